"""Markdown (and figures) of network certificates: ``cert.md`` and the ``certify`` report.

:func:`certificate_markdown` turns one certificate JSON (``workbench certify --json``) into
a readable page: the verdict, the error sups with their enclosures and where they sit, the
verdict table against c for each approach, the refinement history and the provenance.
"""

from __future__ import annotations

from ..atomic_write import save_figure, write_text
from .markdown import cell, relative_note, short_number

import json
import math

import numpy as np


_g = short_number  # the report's number format (workbench.report.markdown)


TERM_LABEL = {"k": "|k̃|", "k_nu": "|k̃_ν|", "k_x": "|k̃_x|", "k_xnu": "|k̃_xν|"}
BOUND_LABEL = {"B_beta": "B_β", "B_beta_nu": "B_βν", "B_beta_x": "B_βx", "B_beta_xnu": "B_βxν"}


def _value(q):
    """The decimal string of a quantity object ``{value, log10}`` (None for null)."""
    return None if q is None else q["value"]


_relative_note = relative_note


def _rounding_text(r: dict) -> str:
    each = ", ".join(f"{cell(TERM_LABEL.get(q, q))} {_g(v, 3)}" for q, v in r["allowance"].items())
    return (f"(the network as run in {r['arithmetic']}: every upper bound below adds the rigorous rounding allowance "
            f"{each}, and every lower bound is a real {r['arithmetic']} evaluation or the exact one less the "
            "allowance; docs/float_arithmetic.md)")


