"""Compiled (numba) time loops of the two schemes: the same formulas as ``schemes.py``.

Why compiled: the exact gain-scheduled run of the paper (n = 100, dt = 1e-5, T = 4, i.e.
400 000 steps, each with a fresh O(n²) kernel solve) leaves about 12 µs per step; a
Python-level loop spends more than that on call overhead alone.  The loop over time, the
kernel recursion (the notebook's, or forward substitution of the project's trapezoid
scheme — the same discrete system ``kernels.kernel_from_samples`` solves by FFT), the
boundary quadrature and the diagnostics all run here.  β is evaluated in the loop for the
families whose formula is known here (``BETA_CHEBYSHEV``, ``BETA_EXPONENTIAL``); other
plants and the ``gs-operator`` controller use the numpy path in ``run.py``, which is also
the reference these loops are tested against (tests/test_simulate.py).

Controller modes: 0 open, 1 fixed kernel, 2 re-solved per step, 3 table (linear in ν,
end rows held).  Kernel methods: 0 the notebook's recursion, 1 trapezoid (project's).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

BETA_CHEBYSHEV = 0  # p = (gamma, amplitude):          β = A cos((γ+ν) arccos x)
BETA_EXPONENTIAL = 1  # p = (a0, a1, lam0, lam1):      β = (a0+a1ν) exp((lam0+lam1ν) x)

PAPER_KAPPA_STEP = 0.01
PICARD = 3


@njit(cache=True)
def _beta_row(code, p, x, theta, nu, out):
    n1 = x.shape[0]
    if code == BETA_CHEBYSHEV:
        m = p[0] + nu
        for i in range(n1):
            out[i] = p[1] * math.cos(m * theta[i])
    else:
        a = p[0] + p[1] * nu
        lam = p[2] + p[3] * nu
        for i in range(n1):
            out[i] = a * math.exp(lam * x[i])


@njit(cache=True)
def _beta_at(code, p, x, theta, i, nu):
    if code == BETA_CHEBYSHEV:
        return p[1] * math.cos((p[0] + nu) * theta[i])
    return (p[0] + p[1] * nu) * math.exp((p[2] + p[3] * nu) * x[i])


@njit(cache=True, fastmath={"reassoc", "contract"})
def _solve_kernel(b, method, h, out):
    """out ← kernel rows from β samples ``b`` (method 0 notebook, 1 trapezoid)."""
    n1 = b.shape[0]
    out[0] = -b[0]
    if method == 0:
        for i in range(1, n1):
            s = 0.0
            for mm in range(1, i):
                s += out[i - mm] * b[mm]
            out[i] = PAPER_KAPPA_STEP * s - b[i]
    else:
        denom = 1.0 - 0.5 * h * b[0]
        k0 = out[0]
        for i in range(1, n1):
            s = 0.5 * b[i] * k0
            for j in range(1, i):
                s += b[i - j] * out[j]
            out[i] = (-b[i] + h * s) / denom


@njit(cache=True)
def _table_row(table_nu, table, nu, out):
    d = table_nu[1] - table_nu[0]
    last = table_nu.shape[0] - 1
    s = (nu - table_nu[0]) / d
    if s < 0.0:
        s = 0.0
    if s > last:
        s = float(last)
    j = int(math.floor(s))
    if j > last - 1:
        j = last - 1
    w = s - j
    for i in range(out.shape[0]):
        out[i] = (1.0 - w) * table[j, i] + w * table[j + 1, i]


@njit(cache=True)
def _kernel_for(mode, method, h, b, nu, fixed, table_nu, table, kbuf):
    if mode == 1:
        for i in range(kbuf.shape[0]):
            kbuf[i] = fixed[i]
    elif mode == 2:
        _solve_kernel(b, method, h, kbuf)
    else:
        _table_row(table_nu, table, nu, kbuf)


@njit(cache=True)
def _omega_l2(u, h):
    n1 = u.shape[0]
    sq = 0.0
    dx2 = 0.0
    for i in range(n1):
        sq += u[i] * u[i]
    sq -= 0.5 * (u[0] * u[0] + u[n1 - 1] * u[n1 - 1])
    for i in range(n1 - 1):
        d = u[i + 1] - u[i]
        dx2 += d * d
    l2sq = h * sq
    return u[0] * u[0] + l2sq + dx2 / h, l2sq


@njit(cache=True)
def _record(r, j, u, om, l2sq, U, rec_omega, rec_l2, rec_u0, rec_U, rec_state):
    rec_omega[r, j] = om
    rec_l2[r, j] = math.sqrt(l2sq) if l2sq >= 0.0 else math.nan
    rec_u0[r, j] = u[0]
    rec_U[r, j] = U
    if rec_state.shape[1] > 0:
        for i in range(u.shape[0]):
            rec_state[r, j, i] = u[i]


@njit(cache=True)
def run_loop(scheme, u_init, x, theta, code, p, mode, method, fixed, table_nu, table,
             dt, h, nsteps, stride, blowup,
             rec_omega, rec_l2, rec_u0, rec_U, rec_state,
             blew, omega_max, effort, u_final, steps_done):
    """Advance every row of ``u_init`` ``nsteps`` steps (scheme 0 paper, 1 accurate)."""
    m, n1 = u_init.shape
    n = n1 - 1
    b = np.empty(n1)
    b_new = np.empty(n1)
    kbuf = np.empty(n1)
    for r in range(m):
        u = u_init[r].copy()
        new = np.empty(n1)
        om, l2sq = _omega_l2(u, h)
        _record(r, 0, u, om, l2sq, u[n], rec_omega, rec_l2, rec_u0, rec_U, rec_state)
        omega_max[r] = om
        eff = 0.0
        done = 0
        for step in range(nsteps):
            if scheme == 0:
                nu = u[0]
                _beta_row(code, p, x, theta, nu, b)
                U = 0.0
                if mode != 0:
                    _kernel_for(mode, method, h, b, nu, fixed, table_nu, table, kbuf)
                    for i in range(n1):
                        U += kbuf[n - i] * u[i]
                    U *= h
                for i in range(n):
                    new[i] = u[i] + dt * ((u[i + 1] - u[i]) / h + nu * b[i])
                new[n] = U
            else:
                v = u[0]
                _beta_row(code, p, x, theta, v, b)
                f0 = b[1] * v
                vn = u[1] + h * f0
                for _ in range(PICARD):
                    vn = u[1] + 0.5 * h * (f0 + _beta_at(code, p, x, theta, 0, vn) * vn)
                _beta_row(code, p, x, theta, vn, b_new)
                for i in range(n):
                    new[i] = u[i + 1] + 0.5 * h * (b[i + 1] * v + b_new[i] * vn)
                U = 0.0
                if mode != 0:
                    _kernel_for(mode, method, h, b_new, vn, fixed, table_nu, table, kbuf)
                    s = 0.5 * kbuf[n] * new[0]
                    for j in range(1, n):
                        s += kbuf[n - j] * new[j]
                    U = h * s / (1.0 - 0.5 * h * kbuf[0])
                new[n] = U
            tmp = u
            u = new
            new = tmp
            done = step + 1
            eff += dt * U * U
            om, l2sq = _omega_l2(u, h)
            if not (om <= blowup):  # catches NaN and inf too
                blew[r] = done * dt
                if math.isfinite(om) and om > omega_max[r]:
                    omega_max[r] = om
                break
            if om > omega_max[r]:
                omega_max[r] = om
            if done % stride == 0:
                _record(r, done // stride, u, om, l2sq, U, rec_omega, rec_l2, rec_u0, rec_U, rec_state)
        effort[r] = eff
        steps_done[r] = done
        for i in range(n1):
            u_final[r, i] = u[i]
