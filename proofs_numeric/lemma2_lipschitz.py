"""Lemma 2 (`lemma:M_Lipschitzness`), first step: ‖K(β₁) - K(β₂)‖_∞ ≤ e^{3B} ‖β₁ - β₂‖_∞ (eq. `K_Lipschitz`).

Checked on random pairs of Chebyshev plants (γ, amplitude perturbed) with B the larger
sup|β|; the measured ratio ‖Δk‖/‖Δβ‖ is reported next to e^{3B}.
"""

from __future__ import annotations

import numpy as np

from workbench import kernels, plants

from . import Claim


def check(quick: bool = False) -> list[Claim]:
    rng = np.random.default_rng(7)
    n = 400
    x = np.arange(n + 1) / n
    worst_margin, worst_ratio, worst_bound = np.inf, 0.0, 0.0
    pairs = 20 if quick else 200
    for _ in range(pairs):
        g1, g2 = rng.uniform(3, 8, 2)
        A1, A2 = rng.uniform(0.5, 5, 2)
        nu = rng.uniform(-0.5, 0.5)
        b1 = plants.chebyshev(g1, A1).beta(x, nu)
        b2 = plants.chebyshev(g2, A2).beta(x, nu)
        k1, k2 = kernels.kernel_from_samples(np.stack([b1, b2]), 1.0 / n)
        ratio = np.max(np.abs(k1 - k2)) / np.max(np.abs(b1 - b2))
        B = max(np.max(np.abs(b1)), np.max(np.abs(b2)))
        bound = np.exp(3 * B)
        margin = (bound - ratio) / bound
        if margin < worst_margin:
            worst_margin, worst_ratio, worst_bound = margin, ratio, bound
    return [Claim("eq:K_Lipschitz", "‖Δk‖∞ ≤ e^{3B} ‖Δβ‖∞", "holds" if worst_margin >= 0 else "violated", float(worst_margin),
                  f"{pairs} random Chebyshev pairs; tightest case ratio {worst_ratio:.3g} vs e^(3B) = {worst_bound:.3g}")]