def certificate_markdown(obj: dict, title: str | None = None) -> str:
    """The Markdown page of one certificate JSON object (format 3: read a file with
    :func:`workbench.certify.check.read_certificate`, which migrates format 2)."""
    plant = obj.get("plant", {})
    L = [f"# {title or 'Network certificate'}", "",
         f"- model: `{obj.get('model', '?')}`{_relative_note(obj.get('model'))} (identity "
         f"`{str(obj.get('model_identity'))[:16]}…`, weights sha256 `{str(obj.get('model_sha256'))[:16]}…`, "
         f"activation {obj.get('model_activation')})",
         f"- plant: `{plant.get('spec', plant)}`, scheduling range ν ∈ [-{obj['B_nu']:g}, {obj['B_nu']:g}]",
         f"- constants variant: **{obj['variant']}**; approaches: {', '.join(obj['approaches'])}",
         *([f"- arithmetic: **{obj['rounding']['arithmetic']}** " + _rounding_text(obj["rounding"])]
           if obj.get("rounding") else []),
         f"- **verdict: {obj['verdict']}**  (PASS: some requested c is certified; every number behind it is an "
         "enclosure)", ""]
    for a, why in obj.get("refused", {}).items():
        L.append(f"- {a}: **refused** — {cell(why)}")
    for n in obj.get("notes", []):
        L.append(f"- note: {cell(n)}")
    L += ["", "## Error sups over [0, 1] × [-B_ν, B_ν]", "",
          "| quantity | lower bound | upper bound | upper/lower | worst at (x, ν) |", "|---|---|---|---|---|"]
    for t, b in obj["terms"].items():
        L.append(f"| sup {cell(TERM_LABEL.get(t, t))} | {_g(b['lower'], 6)} | {_g(b['upper'], 6)} | "
                 f"{_g(b.get('ratio'), 4)} | ({b['argmax'][0]:.4g}, {b['argmax'][1]:.4g}) |")
    for a, b in obj["sums"].items():
        label = "Σ four terms (full-kernel)" if a == "full-kernel" else "|k̃| + |k̃_ν| (gain-only)"
        L.append(f"| sup {cell(label)} | {_g(b['lower'], 6)} | {_g(b['upper'], 6)} | {_g(b.get('ratio'), 4)} | "
                 f"({b['argmax'][0]:.4g}, {b['argmax'][1]:.4g}) |")
    bb = obj.get("branch_and_bound", {})
    L += ["", f"Branch and bound: {bb.get('cells')} cells, Taylor order {bb.get('taylor_order')}, "
          f"stopped: {bb.get('stopped') or ('ratio reached' if bb.get('converged') else 'budget')}, in "
          f"{_g(bb.get('seconds'), 3)} s.", ""]
    L += ["## Rigorous β bounds B̆ (Arb branch and bound)", "", "| bound | lower | upper (used) |", "|---|---|---|"]
    for n, v in obj.get("beta_bounds", {}).items():
        L.append(f"| {BOUND_LABEL.get(n, n)} | {_g(v['lower'], 10)} | {v['upper_decimal']} |")
    if obj.get("tightened_sups"):
        L += ["", "Tightened-chain sups (rigorous upper bounds): " +
              ", ".join(f"{k} ≤ {_g(v, 6)}" for k, v in obj["tightened_sups"].items())]
    for a in obj["approaches"]:
        rows = [p for p in obj["per_c"] if p["approach"] == a]
        best = obj["best"].get(a)
        L += ["", f"## {a}: verdict against c", ""]
        if best:
            region = (f"certified Ω₀ = {_g(_value(best['Omega0_certified']), 6)}" if best["verdict"] == "PASS" else
                      "no region certified (only a PASS certifies one)")
            L.append(f"Best c = {best['c']:.4g}: ε* = {_g(_value(best['eps_star']), 6)}, {best['verdict']}, margin "
                     f"{best['margin_decades']:+.2f} decades, {region}.")
            L.append("")
        L += ["| c | ε* | log₁₀ ε* | sum (upper) | verdict | margin (decades) | Ω₀ (certified) |",
              "|---|---|---|---|---|---|---|"]
        s = obj["sums"][a]
        for p in rows:
            if p["eps_star"] is None:
                L.append(f"| {p['c']:.4g} | — | — | {_g(s['upper'])} | {p['verdict']} | — | — ({cell(p['reason'])}) |")
                continue
            margin = "—" if p["margin_decades"] is None else f"{p['margin_decades']:+.2f}"
            region = _g(_value(p["Omega0_certified"])) if p["verdict"] == "PASS" else "— (not a PASS)"
            L.append(f"| {p['c']:.4g} | {_g(p['eps_star']['value'])} | {p['eps_star']['log10']:.3f} | {_g(s['upper'])} | "
                     f"{p['verdict']} | {margin} | {region} |")
        if obj.get("variant") == "sharp" and best and best.get("sharp") and best["sharp"].get("eps") is not None:
            sh = best["sharp"]
            L += ["", f"Lemma S (docs/sharp_roa.md) at the best c: b = {_g(sh['b'], 6)}, ε used = the sum's upper "
                  f"bound {_g(sh['eps'], 6)}, ε* bracket [{_g(sh['eps_bracket'][0], 6)}, {_g(sh['eps_bracket'][1], 6)}], "
                  f"level r = {_g(_value(sh['level']), 6)}, κ = {_g(sh['kappa'], 6)}, binding: {sh['binding']}; "
                  f"the exact kernel's region at this c is {_g(_value(sh['Omega0_exact_kernel']), 6)}. "
                  "Every state with Ω(u₀) ≤ the certified Ω₀ keeps |u(0, t)| ≤ B_ν and V(t) ≤ V(0)e^{−ηct}."]
    L += ["", "## Provenance", "", f"- versions: {obj.get('versions')}", f"- inputs: {obj.get('command_inputs')}",
          "- re-check: `workbench certify --check CERT.json` re-runs this certificate and compares.", ""]
    return "\n".join(L)


# ----------------------------------------------------------------------------- the report
MD_NAME = "certificate.md"


def _heatmaps(ns, out_dir):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    em = ns.error_map
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.4), constrained_layout=True)
    for ax, (t, arr) in zip(axes, em.terms.items()):
        v = np.maximum(arr, 1e-300)
        im = ax.pcolormesh(em.x, em.nu, v, shading="auto", norm=LogNorm(vmin=max(v.min(), v.max() * 1e-6), vmax=v.max()))
        ax.set_xlabel("x")
        ax.set_ylabel("ν")
        ax.set_title(f"{TERM_LABEL[t]} (max {v.max():.2g})")
        fig.colorbar(im, ax=ax)
    fig.suptitle(f"{ns.name}: sampled error of each term over [0,1] × [-B_ν, B_ν]")
    path = out_dir / f"certificate_{ns.name}_errors.png"
    save_figure(fig, path, "report", dpi=110)
    plt.close(fig)
    return path


