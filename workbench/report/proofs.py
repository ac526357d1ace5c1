"""Report `proofs`: the claim checks of ``proofs_numeric`` → ``reports/proofs_numeric.md`` (+ PNG).

One row per claim (label, lemma by number and label, objects, verdict, tightness, where
the worst case sits, samples), a figure of Lemma 1's bounds against the measured sup along
x on the paper's plant, the disputed gain-only ρ erratum with its numbers, and the
lemma/theorem numbering used everywhere.

Verdict words: a claim is reported as ``holds`` (``Verdict.PASS``, what certify prints as
PASS), ``undecided`` (``UNDECIDED``), and for ``FAIL`` as ``violated`` (a conclusion, inside
the hypotheses), ``step fails`` (a proof step, inside the hypotheses) or ``fails outside
hypotheses`` (a finding); the one table of this mapping is docs/vocabulary.md ("Verdicts"),
the rules are in ``proofs_numeric``'s docstring.
"""

from __future__ import annotations

from ..atomic_write import save_figure, write_text
from .markdown import cell

import json
import math
import pathlib

MD_NAME = "proofs_numeric.md"


def _fmt(v) -> str:
    if isinstance(v, dict) and set(v) == {"value", "log10"}:  # a quantity (docs/vocabulary.md): 10^log10
        return f"10^{float(v['log10']):.4g}"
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
    save_figure(fig, path, "report", dpi=110)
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
        "What was evaluated: the *printed* ρ = 6 + 8l̄² and the *re-derived* 3 + 3l̄², on states of the paper's plant "
        "with \\|u(0)\\| ≤ B_ν = 0.1 (inside the lemma's hypothesis). Verdict: the constant stands, but the printed proof "
        "does not show it. The paper's proof says \"adapt the proof of Lemma 6\", whose route goes through l̄_x "
        "(Lemma 6's ρ = 7 + 4l̄² + 4l̄_x²); Lemma 10 defines l̄_x and never uses it, and the printed 6 + 4l̄² + 4l̄² does not "
        "follow from that route. The derivation below does give it.",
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


def _lemma8_lines(claims) -> list[str]:
    """Lemma 8's w_x(0)² bracket: printed vs re-derived, at the worst point, with the repaired ε*."""
    rows = [c for c in claims if c.id.startswith("eq:wx0_pbc_final_bound:gain-only:printed:derived@")]
    if not rows:
        return []
    L = ["## Lemma 8 (`lemma:lyap_loc_estimate_pbc`): the w_x(0)² bracket", "",
         "What was evaluated: the bracket of eq:wx0_pbc_final_bound *as printed*, c/16 − 2e^c ε² V(2 + Ω̄²), and the "
         "bracket *re-derived* from the paper's own bound on |w_x(1)|, c/16 − e^c V(4ε²Γ̄₁² + 2Ω̄²) (two corrections: "
         "the Γ̄₁² dropped in eq:I21_bound_pbc, and the ε² misplaced onto the Ω̄² term in eq:V2_dot_pbc_bound), both at "
         "the *printed* constants R₀, ε*, at V = R₀ and ε → ε* (the worst corner; both brackets decrease in V and ε). "
         "Every point satisfies the lemma's hypotheses (c = 1 ≥ 1, V ≤ R₀, ε < ε*). A bracket is a step of the proof: a "
         "negative one means the printed choice of ε₂ does not make the proof go through there, not that the lemma's "
         "conclusion V(t) ≤ V(0)e^{−ct/2} fails — it is a gap, not a counterexample. The repaired ε* is the largest ε for "
         "which the re-derived bracket holds at V = R₀ (then for all V ≤ R₀), min(ε*, √[(c/16 − 2e^cΩ̄²R₀)/(4e^cΓ̄₁²R₀)]), "
         "computed in Arb (the constants leave double range on the paper's plant).", "",
         "| point | printed bracket | re-derived | Γ̄₁² correction only | ε² placement only | holds for ε/ε* ≤ | "
         "holds for V/R₀ ≤ (ε → ε*) | repaired ε* | log₁₀ ε* printed |",
         "|---|---|---|---|---|---|---|---|---|"]
    for c in rows:
        w = c.worst_at
        L.append(f"| {cell(w['plant'])}, c = {w['c']:g} | {w['slack_printed']} | {w['slack_rederived']} | "
                 f"{w['slack_Gamma1_only']} | {w['slack_eps2_placement_only']} | {_fmt(w['eps_w_over_eps_star'])} | "
                 f"{_fmt(w['V_max_over_R0'])} | {w['repaired_eps_star']}"
                 f"{'' if w['repair_needed'] else ' (= ε*, no repair needed)'} | {float(w['eps_star']['log10']):.4f} |")
    L += ["", "(Each row is the worst object of its group: the paper's plant, and the worst of the other plants and "
          "abstract bound vectors. Slacks at V = R₀, ε = ε*; ≥ 0 is what the proof needs.)"]
    return L


