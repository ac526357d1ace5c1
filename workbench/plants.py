"""Recirculation functions β(x, ν) of the plant u_t = u_x + β(x, u(0,t)) u(0,t) (eq. `ut_def`).

A :class:`Plant` evaluates β and the three derivatives the paper's analysis needs
(β_x, β_ν, β_xν; Lemma 1 and the set H of Section IV), vectorised with numpy
broadcasting over x ∈ [0, 1] and ν ∈ ℝ.

Three families:

* :func:`chebyshev` — the paper's plant (Section X), β = A cos((γ+ν) arccos x).
  With θ = arccos x and m = γ + ν,

      β_x  = A m sin(mθ) / sin θ,                 β_x(1, ν)  = A m²,
      β_ν  = -A θ sin(mθ),
      β_xν = A [sin(mθ) + mθ cos(mθ)] / sin θ,     β_xν(1, ν) = 2 A m.

  The quotients have removable singularities at x = 1 (θ = 0); they are evaluated
  by their Taylor series in θ there, so no NaN or inf appears anywhere on [0, 1].
* :func:`exponential` — β = a(ν) e^{λ(ν) x} with a, λ affine in ν, whose kernel is
  known in closed form, k = -a e^{(λ+a)x} (Laplace transform of eq. `kernel`).
* :func:`expression` — any sympy expression in ``x`` and ``nu``; derivatives by sympy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import sympy as sp

Array = np.ndarray
_BetaFn = Callable[[Array, Array], Array]

# Below this θ the quotients sin(mθ)/sin θ are taken from their Taylor series:
# the series' truncation error is O(θ⁴ m⁵) ≲ 1e-20 for |m| ≤ 1e3, far below rounding.
_THETA_SERIES = 1e-6


@dataclass(frozen=True)
class Plant:
    """β(x, ν) with its derivatives β_x, β_ν, β_xν, all vectorised (numpy broadcasting).

    ``name`` and ``params`` identify the plant in reports, JSON and checkpoints.
    ``closed_form_kernel`` optionally maps (x, ν) to the exact (k, k_ν, k_x, k_xν);
    it exists only for families with a known solution of eq. `kernel`.
    """

    name: str
    params: tuple[tuple[str, float | str], ...]
    _beta: _BetaFn = field(repr=False, compare=False)
    _beta_x: _BetaFn = field(repr=False, compare=False)
    _beta_nu: _BetaFn = field(repr=False, compare=False)
    _beta_xnu: _BetaFn = field(repr=False, compare=False)
    closed_form_kernel: Callable[[Array, Array], tuple[Array, Array, Array, Array]] | None = field(
        default=None, repr=False, compare=False
    )
    # Optional fused evaluation of all four functions on a tensor grid (same values as the
    # separate methods, fewer transcendental calls); used by :meth:`samples`.
    _fused_samples: Callable[[Array, Array], dict[str, Array]] | None = field(
        default=None, repr=False, compare=False
    )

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
                    raise ValueError(f"plant {self.name!r} gives non-finite {name} on the requested (x, nu)")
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
            raise ValueError(f"x must be finite, got non-finite values for {what}")
        if np.any(x < 0.0) or np.any(x > 1.0):
            raise ValueError(f"x must lie in [0, 1] for {what}; got range [{x.min()}, {x.max()}]")
        if not np.all(np.isfinite(nu)):
            raise ValueError(f"nu must be finite, got non-finite values for {what}")

    def _eval(self, fn: _BetaFn, x, nu, what: str) -> Array:
        x = np.asarray(x, dtype=float)
        nu = np.asarray(nu, dtype=float)
        self._check_args(x, nu, what)
        with np.errstate(all="ignore"):
            out = np.asarray(fn(x, nu), dtype=float)
        out = np.broadcast_to(out, np.broadcast_shapes(x.shape, nu.shape))
        if not np.all(np.isfinite(out)):
            raise ValueError(
                f"plant {self.name!r} gives non-finite {what} on the requested (x, nu); "
                "beta and its derivatives must be finite on [0,1] x [-B_nu, B_nu]"
            )
        return np.array(out)


# ---------------------------------------------------------------------------
# Chebyshev (the paper's plant)
# ---------------------------------------------------------------------------


def _quotients(m: Array, theta: Array, s: Array, c: Array) -> tuple[Array, Array]:
    """sin(mθ)/sin θ and mθ cos(mθ)/sin θ from s = sin(mθ), c = cos(mθ); both → m at θ = 0.

    Below ``_THETA_SERIES`` the Taylor series in θ replaces the 0/0 quotient.
    """
    small = theta < _THETA_SERIES
    inv_sin = 1.0 / np.sin(np.where(small, 1.0, theta))
    t2 = theta * theta
    ratio = np.where(small, m * (1.0 - (m * m - 1.0) * t2 / 6.0), s * inv_sin)
    tcos = np.where(small, m * (1.0 - (3.0 * m * m - 1.0) * t2 / 6.0), m * theta * c * inv_sin)
    return ratio, tcos


def chebyshev(gamma: float, amplitude: float = 5.0) -> Plant:
    """The paper's recirculation β(x, ν) = A cos((γ+ν) arccos x) (Section X, A = 5)."""
    gamma = _finite("gamma", gamma)
    amplitude = _finite("amplitude", amplitude)
    A = amplitude

    def beta(x, nu):
        return A * np.cos((gamma + nu) * np.arccos(x))

    def beta_x(x, nu):
        th = np.arccos(x)
        m = gamma + nu
        ratio, _ = _quotients(m, th, np.sin(m * th), 0.0)
        return A * m * ratio

    def beta_nu(x, nu):
        th = np.arccos(x)
        return -A * th * np.sin((gamma + nu) * th)

    def beta_xnu(x, nu):
        th = np.arccos(x)
        m = gamma + nu
        mth = m * th
        ratio, tcos = _quotients(m, th, np.sin(mth), np.cos(mth))
        return A * (ratio + tcos)

    def fused(x, nu):
        th = np.arccos(x)  # (1, N)
        m = gamma + nu  # (M, 1)
        mth = m * th
        s, c = np.sin(mth), np.cos(mth)
        ratio, tcos = _quotients(m, th, s, c)
        return {
            "beta": A * c,
            "beta_x": A * m * ratio,
            "beta_nu": -A * th * s,
            "beta_xnu": A * (ratio + tcos),
        }

    return Plant(
        name="chebyshev",
        params=(("gamma", gamma), ("amplitude", amplitude)),
        _beta=beta,
        _beta_x=beta_x,
        _beta_nu=beta_nu,
        _beta_xnu=beta_xnu,
        _fused_samples=fused,
    )


