"""Lemma 2 (`lemma:M_Lipschitzness`), first step: the kernel operator is Lipschitz,

    ‖K(β₁) - K(β₂)‖_∞ ≤ e^{3B} ‖β₁ - β₂‖_∞,   B = max(‖β₁‖_∞, ‖β₂‖_∞)        eq:K_Lipschitz

checked as ratios ‖Δk‖/‖Δβ‖ on sampled pairs: each seeded plant against a random smooth
perturbation of itself (relative size 10⁻⁶ … 1) and against the other plants, sup over
x ∈ [0,1] and a few ν.  The ratio is measured on the grids n and 2n; its error estimate
is their difference (the trapezoid kernel's O(h²) error).
"""

from __future__ import annotations

import numpy as np

from workbench import kernels

from . import Claim, cite, decide_le, grouped
from ._common import SEED, cases

LEMMA = cite("lemma:M_Lipschitzness")


def _ratio(b1, b2, n):
    h = 1.0 / n
    k1, k2 = kernels.kernel_from_samples(np.stack([b1, b2]), h)
    return float(np.max(np.abs(k1 - k2)) / np.max(np.abs(b1 - b2)))


def check(quick: bool = False) -> list[Claim]:
    rng = np.random.default_rng(SEED + 2)
    n = 128 if quick else 400
    xs = {m: np.arange(m + 1) / m for m in (n, 2 * n)}
    per_case = 4 if quick else 20
    cs = cases(quick)
    decs, total = [], 0
    for ci, case in enumerate(cs):
        for p in range(per_case):
            nu = float(rng.uniform(-case.B_nu, case.B_nu))
            if p % 2 == 0 or len(cs) < 2:  # a perturbation of the plant itself
                amp, freq, phase = 10.0 ** rng.uniform(-6, 0), rng.uniform(0.5, 8), rng.uniform(0, 6.3)
                scale = float(np.max(np.abs(case.plant.beta(xs[n], nu)))) or 1.0

                def pair(x, amp=amp, freq=freq, phase=phase, scale=scale, nu=nu):
                    b1 = case.plant.beta(x, nu)
                    return b1, b1 + amp * scale * np.cos(freq * x + phase)

                other = f"perturbation {amp:.2g}·cos({freq:.2f}x+{phase:.2f})"
            else:  # against another family's plant
                oc = cs[(ci + 1 + p) % len(cs)]
                if oc is case:
                    continue
                nu2 = float(np.clip(nu, -oc.B_nu, oc.B_nu))

                def pair(x, nu=nu, oc=oc, nu2=nu2):
                    return case.plant.beta(x, nu), oc.plant.beta(x, nu2)

                other = oc.name
            r = {m: _ratio(*pair(xs[m]), m) for m in (n, 2 * n)}
            b1, b2 = pair(xs[2 * n])
            B = max(np.max(np.abs(b1)), np.max(np.abs(b2)))
            d = decide_le(r[2 * n], abs(r[2 * n] - r[n]), np.exp(3 * B))
            decs.append((d, {"plant": case.name, "against": other, "nu": nu, "B": float(B)}, 1))
            total += 1
    return grouped("eq:K_Lipschitz", LEMMA, "‖k₁ - k₂‖_∞ ≤ e^{3B} ‖β₁ - β₂‖_∞ (ratios on pairs)", decs,
                   f"{per_case} pairs per plant (self-perturbations of relative size 1e-6…1 and cross-family), "
                   f"grids n={n},{2 * n}; measured = ‖Δk‖/‖Δβ‖, bound = e^{{3B}}", evaluated="printed", role="conclusion",
                   hypotheses="β₁, β₂ bounded by B (the larger sup of the pair) at a common ν ∈ [-B_ν,B_ν]: satisfied")
