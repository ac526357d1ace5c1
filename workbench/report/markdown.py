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


def short_number(v, digits: int = 4) -> str:
    """A number (or a decimal string, kept as written where it leaves the double range) to ``digits``
    significant digits; "—" for None."""
    import math

    if v is None:
        return "—"
    if isinstance(v, str):
        try:
            f = float(v)
        except ValueError:
            return v
        mant, _, exp = v.lower().partition("e")
        if exp and (f == 0 or abs(f) < 1e-300 or not math.isfinite(f)) and mant.strip("+-0.") != "":
            return f"{float(mant):.{digits}g}e{int(exp):+d}"  # beyond double range: keep the decimal string
        v = f
    return f"{v:.{digits}g}"


def relative_note(model) -> str:
    """The note written after a recorded model path that is relative (to the certificate's folder)."""
    return "" if not isinstance(model, str) or model.startswith("/") else " (relative to this file's folder)"