def _decay_lines(findings) -> list[str]:
    rows = [c for c in findings if c.id.endswith(":outside-Omega0")]
    if not rows:
        return []
    L = ["## The decay bound far outside Ω₀ (Theorems 3 and 5)", "",
         "What was evaluated: the *printed* conclusion Ω(u(t)) ≤ MΩ(u₀)e^{−ct/2} on [0, T], printed M, on closed-loop "
         "runs of the paper's plant started at Ω(u₀) > Ω₀ — **outside the hypotheses** (Ω(u₀) ≤ Ω₀, which also keeps "
         "\\|u(0,t)\\| ≤ B_ν; at the threshold of the first shape max_t \\|u(0,t)\\| = "
         + ", ".join(f"{c.worst_at['u0_at_threshold_over_B_nu']:.1f}" for c in rows if c.worst_at.get("u0_at_threshold_over_B_nu"))
         + " B_ν). Nothing here can contradict the theorems. Per initial shape, the largest Ω(u₀) that still converges "
         "by T was bisected:", "",
         "| theorem | shapes | log₁₀ Ω(u₀)* per shape | decades above Ω₀ (min – max, spread) | max log₁₀ M' of a "
         "converging run | log₁₀ M |", "|---|---|---|---|---|---|"]
    for c in rows:
        w = c.worst_at
        L.append(f"| {cell(c.lemma)} | {w['shapes']} | {', '.join(str(v) for v in w['log10_Omega_u0_threshold_per_shape'])} "
                 f"| {w['decades_above_Omega0_min']:.2f} – {w['decades_above_Omega0_max']:.2f} "
                 f"({w['decades_spread']:.2f}) | {w['max_log10_effective_M_converging']:.2f} | {float(w['M']['log10']):.2f} |")
    L += ["", "M' = max_t Ω(u(t))e^{ct/2}/Ω(u₀). Every converging run has M' many decades below M, so the comparison "
          "with M is vacuous: \"holds\" means only \"converged by T\"; a run that does not converge breaks the bound "
          "at some finite time beyond T. The two theorems' figures come from the same trajectories (the full-kernel "
          "controller differs from gs-exact by (ε*/2)k̃) and differ only through Ω₀: they measure how conservative "
          "Ω₀ is, not how robust the controller is."]
    return L


def _clip(text: str, limit: int) -> str:
    """``text`` cut at a word boundary to at most ``limit`` characters, with "…" when cut."""
    text = " ".join(str(text).split())
    if len(text) <= limit:
        return text
    return text[: limit - 1].rsplit(" ", 1)[0].rstrip(",;:") + " …"


