"""``workbench bench sharp``: the certified sharp Ω₀ (Lemma S, docs/sharp_roa.md) per γ against
the simulated boundary, with its wall time and a break-it run (:mod:`workbench.studies.sharp`).

Columns: γ; approach; ε (0: the exact-kernel loop; the shipped γ = 3 network's certified sum);
certified Ω₀ (log₁₀); (b, c); which constraint binds; the simulated gs-exact boundary Ω(u₀)* of
constant u₀ from ``reports/roa_data.json`` ("—" when the report is absent); the gap in decades;
the break-it check (max V(t)/r over runs started on V = r); seconds (the first row of each γ
includes its kernel cells).  Targets (issue 39): γ = 3 ≥ 10⁻⁴, γ = 5, 8 ≥ 10⁻⁶ and below the
simulated boundary, the γ = 3 network ≥ 10⁻⁵, ≤ 2 min per γ on 2 cores.
"""

from __future__ import annotations


def run(quick: bool) -> str:
    from ..studies.sharp import compute

    lines = ["| γ | approach | ε | certified Ω₀ (log₁₀) | b, c | binds | simulated Ω(u₀)* | gap (decades) | "
             "break-it max V/r | seconds |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in compute(quick):
        sim = "—" if r.simulated is None else f"{r.simulated:.3g}"
        gap = "—" if r.gap is None else f"{r.gap:.2f}"
        brk = "—" if r.break_V_over_r is None else f"{r.break_V_over_r:.6f}"
        lines.append(f"| {r.gamma:g} | {r.approach} | {r.eps:.3g} | {r.Omega0.log10:.3f} | {r.b:.3g}, {r.c:.3g} | "
                     f"{r.binding} | {sim} | {gap} | {brk} | {r.seconds:.1f} |")
    return "\n".join(lines)
