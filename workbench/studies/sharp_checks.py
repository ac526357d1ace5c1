r"""Trying to break Lemma S (docs/sharp_roa.md) with the simulator and with sampled states.

* :func:`state_bounds` — on random smooth states w (w(1) = 0, |w(0)| ≤ B_ν), the quantities
  of Lemma S computed by quadrature (|Q(w)|, Ω(1)², V(w)) against the lemma's bounds at the
  state's own direction t (|Q| ≤ V P(t), Ω(1)² ≤ V ℓ(t)²); and V(w) ≤ κ Ω(u) for random
  plant states u.  Ratios ≤ 1 mean the bounds hold.
* :func:`boundary_runs` — compatible initial states *on the certified boundary* V(w₀) = r
  (random shapes, and the top generalised eigenvector of |Q|/V: the direction the bound
  fears most), mapped to u₀ = w₀ − β∗w₀ and run through the gs-exact loop: the lemma says
  V(t) ≤ V(0)e^{−ηct} ≤ r and |u(0, t)| ≤ B_ν for all t.

Both are independent of the Arb certificate: float quadrature of the true kernel
(``workbench.kernels.solve_kernel``) and the simulator's own trajectories.
"""

from __future__ import annotations

import math

import numpy as np

from .. import kernels
from ..certify.sharp import region as sharp


def trap(f, h):
    """Trapezoid rule over [0, 1] along the last axis."""
    return h * (np.sum(f, axis=-1) - 0.5 * (f[..., 0] + f[..., -1]))


def conv(a, b, h):
    """(a∗b)(x_i) by the trapezoid rule (rows of a with rows of b)."""
    return kernels.trapezoid_convolution(a, b, h)


def dx(w, h):
    """w_x at the nodes: central differences inside, one-sided second order at the ends."""
    return np.gradient(w, h, axis=-1, edge_order=2)


def kernel_terms(plant, x, nus, h):
    """k, β and g = −β_ν + β_ν∗k, g_x = −β_xν + β_ν(0)k + β_xν∗k on the grid x for every ν in
    ``nus``: arrays (len(nus), len(x)) (one kernel solve for all ν, k only)."""
    nus = np.atleast_1d(np.asarray(nus, dtype=float))
    k = kernels.solve_kernel(plant, nus, len(x) - 1, quantities=("k",)).k
    s = plant.samples(x, nus)
    g = -s["beta_nu"] + conv(s["beta_nu"], k, h)
    g_x = -s["beta_xnu"] + s["beta_nu"][:, :1] * k + conv(s["beta_xnu"], k, h)
    return k, s["beta"], g, g_x


def _kernel_at(plant, nu, n):
    x = np.arange(n + 1) / n
    h = 1.0 / n
    k, beta, g, g_x = kernel_terms(plant, x, [nu], h)
    return x, h, beta[0], k[0], g[0], g_x[0]


def V_of(w, b, c, h, x):
    """V = ½‖w‖_c² + (b/2)‖w_x‖_c² by quadrature (along the last axis), with X and Y."""
    e = np.exp(c * x)
    X2 = trap(e * w * w, h)
    Y2 = trap(e * dx(w, h) ** 2, h)
    return 0.5 * X2 + 0.5 * b * Y2, np.sqrt(X2), np.sqrt(Y2)


def _random_w(rng, x, nu):
    j = np.arange(1, 9)
    coef = rng.normal(size=8) / j ** rng.uniform(0.5, 2.0)
    w = np.sin(np.pi * np.outer(1 - x, j) / 2) @ coef   # w(1) = 0 for every mode
    return w * (nu / w[0]) if abs(w[0]) > 1e-9 else w


def _direction(region, S, X, Y, V):
    """(P, ℓ) of the lemma at the state's unit-ellipse point (X, Y)/√V (float)."""
    ops = sharp._FloatOps
    G = sharp._Geometry.of(region.c, ops)
    Xh, Yh = X / math.sqrt(V), Y / math.sqrt(V)
    if region.approach == "full-kernel":
        rho = math.sqrt(float(region.level_cap.value))
        P, ell, _ = sharp._direction_full_kernel(S, region.b, region.c, region.eps, region.eta, G, Xh, Yh, rho, ops)
    else:
        P, ell, _ = sharp._direction_gain_only(S, region.b, region.c, region.eps, region.eta, G, Xh, Yh, ops)
    return P, ell


def state_bounds(plant, region, count: int = 40, n: int = 400, seed: int = 7) -> dict:
    """Max over random states of |Q|/(V P), Ω(1)²/(V ℓ²) and V(w)/(κ Ω(u)) (each ≤ 1 if the
    lemma's bounds hold); exact kernel (ε = 0) states."""
    rng = np.random.default_rng(seed)
    S = region.scalars
    worst = {"Q": 0.0, "Omega1": 0.0, "kappa": 0.0}
    b, c = region.b, region.c
    for _ in range(count):
        nu = rng.uniform(-region.B_nu, region.B_nu)
        x, h, beta, k, g, g_x = _kernel_at(plant, nu, n)
        w = _random_w(rng, x, nu)
        V, X, Y = V_of(w, b, c, h, x)
        e = np.exp(c * x)
        Om = conv(g, w, h)
        Om_x = g[0] * w + conv(g_x, w, h)
        Q = trap(e * w * Om, h) + b * trap(e * dx(w, h) * Om_x, h)
        P, ell = _direction(region, S, X, Y, V)
        worst["Q"] = max(worst["Q"], abs(Q) / (V * P))
        worst["Omega1"] = max(worst["Omega1"], Om[-1] ** 2 / (V * ell * ell))
        u = w - conv(beta, w, h)        # the plant state of this w (exact inverse)
        u2 = _random_w(rng, x, nu) + rng.normal() * x  # a plant state with u(1) free
        for uu in (u, u2):
            ww = uu - conv(k, uu, h)
            Vw, _, _ = V_of(ww, b, c, h, x)
            Om_u = uu[0] ** 2 + trap(uu * uu, h) + trap(dx(uu, h) ** 2, h)
            worst["kappa"] = max(worst["kappa"], Vw / (region.kappa * Om_u))
    return worst


