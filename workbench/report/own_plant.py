"""The constants, ROA and certify reports for a plant of the user's own (``workbench report constants --beta EXPR``).

The paper's reports (:mod:`workbench.report.constants`, :mod:`workbench.report.roa`,
:mod:`workbench.report.certificate`) are built around the Chebyshev family's γ and the shipped
networks.  With plant flags (``--plant``/``--beta`` and the family parameters, as ``certify``
takes them) and ``--model DIR`` (the user's network), ``report constants``, ``report roa`` and
``report certify`` write these pages instead, for that one plant (or, for ``certify``, that
parameter range): ``constants_plant_<slug>.md`` (+ a figure of the constants against c),
``roa_plant_<slug>.md`` (+ a figure of the boundaries against the theorems' Ω₀; with ``--model``
the network's gs-operator loop beside the exact kernel's) and ``certificate_plant_<slug>.md``
(the network's certificate, + a figure of ε*(c) against the certified error).  ``<slug>`` is made
from the plant's spec, so two plants do not overwrite each other's pages.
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


def write_constants(out_dir: pathlib.Path, quick: bool, plant: plants.Plant, B_nu: float = 0.1,
                    model: str | None = None) -> list[pathlib.Path]:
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


def write_roa(out_dir: pathlib.Path, quick: bool, plant: plants.Plant, B_nu: float = 0.1,
              model: str | None = None) -> list[pathlib.Path]:
    """``roa_plant_<slug>.md`` + ``.png`` + ``.json``: the empirical boundary per shape × controller for
    ``plant`` (with ``model``, a checkpoint: its gs-operator loop too), beside the theorems' Ω₀ (best c,
    best B_ν over a list containing ``B_nu``)."""
    from .. import roa

    t0 = time.perf_counter()
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    spec, name = plants.to_spec(plant), slug(plant)
    shapes = ("const",) if quick else ("const", "sin:1", "random:0")
    controllers = ("linear", "gs-exact") + (("gs-operator",) if model is not None else ())
    settings = roa.SimSettings("accurate", 40 if quick else 100,
                               model=None if model is None else str(pathlib.Path(model).resolve()))
    crit = roa.Criterion(horizon=4.0 if quick else 10.0)
    B_list = sorted({float(B_nu)} | (set() if quick else {0.01, 0.05, 0.1, 0.2, 0.5, 1.0}))
    pts = roa.sweep_points([spec], shapes, controllers, settings=settings, criterion=crit,
                           rtol=0.1 if quick else 1e-2)
    results = out_dir / f"roa_plant_{name}.jsonl"
    res = roa.roa_sweep(pts, results_path=str(results), workers=1 if quick else None)
    theory = {spec: roa.theory_omega0(plant, B_list)}
    rows = roa.summary_rows(res, theory)
    cols = roa.omega0_columns(theory)
    fig = out_dir / f"roa_plant_{name}.png"
    _plot_roa(rows, cols.get(spec) or {}, shapes, controllers, fig, spec)
    network = (f" The network `{_rel(model, out_dir)}` closes the loop as gs-operator (its kernel k̂ in place of k), beside "
               "the exact kernel's gs-exact.") if model is not None else ""
    md = [f"# Region of attraction for the plant `{spec}`", "",
          f"Written by `workbench report roa` with plant flags{' (QUICK sizes)' if quick else ''}. "
          f"Scheme accurate, n = {settings.n}; stable = no blow-up and Ω(u(T)) ≤ {crit.fraction:g}·Ω(u₀) at "
          f"T = {crit.horizon:g}; bisection rtol = {pts[0].rtol:g}. Results file: `{results.name}` (reused on rerun)."
          + network, "",
          "```", roa.format_table(rows), "```", "", roa.omega0_columns_text(spec, cols.get(spec), B_list), "",
          "## The boundaries against the theorems' Ω₀", "",
          f"![boundaries]({fig.name})", "",
          "Each marker is the empirical boundary Ω(u₀)* of one controller and shape (log₁₀); the lines are the best Ω₀ "
          "of Theorem 3 (full-kernel) and Theorem 5 (gain-only), drawn within 40 decades of the lowest boundary and "
          "otherwise named in the legend only.", "",
          f"Computed in {time.perf_counter() - t0:.1f} s ({res.reused} points reused, {res.computed} computed).", ""]
    page = out_dir / f"roa_plant_{name}.md"
    write_text(page, "\n".join(md), "report")
    js = out_dir / f"roa_plant_{name}.json"
    write_text(js, json.dumps({"version": 1, "plant": spec, "model": _rel(model, out_dir), "quick": bool(quick),
                               "B_nu_list": B_list, "omega0_columns": cols, "points": _finite_json(rows)},
                              indent=1, allow_nan=False) + "\n", "report")
    return [page, fig, js, results]


def _rel(path: str | None, folder: pathlib.Path) -> str | None:
    """``path`` relative to ``folder`` (what a page and its JSON record: no absolute path), or None."""
    import os

    return None if path is None else os.path.relpath(pathlib.Path(path).resolve(), pathlib.Path(folder).resolve())


def _plot_roa(rows, columns: dict, shapes, controllers, path: pathlib.Path, spec: str) -> None:
    """log₁₀ Ω(u₀)* per shape × controller (markers) and the theorems' best Ω₀ as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..atomic_write import save_figure

    fig, ax = plt.subplots(figsize=(7.5, 4.2), constrained_layout=True)
    width = 0.8 / max(len(controllers), 1)
    lows = []
    for j, ctrl in enumerate(controllers):
        xs, ys = [], []
        for i, sh in enumerate(shapes):
            r = next((r for r in rows if r["shape"] == sh and r["controller"] == ctrl), None)
            om = r and r.get("Omega0_boundary")
            if om is not None and om > 0 and math.isfinite(om):
                xs.append(i + (j - (len(controllers) - 1) / 2) * width)
                ys.append(math.log10(om))
        ax.plot(xs, ys, "o", ms=8, label=ctrl, color=f"C{j}")
        lows += ys
    bottom = min(lows) - 40 if lows else -40  # a line further below than 40 decades is named, not drawn
    for ap, style in (("full-kernel", "--"), ("gain-only", ":")):
        col = columns.get(ap)
        if not col or col.get("Omega0") is None:
            continue
        lg = float(col["Omega0"]["log10"])
        label = f"Ω₀ {ap} (c = {col['c']:.3g}, B_ν = {col['B_nu']:g}): 10^{lg:.1f}"
        if lg >= bottom:
            ax.axhline(lg, color="k", ls=style, lw=1.0, label=label)
        else:  # far below every boundary: named in the legend, not drawn
            ax.plot([], [], color="k", ls=style, lw=1.0, label=label + " (below the axis)")
    ax.set_xticks(range(len(shapes)), shapes)
    ax.set_ylabel("log₁₀ Ω(u₀)*")
    ax.set_title(f"{spec}: empirical boundaries against the theorems' Ω₀", fontsize=9)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=7, loc="lower right")
    save_figure(fig, path, "report", dpi=110)
    plt.close(fig)


