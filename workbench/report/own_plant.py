"""The constants and ROA reports for a plant of the user's own (``workbench report constants --beta EXPR``).

The paper's reports (:mod:`workbench.report.constants`, :mod:`workbench.report.roa`) are built
around the Chebyshev family's γ.  With plant flags (``--plant``/``--beta`` and the family
parameters), ``report constants`` and ``report roa`` write these pages instead, for that one
plant: ``constants_plant_<slug>.md`` (+ a figure of the constants against c) and
``roa_plant_<slug>.md``.  ``<slug>`` is made from the plant's spec, so two plants do not
overwrite each other's pages.
"""

from __future__ import annotations

import hashlib
import json
import math
import pathlib
import re
import sys
import time

import numpy as np

from ..atomic_write import write_text
from .. import plants
from .markdown import constant_text

APPROACHES = ("full-kernel", "gain-only")
VARIANTS = ("printed", "corrected", "tightened")
MAIN = ("eps_star", "R0", "Psi0", "Omega0", "M", "delta", "rho")
LABELS = {"eps_star": "ε*", "R0": "R₀", "Psi0": "Ψ₀", "Omega0": "Ω₀", "M": "M", "delta": "δ", "rho": "ρ"}


def slug(plant: plants.Plant) -> str:
    """A file-name-safe, collision-resistant name for the plant (its spec, cleaned, + 8 hex of its sha256)."""
    spec = plants.to_spec(plant)
    clean = re.sub(r"[^A-Za-z0-9.]+", "_", spec).strip("_")[:40]
    return f"{clean}_{hashlib.sha256(spec.encode()).hexdigest()[:8]}"


def _beta_text(plant: plants.Plant) -> str:
    params = dict(plant.params)
    if plant.name == "expression":
        return str(params.get("beta"))
    return f"{plant.name} family, " + ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}"
                                                for k, v in params.items())


def _f(x, fmt=".3f") -> str:
    return "—" if x is None or not np.isfinite(x) else format(float(x), fmt)


def write_constants(out_dir: pathlib.Path, quick: bool, plant: plants.Plant, B_nu: float = 0.1) -> list[pathlib.Path]:
    """``constants_plant_<slug>.md`` + ``.png`` + ``.json``: B̆, measured sups, the constants per c and
    the optimal c, per approach and variant, for ``plant`` on [0,1] × [−B_ν, B_ν]."""
    from ..bounds import estimate_bounds
    from ..constants import constants, measured_sups, optimal_c
    from ..studies.constants import log10_sweep
    from .constants import _plot_vs_c

    t0 = time.perf_counter()
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    spec, name = plants.to_spec(plant), slug(plant)
    print(f"[report] constants for {spec}, B_ν = {B_nu:g}: bounds and measured sups", file=sys.stderr, flush=True)
    b = estimate_bounds(plant, B_nu)
    bounds = b.upper  # a BetaBounds (floats)
    sups = measured_sups(plant, B_nu, n=64 if quick else 128, m=21 if quick else 41)
    n_c = 12 if quick else 48
    curves, failures = {}, []
    for ap in APPROACHES:
        cs = np.linspace(1.0 if ap == "gain-only" else 0.05, 10.0, n_c)
        for v in VARIANTS:
            ys = log10_sweep(ap, v, cs, bounds, B_nu, sups if v == "tightened" else None)
            failures += [(ap, v, c, m) for c, m in ys["failures"]]
            curves[(ap, v)] = (cs, ys)
    opt = {(ap, v): optimal_c(ap, bounds, B_nu, v, sups if v == "tightened" else None)
           for ap in APPROACHES for v in VARIANTS}
    table_cs = (1.0, 2.0, 5.0) if quick else (1.0, 1.5, 2.0, 3.0, 5.0, 8.0)

    md = [f"# Constants of Theorems 3 and 5 for the plant `{spec}`", "",
          f"β(x, ν) = `{_beta_text(plant)}` on D = [0, 1] × [−B_ν, B_ν], B_ν = {B_nu:g}"
          f"{' (QUICK sizes)' if quick else ''}. Written by `workbench report constants` with plant flags; "
          "regenerate with the same flags.", "",
          "## The bound vector B̆ and the measured kernel sups", "",
          "| B_β | B_βν | B_βx | B_βxν |", "|---|---|---|---|",
          "| " + " | ".join(f"{x:.6g}" for x in bounds) + " |", "",
          "Measured sups (float64 solves with a first-order grid margin; used by the `tightened` variant):", "",
          "| " + " | ".join(sups) + " |", "|" + "---|" * len(sups),
          "| " + " | ".join(f"{float(v):.6g}" for v in sups.values()) + " |", "",
          "## Optimal c (IPOPT over c)", "",
          "| approach | variant | c* | log₁₀ Ω₀(c*) | log₁₀ ε*(c*) | status |", "|---|---|---|---|---|---|"]
    for (ap, v), o in opt.items():
        md.append(f"| {ap} | {v} | {_f(o.c, '.4g')} | {_f(o.Omega0.log10)} | {_f(o.eps_star.log10)} | {o.solver_status} |")
    md += ["", "## The constants at a few c", "",
           "Numbers where they are doubles, `10^x` where they leave double range.", "",
           "| approach | variant | c | " + " | ".join(LABELS[n] for n in MAIN) + " | status |",
           "|---|---|---|" + "---|" * (len(MAIN) + 1)]
    for ap in APPROACHES:
        for v in VARIANTS:
            for c in table_cs:
                r = constants(ap, c, bounds, B_nu, v, sups if v == "tightened" else None)
                status = "ok" if r.failure is None else f"{r.failure.status}: {r.failure.message()}"
                md.append(f"| {ap} | {v} | {c:g} | " + " | ".join(constant_text(r.values.get(n)) for n in MAIN) + f" | {status} |")
    fig = out_dir / f"constants_plant_{name}.png"
    _plot_vs_c(curves, fig, f"{spec}, B_ν = {B_nu:g} (tightened: measured sups)")
    md += ["", "## Against c", "", f"![constants vs c]({fig.name})", ""]
    if failures:
        md += [f"{len(failures)} (approach, variant, c) points stop at a failing step, e.g. "
               f"{failures[0][0]} {failures[0][1]} at c = {failures[0][2]:.3g}: {failures[0][3]}", ""]
    md += [f"Computed in {time.perf_counter() - t0:.1f} s.", ""]
    page = out_dir / f"constants_plant_{name}.md"
    write_text(page, "\n".join(md), "report")
    from .constants import PLANT_SUMMARY_VERSION

    optimal: dict = {}
    for (ap, v), o in opt.items():  # nested per approach, then variant (docs/vocabulary.md: no "/" in keys)
        optimal.setdefault(ap, {})[v] = {"c": _num(o.c), "Omega0": o.Omega0.to_json(), "eps_star": o.eps_star.to_json()}
    summary = {"version": PLANT_SUMMARY_VERSION, "plant": spec, "B_nu": B_nu, "quick": bool(quick),
               "beta_bounds": bounds.to_json(), "optimal": optimal}
    js = out_dir / f"constants_plant_{name}.json"
    write_text(js, json.dumps(summary, indent=1, allow_nan=False) + "\n", "report")
    return [page, fig, js]


