"""The theory side of an ROA sweep: Ω₀ of Theorems 3 and 5 at their best c, summary rows."""

from __future__ import annotations

import math

from .. import plants
from .bisect import decay_constant
from .points import RoaResult


# ---------------------------------------------------------------------------
# Theory side: Ω₀ of Theorems 3 and 5 at their best c
# ---------------------------------------------------------------------------


def theory_omega0(plant: plants.Plant, B_nu_values=(0.01, 0.05, 0.1, 0.2, 0.5, 1.0), variant: str = "printed") -> dict:
    """Best theoretical log10 Ω₀ per approach over c (constants engine) and over B_ν in a list.

    Ω₀ = min(Ψ₀/δ, B_ν²) depends on B_ν through the bounds B̆ on [0,1]×[-B_ν, B_ν]
    (``workbench.bounds.estimate_bounds``); the largest over the list is reported with
    its B_ν and c.  ``variant="tightened"`` also measures the kernel sups of the plant on
    each range (``workbench.constants.measured_sups``).  A B_ν whose chain fails is
    recorded in ``errors`` and the others still count.

    Returns ``{"status", "variant", "B_nu_values", "errors", "full-kernel": best,
    "gain-only": best}`` with ``best = {"Omega0": {"value", "log10"}, "c", "B_nu",
    "solver_status"}`` (None: no feasible c at any B_ν).
    """
    from ..bounds import estimate_bounds
    from ..constants import measured_sups, optimal_c

    out: dict = {"status": "ok", "variant": variant, "B_nu_values": list(B_nu_values), "errors": []}
    sups = {B: measured_sups(plant, B) for B in B_nu_values} if variant == "tightened" else {}
    bounds = {B: estimate_bounds(plant, B).upper for B in B_nu_values}
    for approach in ("full-kernel", "gain-only"):
        best = None
        for B in B_nu_values:
            try:
                o = optimal_c(approach, bounds[B], B, variant=variant, sups=sups.get(B))
            except (ValueError, RuntimeError) as exc:  # recorded, the other B_ν values still count
                out["errors"].append(f"{approach}, B_nu={B}: {type(exc).__name__}: {exc}")
                continue
            if math.isfinite(o.Omega0.log10) and (best is None or o.Omega0.log10 > best["Omega0"]["log10"]):
                best = {"Omega0": o.Omega0.to_json(), "c": float(o.c), "B_nu": float(B),
                        "solver_status": o.solver_status}
        out[approach] = best
    return out


def theory_sharp(plant: plants.Plant, B_nu: float = 0.1) -> dict:
    """Lemma S's certified Ω₀ (docs/sharp_roa.md) for the exact kernel (the gs-exact loop, ε = 0)
    at its best (b, c), per approach, in :func:`theory_omega0`'s shape: ``{"status", "variant":
    "sharp", "B_nu_values", "errors", "full-kernel": best, "gain-only": best}`` with ``best =
    {"Omega0": {"value", "log10"}, "c", "b", "B_nu", "binding"}`` (None: no region certified).
    A plant whose kernel cells cannot be enclosed is recorded in ``errors``."""
    from ..certify.sharp import kernel_cells, sharp_region
    from ..errors import InputError

    out: dict = {"status": "ok", "variant": "sharp", "B_nu_values": [float(B_nu)], "errors": []}
    try:
        cells = kernel_cells(plant, B_nu)
    except InputError as exc:
        out["errors"].append(f"B_nu={B_nu}: {exc}")
        return out | {"full-kernel": None, "gain-only": None}
    for approach in ("full-kernel", "gain-only"):
        r = sharp_region(plant, B_nu, approach, cells=cells)
        out[approach] = ({"Omega0": r.Omega0.to_json(), "c": r.c, "b": r.b, "B_nu": float(B_nu),
                          "binding": r.binding} if r.certified else None)
    return out


