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

The loop is resumable: :func:`run_chunk` advances every live row of the state from global
step ``k0`` to ``k1`` in place, so ``run.py`` calls it in chunks of a fraction of a second
(progress bar, Ctrl-C between chunks, nothing finished is lost).  Rows are independent and
run in parallel (``prange``; numba's thread pool, ``NUMBA_NUM_THREADS``); each row's
arithmetic is the same in any thread, so batched = one by one to the last bit.

Controller modes: 0 open, 1 fixed kernel, 2 re-solved per step, 3 table (linear in ν,
end rows held).  Kernel methods: 0 the notebook's recursion, 1 trapezoid (project's).

Accurate scheme on data with a jump: see ``schemes.py`` (the jump of size ``jump[r]`` sits
at node J = n - (k mod n) after step k; ``u[J]`` holds the older, left value).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

BETA_CHEBYSHEV = 0  # p = (gamma, amplitude):          β = A cos((γ+ν) arccos x)
BETA_EXPONENTIAL = 1  # p = (a0, a1, lam0, lam1):      β = (a0+a1ν) exp((lam0+lam1ν) x)

PAPER_KAPPA_STEP = 0.01
PICARD = 3
_COS_POLY_MAX = 256.0  # |z| beyond which the vectorisable cos falls back to libm (error < 1e-14 below)


@njit(cache=True, inline="always")
def _cos_poly(z):
    """cos z to ≈1e-14 (absolute) for |z| ≤ _COS_POLY_MAX: reduction mod π/2 and Taylor polynomials,
    branch-free, so numba vectorises a β row (libm's cos is a scalar call)."""
    k = math.floor(z * 0.6366197723675814 + 0.5)
    r = (z - k * 1.5707963267948966) - k * 6.123233995736766e-17
    r2 = r * r
    c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24 + r2 * (-1.0 / 720 + r2 * (1.0 / 40320 + r2 * (
        -1.0 / 3628800 + r2 * (1.0 / 479001600 + r2 * (-1.0 / 87178291200)))))))
    s = r * (1.0 + r2 * (-1.0 / 6 + r2 * (1.0 / 120 + r2 * (-1.0 / 5040 + r2 * (1.0 / 362880 + r2 * (
        -1.0 / 39916800 + r2 * (1.0 / 6227020800 + r2 * (-1.0 / 1307674368000))))))))
    q = k - 4.0 * math.floor(k * 0.25)  # k mod 4 in {0, 1, 2, 3}
    w = q - 2.0 * math.floor(q * 0.5)  # 0: cos-like, 1: sin-like
    h = math.floor((q + 1.0) * 0.5)
    sign = 1.0 - 2.0 * (h - 2.0 * math.floor(h * 0.5))  # + for q = 0, 3; - for q = 1, 2
    return sign * ((1.0 - w) * c + w * s)


@njit(cache=True, inline="always")
def _cos(z):
    if abs(z) <= _COS_POLY_MAX:
        return _cos_poly(z)
    return math.cos(z)


@njit(cache=True)
def _beta_row(code, p, x, theta, nu, out):
    n1 = x.shape[0]
    if code == BETA_CHEBYSHEV:
        m = p[0] + nu
        if abs(m) * 3.1416 <= _COS_POLY_MAX:  # θ = arccos x ∈ [0, π]
            for i in range(n1):
                out[i] = p[1] * _cos_poly(m * theta[i])
        else:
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
        return p[1] * _cos((p[0] + nu) * theta[i])
    return (p[0] + p[1] * nu) * math.exp((p[2] + p[3] * nu) * x[i])