def write_certify(out_dir: pathlib.Path, quick: bool, plant: plants.Plant | None, B_nu: float = 0.1,
                  model: str | None = None, family=None) -> list[pathlib.Path]:
    """``certificate_plant_<slug>.md`` + ``.png`` + ``.json``: the certificate of the network ``model``
    for ``plant`` (or, with ``family``, a :class:`workbench.operator.family.FamilyRange`, for every
    plant of the range, box by box) under the printed constants, both approaches, the default
    recipe and a 600 s budget per plant or box (``quick``: :meth:`Recipe.quick`, 60 s, fewer c and
    boxes).  The JSON is the certificate itself (format 6), its model path relative to the page."""
    from ..certify.recipe import Budget, Recipe
    from .certificate import certificate_markdown
    from .family import family_markdown

    if model is None:
        raise ValueError("write_certify needs model, the network to certify")
    t0 = time.perf_counter()
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cs = [float(c) for c in np.linspace(0.5, 10.0, 10 if quick else 40)]  # `--c 0.5:10:N`, certify's default
    budget = Budget(600.0)
    centre = plant if family is None else family.plant_at(family.lo)
    recipe = Recipe.for_model(pathlib.Path(model), centre, box=family is not None)
    if quick:
        recipe, budget = recipe.quick(), budget.quick()
    if family is None:
        from ..certify import certify

        spec, name = plants.to_spec(plant), slug(plant)
        cert = certify(model, plant, B_nu, ("full-kernel", "gain-only"), cs, "printed", budget=budget, recipe=recipe,
                       progress=False)
        obj = cert.to_json() | {"model": _rel(model, out_dir)}
        body = certificate_markdown(obj)
        what = f"the plant `{spec}`"
    else:
        from ..certify.family import certify_family

        spec = f"{family.plant} {family.text}"
        name = slug(family.plant_at(family.lo)) + f"_range_{family.parameter}"
        cert = certify_family(model, family, B_nu, boxes=2 if quick else 5, approaches=("full-kernel", "gain-only"),
                              cs=cs, variant="printed", budget=budget, recipe=recipe, progress=False)
        obj = cert.to_json(model=_rel(model, out_dir))
        body = family_markdown(obj)
        what = f"every plant of {spec}"
    from ..schemas import validate

    validate(obj, "certificate", "the certificate to write")
    fig = out_dir / f"certificate_plant_{name}.png"
    _plot_certificate(obj, fig)
    md = [f"# Certificate of `{_rel(model, out_dir)}` for {what}", "",
          f"Written by `workbench report certify` with plant flags{' (QUICK settings: a first look, bounds looser)' if quick else ''}: "
          f"the printed constants, both approaches, c ∈ [{cs[0]:g}, {cs[-1]:g}] ({len(cs)} values), B_ν = {B_nu:g}, "
          f"budget {budget.seconds:g} s{' per box' if family is not None else ''}. The certificate is "
          f"`{fig.stem}.json`: `workbench certify --check {fig.stem}.json` re-derives every number.", "",
          f"![certificate]({fig.name})", ""]
    md += ["#" + line if line.startswith("#") else line for line in body.split("\n")]
    md += ["", f"Computed in {time.perf_counter() - t0:.1f} s.", ""]
    page = out_dir / f"certificate_plant_{name}.md"
    write_text(page, "\n".join(md), "report")
    js = out_dir / f"certificate_plant_{name}.json"
    write_text(js, json.dumps(obj, indent=1, allow_nan=False) + "\n", "report")
    return [page, fig, js]