def omega0_columns(theory: dict) -> dict:
    """plant spec → approach → {"c", "B_nu", "Omega0": {"value", "log10"}}: what the Ω₀ columns show (None: no value)."""
    out = {}
    for spec, th in theory.items():
        out[spec] = {}
        for approach in ("full-kernel", "gain-only"):
            best = th.get(approach) if th.get("status") == "ok" else None
            out[spec][approach] = ({"c": best["c"], "B_nu": best["B_nu"], "Omega0": best["Omega0"]}
                                   if best else None)
    return out


def omega0_columns_text(spec: str, columns: dict | None, B_list) -> str:
    """One line per plant: the c and B_ν behind its Ω₀ columns (or why there are none)."""
    if B_list is None:
        return f"Ω₀ columns for {spec}: not computed (--no-theory)"
    parts = []
    for approach, label in (("full-kernel", "FK"), ("gain-only", "GO")):
        best = (columns or {}).get(approach)
        parts.append(f"{label} ({approach}) at c = {best['c']:.6g}, B_ν = {best['B_nu']:g}" if best
                     else f"{label} ({approach}): no feasible c")
    return (f"Ω₀ columns for {spec} (Theorems 3/5, printed constants; best c, best B_ν over "
            f"{{{', '.join(f'{b:g}' for b in B_list)}}}): " + "; ".join(parts))


# ---------------------------------------------------------------------------
# Summary rows (shared by the CLI and the report)
# ---------------------------------------------------------------------------


def summary_rows(result: RoaResult, theory: dict | None = None) -> list[dict]:
    """One JSON-ready row per point: boundary, Ω(u₀) there, theory Ω₀ and the conservatism.

    ``theory`` maps plant spec → :func:`theory_omega0` output.  Per approach the row has
    ``theory[approach]`` = ``{"Omega0", "c", "B_nu", "ratio", "M"}`` (None without a theory
    value): ``Omega0`` = ``{"value", "log10"}`` at the best c and B_ν; ``ratio`` =
    Ω(u₀ at the boundary) / Ω₀ as ``{"value", "log10"}`` (its log10 is how many decades the
    theorem's guaranteed region is smaller than the observed one; null without a boundary);
    ``M`` is the empirical :func:`decay_constant` at that approach's best c, on the run at
    the boundary.  Names: docs/vocabulary.md.
    """
    from ..constants.result import Quantity

    rows = []
    for r in result.results:
        p = r.point
        row = {"plant": p.plant, "shape": p.shape, "controller": p.controller, "status": r.status,
               "error": r.error, "bracket": r.bracket, "boundary": r.boundary, "unstable_at": r.unstable_at,
               "Omega0_boundary": r.Omega0_boundary, "evaluations": len(r.evaluations),
               "horizon": p.criterion.horizon, "fraction": p.criterion.fraction, "scheme": p.settings.scheme,
               "n": p.settings.n, "dt": p.settings.dt, "rtol": p.rtol, "blowup_l2": p.criterion.blowup_l2,
               "amp_min": p.amp_min, "amp_max": p.amp_max, "nu_max_visited": r.nu_max_visited,
               "certified_B_nu": r.certified_B_nu, "left_certified_range": r.left_certified_range,
               "strict_range": p.settings.strict_range}
        b = r.band
        row.update(band_first_failure=b.first_failure if b else None, band_last_success=b.last_success if b else None,
                   band_interleaved=bool(b.interleaved) if b else False, band_resolution=b.resolution if b else None,
                   outcomes_above={o: sum(1 for e in r.evaluations if not e.stable and e.outcome == o)
                                   for o in ("blew_up", "settled_elsewhere", "not_settled", "left_range")})
        th = (theory or {}).get(p.plant)
        row["theory"] = {}
        for approach in ("full-kernel", "gain-only"):
            best = th.get(approach) if th and th.get("status") == "ok" else None
            if best is None:
                row["theory"][approach] = None
                continue
            ratio = None
            if r.Omega0_boundary and r.Omega0_boundary > 0:
                ratio = Quantity.from_log10(math.log10(r.Omega0_boundary) - float(best["Omega0"]["log10"])).to_json()
            M = None
            if r.decay_t and r.Omega0_boundary:
                M = decay_constant(r.decay_t, r.decay_omega, r.Omega0_boundary, best["c"])
            row["theory"][approach] = {"Omega0": best["Omega0"], "c": best["c"], "B_nu": best["B_nu"],
                                       "ratio": ratio, "M": M}
        rows.append(row)
    return rows


