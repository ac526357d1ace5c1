"""The plant object and what a family of plants declares about itself.

A :class:`Plant` evaluates β(x, ν) of u_t = u_x + β(x, u(0,t)) u(0,t) (eq. `ut_def`) and the
three derivatives the analysis needs (β_x, β_ν, β_xν; Lemma 1 `lemma_k_knu` and the set H of
Section IV), vectorised with numpy broadcasting over x ∈ [0, 1] and ν ∈ ℝ.

A :class:`PlantFamily` is one module of this package: its name, its parameters with their
defaults and supported ranges, how to build a plant from them, its sympy form (the input of
rigorous enclosures), and the code the compiled simulator loop knows it by (None: the loop
runs its sympy form as a lowered program, ``workbench.simulate._program``).  :class:`CompactSet` is the set a network is trained on and certified over:
a box of family parameters times the scheduling range ν ∈ [ν_min, ν_max].
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import sympy as sp
from ..errors import InputError

Array = np.ndarray
BetaFn = Callable[[Array, Array], Array]

# The symbols every family's sympy form uses.
X, NU = sp.symbols("x nu", real=True)


@dataclass(frozen=True)
class Plant:
    """β(x, ν) with its derivatives β_x, β_ν, β_xν, all vectorised (numpy broadcasting).

    ``name`` (the family) and ``params`` identify the plant in reports, JSON and checkpoints.
    ``closed_form_kernel`` optionally maps (x, ν) to the exact (k, k_ν, k_x, k_xν); it exists
    only for families with a known solution of eq. `kernel`.  ``sympy_beta`` is β as a sympy
    expression in :data:`X`, :data:`NU` (for enclosures; None if the family has none).
    """

    name: str
    params: tuple[tuple[str, float | str], ...]
    _beta: BetaFn = field(repr=False, compare=False)
    _beta_x: BetaFn = field(repr=False, compare=False)
    _beta_nu: BetaFn = field(repr=False, compare=False)
    _beta_xnu: BetaFn = field(repr=False, compare=False)
    closed_form_kernel: Callable[[Array, Array], tuple[Array, Array, Array, Array]] | None = field(
        default=None, repr=False, compare=False
    )
    # Optional fused evaluation of all four functions on a tensor grid (same values as the
    # separate methods, fewer transcendental calls); used by :meth:`samples`.
    _fused_samples: Callable[[Array, Array], dict[str, Array]] | None = field(
        default=None, repr=False, compare=False
    )
    sympy_beta: sp.Expr | None = field(default=None, repr=False, compare=False)

    def param(self, name: str):
        """The value of one family parameter (``plant.param("gamma")``)."""
        for k, v in self.params:
            if k == name:
                return v
        raise KeyError(f"plant {self.name!r} has no parameter {name!r}; it has {[k for k, _ in self.params]}")

    def beta(self, x, nu) -> Array:
        """β(x, ν)."""
        return self._eval(self._beta, x, nu, "beta")

    def beta_x(self, x, nu) -> Array:
        """∂β/∂x (x, ν)."""
        return self._eval(self._beta_x, x, nu, "beta_x")

    def beta_nu(self, x, nu) -> Array:
        """∂β/∂ν (x, ν)."""
        return self._eval(self._beta_nu, x, nu, "beta_nu")

    def beta_xnu(self, x, nu) -> Array:
        """∂²β/∂x∂ν (x, ν)."""
        return self._eval(self._beta_xnu, x, nu, "beta_xnu")

    def samples(self, x, nus) -> dict[str, Array]:
        """β, β_x, β_ν, β_xν on the grid ``x`` for each ν in ``nus``: arrays (len(nus), len(x))."""
        x = np.asarray(x, dtype=float).reshape(1, -1)
        nus = np.asarray(nus, dtype=float).reshape(-1, 1)
        if self._fused_samples is not None:
            self._check_args(x, nus, "samples")
            with np.errstate(all="ignore"):
                out = self._fused_samples(x, nus)
            for name, arr in out.items():
                if not np.all(np.isfinite(arr)):
                    raise InputError(f"plant {self.name!r} gives non-finite {name} on the requested (x, nu)")
            return out
        return {
            "beta": self.beta(x, nus),
            "beta_x": self.beta_x(x, nus),
            "beta_nu": self.beta_nu(x, nus),
            "beta_xnu": self.beta_xnu(x, nus),
        }

    def describe(self) -> dict:
        """JSON-ready identification of the plant."""
        return {"name": self.name, "params": dict(self.params)}

    @staticmethod
    def _check_args(x: Array, nu: Array, what: str) -> None:
        if not np.all(np.isfinite(x)):
            raise InputError(f"x must be finite, got non-finite values for {what}")
        if np.any(x < 0.0) or np.any(x > 1.0):
            raise InputError(f"x must lie in [0, 1] for {what}; got range [{x.min()}, {x.max()}]")
        if not np.all(np.isfinite(nu)):
            raise InputError(f"nu must be finite, got non-finite values for {what}")

    def _eval(self, fn: BetaFn, x, nu, what: str) -> Array:
        x = np.asarray(x, dtype=float)
        nu = np.asarray(nu, dtype=float)
        self._check_args(x, nu, what)
        with np.errstate(all="ignore"):
            out = np.asarray(fn(x, nu), dtype=float)
        out = np.broadcast_to(out, np.broadcast_shapes(x.shape, nu.shape))
        if not np.all(np.isfinite(out)):
            raise InputError(
                f"plant {self.name!r} gives non-finite {what} on the requested (x, nu); "
                "beta and its derivatives must be finite on [0,1] x [-B_nu, B_nu]"
            )
        return np.array(out)


@dataclass(frozen=True)
class Parameter:
    """One parameter of a family: CLI/spec name, default, supported range [lo, hi], help text.

    ``kind`` is ``"float"`` or ``"text"`` (e.g. the expression family's formula).  A float
    outside [lo, hi] is accepted with a warning: the family's code was validated there only.
    """

    name: str
    default: float | str | None
    help: str
    lo: float = -math.inf
    hi: float = math.inf
    kind: str = "float"


@dataclass(frozen=True)
class PlantFamily:
    """Everything the rest of the workbench needs to know about one family of β.

    ``make(**params) -> Plant``; ``parse_spec(rest) -> params`` reads the part after
    ``NAME:`` of a plant spec and ``format_spec(params) -> rest`` writes it (the round trip of
    :mod:`workbench.plants.spec`); ``compiled_code`` names its β's own code in the compiled
    simulator loop (:mod:`workbench.simulate._compiled`), None to run its sympy form as a
    program there (:mod:`workbench.simulate._program`); ``compiled_params`` gives the own
    code's parameter vector.
    """

    name: str
    summary: str
    parameters: tuple[Parameter, ...]
    make: Callable[..., Plant]
    parse_spec: Callable[[str], dict]
    format_spec: Callable[[dict], str]
    spec_usage: str
    compiled_code: int | None = None
    compiled_params: Callable[[Plant], np.ndarray] | None = None

    def defaults(self) -> dict:
        return {p.name: p.default for p in self.parameters}

    def build(self, **params) -> Plant:
        """``make`` with defaults filled in, unknown names refused, range warnings."""
        names = {p.name for p in self.parameters}
        unknown = sorted(set(params) - names)
        if unknown:
            raise InputError(f"plant family {self.name!r} has no parameter(s) {unknown}; it has {sorted(names)}")
        full = self.defaults()
        full.update({k: v for k, v in params.items() if v is not None})
        for p in self.parameters:
            v = full[p.name]
            if v is None:
                raise InputError(f"plant family {self.name!r} needs parameter {p.name!r} ({p.help})")
            if p.kind == "float":
                f = finite(p.name, v)
                if not p.lo <= f <= p.hi:
                    warnings.warn(f"{self.name} {p.name} = {f:g} lies outside the supported range "
                                  f"[{p.lo:g}, {p.hi:g}]; results there are not validated", stacklevel=3)
        return self.make(**full)


@dataclass(frozen=True)
class CompactSet:
    """A box of family parameters × the scheduling range ν ∈ [nu_min, nu_max].

    This is the set over which a network is trained (operator data) and certified: the
    theorems quantify over (x, ν) ∈ [0, 1] × [-B_ν, B_ν] for each plant of the box.
    ``param_box`` maps a parameter name to (lo, hi) (lo == hi for a fixed value); parameters
    not named take the family default.
    """

    family: str
    param_box: tuple[tuple[str, tuple[float, float]], ...]
    nu_range: tuple[float, float]

    def contains(self, plant: Plant, nu_lo: float, nu_hi: float, tol: float = 1e-12) -> bool:
        if plant.name != self.family:
            return False
        for name, (lo, hi) in self.param_box:
            v = float(plant.param(name))
            if not lo - tol <= v <= hi + tol:
                return False
        return self.nu_range[0] - tol <= nu_lo and nu_hi <= self.nu_range[1] + tol


def finite(name: str, value) -> float:
    """``float(value)``, refusing non-numbers and non-finite values with the argument's name."""
    if isinstance(value, bool):
        raise InputError(f"{name} must be a real number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a real number, got {value!r}") from None
    if not np.isfinite(v):
        raise InputError(f"{name} must be finite, got {value!r}")
    return v


def lambdify(e: sp.Expr) -> BetaFn:
    """A sympy expression in (X, NU) as a broadcasting numpy function (erf from scipy.special:
    sympy's numpy printer would otherwise print ``math.erf``, which takes no arrays)."""
    import scipy.special

    f = sp.lambdify((X, NU), e, modules=[{"erf": scipy.special.erf}, "numpy"])

    def fn(x, nu):
        return np.broadcast_to(np.asarray(f(x, nu), dtype=float), np.broadcast_shapes(np.shape(x), np.shape(nu)))

    return fn