def _plot_certificate(obj: dict, path: pathlib.Path) -> None:
    """A single certificate: log₁₀ ε*(c) per approach against log₁₀ of the certified upper bound of
    its error sum (PASS where the curve is above the line); a family: :func:`.family.plot_family`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..atomic_write import save_figure

    if obj["kind"] == "family":
        from .family import plot_family

        ax = plot_family(obj)
        fig = ax.figure
    else:
        fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
        for j, ap in enumerate(obj["approaches"]):
            rows = [r for r in obj["per_c"] if r["approach"] == ap and r["eps_star"] is not None]
            if rows:
                ax.plot([r["c"] for r in rows], [float(r["eps_star"]["log10"]) for r in rows], "-o", ms=3,
                        color=f"C{j}", label=f"log₁₀ ε*(c), {ap} ({obj['variant']})")
            s = obj["sums"].get(ap)
            if s and s["upper"] > 0:
                ax.axhline(math.log10(s["upper"]), color=f"C{j}", ls="--", lw=1,
                           label=f"log₁₀ certified error sum ≤ {s['upper']:.3g} ({ap})")
        ax.set_xlabel("c")
        ax.set_ylabel("log₁₀")
        ax.set_title(f"{obj['plant']['spec']}: verdict {obj['verdict']} (PASS where ε* is above the sum)", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    save_figure(fig, path, "report", dpi=110)
    plt.close(fig)


def _finite_json(obj):
    """Non-finite floats (an unbounded ratio, say) as None: the page's JSON stays standard."""
    if isinstance(obj, dict):
        return {k: _finite_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_json(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


WRITERS = {"constants": write_constants, "roa": write_roa, "certify": write_certify}
