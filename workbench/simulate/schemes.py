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

Incompatible data (u₀(1) ≠ U(0), e.g. the paper's constant initial conditions) make the
exact solution jump across the characteristic x + t = 1; the jump keeps its size D (the
source is the same on both sides), reaches x = 0 at t = 1, where u(0, t) and hence the
kernel and U jump, which starts the next jump at x = 1; so jumps ride on x + t = m and hit
x = 0 at integer times.  At CFL 1 they sit on nodes, and the scheme keeps both one-sided
values there: after step k the jump is at node J = n - (k mod n), ``u[J]`` holds the older
(left) value and D = right - left is carried separately.  Quadratures over [0, 1] (the
control law, ‖u‖²) are trapezoid rules on the two smooth pieces, i.e. node J enters with
the mean u[J] + D/2; when the jump reaches x = 0 (t = m) the boundary law is applied to
u(·, m) (whose limit at y = 0⁺ is the newer value u(0, m⁺)) with the kernel at u(0, m⁻)
and at u(0, m⁺) = u(0, m⁻) + D, giving U(m⁻), U(m⁺) and the new
jump D' = U(m⁺) - U(m⁻) at node n (U(m⁺), like U(0⁺), integrates the left limit
u(1⁻) = U(m⁻), resp. u₀(1), at the end node: an explicit rule); the source integral of the next step starts from
u(0, m⁺).  With the one-sided values the scheme is second order on incompatible data as
well (``studies.convergence``, ``tests/test_simulate.py``); for compatible data D = O(h²).

Diagnostics (eq. `u_norm_def`), for the piecewise-linear interpolant of the nodes:

    Ω(u) = u²(0) + ‖u‖² + ‖u_x‖²,   ‖u‖² by the trapezoid rule,
    ‖u_x‖² = Σ_i (u_{i+1} - u_i)²/h.