# ---------------------------------------------------------------------------
# Exponential family with a closed-form kernel
# ---------------------------------------------------------------------------


def exponential(a0: float = 1.0, a1: float = 0.5, lam0: float = -1.0, lam1: float = 1.0) -> Plant:
    """β = a(ν) e^{λ(ν)x}, a = a0 + a1 ν, λ = lam0 + lam1 ν.

    Closed form of eq. `kernel`: in Laplace variables K = -B/(1-B) with B = a/(s-λ),
    so K = -a/(s-λ-a) and k = -a e^{(λ+a)x}. With μ = λ + a, μ' = lam1 + a1:

        k_ν  = -a1 e^{μx} - a μ' x e^{μx},
        k_x  = -a μ e^{μx},
        k_xν = -(a1 μ + a μ') e^{μx} - a μ μ' x e^{μx}.
    """
    a0, a1, lam0, lam1 = (_finite(n, v) for n, v in (("a0", a0), ("a1", a1), ("lam0", lam0), ("lam1", lam1)))

    def a(nu):
        return a0 + a1 * nu

    def lam(nu):
        return lam0 + lam1 * nu

    def beta(x, nu):
        return a(nu) * np.exp(lam(nu) * x)

    def beta_x(x, nu):
        return a(nu) * lam(nu) * np.exp(lam(nu) * x)

    def beta_nu(x, nu):
        return (a1 + a(nu) * lam1 * x) * np.exp(lam(nu) * x)

    def beta_xnu(x, nu):
        e = np.exp(lam(nu) * x)
        return (a1 * lam(nu) + a(nu) * lam1) * e + a(nu) * lam(nu) * lam1 * x * e

    def kernel(x, nu):
        x = np.asarray(x, dtype=float)
        nu = np.asarray(nu, dtype=float)
        aa, mu, dmu = a(nu), lam(nu) + a(nu), lam1 + a1
        e = np.exp(mu * x)
        k = -aa * e
        k_nu = -a1 * e - aa * dmu * x * e
        k_x = -aa * mu * e
        k_xnu = -(a1 * mu + aa * dmu) * e - aa * mu * dmu * x * e
        return k, k_nu, k_x, k_xnu

    return Plant(
        name="exponential",
        params=(("a0", a0), ("a1", a1), ("lam0", lam0), ("lam1", lam1)),
        _beta=beta,
        _beta_x=beta_x,
        _beta_nu=beta_nu,
        _beta_xnu=beta_xnu,
        closed_form_kernel=kernel,
    )