def _worst_direction(plant, region, n):
    """The state w (w(1) = 0) maximising |Q(w)|/V(w) at ν = 0 (top generalised eigenvector of
    the discretised forms)."""
    from scipy.linalg import eigh

    x, h, beta, k, g, g_x = _kernel_at(plant, 0.0, n)
    b, c = region.b, region.c
    m = n  # unknowns w_0..w_{n-1}; w_n = 0
    I = np.eye(n + 1)[:, :m]
    W = np.array([conv(g, I[:, j], h) for j in range(m)]).T
    Wx = np.array([g[0] * I[:, j] + conv(g_x, I[:, j], h) for j in range(m)]).T
    D = np.array([dx(I[:, j], h) for j in range(m)]).T
    q = np.full(n + 1, h)
    q[0] = q[-1] = h / 2
    E = np.diag(q * np.exp(c * x))
    Vm = 0.5 * I.T @ E @ I + 0.5 * b * D.T @ E @ D
    Qm = I.T @ E @ W + b * D.T @ E @ Wx
    Qm = (Qm + Qm.T) / 2
    vals, vecs = eigh(Qm, Vm)
    j = int(np.argmax(np.abs(vals)))
    return np.concatenate([vecs[:, j], [0.0]])


def boundary_runs(plant, region, count: int = 4, n: int = 200, T: float = 6.0, seed: int = 11,
                  t_after: float = 0.1, model=None) -> dict:
    """Simulate gs-exact (or, with ``model``, the gs-operator loop of that checkpoint: the network
    whose certified ε ``region`` was made at; V is then taken with the exact kernel, which is the
    full-kernel lemma's V up to O(ε)) from compatible states with V(w₀) = r (the certified level): returns
    max_t V(t)/r, max_t V(t)e^{ηct}/V(0) (all t, and over t ≥ ``t_after``, where the lemma's
    inequality is strict), max_t |u(0,t)|/B_ν over the runs (each ≤ 1 if the lemma holds) and
    the final V(T)/V(0)."""
    from ..simulate import simulate
    from ..simulate.schemes import trapezoid_boundary

    rng = np.random.default_rng(seed)
    r = float(region.level.value)
    shapes = [_worst_direction(plant, region, n)]
    x = np.arange(n + 1) / n
    for _ in range(count - 1):
        shapes.append(_random_w(rng, x, rng.uniform(-1, 1)))
    out = {"V_over_r": 0.0, "decay_ratio": 0.0, "decay_ratio_after": 0.0, "u0_over_B": 0.0, "final": 0.0,
           "runs": 0}
    for w0 in shapes:
        w0 = w0.copy()
        for _ in range(3):  # scale so V(w0) = r; ν = w0(0) moves the kernel, so iterate
            nu = float(w0[0])
            xg, h, beta, k, g, g_x = _kernel_at(plant, nu, n)
            V, _, _ = V_of(w0, region.b, region.c, h, xg)
            w0 *= math.sqrt(r / V)
        nu = float(w0[0])
        xg, h, beta, k, g, g_x = _kernel_at(plant, nu, n)
        u0 = w0 - conv(beta, w0, h)
        u0[-1] = trapezoid_boundary(k[None, :], u0[None, :], h)[0]  # the simulator's U(0): compatible data
        controller = "gs-exact"
        if model is not None:
            from ..simulate import controllers

            controller = controllers.make("gs-operator", model=str(model))
        res = simulate(plant, controller, u0, scheme="accurate", n=n, T=T, record_state=True, record_every=5)
        u = np.asarray(res.states)[0]                                # (records, n+1)
        kt, _, _, _ = kernel_terms(plant, xg, u[:, 0], h)
        Vt, _, _ = V_of(u - conv(kt, u, h), region.b, region.c, h, xg)
        ratio = Vt * np.exp(region.eta * region.c * np.asarray(res.t)) / Vt[0]
        after = np.asarray(res.t) >= t_after
        out["V_over_r"] = max(out["V_over_r"], float(np.max(Vt)) / r)
        out["decay_ratio"] = max(out["decay_ratio"], float(np.max(ratio)))
        out["decay_ratio_after"] = max(out["decay_ratio_after"], float(np.max(ratio[after])))
        out["u0_over_B"] = max(out["u0_over_B"], float(np.max(np.abs(u[:, 0]))) / region.B_nu)
        out["final"] = max(out["final"], float(Vt[-1] / Vt[0]))
        out["runs"] += 1
    return out
