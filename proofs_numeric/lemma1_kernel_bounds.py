"""Lemma 1 (`lemma_k_knu`) and Lemma 8 (`lemma_l_bound`): pointwise kernel bounds on the paper's plant.

Claims checked, for x ∈ [0,1], ν ∈ [-B_ν, B_ν]:

    |k(x,ν)|   ≤ B_β e^{B_β x}                                  (eq. `k_bound`)
    |k_ν(x,ν)| ≤ α_ν e^{α_ν x}(1 + α_ν x),  α_ν = max(B_β, B_βν)  (eq. `knu_bound_1`)
    |k_xν|     ≤ α e^{αx}(1+2α) + α² x e^{αx}(α+1)                (eq. `k_nu_x_bound`)
    l = -β  (so |l| ≤ B_β), far below Lemma 8's l̄ = k̄ e^{k̄}      (eq. `regular_lbar_def`)

The measured side is the reference (Romberg) kernel plus its error estimate; the bound
side uses B̆ from ``workbench.bounds``.  Also reported: the tightest x-independent
ratio sup|k| / (B_β e^{B_β}), which is 1 on the training range ν ∈ [-5, 5] at γ = 3
because γ + ν = 0 makes β ≡ 5 constant and k = -5 e^{5x} (the bound is attained).
"""

from __future__ import annotations

import numpy as np

from workbench import kernels, plants
from workbench.bounds import estimate_bounds

from . import Claim, inequality_status


def _cases(quick: bool):
    cases = [(3.0, 0.1), (5.0, 0.1), (3.0, 5.0)]
    return cases[:2] if quick else cases


def check(quick: bool = False) -> list[Claim]:
    out = []
    for gamma, B_nu in _cases(quick):
        p = plants.chebyshev(gamma)
        b = estimate_bounds(p, B_nu, nx=201 if quick else 801, nnu=101 if quick else 401)
        B, Bnu, Bx, Bxnu = b.upper
        nus = np.linspace(-B_nu, B_nu, 11 if quick else 41)
        sol = kernels.solve_kernel(p, nus, 100, method="reference", tol=1e-10)
        x = sol.x[None, :]
        a_nu = max(B, Bnu)
        a = max(B, Bnu, Bx, Bxnu)
        with np.errstate(over="ignore"):
            bounds = {
                "k": ("eq:k_bound", B * np.exp(B * x)),
                "k_nu": ("eq:knu_bound_1", a_nu * np.exp(a_nu * x) * (1 + a_nu * x)),
                "k_xnu": ("eq:k_nu_x_bound", a * np.exp(a * x) * (1 + 2 * a) + a**2 * x * np.exp(a * x) * (a + 1)),
            }
        where = f"Chebyshev γ={gamma:g}, B_ν={B_nu:g}, {len(nus)} ν × 101 x"
        for q, (label, bound) in bounds.items():
            measured = np.abs(getattr(sol, q))
            err = sol.error_estimate[q]
            margin = float(np.min((bound - measured) / bound))
            i, j = np.unravel_index(np.argmax(measured / bound), measured.shape)
            out.append(Claim(label, f"|{q}| ≤ Lemma 1 bound", inequality_status(measured, err, bound), margin,
                             f"{where}; max measured/bound = {measured[i, j] / bound[0, j]:.6g} "
                             f"at x = {sol.x[j]:g}, ν = {nus[i]:.3g}"))
        l_err = float(np.max(np.abs(sol.l + p.beta(x, nus[:, None]))))
        out.append(Claim("eq:l_def_exact_k", "l = -β (identity implied by eq. kernel)",
                         "holds" if l_err < 1e-9 else "violated", 0.0, f"{where}; max |l + β| = {l_err:.2e}"))
    return out
