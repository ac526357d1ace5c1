"""Space-time discretisations of u_t = u_x + β(x, u(0,t)) u(0,t), u(1,t) = U(t) (eqs. `ut_def`, `u1_def`).

Two schemes, both batched over the leading axis (many initial conditions at once).  This
module holds the pure-numpy reference implementation of one time step of each, the two
kernel recursions, the boundary quadratures and the diagnostics; the compiled loops in
``_compiled.py`` implement the same formulas and are cross-checked against these.

``paper`` — the published notebook's discretisation, kept so the paper's figures can be
reproduced.  N = 100 nodes x_i = i h, h = 1/99 (``numpy.linspace(0, 1, 100)``), explicit
Euler in time, first-order upwind in space:

    u_i⁺ = u_i + dt [ (u_{i+1} - u_i)/h + u_0 β(x_i, u_0) ],       i = 0..N-2,
    u_{N-1}⁺ = U = h Σ_{i=0}^{N-1} κ_{N-1-i} u_i                  (rectangle rule, old state),

stable for CFL = dt/h ≤ 1.  Its kernel recursion (``kernel="paper"``) is the notebook's

    κ_0 = -β_0,   κ_i = 0.01 Σ_{m=1}^{i-1} κ_{i-m} β_m - β_i,

a first-order rule for eq. `kernel` that drops the j = 0 and j = i terms (a one-cell shift)
and uses the constant 0.01 although the grid spacing is 1/99.

``accurate`` — exact transport along characteristics at CFL = 1 (dt = h = 1/n, grid
x_i = i/n).  Along x + t = const, d/dτ u = f := β(x, u(0,t)) u(0,t), so

    u_i⁺ = u_{i+1} + ∫₀^h f(x_i + h - τ, t + τ) dτ
         ≈ u_{i+1} + (h/2) [ β(x_{i+1}, v) v + β(x_i, v⁺) v⁺ ],   i = 0..n-1,

with v = u_0 and v⁺ = u_0⁺ (the trapezoid rule; its scalar implicit equation for v⁺ is
solved by ``_PICARD`` fixed-point sweeps, a contraction of factor h|β(0, ·)|/2).  The
transport part is exact (no numerical diffusion, a jump stays a jump); the source and the
boundary law are second order: the control law eq. `U_def` is the trapezoid rule on the
*new* state, implicit in U through the end term ½ k_0 U:

    U (1 - h k_0/2) = h [ ½ k_n u_0 + Σ_{j=1}^{n-1} k_{n-j} u_j ],   k = k(·, u_0⁺).

The scheme is second order for initial data compatible with the feedback
(u_0(1) = U(0) and smooth); for incompatible data (e.g. a constant initial condition, the
paper's cases) the exact solution has a jump travelling with speed 1, and the boundary
quadrature across that jump limits the nodal error to first order.

Diagnostics (eq. `u_norm_def`), for the piecewise-linear interpolant of the nodes:

    Ω(u) = u²(0) + ‖u‖² + ‖u_x‖²,   ‖u‖² by the trapezoid rule,
    ‖u_x‖² = Σ_i (u_{i+1} - u_i)²/h.

For a discontinuous solution ‖u_x‖² is infinite; its discrete value grows like jump²/h.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from .. import kernels

SCHEMES = ("paper", "accurate")
PAPER_NODES = 100  # the notebook's numpy.linspace(0, 1, 100)
PAPER_KAPPA_STEP = 0.01  # the notebook's kernel-recursion constant (its "dx"), not 1/99
_PICARD = 3  # fixed-point sweeps for the trapezoid rule's implicit boundary trace


def grid(scheme: str, n: int | None = None) -> np.ndarray:
    """Nodes of ``scheme``: paper → linspace(0, 1, 100); accurate → x_i = i/n, i = 0..n."""
    if scheme == "paper":
        if n not in (None, PAPER_NODES - 1):
            raise InputError(f"n: the paper scheme has a fixed grid of 100 nodes (n = 99); got n={n!r}")
        return np.linspace(0.0, 1.0, PAPER_NODES)
    if scheme == "accurate":
        if n is None:
            n = 100
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 4:
            raise InputError(f"n must be an integer >= 4 for the accurate scheme, got {n!r}")
        return np.arange(n + 1) / n
    raise InputError(f"scheme must be one of {', '.join(SCHEMES)}, got {scheme!r}")


# ---------------------------------------------------------------------------
# Kernel recursions on a grid (rows = scheduling values)
# ---------------------------------------------------------------------------


def paper_kernel(beta: np.ndarray) -> np.ndarray:
    """The notebook's recursion κ_i = 0.01 Σ_{m=1}^{i-1} κ_{i-m} β_m − β_i (rows of ``beta``)."""
    return kernels.notebook_kernel(beta, PAPER_KAPPA_STEP)


