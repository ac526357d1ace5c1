"""Numerical check of the exact Lyapunov identity dV/dt = -A p² + B p + C along closed-loop runs.

Target state and its equation.  With ν = u(0, t) and the exact gain-scheduled kernel
k(·, ν) (k = -β + β∗k, a∗b(x) = ∫₀ˣ a(x-y) b(y) dy),

    w = u - k(·, ν)∗u,         u = w - β(·, ν)∗w          (exact inverse),

and along exact-kernel closed-loop trajectories (gs-exact)

    w_t = w_x - p Ω(x, t),     w(1, t) = 0,     p := w_x(0, t) = ν_t,
    Ω(x)   = ∫₀ˣ g(x-y, ν) w(y) dy,                 g   = -β_ν + β_ν∗k,
    Ω_x(x) = g(0, ν) w(x) + ∫₀ˣ g_x(x-y, ν) w(y) dy,  g_x = -β_xν + β_ν(0, ν) k + β_xν∗k.

For V = (a/2)∫₀¹e^{c1 x}w² + (b/2)∫₀¹e^{c2 x}w_x² + q w(0)² integration by parts (with
w_x(1) = p Ω(1), from w_t(1) = 0, and Ω(0) = 0) gives, exactly,

    dV/dt = -A p² + B p + C,
    A = (b/2)(1 - e^{c2} Ω(1)²),
    B = 2 q ν - a∫e^{c1 x} w Ω - b∫e^{c2 x} w_x Ω_x,
    C = -(a/2) ν² - (a c1/2)∫e^{c1 x} w² - (b c2/2)∫e^{c2 x} w_x².

:func:`identity_agreement` simulates the gs-exact loop (``workbench.simulate``, accurate
scheme, dt = h = 1/n, every step recorded), maps each recorded state to w, evaluates V and
the right-hand side at every recorded time (trapezoid integrals and convolutions, w_x by
second-order differences, p by the one-sided second-order difference at x = 0) and compares
the right-hand side with the central time difference of V.  It does so on the grids n and
2n, so the disagreement is seen to shrink with the grid.

Initial condition.  w₀(x) = A(1-x)²(1 + 0.3 sin 2πx) + λ x²(x-1): w₀(1) = 0 (the state is
compatible with the control at t = 0), and λ is chosen so that also w₀_x(1) = p(0) Ω(1, 0)
(the x²(x-1) term leaves w₀(0) and w₀_x(0) unchanged; λ solves a linear equation), i.e. the
solution is C¹ across the characteristic x + t = 1 leaving the corner (x, t) = (1, 0); with
λ = 0 (``slope_compatible=False``) w_x jumps there, the jump reaches x = 0 at t = 1 and
p(t) jumps, so dV/dt does too.  Then u₀ = w₀ - β(·, ν₀)∗w₀ (trapezoid), and its end value
u₀(1) is set to the simulator's own discrete control law (an O(h²) change), so the
scheme's carried jump D = U(0⁺) - u₀(1) is zero up to rounding.

Run it: ``python -m proofs_numeric.sharp_identity``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from workbench import kernels, plants
from workbench.studies.sharp_checks import conv, dx, kernel_terms, trap
from workbench.simulate import grid, simulate
from workbench.simulate import schemes

_FINE = 4096  # grid for the slope-compatibility coefficient λ (the same w₀ on every grid)


def _base_w0(x: np.ndarray, amplitude: float) -> tuple[np.ndarray, float]:
    """A(1-x)²(1 + 0.3 sin 2πx) and its exact slope at x = 0."""
    w = amplitude * (1.0 - x) ** 2 * (1.0 + 0.3 * np.sin(2.0 * np.pi * x))
    return w, amplitude * (-2.0 + 0.6 * np.pi)


def _slope_coefficient(plant, amplitude: float) -> float:
    """λ with w₀_x(1) = p(0) Ω(1, 0) for w₀ = base + λ x²(x-1) (Ω is linear in w₀; ν₀, p(0)
    do not depend on λ), on a fine grid so every simulation grid starts from the same w₀."""
    x = np.arange(_FINE + 1) / _FINE
    h = 1.0 / _FINE
    base, p0 = _base_w0(x, amplitude)
    phi = x * x * (x - 1.0)
    _, _, g, _ = kernel_terms(plant, x, np.array([amplitude]), h)
    om_base = conv(g, base[None, :], h)[0, -1]
    om_phi = conv(g, phi[None, :], h)[0, -1]
    # base_x(1) = 0, φ_x(1) = 1:  λ = p0 (Ω1[base] + λ Ω1[φ])
    return float(p0 * om_base / (1.0 - p0 * om_phi))


def initial_condition(plant, n: int, amplitude: float, lam: float):
    """(u₀, w₀) on the accurate grid x_i = i/n (module docstring)."""
    x = grid("accurate", n)
    h = 1.0 / n
    base, _ = _base_w0(x, amplitude)
    w0 = base + lam * x * x * (x - 1.0)
    nu0 = np.array([w0[0]])
    beta0 = plant.beta(x[None, :], nu0[:, None])
    u0 = w0 - conv(beta0, w0[None, :], h)[0]
    k0 = kernels.solve_kernel(plant, nu0, n, quantities=("k",)).k
    u0[-1] = schemes.trapezoid_boundary(k0, u0[None, :], h)[0]  # the simulator's U(0): D = 0
    return u0, w0


def _one_grid(plant, n, amplitude, lam, a, b, c1, c2, q, T, b_sign, engine):
    t0 = time.perf_counter()
    u0, w0 = initial_condition(plant, n, amplitude, lam)
    res = simulate(plant, "gs-exact", u0, scheme="accurate", n=n, T=T, record_state=True, record_every=1,
                   engine=engine)
    t_sim = time.perf_counter() - t0
    if not np.all(np.isnan(res.blew_up_at)):
        raise RuntimeError(f"the closed loop blew up at t = {res.blew_up_at[0]} (amplitude {amplitude})")
    x = res.x
    h = 1.0 / n
    t = res.t
    dt = res.dt
    u = res.states[0]  # (records, n+1): u(x_i, t_j), x_i = i/n, t_j = j dt
    nus = u[:, 0]
    k, _, g, g_x = kernel_terms(plant, x, nus, h)
    w = u - conv(k, u, h)
    w_x = dx(w, h)
    om = conv(g, w, h)
    om_x = g[:, :1] * w + conv(g_x, w, h)
    e1 = np.exp(c1 * x)
    e2 = np.exp(c2 * x)
    I_w2 = trap(e1 * w * w, h)
    I_wx2 = trap(e2 * w_x * w_x, h)
    V = 0.5 * a * I_w2 + 0.5 * b * I_wx2 + q * w[:, 0] ** 2
    p = (-3.0 * w[:, 0] + 4.0 * w[:, 1] - w[:, 2]) / (2.0 * h)
    A = 0.5 * b * (1.0 - math.exp(c2) * om[:, -1] ** 2)
    B = 2.0 * q * w[:, 0] - a * trap(e1 * w * om, h) - b * trap(e2 * w_x * om_x, h)
    C = -0.5 * a * w[:, 0] ** 2 - 0.5 * a * c1 * I_w2 - 0.5 * b * c2 * I_wx2
    rhs = -A * p * p + b_sign * B * p + C
    dV = (V[2:] - V[:-2]) / (2.0 * dt)
    rhs_i = rhs[1:-1]
    scale = float(np.max(np.abs(dV)))
    err = np.abs(dV - rhs_i)
    j = int(np.argmax(err))
    return {
        "n": n,
        "h": h,
        "rel_disagreement": float(err[j] / scale),
        "abs_disagreement": float(err[j]),
        "worst_t": float(t[1:-1][j]),
        "max_abs_dVdt": scale,
        "w_end_max": float(np.max(np.abs(w[:, -1]))),  # w(1, t): 0 up to rounding and D
        "jump_final": float(res.jump_final[0]),
        "w0_at_0": float(w0[0]),
        "engine": res.engine,
        "t": t,
        "V": V,
        "dVdt_fd": np.concatenate([[np.nan], dV, [np.nan]]),
        "rhs": rhs,
        "p": p,
        "nu": nus,
        "A": A,
        "B": B,
        "C": C,
        "Omega_1": om[:, -1],
        "wall_s": time.perf_counter() - t0,
        "sim_wall_s": t_sim,
    }


def identity_agreement(gamma: float = 3.0, n: int = 200, amplitude: float = 0.08, a: float = 1.0,
                       b: float = 0.06, c1: float = 0.72, c2: float = 0.72, q: float = 0.0, T: float = 2.0,
                       *, b_sign: float = 1.0, slope_compatible: bool = True, engine: str = "auto") -> dict:
    """Compare dV/dt (central time differences of V) with -A p² + B p + C on grids n and 2n.

    Parameters
    ----------
    gamma : float
        Plant ``workbench.plants.chebyshev(gamma)`` (the paper's: 3).
    n : int
        Coarse grid x_i = i/n (dt = 1/n); the check also runs on 2n.
    amplitude : float
        w₀(0) = amplitude (keep |amplitude| ≤ 0.1).
    a, b, c1, c2, q : float
        Weights of V.
    T : float
        Horizon.
    b_sign : float
        Multiplies the B p term (1: the identity; -1: a deliberately wrong sign, for tests).
    slope_compatible : bool
        Choose w₀_x(1) = p(0) Ω(1, 0) so w stays C¹ (module docstring).
    engine : str
        Simulator engine.

    Returns
    -------
    dict
        ``rel_disagreement`` (on 2n) = max_t |dV/dt_fd - rhs| / max_t |dV/dt_fd| over interior
        recorded times, ``rel_disagreement_coarse`` (on n), ``ratio`` = coarse / fine,
        ``grids`` = the per-grid results (n, the disagreement and where it peaks, the time
        series t, V, dVdt_fd, rhs, p, ν, A, B, C, Ω(1), w(1) check, wall time), ``params``,
        ``wall_s``.
    """
    t0 = time.perf_counter()
    plant = plants.chebyshev(gamma)
    lam = _slope_coefficient(plant, amplitude) if slope_compatible else 0.0
    grids = [_one_grid(plant, m, amplitude, lam, a, b, c1, c2, q, T, b_sign, engine) for m in (n, 2 * n)]
    coarse, fine = grids
    return {
        "rel_disagreement": fine["rel_disagreement"],
        "rel_disagreement_coarse": coarse["rel_disagreement"],
        "ratio": coarse["rel_disagreement"] / fine["rel_disagreement"] if fine["rel_disagreement"] > 0 else math.inf,
        "grids": grids,
        "params": {"gamma": gamma, "n": n, "amplitude": amplitude, "a": a, "b": b, "c1": c1, "c2": c2, "q": q,
                   "T": T, "b_sign": b_sign, "slope_compatible": slope_compatible, "lambda": lam},
        "wall_s": time.perf_counter() - t0,
    }


def _main() -> None:
    r = identity_agreement()
    for g in r["grids"]:
        print(f"n = {g['n']:5d}: max |dV/dt_fd - rhs| / max|dV/dt| = {g['rel_disagreement']:.3e} "
              f"(at t = {g['worst_t']:.4f}; max|dV/dt| = {g['max_abs_dVdt']:.3e}; "
              f"max|w(1,t)| = {g['w_end_max']:.1e}; {g['wall_s']:.1f} s)")
    print(f"ratio coarse/fine = {r['ratio']:.2f}; λ = {r['params']['lambda']:.4g}; total {r['wall_s']:.1f} s")


if __name__ == "__main__":
    _main()
