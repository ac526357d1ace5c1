"""A package's names imported on first use (PEP 562): ``workbench`` and ``workbench.operator``."""

from __future__ import annotations

import importlib


def attribute(namespace: dict, table: dict, name: str):
    """The package attribute ``name`` (``namespace``: the package's globals) from the module ``table``
    names for it, imported now and kept in ``namespace`` (the next look-up is a plain attribute)."""
    module = table.get(name)
    if module is None:
        raise AttributeError(f"module {namespace['__name__']!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", namespace["__name__"]), name)
    namespace[name] = value
    return value
