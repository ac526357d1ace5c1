"""``workbench bench sharp``: the certified sharp Ω₀ (Lemma S, docs/sharp_roa.md) per γ, against
the printed / tightened Ω₀ and the simulated boundary, with its wall time and a break-it run.

Columns: γ; approach; ε (0: the exact-kernel loop; the shipped γ = 3 network's certified sum);
certified Ω₀ (log₁₀); the simulated gs-exact boundary Ω(u₀)* of constant u₀ from
``reports/roa_data.json`` (the roa report's simulator runs; "—" when the report is absent); the
gap in decades; the break-it check (max V(t)/r over runs started on V = r: ≤ 1 holds); seconds.
Targets (issue 39): γ = 3 ≥ 10⁻⁴, γ = 5, 8 ≥ 10⁻⁶ and below the simulated boundary, the γ = 3
network ≥ 10⁻⁵, ≤ 2 min per γ on 2 cores.
"""

from __future__ import annotations

import json
import math
import pathlib
import time

ROA_DATA = pathlib.Path("reports/roa_data.json")
NETWORK_CERT = pathlib.Path("models/chebyshev_g3_fullkernel/certificate_printed.json")


def simulated_boundaries() -> dict:
    """{plant spec: Ω(u₀)*} of the gs-exact, constant-u₀, accurate-scheme rows of the roa report."""
    if not ROA_DATA.exists():
        return {}
    rows = json.loads(ROA_DATA.read_text()).get("rows", [])
    return {r["plant"]: r["Omega0_boundary"] for r in rows
            if r.get("controller") == "gs-exact" and r.get("shape") == "const" and r.get("scheme") == "accurate"
            and r.get("Omega0_boundary")}


def _cases(quick: bool) -> list:
    gammas = (3.0,) if quick else (3.0, 5.0, 8.0)
    out = [(g, "gain-only", 0.0) for g in gammas] + [(g, "full-kernel", 0.0) for g in gammas]
    if NETWORK_CERT.exists():
        from ..certify.check import read_certificate

        sums = read_certificate(str(NETWORK_CERT))["sums"]
        out += [(3.0, a, float(sums[a]["upper"])) for a in ("full-kernel", "gain-only") if a in sums]
    return out


def rows(quick: bool) -> list[dict]:
    from .. import plants
    from ..certify.sharp import kernel_cells, sharp_region

    sims = simulated_boundaries()
    cache: dict = {}
    out = []
    for gamma, approach, eps in _cases(quick):
        t0 = time.perf_counter()
        plant = plants.chebyshev(gamma)
        if gamma not in cache:
            cache[gamma] = kernel_cells(plant, 0.1)
        region = sharp_region(plant, 0.1, approach, eps, cells=cache[gamma])
        seconds = time.perf_counter() - t0
        from proofs_numeric.sharp_roa import boundary_runs

        brk = boundary_runs(plant, region, count=2 if quick else 3, T=4.0) if region.certified and eps == 0 else None
        sim = sims.get(plants.to_spec(plant))
        out.append({"gamma": gamma, "approach": approach, "eps": eps, "Omega0_log10": region.Omega0.log10,
                    "b": region.b, "c": region.c, "binding": region.binding, "simulated": sim,
                    "gap": (math.log10(sim) - region.Omega0.log10) if sim else None,
                    "break_it": None if brk is None else brk["V_over_r"], "seconds": seconds})
    return out


def run(quick: bool) -> str:

    lines = ["| γ | approach | ε | certified Ω₀ (log₁₀) | b, c | binds | simulated Ω(u₀)* | gap (decades) | "
             "break-it max V/r | seconds |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows(quick):
        sim = "—" if r["simulated"] is None else f"{r['simulated']:.3g}"
        gap = "—" if r["gap"] is None else f"{r['gap']:.2f}"
        brk = "—" if r["break_it"] is None else f"{r['break_it']:.6f}"
        lines.append(f"| {r['gamma']:g} | {r['approach']} | {r['eps']:.3g} | {r['Omega0_log10']:.3f} | "
                     f"{r['b']:.3g}, {r['c']:.3g} | {r['binding']} | {sim} | {gap} | {brk} | {r['seconds']:.1f} |")
    return "\n".join(lines)
