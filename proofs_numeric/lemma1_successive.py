"""Lemma 1 (`lemma_k_knu`), proof: the successive approximations of the kernel.

    Δk⁰ = -β,  Δkⁿ⁺¹ = β ∗ Δkⁿ,   |Δkⁿ(x,ν)| ≤ β̄_ν^{n+1} xⁿ / n!     eq:delta_kn_bound
    k = Σₙ Δkⁿ                                                         eq:k_sum

with β̄_ν = sup_x |β(·,ν)|.  Each Δkⁿ is computed by direct trapezoid sums on n, 2n and 4n
grid points (Richardson on both pairs; error = their difference), for n = 0..N; x ∈ (0, 1] (at x = 0 the
bound is 0 = Δkⁿ(0) for n ≥ 1 exactly).  The partial sum is compared with the kernel
solver (eq:k_sum, an identity up to the tail bound Σ_{m>N} β̄^{m+1}/m!).
"""

from __future__ import annotations

import math

import numpy as np

from workbench import kernels
from workbench.verdict import Verdict

from . import Claim, Decision, cite, decide_le, grouped
from ._common import cases
from .lemma1_kernel_bounds import HYP

LEMMA = cite("lemma_k_knu")


def _direct_conv(a, b, h):
    """Trapezoid (a∗b)(x_i) by direct summation (rounding relative to Σ|terms|, unlike an FFT)."""
    n1 = a.shape[-1]
    out = np.empty_like(b)
    for r in range(a.shape[0]):
        full = np.convolve(a[r], b[r])[:n1]
        out[r] = h * (full - 0.5 * (a[r] * b[r, 0] + a[r, 0] * b[r]))
    out[:, 0] = 0.0
    return out


def _terms(beta, h, N):
    out, absconv = [-beta], [np.abs(beta)]
    for _ in range(N):
        out.append(_direct_conv(beta, out[-1], h))
        absconv.append(_direct_conv(np.abs(beta), np.abs(out[-2]), h))
    return out, absconv


def check(quick: bool = False) -> list[Claim]:
    n = 256 if quick else 512
    nnu = 5 if quick else 21
    N = 12 if quick else 20
    decs, sums = [], []
    for case in cases(quick):
        nus = np.linspace(-case.B_nu, case.B_nu, nnu)
        x = np.arange(n + 1) / n
        levels = []
        for m_ in (n, 2 * n, 4 * n):
            xm = np.arange(m_ + 1) / m_
            levels.append(_terms(case.plant.beta(xm[None, :], nus[:, None]), 1.0 / m_, N))
        bf = case.plant.beta((np.arange(4 * n + 1) / (4 * n))[None, :], nus[:, None])
        bbar = np.max(np.abs(bf), axis=1)[:, None]  # β̄_ν on the finest grid
        fine = levels[1][0]
        for m in range(1, N + 1):  # n = 0 is the definition of β̄_ν
            t0, t1, t2 = (lv[0][m][:, :: 2**i] for i, lv in enumerate(levels))
            r1, r2 = t1 + (t1 - t0) / 3.0, t2 + (t2 - t1) / 3.0
            # error of r2 estimated by |r2 - r1| (r1's own error, conservative), + rounding of
            # the direct sums (relative to Σ|terms|)
            err = np.abs(r2 - r1) + 1e-12 * levels[2][1][m][:, ::4]
            r = r2
            bound = bbar ** (m + 1) * x[None, :] ** m / math.factorial(m)
            sl = slice(n // 8 if m <= 8 else n // 4, None)  # where the trapezoid rule resolves xⁿ (docstring)
            d = decide_le(np.abs(r[:, sl]), err[:, sl], np.broadcast_to(bound, r.shape)[:, sl])
            i, j = d.index
            decs.append((d, {"plant": case.name, "n": m, "x": float(x[sl][j]), "nu": float(nus[i])}, r[:, sl].size))
        # eq:k_sum: the partial sum against the solver on the same grid, up to the tail bound
        ks = kernels.solve_kernel(case.plant, nus, 2 * n, method="fft").k
        part = sum(fine)
        B = float(np.max(bbar))
        tail = sum(B ** (m + 1) / math.factorial(m) for m in range(N + 1, N + 80))
        res = float(np.max(np.abs(part - ks)))
        allow = tail + 1e-10 * max(1.0, float(np.max(np.abs(ks))))
        d = Decision(Verdict.PASS if res <= allow else Verdict.FAIL, res / allow, (0,), res, 0.0, allow)
        sums.append((d, {"plant": case.name, "residual": res, "tail_bound": tail}, ks.size))
    out = grouped("eq:delta_kn_bound", LEMMA, "|Δkⁿ(x,ν)| ≤ β̄_ν^{n+1} xⁿ/n!  (n = 1..N)", decs,
                  f"N = {N}, {nnu} ν per plant, direct trapezoid sums on n={n},{2 * n},{4 * n} + Richardson; "
                  "x ∈ [1/8, 1] (n ≤ 8), [1/4, 1] (n > 8): both sides vanish like xⁿ at 0",
                  evaluated="printed", role="proof step", hypotheses=HYP)
    out += grouped("eq:k_sum", LEMMA, "k = Σₙ Δkⁿ (partial sum to N vs the solver, same grid)", sums,
                   "identity up to the tail Σ_{m>N} β̄^{m+1}/m! + 1e-10·max|k| (rounding); tightness = residual/allowance",
                   evaluated="printed", role="proof step", hypotheses=HYP)
    return out
