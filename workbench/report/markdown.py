"""Markdown helpers shared by the report writers."""

from __future__ import annotations


def cell(text) -> str:
    """A Markdown table cell: '|' escaped (|k| must not split the cell), newlines flattened."""
    return str(text).replace("|", "\\|").replace("\n", " ")