# One colour AND one marker per quantity (never colour alone); the two sums are drawn in
# heavier dash-dot lines with hollow markers over the terms, so a term that equals its sum
# (k_ν under gain-only) still shows through.
BNB_STYLE = {"k": ("C0", "o"), "k_nu": ("C1", "s"), "k_x": ("C2", "^"), "k_xnu": ("C3", "v"),
             "full-kernel": ("k", "D"), "gain-only": ("C4", "P")}
BNB_LABEL = {"k": "|k̃|", "k_nu": "|k̃_ν|", "k_x": "|k̃_x|", "k_xnu": "|k̃_xν|",
             "full-kernel": "Σ four terms (full-kernel)", "gain-only": "|k̃| + |k̃_ν| (gain-only)"}
# each sum against its largest term: where the two curves coincide the ratio panel shows by how much they differ
SUM_TERM = {"gain-only": "k_nu", "full-kernel": "k_xnu"}


def _convergence(ns, out_dir):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cert = ns.certificates[0]
    rounds = cert["branch_and_bound"]["rounds"]
    qs = [q for q in rounds[0] if isinstance(rounds[0][q], list)]
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(7.5, 6.4), sharex=True, constrained_layout=True,
                                  gridspec_kw={"height_ratios": [3, 1.3]})
    cells = [r["cells"] for r in rounds]
    for i, q in enumerate(qs):
        color, marker = BNB_STYLE.get(q, (f"C{(i + 5) % 10}", "x"))
        is_sum = q in SUM_TERM
        lo = [r[q][0] for r in rounds]
        hi = [r[q][1] for r in rounds]
        kw = dict(color=color, marker=marker, markevery=(i % 3, 3) if len(cells) > 6 else None,
                  ms=8 if is_sum else 5, mfc="none" if is_sum else color, mew=1.4,
                  zorder=2 if is_sum else 3)  # the terms on top: a term equal to its sum shows inside the sum's line
        ax.plot(cells, hi, "-." if is_sum else "-", lw=2.2 if is_sum else 1.3, label=BNB_LABEL.get(q, q), **kw)
        ax.plot(cells, lo, ":", lw=1.0, alpha=0.8, **kw)
    for a, b in cert["best"].items():
        if b and b["eps_star"] is not None and b["eps_star"]["log10"] > -300:
            ax.axhline(10 ** b["eps_star"]["log10"], color="k", lw=0.8, ls=(0, (1, 3)))
            ax.annotate(f"ε* {a} ({cert['variant']}, c={b['c']:.3g})", (cells[0], 10 ** b["eps_star"]["log10"]),
                        fontsize=7, va="bottom")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylabel("bound on the sup")
    ax.grid(alpha=0.3, which="major")
    ax.set_title(f"{ns.name}: branch and bound\nupper bounds: solid (terms), heavy dash-dot (sums); "
                 "lower bounds: dotted", fontsize=9)
    ax.legend(fontsize=7, ncol=2, loc="upper right")
    for s_, t_ in SUM_TERM.items():
        if s_ in qs and t_ in qs:
            color, marker = BNB_STYLE[s_]
            ratio = [r[s_][1] / r[t_][1] if r[t_][1] > 0 else float("nan") for r in rounds]
            axr.plot(cells, ratio, "-.", color=color, marker=marker, mfc="none", ms=6, mew=1.3,
                     label=f"{BNB_LABEL[s_]} / {BNB_LABEL[t_]}")
    axr.axhline(1.0, color="0.5", lw=0.8, ls="--")
    axr.set_ylabel("upper bound ratio\n(sum / largest term)", fontsize=8)
    axr.set_xlabel("cells in the partition")
    axr.grid(alpha=0.3)
    axr.legend(fontsize=7, loc="best")
    path = out_dir / f"certificate_{ns.name}_bnb.png"
    save_figure(fig, path, "report", dpi=110)
    plt.close(fig)
    return path


def _per_term_failure(cert) -> list[str]:
    """How many decades each term alone lies above ε* at the best c (a FAIL's anatomy)."""
    L = ["| term | sup lower bound | log₁₀ | decades above ε* (" + cert["variant"] + ", best c) |", "|---|---|---|---|"]
    best = next((b for b in cert["best"].values() if b), None)
    if not best or best["eps_star"] is None:
        return []
    for t, b in cert["terms"].items():
        lg = math.log10(max(b["lower"], 1e-300))
        L.append(f"| {cell(TERM_LABEL.get(t, t))} | {_g(b['lower'])} | {lg:.2f} | {lg - best['eps_star']['log10']:+.2f} |")
    return L