def write(out_dir: pathlib.Path, quick: bool) -> list[pathlib.Path]:
    from proofs_numeric import LEMMAS, THEOREMS, WORDS, overall_word, run_all

    everything = run_all(quick)
    claims = [c for c in everything if not c.finding]
    findings = [c for c in everything if c.finding]
    word = overall_word(claims)
    counts = {w: sum(c.word == w for c in claims) for w in WORDS}
    nstep = counts["step fails"]
    count_text = (f"{counts['holds']} hold, {counts['violated']} violated, {nstep} proof step{'' if nstep == 1 else 's'} "
                  f"fail{'s' if nstep == 1 else ''}, {counts['undecided']} undecided")
    L = [
        "# Numerical checks of the paper's lemmas and theorems",
        "",
        "Regenerate: `workbench report proofs` or `python -m proofs_numeric [--quick] [--json]`"
        + (" (this file: `--quick`)." if quick else "."),
        "",
        "Every claim says what was evaluated (*evaluated*: the paper's expression at its printed constants — "
        "**printed**; the project's corrected constants — **corrected**; an expression re-derived from the paper's "
        "own intermediate bounds — **re-derived**; or a step of the project's own Lemma S, docs/sharp_roa.md — "
        "**new lemma**), whether it is a stated *conclusion* of the lemma/theorem or a "
        "*proof step* (a bracket, an intermediate bound), at which point (*worst at*), on how many *cases* (plants, "
        "bound vectors, initial states), and whether those satisfy the hypotheses (*inside hyp.*, with the "
        "hypotheses in the details below).",
        "",
        "Verdicts: **holds** (with every numerical error added the inequality is strict at every sample), "
        "**undecided** (the error bars straddle the bound — e.g. a bound attained exactly, where no numerical check "
        "can separate ≤ from >), and for a failure (with the error subtracted): **violated** only when a *conclusion* "
        "fails at a point inside its hypotheses — a counterexample, in *worst at*; **step fails** when a *proof step* "
        "fails inside the hypotheses — the printed proof does not establish the conclusion there, which is not a "
        "counterexample to it; **fails outside hypotheses** otherwise (a finding; not in the overall verdict). "
        "*Attained* is only a tightness remark on a holds. Tightness = max measured/bound over the samples.",
        "",
        f"Overall (claims inside their hypotheses): **{word}** — {count_text}, {len(claims)} claims; "
        f"{len(findings)} findings outside the hypotheses.",
        "",
        "| id | lemma | evaluated | role | objects | cases | inside hyp. | claim | verdict | tightness | worst at | samples |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        w = ", ".join(f"{k}={_fmt(v)}" for k, v in c.worst_at.items() if k != "log10_tightness")
        L.append(f"| `{cell(c.id or c.label)}` | {cell(c.lemma)} | {c.evaluated} | {c.role} | {cell(c.plants)} | "
                 f"{c.cases} | {'yes' if c.inside_hypotheses else 'no'} | {cell(c.statement)} | "
                 f"{c.word} | {cell(_tightness(c))} | {cell(w)} | {c.samples} |")
    if findings:
        L += ["", "## Findings outside the hypotheses (not claims of the paper; not in the overall verdict)", "",
              "| id | lemma / theorem | evaluated | objects | cases | question | answer | hypotheses | worst at |",
              "|---|---|---|---|---|---|---|---|---|"]
        for c in findings:
            w = ", ".join(f"{k}={_fmt(v)}" for k, v in c.worst_at.items())
            L.append(f"| `{cell(c.id)}` | {cell(c.lemma)} | {c.evaluated} | {cell(c.plants)} | {c.cases} | "
                     f"{cell(c.statement)} | {c.word} | {cell(c.hypotheses)} | {cell(w)} |")
    L += [""] + _lemma8_lines(claims)
    L += [""] + _decay_lines(findings)
    L += ["", "Details per claim (hypotheses, then method):", ""]
    for c in everything:
        L.append(f"- `{cell(c.id or c.label)}`: hypotheses: {c.hypotheses}." + (f" {c.detail}" if c.detail else ""))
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
    write_text(md, "\n".join(L) + "\n", "report")
    summary = pathlib.Path(out_dir) / "proofs_summary.json"
    head = [["lemma and theorem checks", count_text,
             f"{len(claims)} claims inside their hypotheses on real objects, {len(findings)} findings outside "
             f"([proofs_numeric]({MD_NAME}))"]]
    for c in claims:
        if c.word in ("violated", "step fails"):
            w = c.worst_at
            extra = ""
            if w.get("repaired_eps_star"):
                extra = (f"; printed bracket {w['slack_printed']}; holds for ε ≤ {w['eps_w_over_eps_star']:.3g} ε*; "
                         f"repaired ε* = {w['repaired_eps_star']}")
            head.append([f"{c.word}: {c.lemma} ({c.evaluated} {c.role}, inside hypotheses)", _clip(c.statement, 160),
                         f"at {w.get('plant', '?')}: slack {w.get('slack', w.get('measured'))}{extra}"[:240]])
    for c in findings:
        if c.id.endswith(":outside-Omega0"):
            w = c.worst_at
            head.append([f"finding outside hypotheses: {c.lemma}", f"{w['decades_above_Omega0_min']:.1f}–"
                         f"{w['decades_above_Omega0_max']:.1f} decades above Ω₀ over {w['shapes']} shapes",
                         f"converged by T = {w['T']:g}; max log₁₀ M' of a converging run {w['max_log10_effective_M_converging']:.2f}"
                         f" vs log₁₀ M = {float(w['M']['log10']):.1f}: the comparison with M is vacuous"])
    write_text(summary, json.dumps({"version": 1, "headline": head}, indent=1, default=str) + "\n", "report")
    return [md, summary] + ([fig] if fig is not None else [])
