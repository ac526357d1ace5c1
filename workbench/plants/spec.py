"""Plant specs: the one-line text that names a plant in the CLI, JSON and checkpoints.

``NAME:REST`` where NAME is a registered family (``expr`` is the expression family's short
name) and REST its parameters: ``chebyshev:GAMMA[:AMPLITUDE]``,
``exponential:a0,a1,lam0,lam1``, ``polynomial:c00,c01;c10,c11``, ``expr:EXPRESSION``.
:func:`to_spec` and :func:`from_spec` are inverse: ``from_spec(to_spec(p))`` rebuilds ``p``.
"""

from __future__ import annotations

from ..errors import InputError
from .base import Plant
from .registry import FAMILIES, family

# Short names accepted in specs.
ALIASES = {"expr": "expression"}
_SHORT = {v: k for k, v in ALIASES.items()}


def from_spec(spec: str) -> Plant:
    """The plant a spec string names.

    Parameters
    ----------
    spec : str
        ``FAMILY:VALUES``, e.g. ``"chebyshev:3"`` (γ = 3), ``"chebyshev:3:5"`` (and amplitude 5),
        ``"exponential"`` or ``"expr:(1 + nu)*exp(-x)"`` (``workbench bounds --help`` lists
        every family's keys).

    Returns
    -------
    Plant

    Raises
    ------
    InputError
        (a ``ValueError``) naming what was expected: an unknown family, key or value.
    """
    if not isinstance(spec, str):
        raise InputError(f"plant spec must be a string, got {type(spec).__name__}")
    kind, _, rest = spec.partition(":")
    name = ALIASES.get(kind, kind)
    if name not in FAMILIES:
        usages = ", ".join(f.spec_usage for f in FAMILIES.values())
        raise InputError(f"unknown plant spec {spec!r}; expected one of {usages}")
    fam = family(name)
    return fam.build(**fam.parse_spec(rest))


def to_spec(plant: Plant) -> str:
    """The spec string of a plant built by a registered family (inverse of :func:`from_spec`).

    Parameters
    ----------
    plant : Plant

    Returns
    -------
    str
        ``FAMILY:VALUES``; ``from_spec(to_spec(p))`` builds the same plant.

    Raises
    ------
    InputError
        If ``plant.name`` is not a registered family.
    """
    fam = family(plant.name)
    return f"{_SHORT.get(plant.name, plant.name)}:{fam.format_spec(dict(plant.params))}"
