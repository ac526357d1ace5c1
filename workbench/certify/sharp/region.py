r"""The sharp region of attraction: Lemma S of docs/sharp_roa.md, certified in Arb.

For the functional V = ½‖w‖_c² + (b/2)‖w_x‖_c² of the target system, Lemma S shows dV/dt =
−Ap² + Bp + C exactly in p = w_x(0, t) (identity S1) and bounds A, B, C on each direction
t ∈ [0, π/2] of the ellipse V = r (X = ‖w‖_c = (2r)^{1/2} cos t, Y = ‖w_x‖_c = (2r/b)^{1/2} sin t):

    r*(t) = 2b m(t) / (P(t)² + 2b m(t) e^c ℓ(t)²),    r = min(min_t r*(t), r_ν),
    Ω₀ = min(r/κ, B_ν²)                                (κ: Lemma S-κ, sup V(w)/Ω(u)),

with P ≥ |B|/r, ℓ ≥ |Ω(1)|/r^{1/2}, m ≤ (−C)/r − ηc on the unit ellipse, for the exact kernel
(ε = 0, the gs-exact loop) and for a neural operator of accuracy ε in either approach
("full-kernel": transformation and control with k̂; "gain-only": transformation with k).
Every state with Ω(u₀) ≤ Ω₀ then has |u(0, t)| ≤ B_ν and V(t) ≤ V(0)e^{−ηct}.

Certification: each function of P, ℓ, m is increasing in X and Y (m decreasing), so on a
t-cell [t₀, t₁] the corner X = √2 cos t₀, Y = (2/b)^{1/2} sin t₁ gives a lower bound of r*(t);
it is evaluated in Arb from the scalars' float upper bounds (:mod:`.scalars`), and the
minimum over the cells is the certified level.  (b, c) are chosen by Nelder–Mead on the same
formulas in floats at points t — a two-parameter, nonsmooth (min over t) problem for which a
derivative-free search is the simple, robust choice; IPOPT needs a smooth model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...constants.result import Quantity
from ...errors import InputError
from .scalars import KernelCells, SharpScalars, scalars

APPROACHES = ("full-kernel", "gain-only")
DEFAULT_ETA = 0.01      # certified decay rate ηc of V
DEFAULT_T_CELLS = 512   # cells of [0, π/2] in the certified minimum
C_MAX = 100.0           # the weights e^{cx} stay in double range (at c = 100, Ω₀ is already ~10^-125 at γ = 3)
_SURROGATE_T = 257      # points of [0, π/2] in the float search


class _FloatOps:
    sqrt = staticmethod(math.sqrt)
    exp = staticmethod(math.exp)

    @staticmethod
    def num(v):
        return float(v)

    @staticmethod
    def min(a, b):
        return min(a, b)


class _ArbOps:
    """Arb balls; ``min`` of two balls is a ball containing [min(lo), min(hi)]."""

    @staticmethod
    def num(v):
        from ..arith.arb_float import exact_arb
        return exact_arb(float(v))

    @staticmethod
    def sqrt(v):
        return v.sqrt()

    @staticmethod
    def exp(v):
        return v.exp()

    @staticmethod
    def min(a, b):
        from ..arith.arb_float import interval_ball, lower, upper
        return interval_ball(min(lower(a), lower(b)), min(upper(a), upper(b)))


@dataclass(frozen=True)
class _Geometry:
    """θ = (1−e^{−c})/c, E = 2(e^{c/2}−1)/c, e_c = ((e^c−1)/c)^{1/2}, e^c, e^{c/2}."""

    theta: object
    E: object
    e_c: object
    ec: object
    ec_half: object

    @classmethod
    def of(cls, c, ops) -> "_Geometry":
        ec = ops.exp(c)
        half = ops.exp(c / 2)
        return cls(theta=(1 - ops.exp(-c)) / c, E=2 * (half - 1) / c, e_c=ops.sqrt((ec - 1) / c), ec=ec,
                   ec_half=half)


def _gamma_hat(S, eps, G, X, ops):
    """|Γ|/V^{1/2} ≤ ε θ^{1/2} m_β X̂ (gain-only: w(1) = Γ)."""
    return eps * ops.sqrt(G.theta) * (1 + S.N_beta) * X


def _nu_sq(approach, S, eps, G, X, Y, ops):
    """ν̂² ≥ w(0)²/V at the unit-ellipse corner: with w(1) = 0, min(θY², 2XY) (F1, and
    w(0)² = −2∫w w_x ≤ 2XY); gain-only, min((|Γ| + θ^{1/2}Y)², Γ² + 2XY)."""
    if approach == "gain-only":
        gam = _gamma_hat(S, eps, G, X, ops)
        a = gam + ops.sqrt(G.theta) * Y
        return ops.min(a * a, gam * gam + 2 * X * Y)
    return ops.min(G.theta * Y * Y, 2 * X * Y)


def _direction_full_kernel(S, b, c, eps, eta, G, X, Y, rho, ops, nu2=None):
    """(P, ℓ, m) of the full-kernel loop at the unit-ellipse corner (X, Y) (docs, ε > 0 part);
    ``rho`` ≥ V^{1/2} on the certified set (the cubic terms); ``nu2``: :func:`_nu_sq` at this
    corner when the caller has it already (the cap needs it too)."""
    mb = 1 + S.N_beta
    q = mb * eps * G.E
    if not q < 1:
        return None
    w0 = mb * (S.N_knu * mb * G.E + G.E) / (1 - q)
    w1 = mb * ((S.g0 + S.N_kxnu) * mb * G.E + 1 + G.E) / (1 - q)
    w2 = mb * (S.M_knu * mb * G.E + ops.sqrt(G.theta)) / (1 - q)
    d0 = 1 + S.beta_L1
    d1 = 1 + S.beta0 + S.beta_x_L1
    nu2 = _nu_sq("full-kernel", S, eps, G, X, Y, ops) if nu2 is None else nu2
    nu = ops.sqrt(nu2)
    ell = ops.min(S.L_X * X, S.L_Y * Y) + eps * w2 * X
    P0 = S.N_g * X * X + b * S.g0 * (nu2 / 2 + c * X * X / 2) + b * S.N_gx * X * Y
    D1 = eps * (d0 + rho * ell)
    P = P0 + eps * w0 * X * X + b * eps * w1 * X * Y + b * G.ec * nu * ell * D1
    nuR = nu * eps * (X * (d0 * G.e_c + rho * (S.N_g + eps * w0) * X)
                      + b * Y * (d1 * G.e_c + rho * (S.g0 + S.N_gx + eps * w1) * X))
    m = (1 - eta) * c - nuR - (b / 2) * G.ec * nu2 * D1 * D1
    return P, ell, m


def _direction_gain_only(S, b, c, eps, eta, G, X, Y, ops, nu2=None):
    """(P, ℓ, m) of the gain-only loop at the unit-ellipse corner (X, Y) (docs, ε > 0 part);
    ``nu2`` as in :func:`_direction_full_kernel`."""
    sth = ops.sqrt(G.theta)
    Gam = _gamma_hat(S, eps, G, X, ops)
    T = eps * sth * (Y + (S.beta0 + S.N_beta_x) * X)
    nu2 = _nu_sq("gain-only", S, eps, G, X, Y, ops) if nu2 is None else nu2
    E1 = T + ops.sqrt(nu2) * eps * S.beta_L1
    ell = ops.min(S.L_X * X, S.L_Y * Y + Gam * S.G1) + Gam
    P = (S.N_g * X * X + b * S.g0 * (G.ec * Gam * Gam / 2 + nu2 / 2 + c * X * X / 2) + b * S.N_gx * X * Y
         + b * G.ec * ell * E1)
    m = (1 - eta) * c - (G.ec / 2) * Gam * Gam - (b / 2) * G.ec * E1 * E1
    return P, ell, m


def _level(approach, S, b, c, eps, eta, G, X, Y, rho, ops, nu2=None):
    """r*(X, Y) = 2bm/(P² + 2bm e^c ℓ²) (0 where m ≤ 0 or the ε-series does not converge);
    ``G`` the :class:`_Geometry` of c; ``nu2`` :func:`_nu_sq` at (X, Y) if already computed."""
    if approach == "full-kernel":
        out = _direction_full_kernel(S, b, c, eps, eta, G, X, Y, rho, ops, nu2)
    else:
        out = _direction_gain_only(S, b, c, eps, eta, G, X, Y, ops, nu2)
    if out is None:
        return ops.num(0.0)
    P, ell, m = out
    if not m > 0:
        return ops.num(0.0)
    return 2 * b * m / (P * P + 2 * b * m * G.ec * ell * ell)


def _kappa(approach, S, b, eps, G, ops):
    """κ ≥ sup V(w)/Ω(u) (Lemma S-κ): top eigenvalue of ½ααᵀ + (b/2)ββᵀ."""
    a1, a2 = ops.num(S.norm_phi), ops.num(S.N_phi)
    b1, b2 = ops.num(S.norm_k), G.ec_half * (1 + S.N_k)
    if approach == "full-kernel" and eps > 0:
        r2 = ops.sqrt(ops.num(0.5))
        a1, a2 = a1 + eps * G.E * G.ec_half, a2 + eps * G.E * G.ec_half * r2
        b1, b2 = b1 + eps * (1 + G.E) * G.ec_half, b2 + eps * (1 + G.E) * G.ec_half * r2
    p = a1 * a1 / 2 + b * b1 * b1 / 2
    q = a1 * a2 / 2 + b * b1 * b2 / 2
    s = a2 * a2 / 2 + b * b2 * b2 / 2
    return (p + s) / 2 + ops.sqrt((p - s) * (p - s) / 4 + q * q)


def _check(approach, eps, eta, B_nu):
    if approach not in APPROACHES:
        raise InputError(f"approach must be one of {APPROACHES}, got {approach!r}")
    if not (isinstance(eps, (int, float)) and math.isfinite(eps) and eps >= 0):
        raise InputError(f"eps (network accuracy ε) must be a number >= 0, got {eps!r}")
    if not (math.isfinite(eta) and 0 <= eta < 1):
        raise InputError(f"eta (decay fraction) must lie in [0, 1), got {eta!r}")
    if not (math.isfinite(B_nu) and B_nu > 0):
        raise InputError(f"B_nu must be a positive number, got {B_nu!r}")


def surrogate_log10_omega0(cells: KernelCells, approach: str, b: float, c: float, eps: float = 0.0,
                           eta: float = DEFAULT_ETA) -> float:
    """log₁₀ Ω₀ in floats at points t (the search's objective; not a certificate)."""
    if not (b > 0 and c > 0):
        return -math.inf
    S = scalars(cells, c)
    ops = _FloatOps
    G = _Geometry.of(c, ops)
    ts = np.linspace(0.0, math.pi / 2, _SURROGATE_T)
    pts = [(math.sqrt(2) * math.cos(t), math.sqrt(2 / b) * math.sin(t)) for t in ts]
    nus = [_nu_sq(approach, S, eps, G, X, Y, ops) for X, Y in pts]  # once per point: the cap and the level
    cap = cells.B_nu ** 2 / max(nus)
    r = min(min(_level(approach, S, b, c, eps, eta, G, X, Y, math.sqrt(cap), ops, n)
                for (X, Y), n in zip(pts, nus)), cap)
    if not r > 0:
        return -math.inf
    kappa = _kappa(approach, S, b, eps, G, ops)
    return math.log10(min(r / kappa, cells.B_nu ** 2))


@dataclass(frozen=True)
class SharpRegion:
    """A certified sharp region of attraction (Lemma S): Ω(u₀) ≤ ``Omega0`` ⇒ |u(0,t)| ≤ B_ν and
    V(t) ≤ V(0)e^{−ηct}.  ``Omega0`` is the lower end of the Arb result (a ``Quantity``);
    ``certified`` is False when no positive level could be shown (then Omega0 is none)."""

    approach: str
    eps: float
    B_nu: float
    b: float
    c: float
    eta: float
    level: Quantity          # r: V(0) ≤ r is forward invariant
    level_cap: Quantity      # r_ν: the structural cap |u(0)| ≤ B_ν
    kappa: float             # upper bound of sup V(w)/Ω(u)
    Omega0: Quantity
    certified: bool
    binding: str             # "cap" (|u(0)| ≤ B_ν binds) or "decay" (dV/dt < 0 binds)
    t_cells: int
    scalars: SharpScalars

    def to_json(self) -> dict:
        Om = self.Omega0.to_json()
        return {
            "approach": self.approach, "variant": "sharp", "eps": self.eps, "B_nu": self.B_nu,
            "b": self.b, "c": self.c, "eta": self.eta, "decay_rate": self.eta * self.c,
            "level": self.level.to_json(), "level_cap": self.level_cap.to_json(), "kappa": self.kappa,
            "Omega0": None if Om is None else Om | {"certified": self.certified},
            "binding": self.binding, "t_cells": self.t_cells, "scalars": self.scalars.as_dict(),
            "lemma": "docs/sharp_roa.md (Lemma S)",
        }


def certify_region(cells: KernelCells, approach: str, b: float, c: float, eps: float = 0.0,
                   eta: float = DEFAULT_ETA, t_cells: int = DEFAULT_T_CELLS) -> SharpRegion:
    """The certified Ω₀ of Lemma S at the given (b, c): Arb on ``t_cells`` cells of [0, π/2]."""
    from ..arith.arb_float import exact_arb, lower, upper

    _check(approach, eps, eta, cells.B_nu)
    if not (math.isfinite(b) and b > 0 and math.isfinite(c) and 0 < c <= C_MAX):
        raise InputError(f"b and c must be positive numbers, c ≤ {C_MAX:g}, got b={b!r}, c={c!r}")
    S = scalars(cells, c)
    ops = _ArbOps
    bA, cA, eA, etaA = (exact_arb(v) for v in (b, c, eps, eta))
    Sa = SharpScalars(**{k: (v if k == "c" else exact_arb(v)) for k, v in S.as_dict().items()})
    edges = np.linspace(0.0, math.pi / 2, t_cells + 1)
    two, two_b = exact_arb(2.0), 2 / bA
    last = len(edges) - 2
    corners = []
    for j, (t0, t1) in enumerate(zip(edges[:-1], edges[1:])):
        # the float π/2 is below the true π/2: the last cell takes sin = 1, so no sliver is missed
        X = exact_arb(upper(two.sqrt() * exact_arb(t0).cos()))
        Y = exact_arb(upper(two_b.sqrt() * (exact_arb(1.0) if j == last else exact_arb(t1).sin())))
        corners.append((X, Y))
    G = _Geometry.of(cA, ops)
    nus = [_nu_sq(approach, Sa, eA, G, X, Y, ops) for X, Y in corners]  # once per corner: the cap and the level
    nu_max = max(upper(n) for n in nus)
    cap_lo = lower(exact_arb(cells.B_nu) ** 2 / exact_arb(nu_max))
    rho = exact_arb(upper(exact_arb(cap_lo).sqrt()))  # ≥ V^{1/2} on the certified set (level ≤ cap)
    r_min = min(lower(_level(approach, Sa, bA, cA, eA, etaA, G, X, Y, rho, ops, n)) for (X, Y), n in zip(corners, nus))
    level = max(0.0, min(r_min, cap_lo))
    kappa = upper(_kappa(approach, Sa, bA, eA, G, ops))
    if level > 0:
        om = exact_arb(level) / exact_arb(kappa)
        om_lo = min(lower(om), lower(exact_arb(cells.B_nu) ** 2))
        Omega0 = Quantity.of_decimal(_decimal_down(om_lo))
    else:
        Omega0 = Quantity.none()
    lvl = Quantity.of_decimal(_decimal_down(level)) if level > 0 else Quantity.none()
    return SharpRegion(approach=approach, eps=float(eps), B_nu=cells.B_nu, b=float(b), c=float(c), eta=float(eta),
                       level=lvl, level_cap=Quantity.of_decimal(_decimal_down(cap_lo)), kappa=kappa,
                       Omega0=Omega0, certified=level > 0,
                       binding="cap" if level > 0 and cap_lo <= r_min else "decay", t_cells=t_cells, scalars=S)


def _decimal_down(v: float) -> str:
    from ..arith.arb_float import decimal_down
    return decimal_down(v, 12)


def optimise(cells: KernelCells, approach: str, eps: float = 0.0, eta: float = DEFAULT_ETA,
             c: float | None = None) -> tuple[float, float]:
    """(b, c) maximising the float surrogate of log₁₀ Ω₀ (over b alone when ``c`` is given): a
    coarse grid, then Nelder–Mead in (log b[, c]) from the two best grid points."""
    from scipy.optimize import minimize

    _check(approach, eps, eta, cells.B_nu)
    if c is not None and not (isinstance(c, (int, float)) and math.isfinite(c) and 0 < c <= C_MAX):
        raise InputError(f"c must be a positive number ≤ {C_MAX:g} (Lemma S's weights e^(cx) in double range), got {c!r}")
    fixed = c

    def f(z):
        v = surrogate_log10_omega0(cells, approach, math.exp(z[0]), z[1] if fixed is None else fixed, eps, eta)
        return 1e3 if not math.isfinite(v) else -v

    cs = (0.1, 0.3, 0.6, 1.0, 2.0) if fixed is None else (fixed,)
    grid = [(lb, cc) for lb in np.linspace(-8, 2, 11) for cc in cs]
    grid += [(-3.0, 0.7), (-1.0, 0.5), (-4.0, 0.6)] if fixed is None else []  # seeds near the usual optima
    ranked = sorted(grid, key=f)[:2]
    best = None
    for z0 in ranked:
        z0 = np.array(z0 if fixed is None else z0[:1], dtype=float)
        res = minimize(f, z0, method="Nelder-Mead", options={"xatol": 1e-3, "fatol": 1e-4, "maxiter": 300})
        if best is None or res.fun < best.fun:
            best = res
    return math.exp(best.x[0]), float(best.x[1]) if fixed is None else float(fixed)


def sharp_region(plant, B_nu: float, approach: str, eps: float = 0.0, *, eta: float = DEFAULT_ETA,
                 b: float | None = None, c: float | None = None, cells: KernelCells | None = None,
                 t_cells: int = DEFAULT_T_CELLS) -> SharpRegion:
    """Lemma S end to end: the kernel cells, the (b, c) search unless both are given, and the
    Arb certificate at the optimum."""
    from .scalars import kernel_cells

    _check(approach, eps, eta, B_nu)
    cells = cells if cells is not None else kernel_cells(plant, B_nu)
    if b is None:
        b, c = optimise(cells, approach, eps, eta, c)
    elif c is None:
        raise InputError("give c with b (or neither, to search both)")
    return certify_region(cells, approach, b, c, eps, eta, t_cells)
