"""Report `kernels`: the paper's plant — bounds B̆, K and the gain kernels (Sections III, IV, X).

Writes ``kernels.md`` with:

* B̆ and K for the Chebyshev plant (γ = 3, 5) at several B_ν, next to the bound vector
  printed in our issue tracker for γ = 3, B_ν = 0.1 (5, 7.85398, 48.0155, 30.9529);
* figures of k(x, ν) for γ = 3 and 5 over the simulation range and the training range;
* measured sup|k|, sup|k_ν|, sup|k_xν|, sup|l| against Lemma 1's a-priori bounds
  (eqs. `k_bound`, `knu_bound_1`, `k_nu_x_bound`) and Lemma 7's (`lemma_l_bound`) l̄ = k̄ e^{k̄}
  (eq. `regular_lbar_def`) — how loose each bound is, in orders of magnitude;
* the observed convergence order of the solver on the closed-form exponential plant;
* the error of the notebook's first-order, shifted recursion on the paper's own grid.
"""

from __future__ import annotations

import math
import pathlib


from ..atomic_write import write_text
from ..studies.kernels import FAMILIES, ISSUE_BOUNDS, compute
from .figures import plot_convergence, plot_kernel_family

def _sci(log10v: float) -> str:
    """Decimal scientific notation from a log10 (works far outside double range)."""
    e = math.floor(log10v)
    return f"{10 ** (log10v - e):.4f}e{e:+d}"


def write(out_dir: pathlib.Path, quick: bool) -> list[pathlib.Path]:
    out_dir = pathlib.Path(out_dir)
    data = compute(quick)
    files = []
    figs = {}
    for g, lo, hi, tag in FAMILIES:
        sol = data["families"][tag]
        path = out_dir / f"kernels_{tag}.png"
        plot_kernel_family(sol, path, title=f"k(x, ν), Chebyshev γ = {g:g}, ν ∈ [{lo:g}, {hi:g}]")
        figs[tag] = path.name
        files.append(path)
    conv = out_dir / "kernels_convergence.png"
    plot_convergence(data["ns"], data["errs"], conv, title="trapezoid solver vs closed form (exponential plant)")
    files.append(conv)

    L = ["# Kernels and bounds of the paper's plant", ""]
    L += ["Plant: β(x, ν) = 5 cos((γ+ν) arccos x) (Section X). Regenerate: `workbench report kernels`.", "",
          "**Sensitivity.** Every number here is float64 (Romberg kernels, sampled bounds) or mpmath: regenerated on "
          "another machine or thread count they agree to the printed digits (kernel sups and errors to ~1e-12 "
          "relative; BLAS/FFT rounding is far below the precision shown). Nothing here is timed.", ""]
    L += ["## Bounds B̆ and K (hypotheses of Theorems 3 and 5)", ""]
    L += ["| γ | B_ν | B_β | B_βν | B_βx | B_βxν | K | max refinement move |", "|---|---|---|---|---|---|---|---|"]
    for r in data["rows"]:
        b = r["bounds"]
        L.append(
            f"| {r['gamma']:g} | {r['B_nu']:g} | {b.B_beta:.6g} | {b.B_beta_nu:.6g} | {b.B_beta_x:.6g} | "
            f"{b.B_beta_xnu:.6g} | {b.K:.6g} | {max(b.errors.values()):.1e} |"
        )
    b0 = next(r["bounds"] for r in data["rows"] if r["gamma"] == 3.0 and r["B_nu"] == 0.1)
    L += [
        "",
        f"**Finding.** For γ = 3, B_ν = 0.1 the bound vector quoted with the paper's plant "
        f"({', '.join(f'{v:g}' for v in ISSUE_BOUNDS)}) understates B_βx and B_βxν: the sups are attained at "
        f"x = 1, ν = B_ν, where β_x = A(γ+ν)² = {b0.B_beta_x:.6g} and β_xν = 2A(γ+ν) = {b0.B_beta_xnu:.6g} "
        f"(differences {b0.B_beta_x - ISSUE_BOUNDS[2]:+.4g} and {b0.B_beta_xnu - ISSUE_BOUNDS[3]:+.4g}); "
        "those numbers look sampled on a grid that misses the corner. B_β and B_βν agree.",
        "",
        "## Measured sups vs the a-priori bounds",
        "",
        "Measured on [0,1] × [-B_ν, B_ν] (grid solve plus its error estimate) against Lemma 1 "
        "(k̄ = B_β e^{B_β}, k̄_ν = α_ν e^{α_ν}(1+α_ν), k̄_xν) and Lemma 7 `lemma_l_bound` (l̄ = k̄ e^{k̄}); "
        "'orders' = log₁₀(bound / measured). The identity l = -β (from k = -β + β∗k) gives sup|l| = B_β exactly.",
        "",
        "| γ | B_ν | quantity | measured sup | a-priori bound | orders |",
        "|---|---|---|---|---|---|",
    ]
    for r in data["rows"]:
        for q in ("k", "k_nu", "k_x", "k_xnu", "l"):
            m, la = r["sups"][q], r["apriori"][q]
            L.append(f"| {r['gamma']:g} | {r['B_nu']:g} | {q} | {m:.6g} | {_sci(la)} | {la - math.log10(m):.1f} |")
    L += [
        "",
        "## Kernel figures",
        "",
        f"![k, γ=3]({figs['g3']})",
        "",
        f"![k, γ=5]({figs['g5']})",
        "",
        f"![k, γ=3, training range]({figs['g3_train']})",
        "",
        "## Solver accuracy",
        "",
        "Observed order (log₂ of successive error ratios at the two finest grids) on the exponential plant "
        "β = (1+0.5ν) e^{(-1+ν)x} at ν = 0.3, against its closed form:",
        "",
        "| quantity | " + " | ".join(f"n={m}" for m in data["ns"]) + " | order |",
        "|---|" + "---|" * (len(data["ns"]) + 1),
    ]
    for q, e in data["errs"].items():
        o = data["orders"][q]
        L.append(f"| {q} | " + " | ".join(f"{v:.1e}" for v in e) + f" | {o:.2f} |" if o == o else
                 f"| {q} | " + " | ".join(f"{v:.1e}" for v in e) + " | exact (rounding) |")
    L += [
        "",
        f"![convergence]({conv.name})",
        "",
        "l is exact to rounding at every n: the discrete trapezoid operators commute, so the discrete "
        "identity l_h = -β holds exactly, as the continuous one does.",
        "",
        "## The notebook's kernel recursion",
        "",
        "The published notebook computes k by κ_i = 0.01·Σ_{m=1}^{i-1} κ_{i-m} β_m − β_i: first order, "
        "and the dropped j = 0 term shifts the kernel by one cell. Against the reference kernel on the same grid:",
        "",
        "| γ | ν | max error | sup k | k(1) reference | k(1) notebook |",
        "|---|---|---|---|---|---|",
    ]
    for r in data["notebook"]:
        L.append(f"| {r['gamma']:g} | {r['nu']:g} | {r['max_err']:.3g} | {r['sup_k']:.4g} | "
                 f"{r['k1_ref']:.6g} | {r['k1_nb']:.6g} |")
    md = out_dir / "kernels.md"
    write_text(md, "\n".join(L) + "\n", "report")
    files.append(md)
    return files
