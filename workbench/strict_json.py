"""The one JSON parser for every file the workbench reads (issue 38).

Certificates (``certify --check``), checkpoint sidecars (``model.json``), the ROA results
records (JSONL) and every other file that is validated against a schema in
``workbench/schemas/`` are parsed by :func:`loads`, which is :func:`json.loads` made strict:

* a **duplicate key** in any object is refused, with the key named.  Python's ``json`` keeps
  the last of two equal keys, jq, JavaScript and Go the first; a file whose meaning depends on
  the reader is not a file this workbench accepts;
* the literals ``NaN``, ``Infinity`` and ``-Infinity`` (not JSON, but accepted by Python's
  parser) are refused;
* nesting too deep for the parser, and integers too long to convert, are refused as bad input.

Types are kept as JSON wrote them: ``3`` is an ``int``, ``3.0`` a ``float``.  Where a schema
asks for an integer the validator (:func:`workbench.schemas.problems`) accepts only an ``int``
(never ``3.0``, never ``true``), so a field whose type changed is refused by its JSON path.

Every failure is an :class:`~workbench.errors.InputError` whose message starts with ``what``
(the argument or file it came from).
"""

from __future__ import annotations

import json

from .errors import InputError

__all__ = ["loads", "DuplicateKeyError"]


class DuplicateKeyError(ValueError):
    """A JSON object with the same key twice."""


def _unique_object(pairs: list) -> dict:
    out = {}
    for key, value in pairs:
        if key in out:
            raise DuplicateKeyError(f"duplicate key {key!r} in one object (readers disagree on which one counts)")
        out[key] = value
    return out


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def loads(text: str | bytes, what: str):
    """The JSON value of ``text`` (str, or UTF-8 bytes), parsed strictly (see the module
    docstring), or an :class:`InputError` ``"{what}: not valid JSON (reason)"``."""
    try:
        if isinstance(text, (bytes, bytearray)):
            text = bytes(text).decode("utf-8")
        return json.loads(text, object_pairs_hook=_unique_object, parse_constant=_no_constant)
    except RecursionError:
        raise InputError(f"{what}: not valid JSON (nested too deeply)") from None
    except (UnicodeDecodeError, ValueError) as exc:  # JSONDecodeError, DuplicateKeyError, long ints
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{what}: not valid JSON ({why[:200]})") from None