@njit(cache=True, fastmath={"reassoc", "contract"})
def _solve_kernel(b, method, h, out):
    """out ← kernel rows from β samples ``b`` (method 0 notebook, 1 trapezoid)."""
    n1 = b.shape[0]
    out[0] = -b[0]
    if method == 0:
        for i in range(1, n1):
            # Σ_{m=1}^{i-1} κ_{i-m} β_m with four partial sums (independent chains: ~20 % faster)
            s0 = 0.0
            s1 = 0.0
            s2 = 0.0
            s3 = 0.0
            mm = 1
            while mm + 3 < i:
                s0 += out[i - mm] * b[mm]
                s1 += out[i - mm - 1] * b[mm + 1]
                s2 += out[i - mm - 2] * b[mm + 2]
                s3 += out[i - mm - 3] * b[mm + 3]
                mm += 4
            while mm < i:
                s0 += out[i - mm] * b[mm]
                mm += 1
            out[i] = PAPER_KAPPA_STEP * ((s0 + s1) + (s2 + s3)) - b[i]
    else:
        denom = 1.0 - 0.5 * h * b[0]
        k0 = out[0]
        for i in range(1, n1):
            s0 = 0.5 * b[i] * k0
            s1 = 0.0
            s2 = 0.0
            s3 = 0.0
            j = 1
            while j + 3 < i:
                s0 += b[i - j] * out[j]
                s1 += b[i - j - 1] * out[j + 1]
                s2 += b[i - j - 2] * out[j + 2]
                s3 += b[i - j - 3] * out[j + 3]
                j += 4
            while j < i:
                s0 += b[i - j] * out[j]
                j += 1
            out[i] = (-b[i] + h * ((s0 + s1) + (s2 + s3))) / denom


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
def _omega_l2(u, h, J, D):
    """(Ω, ‖u‖²) of the piecewise-linear interpolant; a jump D at node 1 ≤ J ≤ n-1 splits the
    trapezoid rule there and is left out of ‖u_x‖² (the broken H¹ norm, see schemes.py)."""
    n1 = u.shape[0]
    sq = u[0] * u[0]
    dx2 = 0.0
    for i in range(1, n1):  # one pass
        ui = u[i]
        sq += ui * ui
        d = ui - u[i - 1]
        dx2 += d * d
    sq -= 0.5 * (u[0] * u[0] + u[n1 - 1] * u[n1 - 1])
    if 1 <= J <= n1 - 2 and D != 0.0:
        uL = u[J]
        uR = uL + D
        sq += 0.5 * (uR * uR - uL * uL)
        dold = u[J + 1] - uL
        dnew = u[J + 1] - uR
        dx2 += dnew * dnew - dold * dold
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
def _trap_U(kbuf, u, h, J, D, end):
    """U = h[½ k_n u_0 + Σ_{j=1}^{n-1} k_{n-j} u_j + ½ k_{n-J} D + ½ k_0 u(1⁻)] (jump D at
    1 ≤ J ≤ n-1); u(1⁻) = U (implicit) when ``end`` is NaN, else ``end`` (a jump at x = 1)."""
    n = u.shape[0] - 1
    s = 0.5 * kbuf[n] * u[0]
    for j in range(1, n):
        s += kbuf[n - j] * u[j]
    if 1 <= J <= n - 1:
        s += 0.5 * kbuf[n - J] * D
    if math.isnan(end):
        return h * s / (1.0 - 0.5 * h * kbuf[0])
    return h * (s + 0.5 * kbuf[0] * end)


