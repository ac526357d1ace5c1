"""Report `proofs`: the claim checks of ``proofs_numeric`` → ``reports/proofs_numeric.md`` (+ PNG).

One row per claim (label, lemma by number and label, objects, verdict, tightness, where
the worst case sits, samples), a figure of Lemma 1's bounds against the measured sup along
x on the paper's plant, the disputed gain-only ρ erratum with its numbers, and the
lemma/theorem numbering used everywhere.
"""

from __future__ import annotations

from .markdown import cell

import json
import math
import pathlib

MD_NAME = "proofs_numeric.md"


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _tightness(c) -> str:
    if c.tightness == 0.0 and "log10_tightness" in c.worst_at:
        t = f"10^{c.worst_at['log10_tightness']:.1f}"
    elif math.isfinite(c.tightness):
        t = f"{c.tightness:.4g}"
    else:
        t = str(c.tightness)
    return t + (" (attained)" if c.attained else "")


def _figure(claims, out_dir: pathlib.Path) -> pathlib.Path | None:
    data = {c.label: c.data for c in claims if c.data and c.lemma.startswith("Lemma 1 ")}
    if not data:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(data), figsize=(3.6 * len(data), 3.4))
    axes = [axes] if len(data) == 1 else list(axes)
    for ax, (label, d) in zip(axes, data.items()):
        ax.semilogy(d["x"], d["bound"], "k--", label="bound")
        ax.semilogy(d["x"], d["measured"], "C0-", label="max over ν of measured")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("x")
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7)
    fig.suptitle("Lemma 1 (lemma_k_knu) on the paper's plant (Chebyshev γ = 3, B_ν = 0.1)", fontsize=10)
    fig.tight_layout()
    path = pathlib.Path(out_dir) / "proofs_numeric_lemma1.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _erratum_lines() -> list[str]:
    from workbench.constants import constants

    from proofs_numeric._common import bounds_of, cases

    case = cases(True)[0]
    b = bounds_of(case, True).upper
    rows = []
    for v in ("printed", "corrected", "tightened"):
        r = constants("gain-only", 1, b, case.B_nu, v)
        rows.append(f"| {v} | {r['rho'].log10:.3f} | {r['M'].log10:.3f} |")
    return [
        "## The disputed gain-only ρ (Lemma 10, `lemma:equiv_norm_target_base_pbc`)",
        "",
        "Differentiating u = w + ∫₀ˣ l(s) w(x−s) ds gives u_x = w_x + l(x) w(0) + ∫₀ˣ l(x−y) w_x(y) dy. The gain-only "
        "Ψ(w) = w(0)² + ‖w‖² + ‖w_x‖² contains w(0)², so with \\|l\\| ≤ l̄, Cauchy–Schwarz and (a+b+c)² ≤ 3(a²+b²+c²): "
        "‖u‖² ≤ 2(1+l̄²)‖w‖², ‖u_x‖² ≤ 3‖w_x‖² + 3l̄²w(0)² + 3l̄²‖w_x‖², u(0) = w(0), hence **Ω(u) ≤ (3 + 3l̄²) Ψ(w)**. "
        "The printed ρ = 6 + 4l̄² + 4l̄² = 6 + 8l̄² is therefore valid as printed; no l̄_x is needed. The former `corrected` "
        "ρ = 6 + 4l̄² + 4l̄_x² (the route through l_x of Lemma 6's proof) is valid but looser. The `corrected` chain now keeps "
        "the printed ρ (the M = 4ρδce^c erratum stays). On states (table above, `eq:omega_norm_bound_pbc` rows), the sup of "
        "Ω(u)/Ψ(w) on the paper's plant is about 12.75, below 3 + 3B_β² = 78 and 6 + 8B_β² = 206 with the exact "
        "l̄ = sup\\|l\\| = B_β (l = −β).",
        "",
        f"log₁₀ of the gain-only ρ and M at c = 1 on the paper's plant (B̆ = {', '.join(f'{x:.6g}' for x in b)}, B_ν = 0.1), "
        "after the fix (before it, `corrected` had log₁₀ρ = 660.101 and log₁₀M = 670.931, `tightened` 3.970 and 14.800):",
        "",
        "| variant | log₁₀ ρ | log₁₀ M |",
        "|---|---|---|",
        *rows,
    ]