# ---------------------------------------------------------------------------
# Arbitrary sympy expression
# ---------------------------------------------------------------------------

_X, _NU = sp.symbols("x nu", real=True)


def expression(text: str) -> Plant:
    """β given as a sympy expression in ``x`` and ``nu``, e.g. ``"(1+0.5*nu)*exp((-1+nu)*x)"``.

    The derivatives come from sympy (symbolic differentiation), lambdified to numpy.
    Any other symbol, or a function sympy does not know, is an error.
    """
    if not isinstance(text, str) or not text.strip():
        raise ValueError("beta expression must be a non-empty string in the symbols x and nu")
    from sympy.parsing.sympy_parser import (
        convert_xor,
        parse_expr,
        standard_transformations,
    )

    allowed = {"x": _X, "nu": _NU}
    try:
        expr = parse_expr(
            text,
            local_dict=allowed,
            transformations=standard_transformations + (convert_xor,),
            evaluate=True,
        )
    except Exception as exc:  # sympy raises many kinds here
        raise ValueError(f"cannot parse beta expression {text!r}: {exc}") from None
    if not isinstance(expr, sp.Expr):
        raise ValueError(f"beta expression {text!r} is not a scalar expression")
    unknown = {str(s) for s in expr.free_symbols} - {"x", "nu"}
    if unknown:
        raise ValueError(
            f"beta expression {text!r} uses unknown symbols {sorted(unknown)}; only x and nu are allowed"
        )
    undefined = sorted({str(f.func) for f in expr.atoms(sp.Function) if isinstance(f, sp.core.function.AppliedUndef)})
    if undefined:
        raise ValueError(f"beta expression {text!r} uses unknown functions {undefined}")

    derivs = {
        "beta": expr,
        "beta_x": sp.diff(expr, _X),
        "beta_nu": sp.diff(expr, _NU),
        "beta_xnu": sp.diff(expr, _X, _NU),
    }
    fns = {name: _lambdify(e) for name, e in derivs.items()}
    return Plant(
        name="expression",
        params=(("beta", text),),
        _beta=fns["beta"],
        _beta_x=fns["beta_x"],
        _beta_nu=fns["beta_nu"],
        _beta_xnu=fns["beta_xnu"],
    )


def _lambdify(e: sp.Expr) -> _BetaFn:
    f = sp.lambdify((_X, _NU), e, modules="numpy")

    def fn(x, nu):
        return np.broadcast_to(np.asarray(f(x, nu), dtype=float), np.broadcast_shapes(np.shape(x), np.shape(nu)))

    return fn


def _finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def from_spec(spec: str) -> Plant:
    """Parse a compact plant spec used by the CLI and checkpoints.

    ``chebyshev:GAMMA[:AMPLITUDE]``, ``exponential:a0,a1,lam0,lam1`` or ``expr:EXPRESSION``.
    """
    kind, _, rest = spec.partition(":")
    if kind == "chebyshev":
        parts = [p for p in rest.split(":") if p]
        if not 1 <= len(parts) <= 2:
            raise ValueError(f"plant spec {spec!r}: expected chebyshev:GAMMA[:AMPLITUDE]")
        return chebyshev(*(float(p) for p in parts))
    if kind == "exponential":
        vals = [float(p) for p in rest.split(",") if p] if rest else []
        if len(vals) not in (0, 4):
            raise ValueError(f"plant spec {spec!r}: expected exponential:a0,a1,lam0,lam1")
        return exponential(*vals)
    if kind == "expr":
        return expression(rest)
    raise ValueError(f"unknown plant spec {spec!r}; expected chebyshev:..., exponential:... or expr:...")
