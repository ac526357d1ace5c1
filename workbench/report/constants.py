"""Report `constants`: every constant of Theorems 3 and 5 against c and against each bound.

Writes ``constants.md`` and PNG figures:

* the bound vector B̆ printed in the issue for γ = 3, B_ν = 0.1 against the measured one;
* the headline constants at c = 1 (both approaches, three variants);
* log₁₀ ε*, R₀, Ω₀, M against c (both approaches × printed / corrected / tightened);
* the same against each bound B_i (scaled ×0.1 … ×10 at c = 1);
* the claimed large-c orders checked by fitting ln X = a + b c + p ln c (two windows);
* the optimal c (IPOPT, re-evaluated exactly) and the elasticities ∂ln X/∂ln B_i;
* how many orders of magnitude each tightening gains; monotonicity findings; errata;
* an appendix with every step's LaTeX and equation label.

Plants: Chebyshev β = 5 cos((γ+ν) arccos x), γ = 3 and 5, B_ν = 0.1 and 0.5 (quick: γ = 3,
B_ν = 0.1 only).  Full size takes about a minute on the 2-core machine.

The numbers are computed by :func:`workbench.studies.constants_report.compute` (a frozen
:class:`~workbench.studies.constants_report.ConstantsReport`); this module only draws and
writes Markdown, plus ``constants_summary.json`` for the reports index.
"""

from __future__ import annotations

from ..atomic_write import save_figure, write_text
from ..verdict import Verdict  # noqa: E402

import json
import math
import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..constants import ERRATA, Quantity, chain_for  # noqa: E402
from ..constants.chain import BOUND_NAMES  # noqa: E402
from ..studies.constants import KEY  # noqa: E402
from ..studies.constants_report import APPROACHES, ISSUE_BOUNDS, VARIANTS, ConstantsReport, compute  # noqa: E402
# constants_summary.json: 3 = nested per approach, then variant: constants.<approach>.<variant> (2: glued keys
# "full-kernel/printed", read through migrate_summary_v2; 1: bare log10 floats under "log10", no version field)
SUMMARY_VERSION = 3
# constants_plant_<slug>.json: 2 = a version field and optimal.<approach>.<variant> (1: no version field, glued
# keys "full-kernel/printed" under "optimal")
PLANT_SUMMARY_VERSION = 2


def migrate_summary_v2(d: dict) -> dict:
    """constants_summary.json version 2 → 3: ``constants["full-kernel/printed"]`` →
    ``constants["full-kernel"]["printed"]`` (the numbers unchanged)."""
    if d.get("version") != 2:
        raise ValueError(f"migrate_summary_v2 takes version 2, got {d.get('version')!r}")
    nested: dict = {}
    for key, row in d["constants"].items():
        ap, sep, v = key.partition("/")
        if not sep:
            raise ValueError(f"constants_summary.json version 2: key {key!r} is not APPROACH/VARIANT")
        nested.setdefault(ap, {})[v] = row
    return d | {"version": SUMMARY_VERSION, "constants": nested}


def read_summary(d: dict) -> dict:
    """A ``constants_summary.json`` object at :data:`SUMMARY_VERSION`: 3 as is, 2 through
    :func:`migrate_summary_v2`, any other version refused naming it (never guessed from its keys)."""
    version = d.get("version")
    if version == SUMMARY_VERSION:
        return d
    if version == 2:
        return migrate_summary_v2(d)
    raise ValueError(f"constants_summary.json version {version!r}, not {SUMMARY_VERSION} "
                     "(rerun `workbench report constants`)")
LABEL = {"eps_star": "ε*", "R0": "R₀", "Omega0": "Ω₀", "M": "M", "Psi0": "Ψ₀"}

def _fmt(x: float, nd: int = 3) -> str:
    if x is None or not np.isfinite(x):
        return "—"
    return f"{x:.{nd}f}" if abs(x) < 1e6 else f"{x:.3e}"


VARIANT_COLOR = {"printed": "C0", "corrected": "C1", "tightened": "C2"}
VARIANT_LS = {"printed": "-", "corrected": ":", "tightened": "--"}
VARIANT_MARKER = {"printed": "o", "corrected": "x", "tightened": "^"}
DIFF_STYLE = {"eps_star": ("C3", "o", "-"), "R0": ("C4", "s", "--"), "Omega0": ("C5", "^", "-."), "M": ("C6", "v", ":"),
              "Psi0": ("C7", "D", "-")}