On the accurate scheme a carried jump is left out of ‖u_x‖² (the broken H¹ norm: the
cells on either side use their own one-sided value), so Ω converges with the grid; the
true H¹ norm of a discontinuous solution is infinite (the jump's cell would add D²/h).
The paper scheme smears the jump over a few cells and has no such split.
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


def trapezoid_boundary(k: np.ndarray, u: np.ndarray, h: float, J: int | None = None,
                       D: np.ndarray | None = None, end: np.ndarray | None = None) -> np.ndarray:
    """U solving U = h[½ k_n u_0 + Σ_{j=1}^{n-1} k_{n-j} u_j + ½ k_0 U] (u_n is not used).

    With a jump D at node 1 ≤ J ≤ n-1 (``u[:, J]`` the left value) the rule runs on the two
    smooth pieces: the node enters with the mean, i.e. + ½ k_{n-J} D.  With a jump at
    x = 1 (t = 0, or just after the jump reached x = 0) the end term uses the left limit
    ``end`` = u(1⁻) instead of U, and the rule is explicit.
    """
    n = u.shape[1] - 1
    s = 0.5 * k[:, n] * u[:, 0] + np.einsum("mj,mj->m", k[:, n - 1 : 0 : -1], u[:, 1:n])
    if J is not None and D is not None and 1 <= J <= n - 1:
        s = s + 0.5 * k[:, n - J] * D
    if end is not None:
        return h * (s + 0.5 * k[:, 0] * end)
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


def accurate_interior(u: np.ndarray, beta_at, h: float, beta0_at=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Characteristic step for nodes 0..n-1 of the accurate scheme; node n is left for U.

    ``beta_at(nu)`` returns β(x_i, ν_m) on the grid for the batch of scheduling values
    ``nu`` (shape (m,)), as an array (m, n+1); ``beta0_at(nu)``, if given, β(x_0, ν_m) alone
    (m,), for the fixed-point sweeps (otherwise column 0 of ``beta_at``).  Returns (new
    state, β(x_i, v⁺), v⁺), where v⁺ is the trapezoid fixed point for the new boundary
    trace, on which the controller schedules its kernel.
    """
    h_half = 0.5 * h
    if beta0_at is None:
        def beta0_at(nu):
            return beta_at(nu)[:, 0]
    v = u[:, 0]
    b_old = beta_at(v)
    f_old = b_old[:, 1:] * v[:, None]  # f at x_{i+1}, old time, i = 0..n-1
    v_new = u[:, 1] + h * f_old[:, 0]  # explicit predictor
    for _ in range(_PICARD):
        v_new = u[:, 1] + h_half * (f_old[:, 0] + beta0_at(v_new) * v_new)
    b_new = beta_at(v_new)
    new = np.empty_like(u)
    new[:, :-1] = u[:, 1:] + h_half * (f_old + b_new[:, :-1] * v_new[:, None])
    return new, b_new, v_new


# ---------------------------------------------------------------------------
# Diagnostics
# ---------------------------------------------------------------------------


def _has_jump(u: np.ndarray, J, D) -> bool:
    return J is not None and D is not None and 1 <= J <= u.shape[1] - 2


def omega(u: np.ndarray, h: float, J: int | None = None, D: np.ndarray | None = None) -> np.ndarray:
    """Ω(u) = u²(0) + ‖u‖² + ‖u_x‖² (eq. `u_norm_def`) of the piecewise-linear interpolant
    (broken H¹ norm across a carried jump D at node J: module docstring)."""
    u = np.atleast_2d(u)
    with np.errstate(over="ignore", invalid="ignore"):
        dx2 = np.sum(np.diff(u, axis=1) ** 2, axis=1)
        if _has_jump(u, J, D):
            uL = u[:, J]
            dx2 = dx2 + (u[:, J + 1] - uL - D) ** 2 - (u[:, J + 1] - uL) ** 2
        return u[:, 0] ** 2 + l2_squared(u, h, J, D) + dx2 / h


def l2_squared(u: np.ndarray, h: float, J: int | None = None, D: np.ndarray | None = None) -> np.ndarray:
    """‖u‖² by the trapezoid rule (on the two pieces across a carried jump D at node J)."""
    u = np.atleast_2d(u)
    with np.errstate(over="ignore", invalid="ignore"):
        sq = u * u
        s = np.sum(sq, axis=1) - 0.5 * (sq[:, 0] + sq[:, -1])
        if _has_jump(u, J, D):
            uL = u[:, J]
            s = s + 0.5 * ((uL + D) ** 2 - uL**2)
        return h * s


def jump_node(step: int, n: int) -> int:
    """Node of the carried jump after ``step`` steps of the accurate scheme (n at t = 0)."""
    return n - (step % n)


def initial_jump(u: np.ndarray, U0: np.ndarray) -> np.ndarray:
    """D = U(0⁺) - u₀(1): the jump the feedback puts at x = 1 at t = 0 (0 when compatible)."""
    return np.asarray(U0, dtype=float) - u[:, -1]


def accurate_step(state: np.ndarray, D: np.ndarray, step: int, beta_at, kernel_at, h: float, beta0_at=None):
    """One step of the accurate scheme from step ``step`` with the carried jump ``D``.

    ``kernel_at(nu, beta_rows)`` gives the controller's kernel rows (None = open loop);
    ``beta_at``, ``beta0_at``: as in :func:`accurate_interior`.
    Returns (new state, new D, J after the step, U(t+h)); at an arrival of the jump at x = 0
    U is U(t+h⁺) and the state's node 0 holds u(0, t+h⁺) (module docstring).
    """
    n = state.shape[1] - 1
    new, b_new, v_new = accurate_interior(state, beta_at, h, beta0_at)
    J = n - (step % n) - 1
    m = state.shape[0]
    if J >= 1:
        k = kernel_at(v_new, b_new)
        U = np.zeros(m) if k is None else trapezoid_boundary(k, new, h, J, D)
        new[:, -1] = U
        return new, D, J, U
    vp = v_new + D
    new[:, 0] = vp  # u(y, m) for y > 0 is the newer side: its limit at y = 0 is u(0, m⁺)
    k = kernel_at(v_new, b_new)
    if k is None:
        Um = Up = np.zeros(m)
    else:
        Um = trapezoid_boundary(k, new, h)  # kernel at u(0, m⁻)
        Up = trapezoid_boundary(kernel_at(vp, beta_at(vp)), new, h, end=Um)  # u(1⁻, m⁺) = U(m⁻)
    new[:, 0] = vp
    new[:, -1] = Um
    return new, Up - Um, n, Up