def band_text(row: dict) -> str:
    """'[first failure, last success] interleaved' or '[last success, first failure]' of a summary row."""
    ff, ls = row.get("band_first_failure"), row.get("band_last_success")
    if ff is None or ls is None:
        return "—"
    if row.get("band_interleaved"):
        return f"band [{ff:.6g}, {ls:.6g}] (interleaved)"
    return f"[{ls:.6g}, {ff:.6g}]"


def theory_log10(row: dict, approach: str, name: str) -> float | None:
    """log10 of ``row["theory"][approach][name]`` (``Omega0`` or ``ratio``) of a summary row; None where absent."""
    q = ((row.get("theory") or {}).get(approach) or {}).get(name)
    return None if q is None else float(q["log10"])


def format_table(rows: list[dict]) -> str:
    """Plain-text table of :func:`summary_rows`.  The plant, shape and controller columns are as
    wide as their longest entry (a user's formula plant is longer than a family's spec); "gap FK
    dec" is log10 Ω(u₀)* − log10 Ω₀ in decades (the theory's conservatism), per approach.  A* is
    marked † where the run at the boundary scheduled the network beyond its certified B_ν."""

    def f(v, fmt):
        return "—" if v is None else format(v, fmt)

    wp = max([22] + [len(str(r["plant"])) for r in rows])
    ws = max([10] + [len(str(r["shape"])) for r in rows])
    wc = max([9] + [len(str(r["controller"])) for r in rows])
    head = (f"{'plant':<{wp}} {'shape':<{ws}} {'controller':<{wc}} {'bracket':<16} {'A*':>9} {'Ω(u0)*':>10} "
            f"{'log10Ω0 FK':>10} {'log10Ω0 GO':>10} {'gap FK dec':>10} {'gap GO dec':>10}  band")
    lines = [head, "-" * len(head)]
    for r in rows:
        if r["status"] != "ok":
            lines.append(f"{r['plant']:<{wp}} {r['shape']:<{ws}} {r['controller']:<{wc}} FAILED: {r['error']}")
            continue
        amp = f(r['boundary'], '.5g') + ("†" if r.get("left_certified_range") else "")
        lines.append(
            f"{r['plant']:<{wp}} {r['shape']:<{ws}} {r['controller']:<{wc}} {r['bracket']:<16} {amp:>9} "
            f"{f(r['Omega0_boundary'], '.4g'):>10} {f(theory_log10(r, 'full-kernel', 'Omega0'), '.2f'):>10} "
            f"{f(theory_log10(r, 'gain-only', 'Omega0'), '.2f'):>10} {f(theory_log10(r, 'full-kernel', 'ratio'), '.1f'):>10} "
            f"{f(theory_log10(r, 'gain-only', 'ratio'), '.1f'):>10}  {band_text(r)}")
    lines += range_footnotes(rows)
    return "\n".join(lines)


def range_footnotes(rows: list[dict]) -> list[str]:
    """The † note of :func:`format_table` (and the reports): where a boundary run left the range."""
    out = []
    for r in rows:
        if r.get("left_certified_range"):
            out.append(f"† {r['plant']} {r['shape']}: at A* the loop scheduled the network at |ν| up to "
                       f"{r['nu_max_visited']:.4g}, beyond its certified B_ν = {r['certified_B_nu']:g} "
                       "(roa --strict-range finds where the certified loop holds)")
    return out