def accurate_kernel(beta: np.ndarray, h: float) -> np.ndarray:
    """The project's trapezoid solve of eq. `kernel` (``workbench.kernels.kernel_from_samples``)."""
    return kernels.kernel_from_samples(np.atleast_2d(beta), h)


# ---------------------------------------------------------------------------
# Boundary control laws (eq. `U_def`)
# ---------------------------------------------------------------------------


def paper_boundary(kappa: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """U = h Σ_{i=0}^{N-1} κ_{N-1-i} u_i (the notebook's rectangle rule on the old state)."""
    return h * np.einsum("mi,mi->m", kappa[:, ::-1], u)


def trapezoid_boundary(k: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """U solving U = h[½ k_n u_0 + Σ_{j=1}^{n-1} k_{n-j} u_j + ½ k_0 U] (u_n is not used)."""
    n = u.shape[1] - 1
    s = 0.5 * k[:, n] * u[:, 0] + np.einsum("mj,mj->m", k[:, n - 1 : 0 : -1], u[:, 1:n])
    return h * s / (1.0 - 0.5 * h * k[:, 0])


# ---------------------------------------------------------------------------
# One step of each scheme (numpy reference)
# ---------------------------------------------------------------------------


def paper_step(u: np.ndarray, beta_row: np.ndarray, U: np.ndarray, dt: float, h: float) -> np.ndarray:
    """Euler/upwind step of the paper scheme; ``beta_row`` = β(x_i, u_0) per trajectory."""
    new = np.empty_like(u)
    new[:, :-1] = u[:, :-1] + dt * ((u[:, 1:] - u[:, :-1]) / h + u[:, :1] * beta_row[:, :-1])
    new[:, -1] = U
    return new


def accurate_interior(u: np.ndarray, beta_at, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Characteristic step for nodes 0..n-1 of the accurate scheme; node n is left for U.

    ``beta_at(nu)`` returns β(x_i, ν_m) on the grid for the batch of scheduling values
    ``nu`` (shape (m,)), as an array (m, n+1).  Returns (new state, β(x_i, v⁺), v⁺), where
    v⁺ is the trapezoid fixed point for the new boundary trace, on which the controller
    schedules its kernel.
    """
    h_half = 0.5 * h
    v = u[:, 0]
    b_old = beta_at(v)
    f_old = b_old[:, 1:] * v[:, None]  # f at x_{i+1}, old time, i = 0..n-1
    v_new = u[:, 1] + h * f_old[:, 0]  # explicit predictor
    for _ in range(_PICARD):
        v_new = u[:, 1] + h_half * (f_old[:, 0] + beta_at(v_new)[:, 0] * v_new)
    b_new = beta_at(v_new)
    new = np.empty_like(u)
    new[:, :-1] = u[:, 1:] + h_half * (f_old + b_new[:, :-1] * v_new[:, None])
    return new, b_new, v_new


# ---------------------------------------------------------------------------
# Diagnostics
# ---------------------------------------------------------------------------


def omega(u: np.ndarray, h: float) -> np.ndarray:
    """Ω(u) = u²(0) + ‖u‖² + ‖u_x‖² (eq. `u_norm_def`) of the piecewise-linear interpolant."""
    u = np.atleast_2d(u)
    with np.errstate(over="ignore", invalid="ignore"):
        return u[:, 0] ** 2 + l2_squared(u, h) + np.sum(np.diff(u, axis=1) ** 2, axis=1) / h


def l2_squared(u: np.ndarray, h: float) -> np.ndarray:
    """‖u‖² by the trapezoid rule."""
    u = np.atleast_2d(u)
    with np.errstate(over="ignore", invalid="ignore"):
        sq = u * u
        return h * (np.sum(sq, axis=1) - 0.5 * (sq[:, 0] + sq[:, -1]))
