"""A plant family as a range of one parameter (issue 22); the network fitted for all of it is
:mod:`workbench.operator.family_fit`'s.

Shift-invariant families
------------------------
The paper trains one DeepONet for the family β(x, ν; γ) = A cos((γ + ν) arccos x), γ ∈ [3, 8]
(Section V).  There β depends on (γ, ν) only through s = γ + ν, and so does the kernel: the
Volterra equation eq. `kernel`, k = −β + β∗k at a fixed ν, needs nothing but the function
β(·, ν), so k(x, ν; γ) = K(x, γ + ν).  A DeepONet whose branch ignores its ν entry (first-layer
weights 0 there, :func:`workbench.operator.single_plant.zero_nu_column`) is the operator form
β(·, ν) ↦ k(·, ν) itself, and is a function of (x, γ + ν) as well.  Every ν-derivative at a
fixed γ is then an s-derivative, and for a parameter box [a, b] (centre γ₀, half-width h)

    {(x, γ + ν) : x ∈ [0, 1], γ ∈ [a, b], |ν| ≤ B_ν} = [0, 1] × [γ₀ − (B_ν + h), γ₀ + (B_ν + h)],

the single plant γ₀ on the widened range |ν'| ≤ B_ν + h.  So the whole box is one single-plant
problem — exactly, not by sampling γ: the fit is the single-plant recipe at γ₀ on the
widened range with the ν column held at 0 (:func:`workbench.operator.family_fit.fit_family`), and family certification
(:mod:`workbench.certify.family`) is single-plant certification of each box on its widened range,
with ε*(c) of the box from the β bounds on the widened range (they hold for every plant in the
box) and the constants' own B_ν unchanged.

Other parameters (the amplitude, the exponential family's a₀ … λ₁), and γ for a network that
reads ν, have no such reduction.  A network for such a range is fitted on several plants of it
(the paper's branch input [β(sensors, ν), ν]; :func:`workbench.operator.family_fit.fit_family`);
its boxes are certified with the parameter carried as an interval through every enclosure
(:func:`workbench.certify.enclose.plant_forms.check_box`): sound for every plant of the box, but
the enclosures lose the parameter's correlation between sensors and between series terms, so a
box must be very narrow (measured on the shipped γ = 3 network: an amplitude box of half-width
10⁻⁸ widens the kernel's point enclosures by 1.8e-4 and the network's by 3.6e-6) — until the
parameter is enclosed to first order, a fitted range is certified as parameter uncertainty
around its plants, not as the training range it is.  So is an
expression's free parameter (``--beta "a*cos((3+nu)*x)" --beta-param a=LO:HI``): the formula
parsed with the parameter as a symbol, bound to the box's ball in the Arb and jet evaluators.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InputError

# family → (its shift parameter, the other parameters with their defaults)
SHIFT_FAMILIES = {"chebyshev": ("gamma", {"amplitude": 5.0})}
# family → every parameter with its default: each may be a range (a box parameter unless it is
# the shift parameter of a ν-blind network); keep in step with providers.BOX_PARAMETERS
RANGE_FAMILIES = {"chebyshev": {"gamma": 3.0, "amplitude": 5.0},
                  "exponential": {"a0": 1.0, "a1": 0.5, "lam0": -1.0, "lam1": 1.0}}


@dataclass(frozen=True)
class FamilyRange:
    """One parameter of a family over [lo, hi], the others fixed (see the module docstring:
    :attr:`is_shift` says whether the range reduces to one plant on a widened ν-range)."""

    plant: str
    parameter: str
    lo: float
    hi: float
    fixed: tuple = ()  # ((name, value), ...)
    beta: str | None = None  # the formula, for plant "expression" (its parameters: --beta-param)

    def __post_init__(self):
        if self.plant == "expression":
            self._check_expression()
            return
        if self.beta is not None:
            raise InputError(f"a {self.plant} family range takes no formula (beta is for plant 'expression')")
        if self.plant not in RANGE_FAMILIES:
            raise InputError(f"a parameter range needs a family whose β is enclosed over a parameter box; "
                             f"{self.plant!r} is not one (known: {', '.join(RANGE_FAMILIES)})")
        if self.parameter not in RANGE_FAMILIES[self.plant]:
            raise InputError(f"--{self.parameter}: not a parameter of the {self.plant} family "
                             f"({', '.join(RANGE_FAMILIES[self.plant])})")
        defaults = {k: v for k, v in RANGE_FAMILIES[self.plant].items() if k != self.parameter}
        for v, name in ((self.lo, "lower end"), (self.hi, "upper end")):
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InputError(f"--{self.parameter} range: the {name} must be a finite number, got {v!r}")
        if not self.lo < self.hi:
            raise InputError(f"--{self.parameter} {self.lo:g}:{self.hi:g}: the range needs LO < HI")
        self._check_domain()
        fixed = dict(defaults) | dict(self.fixed)
        unknown = set(fixed) - set(defaults)
        if unknown:
            raise InputError(f"{self.plant} family: unknown parameters {sorted(unknown)}")
        object.__setattr__(self, "lo", float(self.lo))
        object.__setattr__(self, "hi", float(self.hi))
        object.__setattr__(self, "fixed", tuple(sorted((k, float(v)) for k, v in fixed.items())))

    def _check_domain(self):
        """The range lies in the family's supported range of the parameter
        (:class:`workbench.plants.base.Parameter` ``lo``/``hi``, where the family's code was
        validated; a single plant outside it only warns, but a range is certified on boxes whose
        enclosures are only known to hold there — e.g. ``--a0 1:1e308`` overflows the
        exponential family's series), and its width is a finite double.  Checked here, before
        any work (issue 38)."""
        from .. import plants

        prm = {p.name: p for p in plants.family(self.plant).parameters}[self.parameter]
        flag = self.flag
        if not (prm.lo <= self.lo and self.hi <= prm.hi):
            raise InputError(f"{flag}: outside the {self.plant} family's supported range "
                             f"[{prm.lo:g}, {prm.hi:g}] of {self.parameter} (a range must lie in it)")
        if not math.isfinite(float(self.hi) - float(self.lo)):
            raise InputError(f"{flag}: the range's width overflows double range")

    def _check_expression(self):
        """An expression's range: its formula parses with the range's parameter and the fixed
        ones (:func:`workbench.plants.expression.parse_beta`, never evaluated), ends finite."""
        from ..plants.expression import check_parameter_names, parse_beta

        if not isinstance(self.beta, str):
            raise InputError("an expression family range needs its formula (beta)")
        for v, name in ((self.lo, "lower end"), (self.hi, "upper end")):
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InputError(f"--beta-param {self.parameter} range: the {name} must be a finite number, got {v!r}")
        if not self.lo < self.hi:
            raise InputError(f"--beta-param {self.parameter}={self.lo:g}:{self.hi:g}: the range needs LO < HI")
        if not math.isfinite(float(self.hi) - float(self.lo)):
            raise InputError(f"--beta-param {self.parameter}={self.lo:g}:{self.hi:g}: the range's width "
                             "overflows double range")
        fixed = dict(self.fixed)
        for k, v in fixed.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InputError(f"--beta-param {k}: expected a finite number, got {v!r}")
        check_parameter_names((self.parameter, *fixed))
        parse_beta(self.beta, (self.parameter, *fixed))
        object.__setattr__(self, "lo", float(self.lo))
        object.__setattr__(self, "hi", float(self.hi))
        object.__setattr__(self, "fixed", tuple(sorted((k, float(v)) for k, v in fixed.items())))

    @property
    def is_shift(self) -> bool:
        """Whether the parameter is its family's shift parameter (β depends on it + ν only)."""
        return SHIFT_FAMILIES.get(self.plant, (None,))[0] == self.parameter

    @property
    def flag(self) -> str:
        """The command-line flag that names this range: ``--amplitude 4.5:5.5``, or ``--beta-param a=1:2``
        for an expression's parameter."""
        return self.flag_with(f"{self.lo:g}:{self.hi:g}")

    def flag_with(self, value: str) -> str:
        """The flag of this range's parameter with ``value`` (e.g. ``LO:HI``)."""
        if self.plant == "expression":
            return f"--beta-param {self.parameter}={value}"
        return f"--{self.parameter.replace('_', '-')} {value}"

    @property
    def range_key(self) -> str:
        """The range's key in a sidecar's ``training_ranges``: the parameter's name, or
        ``beta_param:NAME`` for an expression's (a formula's names are its own: they cannot clash
        with ``nu`` or a family's parameters there)."""
        return f"beta_param:{self.parameter}" if self.plant == "expression" else self.parameter

    @property
    def text(self) -> str:
        """``gamma 3:8`` (the CLI's form)."""
        return f"{self.parameter} {self.lo:.12g}:{self.hi:.12g}"

    def plant_at(self, value: float):
        """The single plant at parameter ``value``."""
        from .. import plants

        if self.plant == "expression":
            return plants.expression(self.beta, dict(self.fixed) | {self.parameter: float(value)})
        return getattr(plants, self.plant)(**(dict(self.fixed) | {self.parameter: float(value)}))

    def box_plant(self, lo: float, hi: float):
        """(the plant at the box centre γ₀, the half-width h) of the box [lo, hi]: γ₀ is the float
        nearest the midpoint and h the float ≥ max(γ₀ − lo, hi − γ₀) (exact rational arithmetic),
        so [γ₀ − h, γ₀ + h] ⊇ [lo, hi] in spite of rounding."""
        g0 = 0.5 * (float(lo) + float(hi))
        return self.plant_at(g0), covering_half_width(g0, lo, hi)

    def boxes(self, n: int) -> list[tuple[float, float]]:
        """[lo, hi] cut into ``n`` equal boxes (end points exact: lo and hi themselves)."""
        if not (isinstance(n, int) and 1 <= n <= 1000):
            raise InputError(f"--boxes must be an integer in [1, 1000], got {n!r}")
        edges = [self.lo + (self.hi - self.lo) * i / n for i in range(n + 1)]
        edges[0], edges[-1] = self.lo, self.hi
        return list(zip(edges[:-1], edges[1:]))

    def contains(self, other: "FamilyRange") -> bool:
        return (self.plant, self.parameter, self.fixed, self.beta) == (other.plant, other.parameter, other.fixed,
                                                                       other.beta) and \
            self.lo <= other.lo and other.hi <= self.hi

    def to_json(self) -> dict:
        return {"plant": self.plant, "parameter": self.parameter, "range": [self.lo, self.hi],
                "fixed": dict(self.fixed)} | ({"beta": self.beta} if self.beta is not None else {})

    @classmethod
    def from_json(cls, d, where: str = "family") -> "FamilyRange":
        if not isinstance(d, dict) or set(d) - {"beta"} != {"plant", "parameter", "range", "fixed"}:
            raise InputError(f"{where}: expected an object with plant, parameter, range and fixed (and beta for "
                             "an expression)")
        if "beta" in d and not isinstance(d["beta"], str):
            raise InputError(f"{where}.beta: expected the formula as a string")
        r, fixed = d["range"], d["fixed"]
        if not (isinstance(r, list) and len(r) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                            for v in r)):
            raise InputError(f"{where}.range: expected [LO, HI], two numbers")
        if not (isinstance(fixed, dict) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                for v in fixed.values())):
            raise InputError(f"{where}.fixed: expected an object of numbers")
        if not (isinstance(d["plant"], str) and isinstance(d["parameter"], str)):
            raise InputError(f"{where}: plant and parameter must be strings")
        return cls(d["plant"], d["parameter"], float(r[0]), float(r[1]), tuple(fixed.items()), d.get("beta"))


