"""Lemma 1 (`lemma_k_knu`): pointwise bounds of the kernel and its derivatives.

For x ∈ [0,1], ν ∈ [-B_ν, B_ν] (B̆ from ``workbench.bounds``, α_ν = max(B_β, B_βν),
α = max of all four):

    |k(x,ν)|   ≤ B_β e^{B_β x}                                   eq:k_bound
    |k_ν(x,ν)| ≤ α_ν e^{α_ν x}(1 + α_ν x)                        eq:knu_bound_1
    |k_x(x,ν)| ≤ (B_β² + B_βx) e^{B_β x}                         eq:kn_x_upper summed over n (proof of Lemma 1;
                                                                  the lemma states no k_x bound)
    |k_xν|     ≤ α e^{αx}(1+2α) + α² x e^{αx}(α+1)               eq:k_nu_x_bound
    l = -β  (so |l| ≤ B_β, far below Lemma 7's l̄ = k̄ e^{k̄})       eq:l_def_exact_k

Measured side: the trapezoid kernel on n and 2n, Richardson-extrapolated, with a pointwise
error estimate (``_common.point_kernel``; at x = 0 the values are exact boundary values).
At x = 0, k_ν(0,ν) = -β_ν(0,ν), so the k_ν bound is attained wherever |β_ν(0,ν)| = B_βν
(the paper's plant at ν = 0): that is a ``holds`` with tightness 1.
"""

from __future__ import annotations

import numpy as np

from workbench.verdict import Verdict

from . import PAPER_PLANT, Claim, Decision, cite, decide_le, grouped
from ._common import bounds_of, cases, point_kernel

LEMMA = cite("lemma_k_knu")
HYP = ("β ∈ C¹ with |β|, |β_ν|, |β_x|, |β_xν| ≤ B̆ on [0,1]×[-B_ν,B_ν], B̆ = the plant's own sups (estimate_bounds); "
       "samples x ∈ [0,1], ν ∈ [-B_ν,B_ν]: satisfied")


def _bounds(B, Bnu, Bx, Bxnu, x):
    a_nu = max(B, Bnu)
    a = max(B, Bnu, Bx, Bxnu)
    with np.errstate(over="ignore"):
        return {
            "k": ("eq:k_bound", "|k| ≤ B_β e^{B_β x}", B * np.exp(B * x)),
            "k_nu": ("eq:knu_bound_1", "|k_ν| ≤ α_ν e^{α_ν x}(1+α_ν x)", a_nu * np.exp(a_nu * x) * (1 + a_nu * x)),
            "k_x": ("eq:kn_x_upper", "|k_x| ≤ (B_β² + B_βx) e^{B_β x} (Σₙ of eq:kn_x_upper)",
                    (B**2 + Bx) * np.exp(B * x)),
            "k_xnu": ("eq:k_nu_x_bound", "|k_xν| ≤ αe^{αx}(1+2α) + α²xe^{αx}(α+1)",
                      a * np.exp(a * x) * (1 + 2 * a) + a**2 * x * np.exp(a * x) * (a + 1)),
        }


def check(quick: bool = False) -> list[Claim]:
    n = 128 if quick else 256
    nnu = 9 if quick else 41
    per: dict[str, list] = {q: [] for q in ("k", "k_nu", "k_x", "k_xnu")}
    ident, meta, figs = [], {}, {}
    for case in cases(quick):
        B, Bnu, Bx, Bxnu = bounds_of(case, quick).upper
        nus = np.linspace(-case.B_nu, case.B_nu, nnu)
        pk = point_kernel(case.plant, nus, n)
        x = pk.x[None, :]
        size = pk.values["k"].size
        for q, (label, stmt, bound) in _bounds(B, Bnu, Bx, Bxnu, x).items():
            meta[q] = (label, stmt)
            b = np.broadcast_to(bound, pk.values[q].shape)
            d = decide_le(np.abs(pk.values[q]), pk.errors[q], b)
            i, j = d.index
            per[q].append((d, {"plant": case.name, "x": float(pk.x[j]), "nu": float(nus[i])}, size))
            if case.name == PAPER_PLANT:
                figs[q] = {"x": pk.x, "measured": np.max(np.abs(pk.values[q]), axis=0), "bound": b[0]}
        beta = case.plant.beta(x, nus[:, None])
        res = np.abs(pk.values["l"] + beta)
        err = pk.errors["l"]
        # an identity: holds when the residual is explained by the numerical error
        idx = np.unravel_index(int(np.argmax(res - err)), res.shape)
        ratio = float(np.max(res / np.maximum(err, 1e-300)))
        d = Decision(Verdict.FAIL if np.any(res > err) else Verdict.PASS, ratio, idx, float(res[idx]), float(err[idx]), 0.0)
        ident.append((d, {"plant": case.name, "x": float(pk.x[idx[1]]), "nu": float(nus[idx[0]])}, size))
    out = []
    grid = f"{nnu} ν × {n + 1} x per plant; trapezoid n={n},{2 * n} + Richardson, pointwise errors"
    for q, decs in per.items():
        label, stmt = meta[q]
        note = grid
        if q in ("k", "k_nu"):
            note += ("; at x = 0 the claim is the hypothesis itself (k(0) = -β(0), k_ν(0) = -β_ν(0)): where "
                     "B̆ is attained at x = 0 (k_ν on the paper plant at ν = 0) the two sides agree to rounding, "
                     "which no numerical check can decide")
        out += grouped(label, LEMMA, stmt, decs, note, data=figs.get(q), evaluated="printed",
                       role="proof step" if label == "eq:kn_x_upper" else "conclusion", hypotheses=HYP)
    out += grouped("eq:l_def_exact_k", LEMMA, "l = -β (l = k + k∗l is solved by -β, from eq:kernel)", ident,
                   "identity: measured = |l + β|, verdict holds when ≤ the error estimate; tightness = "
                   "max |l + β| / error (≤ 1)", evaluated="re-derived", role="conclusion", hypotheses=HYP)
    return out