def write(out_dir, quick: bool):
    import pathlib

    from ..studies.certify import compute

    out_dir = pathlib.Path(out_dir)
    st = compute(quick)
    files = []
    L = ["# Network certificates (Theorems 3 and 5)", "",
         "Generated by `workbench report certify`" + (" --quick" if quick else "") + ". A certificate says PASS only if",
         "the rigorous upper bound of the error sum is below the lower end of ε*(c)'s enclosure (every number an",
         "enclosure: B̆ by Arb boxes, the kernel by a proved power series, the network by interval Taylor mode, the",
         "sups by branch and bound); FAIL if the rigorous lower bound is above ε*'s upper end. Each shipped",
         "certificate lives next to its network in `models/NAME/`; `workbench certify --check FILE` re-runs it.", ""]
    for n in st.notes:
        L.append(f"- {n}")
    if st.reproduction:
        r = st.reproduction
        if r.get("unfinished"):
            L += [f"Reproduction (quick settings): `{r['file']}` was not re-certified within the smoke run's budget "
                  f"({r['unfinished']}); `workbench report certify` without --quick re-certifies it in full.", ""]
        elif r["quick"]:
            L += [f"Reproduction (quick settings, looser bounds): `{r['file']}` re-certified from scratch in "
                  f"{r['seconds']:.1f} s: verdict {r['verdict']}; "
                  f"{'no per-c verdict contradicts' if r['matches'] else '**a per-c verdict CONTRADICTS**'} the "
                  "shipped certificate (a looser sound run may only say UNDECIDED where it said PASS or FAIL).", ""]
        else:
            L += [f"Reproduction: `{r['file']}` re-certified from scratch in {r['seconds']:.1f} s: verdict "
                  f"{r['verdict']}, per-c verdicts {'match' if r['matches'] else 'DIFFER from'} the shipped "
                  "certificate.", ""]
    L += ["## Summary", "", "| network | plant | approach | variant | sum: lower | upper | best c | ε* | verdict | "
          "margin (decades) | certified Ω₀ |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for ns in st.networks:
        for cert in ns.certificates:
            for a in list(cert["approaches"]) + list(cert.get("refused", {})):
                if a in cert.get("refused", {}):
                    rows = [p for p in cert["per_c"] if p["approach"] == a and p["margin_decades"] is not None]
                    if rows and all(p["verdict"] == "FAIL" for p in cert["per_c"] if p["approach"] == a):
                        b = max(rows, key=lambda p: p["margin_decades"])
                        L.append(f"| {ns.name} | `{cert['plant']['spec']}` | {a} | {cert['variant']} | "
                                 f"≥ {_g(cert['sums']['gain-only']['lower'])} | — (not C¹) | {_g(b['c'])} | "
                                 f"{_g(_value(b['eps_star']))} | FAIL (lower bound only) | {b['margin_decades']:+.2f} | — |")
                    else:
                        L.append(f"| {ns.name} | `{cert['plant']['spec']}` | {a} | {cert['variant']} | — | — | — | — | "
                                 f"refused | — | — |")
                    continue
                s, b = cert["sums"][a], cert["best"].get(a)
                L.append(f"| {ns.name} | `{cert['plant']['spec']}` | {a} | {cert['variant']} | {_g(s['lower'])} | "
                         f"{_g(s['upper'])} | {_g(b and b['c'])} | {_g(b and _value(b['eps_star']))} | "
                         f"{b['verdict'] if b else '—'} | {('%+.2f' % b['margin_decades']) if b else '—'} | "
                         f"{_g(_value(b['Omega0_certified'])) if b and b['verdict'] == 'PASS' else '—'} |")
    for ns in st.networks:
        L += ["", f"## {ns.name}", ""]
        if ns.error_map is not None:
            files.append(_heatmaps(ns, out_dir))
            L += [f"![errors]({files[-1].name})", ""]
        files.append(_convergence(ns, out_dir))
        L += [f"![branch and bound]({files[-1].name})", ""]
        for cert in ns.certificates:
            body = certificate_markdown(cert, title=f"{cert['file']}").split("\n")
            L += ["#" + line if line.startswith("#") else line for line in body]
            if cert["verdict"] == "FAIL":
                L += ["", "Per term (each alone against ε*):", ""] + _per_term_failure(cert)
        if ns.loop:
            L += ["", "### Closing the loop: the gs-operator closed loop from Ω(u₀) = certified Ω₀", "",
                  "| shape | c | certified Ω₀ | amplitude | converged | max Ω(u(t)) / (M Ω(u₀) e^{-ct/2}) | "
                  "empirical boundary amplitude | its Ω(u₀) | decades between |", "|---|---|---|---|---|---|---|---|---|"]
            for lc in ns.loop:
                gap = (math.log10(lc.boundary_omega / lc.Omega0) if lc.boundary_omega else None)
                L.append(f"| {lc.shape} | {lc.c:.4g} | {lc.Omega0:.3e} | {lc.certified_amplitude:.3e} | "
                         f"{'yes' if lc.converged else '**NO**'} | {lc.worst_ratio:.3g} "
                         f"({'holds' if lc.decay_holds else '**violated**'}) | {_g(lc.boundary_amplitude)} | "
                         f"{_g(lc.boundary_omega)} | {('%.1f' % gap) if gap is not None else '—'} |")
            bad = [lc for lc in ns.loop if not (lc.converged and lc.decay_holds)]
            L += ["", ("Every run started inside the certified region converged and stayed under the theorem's "
                       "envelope." if not bad else "**Finding:** a run started inside the certified region did not "
                       "converge or left the theorem's envelope — see the rows marked above.")]
    L += _family_section(quick, out_dir, files)
    md = out_dir / MD_NAME
    write_text(md, "\n".join(L) + "\n", "report")
    write_text((out_dir / "certificate_summary.json"), json.dumps(_summary(st), indent=1, allow_nan=False) + "\n", "report")
    return [md, out_dir / "certificate_summary.json", *files]


def family_figure_name(file: str) -> str:
    """The figure of the family certificate ``models/NAME/certificate_printed[_TAG].json``:
    ``certificate_family_NAME[_TAG].png`` — one per file, also where a network has several
    (``chebyshev_family_g3-8`` is certified in two halves)."""
    import pathlib

    f = pathlib.Path(file)
    tag = f.stem.removeprefix("certificate").removeprefix("_printed").lstrip("_")
    return f"certificate_family_{f.parent.name}" + (f"_{tag}" if tag else "") + ".png"


def _family_section(quick: bool, out_dir, files: list) -> list[str]:
    """The family certificates (issue 22): each one's table, its figure of ε*(γ) against the
    certified error, and the loop closed per plant at γ = lo, mid, hi next to the certified Ω₀
    (:mod:`workbench.studies.family`)."""
    import matplotlib.pyplot as plt

    from ..studies.family import compute
    from .family import family_markdown, plot_family

    st = compute(quick)
    if not st.certificates:
        return []
    L = ["", "## One network for a plant family", "",
         "A family network (`workbench fit --plant chebyshev --gamma LO:HI`: its branch ignores ν, so k̂ depends on "
         "γ + ν only, like β and k) is certified box by box for every γ of its range "
         "(`workbench certify MODEL --gamma LO:HI --boxes N`)."]
    for (file, cert), loops in zip(st.certificates, st.loops):
        body = family_markdown(cert, title=file).split("\n")
        L += [""] + ["##" + line if line.startswith("#") else line for line in body]
        ax = plot_family(cert)
        f = out_dir / family_figure_name(file)
        ax.figure.tight_layout()
        save_figure(ax.figure, f, "report", dpi=120)
        plt.close(ax.figure)
        files.append(f)
        L += [f"![family]({f.name})", ""]
        if loops:
            L += ["### The loop closed per plant", "",
                  "Empirical ROA boundary by bisection (accurate scheme; stable = Ω(u(T)) ≤ 0.01 Ω(u₀) at T = 10, no "
                  "blow-up) with the family network (gs-operator) and with the true kernel (gs-exact), next to the "
                  "certified Ω₀ of the box holding γ (Theorem 3, full-kernel, best c; a γ on a cut: the larger of the "
                  "two boxes' Ω₀, both hold)." + (" Quick settings: the first family file only, γ = lo only, const shape, coarse." if quick else ""),
                  "", "| γ | shape | controller | A* | Ω(u₀)* | box | certified Ω₀ | decades between |",
                  "|---|---|---|---|---|---|---|---|"]
            for lp in loops:
                box = f"[{lp.box[0]:g}, {lp.box[1]:g}]" if lp.box else "— (no PASS box)"
                om = f"10^{float(lp.Omega0['log10']):.1f}" if lp.Omega0 else "—"
                gap = lp.ratio_decades
                L.append(f"| {lp.gamma:g} | {lp.shape} | {lp.controller} | {_g(lp.boundary)} | {_g(lp.Omega_boundary)} | "
                         f"{box} | {om} | {('%.1f' % gap) if gap is not None else '—'} |")
            L += ["", "Where the gs-operator boundary is far from gs-exact's, the loop leaves the network's trained range "
                  "of γ + ν (accurate, and certified, for |ν| ≤ B_ν only): the certificate says nothing there."]
    for n in st.notes:
        L.append(f"- {n}")
    return L


# certificate_summary.json: 2 = a version field, each row's quantities under their vocabulary names
# (eps_star and Omega0_certified as {value, log10}, the plant's spec); 1 (no version field): eps_star and
# "Omega0" (the certified Ω₀) as bare decimal strings, read through migrate_summary_v1
SUMMARY_VERSION = 2


def _summary(st) -> dict:
    """certificate_summary.json: every shipped certificate, and the index's headline rows."""
    rows, head = [], []
    for ns in st.networks:
        for cert in ns.certificates:
            for a in cert["approaches"]:
                b = cert["best"].get(a)
                rows.append({"network": ns.name, "plant": cert["plant"]["spec"], "approach": a,
                             "variant": cert["variant"], "verdict": b["verdict"] if b else None, "c": b and b["c"],
                             "eps_star": b and b["eps_star"], "sum_upper": cert["sums"][a]["upper"],
                             "margin_decades": b and b["margin_decades"],
                             "Omega0_certified": b["Omega0_certified"] if b and b["verdict"] == "PASS" else None})
                if b:
                    head.append([f"{ns.name}: {a}, {cert['variant']} constants",
                                 f"**{b['verdict']}** ({b['margin_decades']:+.2f} decades)",
                                 f"c = {b['c']:.4g}, ε* = {_g(_value(b['eps_star']))}, sum ≤ {_g(cert['sums'][a]['upper'])}"
                                 + (f", certified Ω₀ = {_g(_value(b['Omega0_certified']))}" if b["verdict"] == "PASS" else
                                    ", no region certified")
                                 + " ([certificate](certificate.md))"])
    return {"version": SUMMARY_VERSION, "rows": rows, "headline": head, "reproduction": st.reproduction}


def migrate_summary_v1(d: dict) -> dict:
    """certificate_summary.json 1 (no version field) → 2: a row's ``eps_star`` (a decimal string) →
    ``{value, log10}``; ``Omega0`` (the certified Ω₀'s decimal string) → ``Omega0_certified: {value,
    log10}``, null on a row that is not PASS (a region is certified only there); ``plant`` is not
    recorded in 1 and stays absent.  The numbers are the same strings."""
    from ..constants import Quantity

    if "version" in d:
        raise ValueError(f"migrate_summary_v1 takes a summary without a version field, got version {d['version']!r}")

    def q(v):
        return None if v is None else Quantity.of_decimal(v).to_json()

    rows = []
    for r in d["rows"]:
        r = dict(r)
        om = r.pop("Omega0", None)
        r["eps_star"] = q(r.get("eps_star"))
        r["Omega0_certified"] = q(om) if r.get("verdict") == "PASS" else None
        rows.append(r)
    return d | {"version": SUMMARY_VERSION, "rows": rows}


def read_summary(d: dict) -> dict:
    """A ``certificate_summary.json`` object at :data:`SUMMARY_VERSION`: 2 as is, 1 (no version
    field) through :func:`migrate_summary_v1`, any other version refused naming it."""
    if "version" not in d:
        return migrate_summary_v1(d)
    if d["version"] == SUMMARY_VERSION:
        return d
    raise ValueError(f"certificate_summary.json version {d['version']!r}, not {SUMMARY_VERSION} "
                     "(rerun `workbench report certify`)")
