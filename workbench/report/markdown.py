"""Markdown helpers shared by the report writers."""

from __future__ import annotations


def cell(text) -> str:
    """A Markdown table cell: '|' escaped (|k| must not split the cell), newlines flattened."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def constant_text(v) -> str:
    """A constant (an object with ``.value``, a decimal string, and ``.log10``) as a short number,
    or as 10^log10 where it leaves the double range; "—" for a missing one."""
    import math

    if v is None:
        return "—"
    try:
        f = float(v.value)
    except (TypeError, ValueError):
        f = float("nan")
    if math.isfinite(f) and f != 0.0 and 1e-300 < abs(f) < 1e300:
        return f"{f:.4g}"
    return f"10^{v.log10:.2f}"