def _num(x):
    return float(x) if x is not None and np.isfinite(x) else None


def write_roa(out_dir: pathlib.Path, quick: bool, plant: plants.Plant, B_nu: float = 0.1) -> list[pathlib.Path]:
    """``roa_plant_<slug>.md`` + ``.json``: the empirical boundary per shape × controller for ``plant``,
    beside the theorems' Ω₀ (best c, best B_ν over a list containing ``B_nu``)."""
    from .. import roa

    t0 = time.perf_counter()
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    spec, name = plants.to_spec(plant), slug(plant)
    shapes = ("const",) if quick else ("const", "sin:1", "random:0")
    controllers = ("linear", "gs-exact")
    settings = roa.SimSettings("accurate", 40 if quick else 100)
    crit = roa.Criterion(horizon=4.0 if quick else 10.0)
    B_list = sorted({float(B_nu)} | (set() if quick else {0.01, 0.05, 0.1, 0.2, 0.5, 1.0}))
    pts = roa.sweep_points([spec], shapes, controllers, settings=settings, criterion=crit,
                           rtol=0.1 if quick else 1e-2)
    results = out_dir / f"roa_plant_{name}.jsonl"
    res = roa.roa_sweep(pts, results_path=str(results), workers=1 if quick else None)
    theory = {spec: roa.theory_omega0(plant, B_list)}
    rows = roa.summary_rows(res, theory)
    cols = roa.omega0_columns(theory)
    md = [f"# Region of attraction for the plant `{spec}`", "",
          f"Written by `workbench report roa` with plant flags{' (QUICK sizes)' if quick else ''}. "
          f"Scheme accurate, n = {settings.n}; stable = no blow-up and Ω(u(T)) ≤ {crit.fraction:g}·Ω(u₀) at "
          f"T = {crit.horizon:g}; bisection rtol = {pts[0].rtol:g}. Results file: `{results.name}` (reused on rerun).", "",
          "```", roa.format_table(rows), "```", "", roa.omega0_columns_text(spec, cols.get(spec), B_list), "",
          f"Computed in {time.perf_counter() - t0:.1f} s ({res.reused} points reused, {res.computed} computed).", ""]
    page = out_dir / f"roa_plant_{name}.md"
    write_text(page, "\n".join(md), "report")
    js = out_dir / f"roa_plant_{name}.json"
    write_text(js, json.dumps({"plant": spec, "quick": bool(quick), "B_nu_list": B_list, "omega0_columns": cols,
                               "points": _finite_json(rows)}, indent=1, allow_nan=False) + "\n", "report")
    return [page, js, results]


def _finite_json(obj):
    """Non-finite floats (an unbounded ratio, say) as None: the page's JSON stays standard."""
    if isinstance(obj, dict):
        return {k: _finite_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_json(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


WRITERS = {"constants": write_constants, "roa": write_roa}