@njit(cache=True)
def _advance(r, scheme, u, jump, x, theta, code, p, mode, method, fixed, table_nu, table,
             dt, h, k0, k1, stride, blowup_l2, blowup_omega,
             rec_omega, rec_l2, rec_u0, rec_U, rec_state, blew, omega_max, effort, steps_done):
    """Row ``r``: steps k0 → k1 (state ``u[r]``, jump ``jump[r]`` updated in place)."""
    n1 = u.shape[1]
    n = n1 - 1
    cur = u[r].copy()
    new = np.empty(n1)
    b = np.empty(n1)
    b_new = np.empty(n1)
    kbuf = np.empty(n1)
    D = jump[r]
    inv_h = 1.0 / h
    eff = effort[r]
    ommax = omega_max[r]
    done = k0
    for step in range(k0, k1):
        if scheme == 0:
            nu = cur[0]
            _beta_row(code, p, x, theta, nu, b)
            U = 0.0
            if mode != 0:
                if mode == 1:  # the fixed row itself, no copy
                    for i in range(n1):
                        U += fixed[n - i] * cur[i]
                elif mode == 3:  # the two table rows around ν, combined after the quadrature
                    d = table_nu[1] - table_nu[0]
                    last = table_nu.shape[0] - 1
                    sv = (nu - table_nu[0]) / d
                    sv = min(max(sv, 0.0), float(last))
                    j = min(int(math.floor(sv)), last - 1)
                    w = sv - j
                    U0 = 0.0
                    U1 = 0.0
                    for i in range(n1):
                        U0 += table[j, n - i] * cur[i]
                        U1 += table[j + 1, n - i] * cur[i]
                    U = (1.0 - w) * U0 + w * U1
                else:
                    _kernel_for(mode, method, h, b, nu, fixed, table_nu, table, kbuf)
                    for i in range(n1):
                        U += kbuf[n - i] * cur[i]
                U *= h
            for i in range(n):
                new[i] = cur[i] + dt * ((cur[i + 1] - cur[i]) * inv_h + nu * b[i])
            new[n] = U
            J = -1
            Urec = U
        else:
            v = cur[0]
            _beta_row(code, p, x, theta, v, b)
            f0 = b[1] * v
            vn = cur[1] + h * f0
            for _ in range(PICARD):
                vn = cur[1] + 0.5 * h * (f0 + _beta_at(code, p, x, theta, 0, vn) * vn)
            _beta_row(code, p, x, theta, vn, b_new)
            for i in range(n):
                new[i] = cur[i + 1] + 0.5 * h * (b[i + 1] * v + b_new[i] * vn)
            J = n - (step % n) - 1  # the jump's node after this step
            if J >= 1:
                U = 0.0
                if mode != 0:
                    _kernel_for(mode, method, h, b_new, vn, fixed, table_nu, table, kbuf)
                    U = _trap_U(kbuf, new, h, J, D, math.nan)
                new[n] = U
                Urec = U
            else:  # the jump reaches x = 0: the boundary law just before and just after it
                vp = vn + D
                Um = 0.0
                Up = 0.0
                new[0] = vp  # u(y, m) for y > 0 is the newer side: its limit at y = 0 is u(0, m⁺)
                if mode != 0:
                    _kernel_for(mode, method, h, b_new, vn, fixed, table_nu, table, kbuf)
                    Um = _trap_U(kbuf, new, h, 0, 0.0, math.nan)  # kernel at u(0, m⁻)
                    _beta_row(code, p, x, theta, vp, b_new)
                    _kernel_for(mode, method, h, b_new, vp, fixed, table_nu, table, kbuf)
                    Up = _trap_U(kbuf, new, h, 0, 0.0, Um)  # u(1⁻, m⁺) = U(m⁻)
                new[0] = vp
                new[n] = Um
                D = Up - Um
                J = n
                U = Up
                Urec = Up
        tmp = cur
        cur = new
        new = tmp
        done = step + 1
        eff += dt * U * U
        om, l2sq = _omega_l2(cur, h, J, D)
        if not (l2sq <= blowup_l2 * blowup_l2 and om <= blowup_omega):  # catches NaN and inf too
            blew[r] = done * dt
            if math.isfinite(om) and om > ommax:
                ommax = om
            break
        if om > ommax:
            ommax = om
        if done % stride == 0:
            _record(r, done // stride, cur, om, l2sq, Urec, rec_omega, rec_l2, rec_u0, rec_U, rec_state)
    effort[r] = eff
    omega_max[r] = ommax
    steps_done[r] = done
    jump[r] = D
    for i in range(n1):
        u[r, i] = cur[i]


@njit(cache=True)
def run_chunk_serial(scheme, u, jump, x, theta, code, p, mode, method, fixed, table_nu, table,
                     dt, h, k0, k1, stride, blowup_l2, blowup_omega,
                     rec_omega, rec_l2, rec_u0, rec_U, rec_state, blew, omega_max, effort, steps_done):
    """:func:`run_chunk` on the calling thread only (one row, or a caller that is itself a
    worker thread: numba's default thread pool must not be entered from two threads)."""
    for r in range(u.shape[0]):
        if math.isnan(blew[r]):
            _advance(r, scheme, u, jump, x, theta, code, p, mode, method, fixed, table_nu, table,
                     dt, h, k0, k1, stride, blowup_l2, blowup_omega,
                     rec_omega, rec_l2, rec_u0, rec_U, rec_state, blew, omega_max, effort, steps_done)


@njit(cache=True, parallel=True)
def run_chunk(scheme, u, jump, x, theta, code, p, mode, method, fixed, table_nu, table,
              dt, h, k0, k1, stride, blowup_l2, blowup_omega,
              rec_omega, rec_l2, rec_u0, rec_U, rec_state, blew, omega_max, effort, steps_done):
    """Advance every live row (``blew[r]`` NaN) of ``u`` from step k0 to k1 (scheme 0 paper, 1 accurate)."""
    m = u.shape[0]
    for r in prange(m):
        if math.isnan(blew[r]):
            _advance(r, scheme, u, jump, x, theta, code, p, mode, method, fixed, table_nu, table,
                     dt, h, k0, k1, stride, blowup_l2, blowup_omega,
                     rec_omega, rec_l2, rec_u0, rec_U, rec_state, blew, omega_max, effort, steps_done)