FAMILY_KEYS = ("plant", "parameter", "range", "fixed", "beta")  # a sidecar's family record, less its B_nu


def family_of_model(model) -> FamilyRange | None:
    """The family a checkpoint was fitted for (its sidecar's ``family``), or None."""
    meta = getattr(model, "metadata", None) or {}
    d = meta.get("family")
    return None if d is None else FamilyRange.from_json({k: d[k] for k in FAMILY_KEYS if k in d},
                                                        "the sidecar's family")


def covering_half_width(centre: float, lo: float, hi: float) -> float:
    """The float h ≥ max(centre − lo, hi − centre) in exact rational arithmetic (the nearest one,
    rounded up), so that [centre − h, centre + h] ⊇ [lo, hi] in spite of rounding."""
    from fractions import Fraction

    h_exact = max(Fraction(centre) - Fraction(lo), Fraction(hi) - Fraction(centre))
    h = float(h_exact)
    if Fraction(h) < h_exact:
        h = math.nextafter(h, math.inf)
    return h


def nu_blind(model) -> bool:
    """True when the branch's first-layer weights on the ν entry are all exactly 0 (k̂ then
    depends on ν only through the β samples; see the module docstring)."""
    import numpy as np

    w = model.net.branch.linears[0].weight.detach().double().numpy()
    return bool(np.all(w[:, model.config.nu_index] == 0.0))


__all__ = ["FAMILY_KEYS", "FamilyRange", "RANGE_FAMILIES", "SHIFT_FAMILIES", "covering_half_width", "family_of_model",
           "nu_blind"]
