"""Convergence studies of the ``accurate`` scheme (computing only; the report draws them).

Closed-form case.  For β(x, ν) = a e^{λx} (independent of ν: ``plants.exponential(a, 0, λ, 0)``)
the kernel is k = -a e^{(λ+a)x}, the inverse kernel is l = -β (eq. `l_def_exact_k`), and
the exact feedback maps the plant onto w_t = w_x, w(1, t) = 0 (eq. `w_true_k_1`), so

    w(x, t) = w₀(x + t) 1[x + t < 1],      u(x, t) = w(x, t) + ∫₀ˣ l(x - y) w(y, t) dy,

computed here by adaptive quadrature (scipy.integrate.quad), independently of the
simulator.  With w₀(x) = (1-x)³ cos 2x the data are C²-compatible with w(1, t) = 0.

Nonlinear case.  For the Chebyshev plant there is no closed form; :func:`self_convergence`
measures successive differences on the common coarse nodes (observed order
log₂(d₁/d₂)).

The paper's own data.  Constant initial conditions u₀ = A are incompatible with the
feedback (u₀(1) = A ≠ U(0)): the solution jumps across x + t = m and u(0, t) jumps at
t = m.  :func:`constant_data_convergence` runs them past two arrivals of the jump at x = 0
(T = 2.5) and measures self-convergence of the state on the coarse nodes (the jump node
holds the older one-sided value on every grid) or of the trace u(0, t) on the coarse
time levels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.integrate as si

from ..errors import InputError

from .. import plants
from ..simulate.run import simulate
from ..simulate.schemes import grid


def _w0(y: float) -> float:
    return (1.0 - y) ** 3 * np.cos(2.0 * y)


def linear_closed_loop_exact(a: float, lam: float, x: np.ndarray, t: float, w0=_w0) -> np.ndarray:
    """u(x, t) of the exact linear closed loop for β = a e^{λx} (module docstring)."""

    def w(y):
        return w0(y + t) if y + t < 1 else 0.0

    out = []
    for xi in np.asarray(x, dtype=float):
        if xi == 0.0:
            out.append(w(0.0))
            continue
        brk = [1.0 - t] if 0.0 < 1.0 - t < xi else None
        integ = si.quad(lambda y: -a * np.exp(lam * (xi - y)) * w(y), 0.0, xi, epsabs=1e-14, epsrel=1e-13,
                        points=brk, limit=200)[0]
        out.append(w(xi) + integ)
    return np.array(out)


@dataclass(frozen=True)
class ConvergenceStudy:
    """Max nodal errors (or successive differences) against n, with observed orders."""

    name: str
    ns: tuple[int, ...]
    errors: tuple[float, ...]
    orders: tuple[float, ...]


def closed_form_convergence(ns=(25, 50, 100, 200), a: float = 2.0, lam: float = -1.0, T: float = 0.5) -> ConvergenceStudy:
    """Accurate scheme, exact (= linear) feedback, against the closed-form solution at time T."""
    p = plants.exponential(a, 0.0, lam, 0.0)
    errs = []
    for n in ns:
        x = grid("accurate", n)
        u0 = linear_closed_loop_exact(a, lam, x, 0.0)
        r = simulate(p, "gs-exact", u0, scheme="accurate", n=n, T=T)
        errs.append(float(np.max(np.abs(r.u_final[0] - linear_closed_loop_exact(a, lam, x, r.T)))))
    orders = tuple(float(np.log2(e0 / e1)) for e0, e1 in zip(errs[:-1], errs[1:]))
    return ConvergenceStudy(f"closed form, β = {a} e^({lam} x), T = {T}", tuple(ns), tuple(errs), orders)


def self_convergence(plant, u0_fn, controller: str = "gs-exact", ns=(50, 100, 200, 400), T: float = 0.6,
                     name: str = "") -> ConvergenceStudy:
    """Successive differences max|u_n - u_2n| on the nodes of the coarsest grid (ns doubling)."""
    ns = tuple(ns)
    if any(b != 2 * a for a, b in zip(ns[:-1], ns[1:])):
        raise InputError(f"ns must double at each step, got {ns}")
    finals = []
    for n in ns:
        x = grid("accurate", n)
        finals.append(simulate(plant, controller, u0_fn(x), scheme="accurate", n=n, T=T).u_final[0])
    coarse = [f[:: (n // ns[0])] for f, n in zip(finals, ns)]
    diffs = [float(np.max(np.abs(c0 - c1))) for c0, c1 in zip(coarse[:-1], coarse[1:])]
    orders = tuple(float(np.log2(d0 / d1)) for d0, d1 in zip(diffs[:-1], diffs[1:]))
    return ConvergenceStudy(name or f"self-convergence, {controller}", ns[:-1], tuple(diffs), orders)


def constant_data_convergence(gamma: float = 3.0, amplitude: float = 0.3, controller: str = "gs-exact",
                              ns=(50, 100, 200, 400), T: float = 2.5, norm: str = "state") -> ConvergenceStudy:
    """Self-convergence on u₀ = A for the Chebyshev plant (``norm``: ``state`` = max over the
    coarse nodes at T, ``trace`` = max over the coarse time levels of u(0, t))."""
    ns = tuple(ns)
    if any(b != 2 * a for a, b in zip(ns[:-1], ns[1:])):
        raise InputError(f"ns must double at each step, got {ns}")
    if norm not in ("state", "trace"):
        raise InputError(f"norm must be 'state' or 'trace', got {norm!r}")
    p = plants.chebyshev(gamma)
    vals = []
    for n in ns:
        r = simulate(p, controller, np.full(n + 1, float(amplitude)), scheme="accurate", n=n, T=T,
                     record_every=n // ns[0])
        vals.append(r.u_final[0, :: n // ns[0]] if norm == "state" else r.u_boundary[0])
    diffs = [float(np.max(np.abs(a - b))) for a, b in zip(vals[:-1], vals[1:])]
    orders = tuple(float(np.log2(d0 / d1)) for d0, d1 in zip(diffs[:-1], diffs[1:]))
    what = "u(·, T)" if norm == "state" else "u(0, t)"
    return ConvergenceStudy(f"constant data u₀ = {amplitude:g}, γ = {gamma:g}, {controller}, T = {T:g}, {what}",
                            ns[:-1], tuple(diffs), orders)
