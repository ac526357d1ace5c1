"""Markdown and figure of a family certificate (``workbench certify MODEL --gamma LO:HI``).

:func:`family_markdown` renders the family certificate JSON (:mod:`workbench.certify.family`):
the family verdict, one row per γ-box (its ε* at the best c, the certified [lower, upper] of the
error sum, the margin), the independent spot checks, and the provenance.  :func:`plot_family`
draws ε*(γ) of each box against the certified error bounds (a matplotlib Axes; the file is
the caller's business).
"""

from __future__ import annotations

import math

from .markdown import relative_note as _relative_note
from .markdown import short_number as _g


def _route_sentence(obj: dict, p: str) -> str:
    """How the boxes were certified: the shift reduction, or the parameter as an interval."""
    if any((b["certificate"]["command_inputs"].get("box") or {}).get("route") == "enclosed" for b in obj["boxes"]):
        return (f"Each box [a, b] is certified for every plant in it with {p} as an interval: B̆, the true kernel "
                "and the network's branch input β(s_j, ν) are enclosed over the whole box (Arb balls, float "
                "intervals), so ε* of the box and the error bounds hold for each of its plants (Theorems 3 and 5); "
                "the intervals forget the correlation in the parameter, so only narrow boxes pass. PASS for the "
                "family = PASS in every box.")
    return ("Each box [a, b] is certified for every plant in it: β, k and the (ν-blind) network depend on "
            f"{p} + ν only, so the box is the centre plant on |ν'| ≤ B_ν + h exactly; ε* of the box comes from "
            "B̆ over the whole box (Theorems 3 and 5). PASS for the family = PASS in every box.")


def family_markdown(obj: dict, title: str | None = None) -> str:
    """The Markdown page of a family certificate (boxes in format 3: read the file with
    :func:`workbench.certify.check.read_certificate`); ``title``: e.g. the file's path."""
    from ..certify.family import family_curve

    fam = obj["family"]
    p = fam["parameter"]
    lines = [f"# {title or 'Family certificate'}: {obj['verdict']}", "",
             f"Network `{obj['model']}`{_relative_note(obj['model'])}, {fam['plant']} family, "
             f"{p} ∈ [{fam['range'][0]:.12g}, {fam['range'][1]:.12g}] ({', '.join(f'{k} = {v:g}' for k, v in fam['fixed'].items())}), "
             f"|ν| ≤ B_ν = {obj['B_nu']:g}, {len(obj['boxes'])} boxes, variant {obj['command_inputs']['variant']}.", "",
             _route_sentence(obj, p), "",
             f"| {p} box | approach | best c | ε* | certified sum ∈ [lower, upper] | margin (decades) | verdict |",
             "|---|---|---|---|---|---|---|"]
    for r in family_curve(obj):
        eps = r["eps_star"] and r["eps_star"]["value"]
        margin = None if r["eps_star"] is None or r["upper"] <= 0 else r["eps_star"]["log10"] - math.log10(r["upper"])
        lines.append(f"| [{r['range'][0]:.12g}, {r['range'][1]:.12g}] | {r['approach']} | {r['c']:.4g} | {_g(eps)} | "
                     f"[{_g(r['lower'])}, {_g(r['upper'])}] | {_g(margin, 3)} | {r['verdict']} |")
    if obj["spot_checks"]:
        lines += ["", "Spot checks (independent: the network against the reference kernel solver on a "
                  f"{obj['spot_checks'][0]['grid'][0]} × {obj['spot_checks'][0]['grid'][1]} grid at seeded random {p} "
                  f"{'inside every box' if obj['command_inputs'].get('spot_checks_per_box') else 'over the range'}; "
                  "each must lie below its box's certified upper bound):", "",
                  f"| {p} | four-term error | two-term error | box | below the certified upper bound |", "|---|---|---|---|---|"]
        for s in obj["spot_checks"]:
            lines.append(f"| {s[p]:.12g} | {s['four_term']:.3e} | {s['two_term']:.3e} | "
                         f"[{s['box'][0]:.12g}, {s['box'][1]:.12g}] | "
                         f"{'yes' if s['consistent'] else '**NO**'} |")
    for n in obj.get("notes", []):
        lines += ["", f"**Note:** {n}"]
    lines += ["", f"Re-derive every number: `workbench certify --check <this file's .json>`. "
              f"Model identity {obj['model_identity'][:16]}…; {obj['seconds']:.0f} s."]
    return "\n".join(lines) + "\n"


def plot_family(obj: dict, ax=None):
    """ε*(γ) per box (steps) against the certified upper and lower bounds of the error sum, log scale."""
    import matplotlib.pyplot as plt

    from ..certify.family import family_curve

    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 3.8))
    styles = {"full-kernel": ("C0", "-", "o"), "gain-only": ("C3", "--", "s")}
    for a, (col, ls, mk) in styles.items():
        rows = [r for r in family_curve(obj) if r["approach"] == a]
        for i, r in enumerate(rows):
            lo, hi = r["range"]
            lab = (lambda s: s if i == 0 else None)
            if r["eps_star"] is not None and r["eps_star"]["log10"] > -300:  # a float on the plot
                ax.plot([lo, hi], [10 ** r["eps_star"]["log10"]] * 2, color=col, ls=ls, lw=2, label=lab(f"ε* ({a}, best c)"))
            ax.plot([lo, hi], [r["upper"]] * 2, color=col, ls=":", marker=mk, ms=4, label=lab(f"certified upper ({a})"))
            ax.fill_between([lo, hi], [r["lower"]] * 2, [r["upper"]] * 2, color=col, alpha=0.15,
                            label=lab(f"[lower, upper] of the error sum ({a})"))
    p = obj["family"]["parameter"]
    for i, s in enumerate(obj["spot_checks"]):  # one plant's error: below its box's lower bound, a sup over the box
        ax.plot([s[p]], [s["four_term"]], "kx", ms=6, label="dense four-term error at one γ (spot check)" if i == 0 else None)
    ax.set_yscale("log")
    ax.set_xlabel({"gamma": "γ"}.get(p, p))
    ax.set_ylabel("error sum / ε*")
    ax.set_title(f"family certificate {obj['verdict']}: ε* per box vs the certified error (× = spot checks)", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    return ax