def write(out_dir: pathlib.Path, quick: bool) -> list[pathlib.Path]:
    from proofs_numeric import LEMMAS, THEOREMS, overall, run_all

    everything = run_all(quick)
    claims = [c for c in everything if not c.finding]
    findings = [c for c in everything if c.finding]
    verdict = overall(claims)
    counts = {w: sum(c.word == w for c in claims) for w in ("holds", "violated", "undecided")}
    L = [
        "# Numerical checks of the paper's lemmas and theorems",
        "",
        "Regenerate: `workbench report proofs` or `python -m proofs_numeric [--quick] [--json]`"
        + (" (this file: `--quick`)." if quick else "."),
        "",
        "Verdicts are three-valued: **holds** (with every numerical error added the inequality is strict at every "
        "sample), **violated** (fails with the error subtracted; the counterexample is in *worst at*), **undecided** "
        "(the error bars straddle the bound — e.g. a bound attained exactly, where no numerical check can separate "
        "≤ from >). *Attained* is only a tightness remark on a holds. Tightness = max measured/bound over the samples.",
        "",
        f"Overall: **{verdict.claim_word}** — {counts['holds']} hold, {counts['violated']} violated, "
        f"{counts['undecided']} undecided, {len(claims)} claims.",
        "",
        "| id | lemma | objects | claim | verdict | tightness | worst at | samples |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        w = ", ".join(f"{k}={_fmt(v)}" for k, v in c.worst_at.items() if k != "log10_tightness")
        L.append(f"| `{cell(c.id or c.label)}` | {cell(c.lemma)} | {cell(c.plants)} | {cell(c.statement)} | "
                 f"{c.word} | {cell(_tightness(c))} | {cell(w)} | {c.samples} |")
    if findings:
        L += ["", "## Findings outside the hypotheses (not claims of the paper; not in the overall verdict)", "",
              "| id | theorem | objects | question | answer | worst at |", "|---|---|---|---|---|---|"]
        for c in findings:
            w = ", ".join(f"{k}={_fmt(v)}" for k, v in c.worst_at.items())
            L.append(f"| `{cell(c.id)}` | {cell(c.lemma)} | {cell(c.plants)} | {cell(c.statement)} | "
                     f"{'holds everywhere tried' if c.word == 'holds' else 'fails somewhere tried'} | {cell(w)} |")
    L += ["", "Details per claim:", ""]
    for c in everything:
        if c.detail:
            L.append(f"- `{cell(c.id or c.label)}`: {c.detail}")
    fig = _figure(claims, out_dir)
    if fig is not None:
        L += ["", f"![Lemma 1 bounds against the measured kernel]({fig.name})", ""]
    L += [""] + _erratum_lines()
    L += ["", "## Numbering", "",
          "The LaTeX numbers lemmas and theorems with separate counters; every claim cites both number and label:", "",
          "| number | label |", "|---|---|"]
    L += [f"| Lemma {n} | `{lab}` |" for lab, n in LEMMAS.items()]
    L += [f"| Theorem {n} | `{lab}` |" for lab, n in THEOREMS.items()]
    md = pathlib.Path(out_dir) / MD_NAME
    md.write_text("\n".join(L) + "\n")
    summary = pathlib.Path(out_dir) / "proofs_summary.json"
    head = [["lemma and theorem checks", f"{counts['holds']} hold, {counts['violated']} violated, "
             f"{counts['undecided']} undecided", f"{len(claims)} claims on real objects ([proofs_numeric]({MD_NAME}))"]]
    head += [[f"violated: {c.lemma}", c.statement[:80], f"worst at {c.worst_at}"[:160]] for c in claims if c.word == "violated"]
    summary.write_text(json.dumps({"headline": head}, indent=1, default=str) + "\n")
    return [md, summary] + ([fig] if fig is not None else [])
