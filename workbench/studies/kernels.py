"""The study behind the ``kernels`` report: B̆ and K of the paper's plant, kernel sups against
Lemma 1's (`lemma_k_knu`) and Lemma 7's (`lemma_l_bound`) a-priori bounds, the solver's
convergence order on the closed-form exponential plant, and the notebook recursion's error.
Compute only; ``workbench.report.kernels`` tabulates and draws.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np

from .. import kernels, plants
from ..bounds import estimate_bounds

ISSUE_BOUNDS = (5.0, 7.85398, 48.0155, 30.9529)
# the kernel figures: (γ, ν_min, ν_max, tag) over the simulation range and the training range
FAMILIES = ((3.0, -0.5, 0.5, "g3"), (5.0, -0.5, 0.5, "g5"), (3.0, -5.0, 5.0, "g3_train"))


def _lemma1_bounds(b) -> dict[str, float]:
    """log₁₀ of the a-priori bounds of Lemma 1 (x = 1) and Lemma 7 (`lemma_l_bound`), from B̆ (mpmath: l̄ leaves double range)."""
    B, Bnu, Bx, Bxnu = (mp.mpf(v) for v in b.upper)
    a_nu = max(B, Bnu)
    a = max(B, Bnu, Bx, Bxnu)
    kbar = B * mp.exp(B)
    vals = {
        "k": kbar,
        "k_nu": a_nu * mp.exp(a_nu) * (1 + a_nu),
        "k_x": Bx + B**2 * mp.exp(B) + Bx * B * mp.exp(B),
        "k_xnu": a * mp.exp(a) * (1 + 2 * a) + a**2 * mp.exp(a) * (a + 1),
        "l": kbar * mp.exp(kbar),
    }
    return {q: float(mp.log10(v)) for q, v in vals.items()}



def compute(quick: bool) -> dict:
    """Everything the report shows (no plotting)."""
    B_nus = (0.1, 0.5) if quick else (0.1, 0.5, 1.0)
    gammas = (3.0, 5.0)
    n = 200 if quick else 1000
    rows = []
    for g in gammas:
        p = plants.chebyshev(g)
        for B_nu in B_nus:
            b = estimate_bounds(p, B_nu, nx=201 if quick else 801, nnu=51 if quick else 201)
            sol = kernels.solve_kernel(p, np.linspace(-B_nu, B_nu, 21 if quick else 81), n,
                                       error_estimate=True)
            sups = {q: sol.sup(q) + sol.error_estimate[q] for q in ("k", "k_nu", "k_x", "k_xnu", "l")}
            rows.append({"gamma": g, "B_nu": B_nu, "bounds": b, "sups": sups, "apriori": _lemma1_bounds(b)})
    # Convergence on the closed form.
    ex = plants.exponential()
    ns = [50, 100, 200, 400, 800] if quick else [50, 100, 200, 400, 800, 1600, 3200]
    errs = {q: [] for q in ("k", "k_nu", "k_x", "k_xnu", "l")}
    for m in ns:
        s = kernels.solve_kernel(ex, [0.3], m)
        exact = dict(zip(("k", "k_nu", "k_x", "k_xnu"), ex.closed_form_kernel(s.x, 0.3)))
        exact["l"] = -ex.beta(s.x, 0.3)
        for q in errs:
            errs[q].append(float(np.max(np.abs(getattr(s, q)[0] - exact[q]))))
    orders = {
        q: float(np.log2(e[-2] / e[-1])) if e[-1] > 1e-14 else float("nan") for q, e in errs.items()
    }
    # Notebook recursion vs the reference kernel on the notebook grid (dx = 0.01).
    nb = []
    for g, nu in ((3.0, 0.37), (5.0, 0.04)):
        p = plants.chebyshev(g)
        ref = kernels.solve_kernel(p, [nu], 100, method="reference", quantities=("k",))
        k_nb = kernels.notebook_kernel(p.beta(ref.x, nu), 0.01)[0]
        nb.append({"gamma": g, "nu": nu, "max_err": float(np.max(np.abs(k_nb - ref.k[0]))),
                   "sup_k": ref.sup("k"), "k1_ref": float(ref.k[0, -1]), "k1_nb": float(k_nb[-1])})
    families = {}
    for g, lo, hi, tag in FAMILIES:
        families[tag] = kernels.solve_kernel(plants.chebyshev(g), np.linspace(lo, hi, 41), 400, quantities=("k",))
    return {"rows": rows, "ns": ns, "errs": errs, "orders": orders, "notebook": nb, "n": n, "families": families}