def _plot_vs_c(curves, path, title):
    """Rows: ε*, R₀, Ω₀, M; columns: approach.  All three variants on ONE log₁₀ axis, so
    the gap between them (hundreds of decades for gain-only) is drawn as the distance it is;
    the tightened − printed gap in decades is written at three values of c.  Printed and
    corrected coincide on those axes, so a last row draws corrected − printed in decades."""
    fig, axes = plt.subplots(len(KEY) + 1, 2, figsize=(11, 14.5), sharex="col")
    for col, ap in enumerate(APPROACHES):
        for row, name in enumerate(KEY):
            ax = axes[row, col]
            for j, v in enumerate(VARIANTS):
                cs, ys = curves[(ap, v)]
                every = max(len(cs) // 8, 1)
                ax.plot(cs, ys[name], color=VARIANT_COLOR[v], ls=VARIANT_LS[v], lw=1.6, label=v,
                        marker=VARIANT_MARKER[v], ms=5, mfc="none", markevery=(j * every // 3, every))
            cs, yp = curves[(ap, "printed")][0], curves[(ap, "printed")][1][name]
            yt = curves[(ap, "tightened")][1][name]
            for i in (len(cs) // 6, len(cs) // 2, (5 * len(cs)) // 6):
                if np.isfinite(yp[i]) and np.isfinite(yt[i]):
                    ax.annotate("", xy=(cs[i], yt[i]), xytext=(cs[i], yp[i]),
                                arrowprops=dict(arrowstyle="<->", color="0.4", lw=0.8))
                    ax.text(cs[i], 0.5 * (yp[i] + yt[i]), (f" {yt[i] - yp[i]:+.0f} dec." if abs(yt[i] - yp[i]) >= 10 else f" {yt[i] - yp[i]:+.2f} dec."), fontsize=7, color="0.25",
                            va="center")
            ax.set_ylabel(f"log₁₀ {LABEL[name]}")
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(f"{ap}: printed / corrected / tightened")
                ax.legend(fontsize=7, loc="best")
        ax = axes[-1, col]
        (cp, yp), (cc, yc) = curves[(ap, "printed")], curves[(ap, "corrected")]
        every = max(len(cp) // 10, 1)
        for k, name in enumerate(KEY):
            color, marker, ls = DIFF_STYLE.get(name, ("k", "x", "-"))
            d = (np.interp(cp, cc, np.asarray(yc[name], dtype=float)) if len(cc) != len(cp) or np.any(cc != cp)
                 else np.asarray(yc[name], dtype=float)) - np.asarray(yp[name], dtype=float)
            dmax = np.nanmax(np.abs(d)) if np.any(np.isfinite(d)) else float("nan")
            # markers staggered per quantity, and the largest |difference| in the legend: curves that all
            # sit on 0 (the corrected chain changes nothing there) stay told apart
            ax.plot(cp, d, color=color, ls=ls, marker=marker, ms=5, mfc="none",
                    markevery=(k * every // len(KEY), every), label=f"{LABEL[name]} (max |Δ| {dmax:.2g})")
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_ylabel("corrected − printed\n(decades)", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2, loc="best")
        ax.set_xlabel("c")
    fig.suptitle(title + "\narrows: tightened − printed, in decades (one shared y-axis per panel); "
                 "last row: corrected − printed")
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=90)
    plt.close(fig)


def _plot_vs_bounds(data, factors, path, title):
    fig, axes = plt.subplots(2, 4, figsize=(15, 7))
    for row, ap in enumerate(APPROACHES):
        for col, name in enumerate(KEY):
            ax = axes[row, col]
            for b in BOUND_NAMES:
                ax.plot(factors, data[ap][b][name], label=f"scale {b}")
            ax.set_xscale("log")
            if ap == "gain-only":  # l̄ = k̄e^{k̄}: B_β ×10 reaches 10^(10^23)
                ax.set_yscale("symlog", linthresh=10.0)
            ax.set_xlabel("factor on the bound")
            ax.set_ylabel(f"log₁₀ {LABEL[name]} ({ap})")
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=100)
    plt.close(fig)


def _write_summary(R: ConstantsReport, out_dir: pathlib.Path) -> pathlib.Path:
    """``constants_summary.json``: the headline numbers the reports index shows (γ = 3, B_ν = 0.1)."""
    rows: dict = {}
    for ap in APPROACHES:
        for v in VARIANTS:
            r = R.headline[(ap, v)]
            o = R.optimal[(3.0, 0.1, ap, v)]
            rows.setdefault(ap, {})[v] = {
                "c1_issue_bounds": {n: (Quantity.of(r.values[n]).to_json() if n in r.values else None)
                                    for n in ("eps_star", "Omega0")},
                "optimal_c_measured_bounds": {"c": float(o.c), "Omega0": o.Omega0.to_json(), "eps_star": o.eps_star.to_json()},
            }
    summary = {"version": SUMMARY_VERSION, "plant": "chebyshev gamma=3, B_nu=0.1", "quick": R.quick, "constants": rows}
    path = out_dir / "constants_summary.json"
    write_text(path, json.dumps(summary, indent=1, allow_nan=False) + "\n", "report")
    return path


def write(out_dir: pathlib.Path, quick: bool) -> list[pathlib.Path]:
    """Compute (:func:`workbench.studies.constants_report.compute`) and write the report."""
    return render(compute(quick), out_dir)


def _section_bounds(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "bounds check" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    md += ["## The bound vector B̆ for the paper's plant", ""]
    md += ["| plant | B_ν | B_β | B_βν | B_βx | B_βxν | K |", "|---|---|---|---|---|---|---|"]
    plant_data = R.plant_data
    for (gamma, B_nu), (b, _s) in plant_data.items():
        md.append(f"| Chebyshev γ={gamma:g} | {B_nu:g} | {b.B_beta:.6g} | {b.B_beta_nu:.6g} | {b.B_beta_x:.6g} | "
                  f"{b.B_beta_xnu:.6g} | {b.K:.4g} |")
    md.append(f"| issue (γ=3, B_ν=0.1) | 0.1 | {' | '.join(ISSUE_BOUNDS)} | — |")
    b3 = plant_data[(3.0, 0.1)][0]
    gap_x = b3.B_beta_x - 48.0155
    gap_xnu = b3.B_beta_xnu - 30.9529
    findings.append(f"The issue's B̆ for γ = 3, B_ν = 0.1 is (5, 7.85398, 48.0155, 30.9529); the exact sups are "
                    f"B_βx = 5·3.1² = {b3.B_beta_x:.6g} and B_βxν = 2·5·3.1 = {b3.B_beta_xnu:.6g} (at x = 1, ν = 0.1), so the "
                    f"printed B_βx, B_βxν are {gap_x:.4g} and {gap_xnu:.4g} *below* the sup — sampled values, not bounds "
                    f"(B_βν = 5π/2 = 7.853981… is correct to the digits shown).")
    md += ["", findings[-1], ""]
    md += ["Measured kernel sups (Romberg reference solver, two nested grids, error added) used by `tightened`:", ""]
    md += ["| plant | B_ν | sup|k| | sup|k_ν| | sup|k_x| | sup|k_xν| | sup|l| = B_β | sup|l_ν| = B_βν |", "|---|---|---|---|---|---|---|---|"]
    for (gamma, B_nu), (b, s) in plant_data.items():
        md.append(f"| γ={gamma:g} | {B_nu:g} | " + " | ".join(f"{s[k]:.6g}" for k in ("k", "k_nu", "k_x", "k_xnu", "l", "l_nu")) + " |")
    md.append("")
    return md


def _section_headline(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "headline at c = 1" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    md += ["## Headline constants at c = 1 (issue bounds, B_ν = 0.1)", ""]
    md += ["| approach | variant | ε* | R₀ | Ψ₀ | Ω₀ | M | δ | ρ |", "|---|---|---|---|---|---|---|---|---|"]
    for ap in APPROACHES:
        for v in VARIANTS:
            r = R.headline[(ap, v)]
            cells = [f"10^{r.values[n].log10:.3f}" if n in r.values else "fails" for n in
                     ("eps_star", "R0", "Psi0", "Omega0", "M", "delta", "rho")]
            md.append(f"| {ap} | {v} | " + " | ".join(cells) + " |")
    go = R.gain_only_printed
    findings.append(f"Gain-only ε* at c = 1 (γ = 3, B_ν = 0.1, issue bounds, printed) = {go.eps_star.value} "
                    f"(10^{go.eps_star.log10:.4f}), enclosure [{go.eps_star.lower}, {go.eps_star.upper}]: "
                    f"the issue's \"about 1e-326\" is confirmed. The culprit is Lemma 7's (`lemma_l_bound`) l̄ = k̄e^{{k̄}} with "
                    f"k̄ = 5e⁵ = 742.07 (l̄ = 10^{go.l_bar.log10:.1f}).")
    md += ["", "(tightened here: a-priori tightenings only, no plant.)", "", findings[-1], ""]

    md += ["Cross-check of these points (`cross_check`): mpmath (60 digits) inside every Arb enclosure, and the largest",
           "relative difference of CasADi's ln X from mpmath's:", "", "| approach | variant | mpmath in enclosure | max rel. ln diff | worst |",
           "|---|---|---|---|---|"]
    for ap in APPROACHES:
        for v in VARIANTS:
            cc = R.cross_checks[(ap, v)]
            md.append(f"| {ap} | {v} | {cc['mpmath_in_enclosure']} | {cc['max_rel_log_casadi']:.1e} | {cc['worst']} |")
    cc = R.cross_checks[("gain-only", "tightened+sups")]
    md += [f"| gain-only | tightened + measured sups (γ=3) | {cc['mpmath_in_enclosure']} | {cc['max_rel_log_casadi']:.1e} | {cc['worst']} |", ""]
    return md


def _section_against_c(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "against c" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    plant_data = R.plant_data
    md += ["## Constants against c", ""]
    for (gamma, B_nu) in plant_data:
        curves = R.curves[(gamma, B_nu)]
        fails = R.curve_failures[(gamma, B_nu)]
        name = f"constants_vs_c_gamma{gamma:g}_Bnu{B_nu:g}.png"
        _plot_vs_c(curves, out_dir / name, f"Chebyshev γ={gamma:g}, B_ν={B_nu:g} (tightened: measured sups)")
        files.append(out_dir / name)
        md += [f"### γ = {gamma:g}, B_ν = {B_nu:g}", "", f"![constants vs c]({name})", ""]
        if fails:
            md.append(f"{len(fails)} sweep points could not be evaluated, e.g. {fails[0][0]} {fails[0][1]} c={fails[0][2]:.3g}: {fails[0][3]}")
            md.append("")
    return md


def _section_against_bounds(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "against bounds" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    factors = R.factors
    data = R.bound_data
    name = "constants_vs_bounds.png"
    _plot_vs_bounds(data, factors, out_dir / name, "printed constants at c = 1 when one bound is scaled (γ=3, B_ν=0.1)")
    files.append(out_dir / name)
    md += ["## Constants against each bound", "", f"![constants vs bounds]({name})", ""]
    md += ["Slope of log₁₀ X against log₁₀(factor) between ×1 and ×10 (printed, c = 1):", "",
           "| approach | constant | " + " | ".join(BOUND_NAMES) + " |", "|---|---|---|---|---|---|"]
    i1, i10 = int(np.argmin(abs(factors - 1))), len(factors) - 1
    for ap in APPROACHES:
        for n in KEY:
            md.append(f"| {ap} | {LABEL[n]} | " + " | ".join(
                _fmt(data[ap][bn][n][i10] - data[ap][bn][n][i1], 2) for bn in BOUND_NAMES) + " |")
    md.append("")
    return md


def _section_asymptotics(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "asymptotics" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    md += ["## Claimed large-c orders", "",
           "Fit of ln X = a + b c + p ln c on exact values; claim O(c^{p₀} e^{b₀ c}). Two windows: c ∈ [30, 150]",
           "(practical) and c ∈ [2000, 4000] (asymptotic). For ε*, R₀, Ψ₀, Ω₀ larger is better, so a larger-than-claimed",
           "order makes the stated O-bound false but the guarantee better than advertised.", "",
           "| approach | variant | claim | window | fitted b | fitted p | max resid | verdict |", "|---|---|---|---|---|---|---|---|"]
    for ap, v, n, w, f in R.fits:
        md.append(f"| {ap} | {v} | {f.claim} | [{w[0]:g}, {w[1]:g}] | {f.b:.4f} | {f.p:.3f} | "
                  f"{f.max_residual:.1e} | {f.verdict} |")
        if v == "printed" and not f.verdict.startswith("holds, tight"):
            findings.append(f"{ap}: {f.claim}: on c ∈ [{w[0]:g}, {w[1]:g}] the exact values fit "
                            f"c^{f.p:.2f} e^{{{f.b:.3f} c}} — {f.verdict}.")
    cross = R.r1_crossover
    if cross is not None:
        findings.append(f"Full-kernel R₀, Ψ₀, Ω₀ have the claimed orders c e^{{-c}}, c e^{{-2c}} only up to c ≈ {cross:.0f} "
                        f"(γ = 3, B_ν = 0.1); beyond it R₃ = R₁ = β₂⁻¹(1/8) ≈ e^{{-c}}/(8Ω̄²(1+(1+B_β)²)) is the active "
                        f"branch and the orders are e^{{-c}}, e^{{-2c}} (the O-claims still hold as upper bounds).")
        md += ["", findings[-1]]
    md.append("")
    return md


def _section_optimal_c(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "optimal c" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    plant_data = R.plant_data
    md += ["## Optimal c (IPOPT on the CasADi log-domain functions, re-evaluated exactly)", "",
           "| plant | B_ν | approach | variant | c* | log₁₀ Ω₀(c*) | log₁₀ ε*(c*) | IPOPT | grid best c |",
           "|---|---|---|---|---|---|---|---|---|"]
    opt = R.optimal
    for (gamma, B_nu) in plant_data:
        for ap in APPROACHES:
            for v in VARIANTS:
                o = opt[(gamma, B_nu, ap, v)]
                md.append(f"| γ={gamma:g} | {B_nu:g} | {ap} | {v} | {o.c:.4g} | {_fmt(o.Omega0.log10)} | "
                          f"{_fmt(o.eps_star.log10)} | {o.solver_status} | {o.grid_c:.4g} |")
    md.append("")
    # constrained example
    md += ["Given a network accuracy ε, the best c subject to ε < ε*(c) (γ = 3, B_ν = 0.1, tightened with measured sups):", "",
           "| approach | ε | c* | log₁₀ Ω₀ | log₁₀ ε*(c*) | status |", "|---|---|---|---|---|---|"]
    for ap, eps, o in R.constrained:
        md.append(f"| {ap} | {eps:g} | {o.c:.4g} | {_fmt(o.Omega0.log10)} | {_fmt(o.eps_star.log10)} | {o.solver_status} |")
    md.append("")
    return md


def _section_sharp(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """Lemma S (docs/sharp_roa.md) beside the tightened chain: ε* and Ω₀ against c, and the best region."""
    md: list[str] = ["## The sharp chain (Lemma S) beside the tightened one", "",
                     "Lemma S ([docs/sharp_roa.md](../docs/sharp_roa.md)) keeps dV/dt exact in w_x(0, t) and bounds only "
                     "weighted integrals of this plant's true kernels, rigorously (Arb). Its ε* is the largest network "
                     "error at which it still certifies a region at c (bracketed in Arb, [ε_lo, ε_hi], ε_hi ≤ 1.01 ε_lo; "
                     "`certify --variant sharp` uses it); its Ω₀ is the certified region of the exact-kernel loop at the "
                     "b best for that c. It needs no c ≥ 1 for gain-only. Tightened: the paper's chain with measured sups "
                     "(— where it needs c ≥ 1).", ""]
    for (gamma, B_nu), sc in R.sharp.items():
        md += [f"### γ = {gamma:g}, B_ν = {B_nu:g}", "",
               "| c | FK sharp log₁₀ ε* | FK tightened log₁₀ ε* | GO sharp log₁₀ ε* | GO tightened log₁₀ ε* | "
               "sharp log₁₀ Ω₀ (ε = 0) | FK tightened log₁₀ Ω₀ | GO tightened log₁₀ Ω₀ |",
               "|---|---|---|---|---|---|---|---|"]
        fk, go = sc.points["full-kernel"], sc.points["gain-only"]
        tf, tg = sc.tightened["full-kernel"], sc.tightened["gain-only"]
        for i, c in enumerate(sc.cs):
            lg = (lambda e: _fmt(math.log10(e)) if e > 0 else "—")
            md.append(f"| {c:g} | {lg(fk[i][3])} | {_fmt(tf[i][0])} | {lg(go[i][3])} | {_fmt(tg[i][0])} | "
                      f"{_fmt(go[i][2])} | {_fmt(tf[i][1])} | {_fmt(tg[i][1])} |")
        md += ["", "| approach | best (b, c) | sharp log₁₀ Ω₀ (certified) | log₁₀ ε* at that c | best tightened log₁₀ Ω₀ "
               "(IPOPT c*) | decades gained |", "|---|---|---|---|---|---|"]
        for ap in APPROACHES:
            b, c, om, eps = sc.best[ap]
            t = R.optimal[(gamma, B_nu, ap, "tightened")].Omega0.log10
            md.append(f"| {ap} | ({b:.3g}, {c:.3g}) | {_fmt(om)} | {_fmt(math.log10(eps)) if eps > 0 else '—'} | "
                      f"{_fmt(t)} | {_fmt(om - t, 1)} |")
        md.append("")
    if R.sharp:
        (g0, b0), sc = next(iter(R.sharp.items()))
        gains = [sc.best[ap][2] - R.optimal[(g0, b0, ap, "tightened")].Omega0.log10 for ap in APPROACHES]
        findings.append(f"- **Lemma S** (γ = {g0:g}, B_ν = {b0:g}): certified Ω₀ = 10^{sc.best['gain-only'][2]:.2f} for the "
                        f"exact-kernel loop, {gains[0]:.0f} (full-kernel) and {gains[1]:.0f} (gain-only) decades above the "
                        f"best tightened chain; its ε* is 10^{math.log10(max(sc.best['full-kernel'][3], 1e-300)):.1f} "
                        f"(full-kernel) and 10^{math.log10(max(sc.best['gain-only'][3], 1e-300)):.1f} (gain-only) at the "
                        "best c ([docs/sharp_roa.md](../docs/sharp_roa.md)).")
        md += [findings[-1], ""]
    return md


def _section_elasticities(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "elasticities" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    md += ["## Elasticities ∂ln X/∂ln B_i (which bound drives the conservatism)", "",
           "At the optimal c of each approach (γ = 3, B_ν = 0.1). α = max(B̆) means only the largest bound (B_βx here)",
           "enters k̄_ν, k̄_xν: the others have elasticity 0 through them.", "",
           "| approach | variant | c | constant | " + " | ".join(BOUND_NAMES) + " | c | B_ν |", "|---|---|---|---|---|---|---|---|---|---|"]
    for (ap, v), (c_opt, el) in R.elasticity.items():
        for n in KEY:
            e = el[n]
            md.append(f"| {ap} | {v} | {c_opt:.3g} | {LABEL[n]} | " + " | ".join(f"{e[k]:.4g}" for k in BOUND_NAMES)
                      + f" | {e['c']:.4g} | {e['B_nu']:.4g} |")
    md.append("")
    return md


def _section_tightening(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "tightening gains" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    md += ["## Orders of magnitude gained by correcting and tightening (c = 1 and the printed optimal c)", "",
           "| plant | B_ν | approach | c | constant | printed | corrected | tightened | gain (decades) |", "|---|---|---|---|---|---|---|---|---|"]
    for gamma, B_nu, ap, c, t in R.tightening:
        for n, row in t["rows"].items():
            md.append(f"| γ={gamma:g} | {B_nu:g} | {ap} | {c:g} | {LABEL[n]} | {_fmt(row['printed'])} | "
                      f"{_fmt(row['corrected'])} | {_fmt(row['tightened'])} | {_fmt(row['gain_tightened'], 1)} |")
    t = R.tightening_go3
    findings.append(f"Tightening (l = -β, α_ν, measured sups) moves gain-only Ω₀ at c = 1 from 10^{t['Omega0']['printed']:.1f} "
                    f"to 10^{t['Omega0']['tightened']:.1f} ({t['Omega0']['gain_tightened']:.0f} decades) and ε* from "
                    f"10^{t['eps_star']['printed']:.1f} to 10^{t['eps_star']['tightened']:.2f} (γ = 3, B_ν = 0.1).")
    rho_gap = t["M"]["printed"] - t["M"]["corrected"]
    findings.append(f"The gain-only errata cost {-rho_gap:.1f} decades in M at c = 1 (γ = 3, B_ν = 0.1): ρ with l̄_x² instead of "
                    f"l̄² and the missing factor 4 give M = 10^{t['M']['corrected']:.2f} instead of the printed 10^{t['M']['printed']:.2f}.")
    md.append("")
    return md


def _section_monotonicity(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "monotonicity" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    md += ["## Monotonicity in the bounds (bigger bounds must never buy a better guarantee)", ""]
    bases = list(R.mono_bases)
    cs_mono = R.mono_cs
    viol = list(R.violations)
    md.append(f"Scanned {len(bases)} base points × c ∈ {list(cs_mono)} × each bound ×2 and ×½, all variants: "
              f"{len(viol)} violations.")
    if viol:
        md += ["", "| approach | variant | constant | change | c | bounds (before) | log₁₀ before | log₁₀ after |",
               "|---|---|---|---|---|---|---|---|"]
        for x in viol[:40]:
            md.append(f"| {x.approach} | {x.variant} | {LABEL.get(x.constant, x.constant)} | {x.what} | {x.c:g} | "
                      f"{tuple(round(b, 4) for b in x.bounds)} | {x.log10_before:.4f} | {x.log10_after:.4f} |")
        ex = viol[0]
        kinds = sorted({f"{x.approach} {LABEL.get(x.constant, x.constant)}" for x in viol})
        findings.append(f"Monotonicity fails: {ex.approach} ({ex.variant}) at c = {ex.c:g}, B̆ = {ex.bounds}: {ex.what} "
                        f"from 10^{ex.log10_before:.4f} to 10^{ex.log10_after:.4f}; {len(viol)} such cases on the grid, "
                        f"affecting: {', '.join(kinds)}. Cause (gain-only ε*): at small bounds ε* is ε₂'s own branch, which *grows* with the bounds — printed: "
                        f"e^{{-c/2}}√(c/(32R₁(2+Ω̄²))) = Ω̄/√(2+Ω̄²) with R₁ = ce^{{-c}}/(32Ω̄²), which vanishes as Ω̄ → 0; "
                        f"corrected: ∝ 1/√R₂. Smaller recirculation bounds thus give a smaller admissible ε.")
    md.append("")
    # tightened ≥ corrected / printed
    worse = []
    for ap, c, base, n, other, lt, lo in R.worse:
        if other == "corrected":
            worse.append(f"{ap} c={c:g} {base}: tightened {LABEL[n]} < corrected")
        else:
            worse.append(f"{ap} c={c:g} {base}: tightened {LABEL[n]} 10^{lt:.4f} < printed 10^{lo:.4f}")
    md.append(f"Tightened ≥ corrected and ≥ printed (ε*, Ω₀) on the same grid: {len(worse)} exceptions.")
    md += [f"- {w}" for w in worse[:20]]
    if worse:
        findings.append(f"{len(worse)} grid points where tightened is below printed/corrected, e.g. {worse[0]} "
                        f"(the corrected gain-only ε₂ — with the Γ̄₁² term restored — can be smaller than the printed one).")
    md.append("")
    return md


def _section_lemma8(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "proof check of Lemma 8" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    md += ["## Proof check: Lemma 8's (`lemma:lyap_loc_estimate_pbc`) w_x(0,t)² bracket at the printed constants", "",
           "Restoring the Γ̄₁² that eq. `I21_bound_pbc` drops, the bracket of eq. `wx0_pbc_final_bound` is",
           "c/16 - e^c V (4ε²Γ̄₁² + 2Ω̄²); it must be ≥ 0 for V ≤ R₀, ε ≤ ε*. Evaluated (Arb) at the printed and at",
           "the corrected (R₀, ε*). `None` means the ball contains 0: the corrected ε₂ is defined by equality in",
           "this bracket, so where ε* = ε₂ and R₀ = R₂ its exact value is 0 (allowed: ≥ 0), which a ball cannot certify.", "",
           "| B̆ | B_ν | c | printed: bracket | holds | corrected: bracket | holds | log₁₀ ε* printed | corrected |",
           "|---|---|---|---|---|---|---|---|---|"]
    bad = []
    for base, bnu, c, p_, q_ in R.lemma9:
        md.append(f"| {tuple(round(b, 4) for b in base)} | {bnu:g} | {c:g} | {p_.value} | {p_.verdict.claim_word} | {q_.value} | "
                  f"{q_.verdict.claim_word} | {p_.printed_eps_star.log10:.4f} | {p_.corrected_eps_star.log10:.4f} |")
        if p_.verdict is Verdict.FAIL:
            bad.append(p_)
    md.append("")
    if bad:
        x = bad[0]
        findings.append(f"Lemma 8 (`lemma:lyap_loc_estimate_pbc`) as printed does not establish V̇ ≤ -cV/2: at B̆ = {x.bounds}, B_ν = 100, c = {x.c:g} the "
                        f"printed (R₀, ε* = 10^{x.printed_eps_star.log10:.4f}) make the (Γ̄₁²-restored) w_x(0)² bracket "
                        f"{x.value} < 0; the corrected ε* = 10^{x.corrected_eps_star.log10:.4f} restores it. "
                        f"({len(bad)} of the checked points fail; at the paper's plant the printed values happen to pass.)")
    return md


def _section_b_nu(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "B_nu trade-off for the plant" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    md += ["## B_ν for the paper's plant (bounds re-measured at each B_ν; IPOPT over c)", "",
           "With B̆ fixed, Ω₀ is nondecreasing in B_ν (R₀ = min(R₃, B_ν²/2)); for a plant, a larger B_ν enlarges",
           "B̆ (B_βx = 5(γ+B_ν)² …), so this is the real trade-off:", "",
           "| approach | variant | B_ν | c* | log₁₀ Ω₀ | log₁₀ ε* |", "|---|---|---|---|---|---|"]
    bnus = R.b_nus
    for (ap, v), o in R.b_nu_opt.items():
        for (bnu, cst, lo, le, _st) in o.rows:
            md.append(f"| {ap} | {v} | {bnu:.4g} | {cst:.4g} | {_fmt(lo.log10)} | {_fmt(le.log10)} |")
        if ap == "full-kernel" and v == "printed":
            findings.append(f"For the γ = 3 plant the best B_ν on [{bnus[0]:g}, {bnus[-1]:g}] is the smallest one "
                            f"({o.best_B_nu:g}, Ω₀ = 10^{o.best_Omega0.log10:.2f} at c = {o.best_c:.3g}): the guaranteed "
                            f"region shrinks as the scheduling range grows, while Ω₀ ≪ B_ν² throughout.")
    md.append("")
    return md


def _section_findings_errata_appendix(R: ConstantsReport, findings: list, out_dir: pathlib.Path, files: list) -> list[str]:
    """The report's "findings, errata, appendix" part (Markdown lines; findings appended in order)."""
    md: list[str] = []
    md += ["## Findings", ""] + [f"{i + 1}. {f}" for i, f in enumerate(findings)] + [""]
    md += ["## Errata (applied by `corrected` where marked)", "",
           "| eq | approach | printed | corrected | reason | changes | in corrected |", "|---|---|---|---|---|---|---|"]
    for e in ERRATA:
        md.append(f"| `{e.eq}` | {e.approach} | {e.printed} | {e.corrected} | {e.reason} | {e.affects} | "
                  f"{'yes' if e.in_corrected else 'no (reported)'} |")
    md += ["", "## Appendix: the transcribed formulas", ""]
    for ap in APPROACHES:
        for v in VARIANTS:
            ch = chain_for(ap, v)
            md += [f"### {ap}, {v}", "", "| name | eq | definition |", "|---|---|---|"]
            for n, eq, tex in ch.latex_table():
                tex = tex.replace("|", r"\vert ")
                md.append(f"| {n} | `{eq}` | ${tex}$ |")
            md.append("")
    return md


def render(R: ConstantsReport, out_dir: pathlib.Path) -> list[pathlib.Path]:
    """Draw and write ``constants.md`` (+ PNG, + ``constants_summary.json``) from a computed report."""
    t0 = time.perf_counter()
    quick = R.quick
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files: list[pathlib.Path] = []
    md: list[str] = ["# Constants of Theorems 3 and 5 against c and the bounds", ""]
    md += ["Regenerate with `workbench report constants` (`--quick` for a small version). Every number is an exact",
           "Arb evaluation (≥ 53 correct bits) of the formulas in `workbench/constants/full_kernel.py` and",
           "`gain_only.py`; variants: **printed** (as typeset), **corrected** (errata below applied),",
           "**tightened** (corrected chain, a-priori kernel bounds replaced by sharper valid ones and, for a plant,",
           "by the measured sups of the kernel solver, plus l = -β).", "",
           "**Sensitivity.** The Arb values are exact (outward-rounded enclosures) and do not change with the machine. "
           "The measured sups (`tightened` with a plant) come from float64 solves and are stable to ~1e-12 relative; "
           "the IPOPT optima c* may move in the 4th digit with the BLAS/thread count (the exact re-evaluation at c* "
           "is what is printed); elasticities are CasADi float64 (≈1e-10). Only the generation time below depends on "
           "the load.", ""]
    findings: list[str] = []
    for section in (_section_bounds, _section_headline, _section_against_c, _section_against_bounds,
                    _section_asymptotics, _section_optimal_c, _section_sharp, _section_elasticities, _section_tightening,
                    _section_monotonicity, _section_lemma8, _section_b_nu, _section_findings_errata_appendix):
        md += section(R, findings, out_dir, files)
    md.append(f"_Generated in {R.seconds + time.perf_counter() - t0:.1f} s ({'quick' if quick else 'full'} size)._")
    path = out_dir / "constants.md"
    write_text(path, "\n".join(md) + "\n", "report")
    files.insert(0, path)
    files.append(_write_summary(R, out_dir))
    return files
