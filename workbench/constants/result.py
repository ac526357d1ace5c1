"""Result types of the constants engine: ``ConstantValue`` and ``Constants`` (frozen)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..bounds import BetaBounds
from ..verdict import Verdict
from .evaluate import Failure

DECIMAL_LOG10_BITS = 128  # Arb precision of Quantity.of_decimal's log10


@dataclass(frozen=True)
class ConstantValue:
    """One constant: decimal ``value`` (17 significant digits, the ball's midpoint),
    ``log10`` (float), the guaranteed enclosure ``lower`` ≤ exact ≤ ``upper`` (decimal
    strings rounded outward), the paper's equation label ``eq`` and the definition."""

    name: str
    value: str
    log10: float
    lower: str
    upper: str
    eq: str
    doc: str
    latex: str
    correct_bits: int

    def to_json(self) -> dict:
        return {"value": self.value, "log10": self.log10, "enclosure": [self.lower, self.upper], "eq": self.eq}


@dataclass(frozen=True)
class Constants:
    """Every constant of one theorem for one (approach, variant, c, B̆, B_ν[, sups]).

    ``beta_bounds`` is B̆ as used (:class:`workbench.bounds.BetaBounds`; JSON ``beta_bounds``).

    ``values`` maps names (``eps_star``, ``R0``, ``Omega0``, ``M``, ...) to
    ``ConstantValue``; they are also attributes (``result.eps_star.log10``).  If a
    precondition fails, ``failure`` says where and ``values`` holds the steps before it.
    ``balls`` keeps the Arb balls for sound downstream decisions (``ball("eps_star")``).
    """

    approach: str
    variant: str
    c: float
    B_nu: float
    beta_bounds: BetaBounds
    sups: dict | None
    values: dict
    failure: Failure | None
    precision_bits: int
    order: tuple[str, ...]
    balls: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        return self.failure is None

    @property
    def bounds(self) -> BetaBounds:
        """Deprecated alias of :attr:`beta_bounds` (the name before the one vocabulary, issue 23)."""
        import warnings

        warnings.warn("Constants.bounds is deprecated: use Constants.beta_bounds", DeprecationWarning, stacklevel=2)
        return self.beta_bounds

    def __getattr__(self, name):
        values = object.__getattribute__(self, "values")
        if name in values:
            return values[name]
        raise AttributeError(name)

    def __getitem__(self, name: str) -> ConstantValue:
        return self.values[name]

    def ball(self, name: str):
        return self.balls[name]

    def __repr__(self) -> str:  # short: the headline constants (issue 23)
        shown = ", ".join(f"{n}=10^{self.values[n].log10:.4g}" for n in ("eps_star", "Omega0") if n in self.values)
        status = "ok" if self.failure is None else f"{self.failure.status} at {self.failure.step}"
        return (f"Constants({self.approach}, {self.variant}, c={self.c:g}, B_nu={self.B_nu:g}, {status}"
                f"{', ' + shown if shown else ''}, {len(self.values)} values)")

    def to_json(self) -> dict:
        out = {
            "approach": self.approach,
            "variant": self.variant,
            "c": self.c,
            "B_nu": self.B_nu,
            "beta_bounds": self.beta_bounds.to_json(),
            "status": "ok" if self.failure is None else ("failed" if self.failure.status is Verdict.FAIL else "undecided"),
            "failure": None if self.failure is None else self.failure.to_json(),
            "precision_bits": self.precision_bits,
        }
        if self.sups is not None:
            out["sups"] = dict(self.sups)
        for name in self.order:
            if name in self.values:
                out[name] = self.values[name].to_json()
        return out


@dataclass(frozen=True)
class Quantity:
    """A positive quantity that may leave double range, as JSON writes it: ``value`` a decimal
    string, ``log10`` a float (``{"value": ..., "log10": ...}``, docs/vocabulary.md).  "None
    found" is ``Quantity("0", -inf)``, written as JSON ``null``."""

    value: str
    log10: float

    @classmethod
    def of(cls, v: ConstantValue) -> "Quantity":
        return cls(v.value, v.log10)

    @classmethod
    def from_log10(cls, log10: float, digits: int = 12) -> "Quantity":
        """From a float log10 alone (a CasADi value): ``digits`` significant digits, since the
        float's rounding, times |log10|, is the value's relative error."""
        import math

        if not math.isfinite(log10):
            return cls.none()
        import flint

        from ..balls import decimal_string

        return cls(decimal_string(flint.arb(10) ** flint.arb(log10), digits), float(log10))

    @classmethod
    def of_decimal(cls, value: str) -> "Quantity":
        """From a decimal string alone (any exponent; a certificate's rounded-outward ends): the
        string kept as it is, its log10 evaluated in Arb at :data:`DECIMAL_LOG10_BITS` bits, so
        the float is the same on every machine.  A string that is not positive is
        :meth:`none` (no positive quantity)."""
        import math

        import flint

        from ..balls import arb_precision, log10_of

        with arb_precision(DECIMAL_LOG10_BITS):
            x = flint.arb(value)
            if not x > 0:
                return cls.none()
            log10 = log10_of(x)
        return cls(value, log10) if math.isfinite(log10) else cls.none()

    @classmethod
    def none(cls) -> "Quantity":
        return cls("0", float("-inf"))

    def to_json(self) -> dict | None:
        import math

        return {"value": self.value, "log10": self.log10} if math.isfinite(self.log10) else None


@dataclass(frozen=True)
class OptimalC:
    """The c maximising Ω₀ (optionally subject to ε < ε*(c)), found by IPOPT on the
    CasADi log-domain functions and re-evaluated exactly (``constants``).

    ``Omega0`` and ``eps_star`` are the exact values at ``c`` (:class:`Quantity`;
    ``Quantity.none()`` when there is no feasible c or the exact chain fails);
    ``grid_c`` and ``grid_Omega0`` the best point of the grid that started IPOPT.  JSON:
    ``{"c", "Omega0": {"value", "log10"}, "eps_star": {...}, "grid_check": {"c", "Omega0"}, ...}``.
    """

    approach: str
    variant: str
    c: float
    Omega0: Quantity
    eps_star: Quantity
    epsilon: float | str | None
    solver_status: str
    grid_c: float
    grid_Omega0: Quantity
    constants: Constants | None = field(default=None, repr=False)

    def _deprecated(self, old: str, new: str):
        import warnings

        warnings.warn(f"OptimalC.{old} is deprecated: use OptimalC.{new}", DeprecationWarning, stacklevel=3)

    @property
    def log10_Omega0(self) -> float:
        """Deprecated alias of ``Omega0.log10`` (the name before the one vocabulary, issue 23)."""
        self._deprecated("log10_Omega0", "Omega0.log10")
        return self.Omega0.log10

    @property
    def log10_eps_star(self) -> float:
        """Deprecated alias of ``eps_star.log10``."""
        self._deprecated("log10_eps_star", "eps_star.log10")
        return self.eps_star.log10

    @property
    def grid_log10_Omega0(self) -> float:
        """Deprecated alias of ``grid_Omega0.log10``."""
        self._deprecated("grid_log10_Omega0", "grid_Omega0.log10")
        return self.grid_Omega0.log10

    def to_json(self) -> dict:
        return {
            "approach": self.approach, "variant": self.variant, "c": self.c,
            "Omega0": self.Omega0.to_json(), "eps_star": self.eps_star.to_json(),
            "epsilon": self.epsilon, "solver_status": self.solver_status,
            "grid_check": {"c": self.grid_c, "Omega0": self.grid_Omega0.to_json()},
        }
