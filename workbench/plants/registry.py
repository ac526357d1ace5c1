"""The registered plant families: adding a family is one module and one line here."""

from __future__ import annotations

from ..errors import InputError
from .base import PlantFamily
from .chebyshev import FAMILY as CHEBYSHEV
from .exponential import FAMILY as EXPONENTIAL
from .expression import FAMILY as EXPRESSION
from .polynomial import FAMILY as POLYNOMIAL

FAMILIES: dict[str, PlantFamily] = {f.name: f for f in (CHEBYSHEV, EXPONENTIAL, EXPRESSION, POLYNOMIAL)}


def family(name: str) -> PlantFamily:
    """The family called ``name`` (ValueError listing the known ones)."""
    try:
        return FAMILIES[name]
    except KeyError:
        raise InputError(f"unknown plant family {name!r}; expected one of {', '.join(FAMILIES)}") from None
