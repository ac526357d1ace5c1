"""Report `roa`: where the closed loop really stabilizes, against Theorems 3 and 5 (Section X).

Writes ``roa.md`` (+ PNG figures and ``roa_data.json``) with:

* the open-loop limit cycle (Fig. `gs-openloop`: γ = 3, u₀ = 0.38; γ = 5, u₀ = 0.04);
* linear vs gain-scheduled feedback at the paper's cases (Figs. `gainScheduleROA`,
  `gainScheduleLinear`) on the paper's scheme and on the accurate scheme, with the verdict
  at each horizon (the paper calls 0.39 and 0.05 failures: at which horizon does it hold?);
* the boundary amplitude against the horizon and against the grid;
* the boundary amplitude against γ ∈ [3, 8] per controller and initial shape;
* empirical Ω(u₀) at the boundary against the theoretical Ω₀ of both approaches at their
  best c and B_ν (log scale): the conservatism of the theory; the decay claim
  Ω(u(t)) ≤ M Ω(u₀) e^{-ct/2} checked on the boundary runs;
* the compatibility jump of constant initial data (Ω is an H¹ norm; it is infinite there);
* the accurate scheme's convergence order.

Default size: about 4 minutes of CPU (the band scans around the boundaries are most of it;
longer in wall time when other jobs share the 2 cores); ``--quick``: under a minute.  Computing is in ``workbench.roa``, ``workbench.studies.roa`` and
``workbench.studies.convergence``; this module tabulates and draws.
"""

from __future__ import annotations

import json
import math
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..atomic_write import save_figure, write_text  # noqa: E402
from .. import plants  # noqa: E402
from ..studies import roa as roa_studies  # noqa: E402
from ..studies.roa import compute  # noqa: E402
from ..roa.theory import theory_log10  # noqa: E402
from ..simulate.plot import plot_omega, save  # noqa: E402


# ---------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------



def _surface(ax, res, r, title):
    st = res.states[r]
    ok = np.all(np.isfinite(st), axis=1) & (res.t <= 5.0)  # the transient; later u ≈ 0 or a repeat
    stride = max(1, int(ok.sum()) // 150)
    t = res.t[ok][::stride]
    X, TT = np.meshgrid(res.x[::2], t)
    ax.plot_surface(X, TT, st[ok][::stride, ::2], cmap="viridis", linewidth=0)
    ax.set_xlabel("x")
    ax.set_ylabel("t")
    ax.set_zlabel("u(x, t)", labelpad=10)
    ax.set_title(title, fontsize=10)


def _fig_surfaces(runs: dict, labels, path: pathlib.Path, suptitle: str) -> None:
    n = len(labels)
    cols = 2 if n >= 2 else 1
    rows_ = (n + cols - 1) // cols
    fig = plt.figure(figsize=(6.2 * cols, 5.0 * rows_))
    for i, (g, r, title) in enumerate(labels):
        ax = fig.add_subplot(rows_, cols, i + 1, projection="3d")
        _surface(ax, runs[g], r, title)
    fig.suptitle(suptitle)
    with np.errstate(over="ignore"):  # mplot3d's projection can overflow on degenerate views (seen once)
        fig.tight_layout()
        save_figure(fig, path, "report", dpi=100)
    plt.close(fig)


OMEGA_FLOOR = 1e-12


def _fig_cases(d, path):
    schemes_seen = sorted({cv.scheme for cv in d["case_verdicts"]}, key=lambda s: s != "paper")
    fig, axes = plt.subplots(len(schemes_seen), 2, figsize=(12, 4.0 * len(schemes_seen)), squeeze=False)
    for row, scheme in zip(axes, schemes_seen):
        for ax, g in zip(row, roa_studies.PAPER_CASES):
            for c, style in (("linear", "--"), ("gs-exact", "-")):
                for cv in d["case_verdicts"]:
                    if cv.gamma == g and cv.controller == c and cv.scheme == scheme:
                        om = np.array([np.nan if v is None else v for v in cv.verdicts.omega], dtype=float)
                        ended = cv.verdicts.blew_up_at is not None
                        line, = ax.semilogy(cv.verdicts.t, np.where(om >= 0, np.maximum(om, OMEGA_FLOOR), np.nan),
                                            style, label=f"{c} u₀={cv.amplitude}" + (" (blows up)" if ended else ""))
                        if ended:
                            ok = np.isfinite(om)
                            ax.plot(np.array(cv.verdicts.t)[ok][-1:], om[ok][-1:], "x", color=line.get_color(), ms=7)
            ax.set_ylim(OMEGA_FLOOR, None)
            ax.set_title(f"γ = {g:g}, {scheme} scheme", fontsize=9)
            ax.set_xlabel("t")
            ax.set_ylabel("Ω(u(t)) = u(0)² + ‖u‖² + ‖u_x‖²")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7)
    fig.suptitle(f"Ω(u(t)) at the paper's cases. × = blow-up (‖u‖_L2 > 100), where a curve ends; "
                 f"values below {OMEGA_FLOOR:g} (down to exact 0) are drawn at {OMEGA_FLOOR:g}: converged", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=100)
    plt.close(fig)


def _fig_sweep(d, path):
    """A* against γ; censored points marked: ▲ stable at the bracket's top (A* ≥ amp_max),
    ▼ unstable at its bottom (A* < amp_min), drawn at the bracket end they are censored by."""
    rows = [r for r in d["rows"] if r["status"] == "ok"]
    shapes = d["shapes"]
    fig, axes = plt.subplots(1, len(shapes), figsize=(5 * len(shapes), 4.8), squeeze=False)
    amp_min = min((r.get("amp_min", 1e-3) for r in rows), default=1e-3)
    for ax, s in zip(axes[0], shapes):
        for i, c in enumerate(d["ctrls"]):
            color = f"C{i}"
            sel = [r for r in rows if r["shape"] == s and r["controller"] == c]
            g_of = {id(r): plants.from_spec(r["plant"]).param("gamma") for r in sel}
            # the line breaks at censored γ (no number to connect)
            pts = sorted((g_of[id(r)], r["boundary"] if r["bracket"] == "bracketed" else np.nan) for r in sel)
            if any(np.isfinite(a) for _, a in pts):
                g, a = zip(*pts)
                mk, ls, ms = {"open": ("o", "-", 5), "linear": ("s", "-", 5), "gs-exact": ("D", "--", 7),
                              "gs-table": ("o", ":", 4)}.get(c, ("o", "-", 5))
                ax.semilogy(g, a, marker=mk, ls=ls, ms=ms, mfc="none" if c == "gs-exact" else color, color=color,
                            label=c)
            up = [(g_of[id(r)], r["boundary"]) for r in sel if r["bracket"] == "stable_at_max"]
            if up:
                g, a = zip(*up)
                ax.semilogy(g, a, "^", color=color, ms=9, mfc="none", label=f"{c}: stable at the top (A* ≥ {a[0]:g})")
            down = [g_of[id(r)] for r in sel if r["bracket"] == "unstable_at_min"]
            if down:
                ax.semilogy(down, [amp_min] * len(down), "v", color=color, ms=9, mfc="none",
                            label=f"{c}: unstable at the bottom (A* < {amp_min:g})")
        ax.set_xlabel("γ")
        ax.set_ylabel("boundary amplitude A* (u₀ = A*·shape)")
        ax.set_title(f"shape {s} (accurate scheme n = 100, T = 10)", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.set_ylim(amp_min / 2, None)
    handles = {}
    for ax in axes[0]:
        for hd, lb in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lb, hd)
    fig.legend(list(handles.values()), list(handles.keys()), loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.13, 1, 1))
    save_figure(fig, path, "report", dpi=100)
    plt.close(fig)


def _tightened_table(d) -> list[str]:
    """Printed vs tightened vs sharp theory Ω₀ per plant, against the largest empirical Ω(u₀)* of the sweep."""
    md = ["", "### Printed, tightened and sharp constants", "",
          "Tightened = the corrected chain with the a-priori kernel bounds replaced by the measured sups of "
          f"this plant (and l = -β), `optimal_c(..., variant='tightened')`, best over B_ν ∈ {list(d['B_list_tight'])}. "
          "Sharp = Lemma S ([docs/sharp_roa.md](../docs/sharp_roa.md)), certified in Arb for the exact kernel "
          "(gs-exact) at B_ν = 0.1 and its best (b, c); at ε = 0 the two approaches' sharp regions are the same "
          "(their code paths agree; a test checks it), so one column shows both. "
          "Gap = log10(largest Ω(u₀) at an empirical boundary over shapes and feedback controllers) − log10 Ω₀.", "",
          "| plant | largest Ω(u₀)* (controller, shape) | log10 Ω₀ FK printed | FK tightened | GO printed | "
          "GO tightened | sharp (both) | gap FK tightened | gap GO tightened | gap sharp |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for spec, tight in d["theory_tight"].items():
        rows = [r for r in d["rows"] if r["plant"] == spec and r["status"] == "ok" and r["controller"] != "open"
                and r.get("Omega0_boundary") is not None]
        best = max(rows, key=lambda r: r["Omega0_boundary"], default=None)
        printed = d["theory"].get(spec, {})

        def lg(th, ap):
            v = (th or {}).get(ap)
            return None if not v else float(v["Omega0"]["log10"])

        emp = None if best is None else math.log10(best["Omega0_boundary"])
        gaps = [None if emp is None or lg(tight, ap) is None else emp - lg(tight, ap)
                for ap in ("full-kernel", "gain-only")]
        sharp = lg(d.get("theory_sharp", {}).get(spec), "gain-only")
        gap_sharp = None if emp is None or sharp is None else emp - sharp
        where = "—" if best is None else f"{_fmt(best['Omega0_boundary'], '.3g')} ({best['controller']}, {best['shape']})"
        md.append(f"| {spec} | {where} | {_fmt(lg(printed, 'full-kernel'), '.2f')} | "
                  f"{_fmt(lg(tight, 'full-kernel'), '.2f')} | {_fmt(lg(printed, 'gain-only'), '.2f')} | "
                  f"{_fmt(lg(tight, 'gain-only'), '.2f')} | {_fmt(sharp, '.2f')} | {_fmt(gaps[0], '.1f')} | "
                  f"{_fmt(gaps[1], '.1f')} | {_fmt(gap_sharp, '.1f')} |")
    errs = [e for th in list(d["theory_tight"].values()) + list(d.get("theory_sharp", {}).values())
            for e in th.get("errors", [])]
    if errs:
        md += ["", "Tightened or sharp chains that failed (recorded, not hidden): " + "; ".join(errs)]
    return md


def _fig_theory(d, path):
    """The gap in decades, log10 Ω(u₀ at the empirical boundary) − log10 Ω₀, per γ and
    approach: the largest empirical Ω(u₀)* over shapes and feedback controllers (bars span
    smallest to largest), against printed, tightened and sharp (Lemma S) constants."""
    rows = [r for r in d["rows"] if r["status"] == "ok" and r["Omega0_boundary"] and r["controller"] != "open"]
    gam = sorted({plants.from_spec(r["plant"]).param("gamma") for r in rows})
    panels = (("theory", "printed"), ("theory_tight", "tightened")) + ((("theory_sharp", "sharp"),)
                                                                         if d.get("theory_sharp") else ())
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.4))
    for ax, (key, variant) in zip(axes, panels):
        for j, (approach, color) in enumerate((("full-kernel", "tab:blue"), ("gain-only", "tab:orange"))):
            lo, hi, gs = [], [], []
            for g in gam:
                sp = roa_studies.spec(g)
                th = d[key].get(sp, {})
                best = th.get(approach) if th.get("status") == "ok" else None
                emp = [math.log10(r["Omega0_boundary"]) for r in rows if r["plant"] == sp]
                if best is None or not emp:
                    continue
                gs.append(g)
                lo.append(min(emp) - float(best["Omega0"]["log10"]))
                hi.append(max(emp) - float(best["Omega0"]["log10"]))
            if gs:
                off = (j - 0.5) * 0.25
                x = np.array(gs) + off
                ax.bar(x, np.array(hi) - np.array(lo), bottom=lo, width=0.22, color=color, alpha=0.35)
                which = "Lemma S" if variant == "sharp" else f"Theorem {'3' if approach == 'full-kernel' else '5'}"
                ax.plot(x, hi, "o-", color=color, label=f"{approach} ({which})")
                for xi, v in zip(x, hi):
                    ax.annotate(f"{v:.0f}", (xi, v), textcoords="offset points", xytext=(0, 4), ha="center", fontsize=7)
        ax.set_xlabel("γ")
        ax.set_ylabel("gap: log10 Ω(u₀)* − log10 Ω₀  [decades]")
        ax.set_title(f"{variant} constants (best c, B_ν)" if variant != "sharp" else
                     "sharp (Lemma S, certified, best (b, c), B_ν = 0.1)", fontsize=9)
        ax.set_xticks(gam)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_ylim(0, None)
    fig.suptitle("How many decades the empirical region (accurate scheme, n = 100, T = 10) exceeds the guaranteed Ω₀; "
                 "dot = largest over shapes/controllers, bar = smallest to largest", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=100)
    plt.close(fig)


def _fig_bands(d, path):
    """Every evaluation of the scanned boundary points against the amplitude: ● stable, × unstable;
    the band [first failure, last success] shaded where they interleave, else the bracket."""
    res = [r for r in d["bvn"].results if r.status == "ok" and r.band is not None and r.band.lo is not None]
    if not res:
        return False
    fig, axes = plt.subplots(len(res), 1, figsize=(8.5, 0.9 * len(res) + 1.2), squeeze=False)
    for ax, r in zip(axes[:, 0], res):
        b = r.band
        lo_w, hi_w = (b.scan_lo, b.scan_hi) if b.scan_lo is not None else (b.lo * 0.99, b.hi * 1.01)
        ev = [e for e in r.evaluations if lo_w * 0.999 <= e.amplitude <= hi_w * 1.001]
        ok = [e.amplitude for e in ev if e.stable]
        bad = [e.amplitude for e in ev if not e.stable]
        ax.axvspan(b.lo, b.hi, color="tab:orange" if b.interleaved else "tab:gray", alpha=0.3, lw=0)
        ax.plot(ok, [0] * len(ok), "o", color="tab:green", ms=4, label="stable")
        ax.plot(bad, [0] * len(bad), "x", color="tab:red", ms=5, label="unstable")
        s_ = r.point.settings
        g = plants.from_spec(r.point.plant).param("gamma")
        lab = f"γ = {g:g}, {s_.scheme}" + (f" n = {s_.n}" if s_.scheme == "accurate" else
                                           f", kernel {s_.kernel or 'notebook'}")
        ax.set_yticks([])
        ax.set_ylabel(lab, rotation=0, ha="right", va="center", fontsize=8)
        ax.set_xlim(lo_w, hi_w)
        ax.tick_params(axis="x", labelsize=7)
        ax.text(1.01, 0.5, ("band" if b.interleaved else "bracket") + f"\n[{b.lo:.6g},\n {b.hi:.6g}]",
                transform=ax.transAxes, fontsize=7, va="center")
    axes[0, 0].legend(fontsize=7, loc="upper left", ncol=2)
    axes[-1, 0].set_xlabel("amplitude A of u₀ = A (T = 10)")
    fig.suptitle("Scanned boundaries: orange = stable and unstable amplitudes interleave (a band), "
                 "gray = a sharp bracket", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=100)
    plt.close(fig)
    return True


def _fig_convergence(d, path):
    fig, ax = plt.subplots(figsize=(6, 4.2))
    marks = "osD^vx"
    for i, st in enumerate((d["conv_closed"], d["conv_self"], *d["conv_const"])):
        ax.loglog(st.ns, st.errors, marker=marks[i % len(marks)], ls="-", mfc="none", label=st.name)
    ns = np.array(d["conv_closed"].ns, dtype=float)
    ax.loglog(ns, d["conv_closed"].errors[0] * (ns[0] / ns) ** 2, "k:", label="h² guide")
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    all_ns = sorted({n for st in (d["conv_closed"], d["conv_self"], *d["conv_const"]) for n in st.ns})
    ax.xaxis.set_major_locator(FixedLocator(all_ns))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xticklabels([str(n) for n in all_ns])
    ax.set_xlabel("n (h = dt = 1/n)")
    ax.set_ylabel("max nodal error / successive difference")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------------------
# Markdown
# ---------------------------------------------------------------------------


def _fmt(v, f=".4g"):
    return "—" if v is None else format(v, f)


def _verdict_table(d) -> list[str]:
    hz = d["horizons"]
    lines = ["| γ | u₀ | controller | scheme | " + " | ".join(f"T={h:g}" for h in hz) + " | settles at t | blow-up at t |",
             "|---|---|---|---|" + "---|" * len(hz) + "---|---|"]
    for cv in d["case_verdicts"]:
        v = cv.verdicts
        marks = ["stable" if s else "**fail**" for s in v.stable]
        lines.append(f"| {cv.gamma:g} | {cv.amplitude:g} | {cv.controller} | {cv.scheme} | " + " | ".join(marks)
                     + f" | {_fmt(v.settle_time, '.3g')} | {_fmt(v.blew_up_at, '.4g')} |")
    return lines


def _boundary_of(res, gamma, scheme, n=None, horizon=None, kernel=None):
    for r in res.results:
        p = r.point
        if (plants.from_spec(p.plant).param("gamma") == gamma and p.settings.scheme == scheme
                and p.settings.kernel == kernel
                and (n is None or p.settings.n == n) and (horizon is None or p.criterion.horizon == horizon)):
            return r
    return None


def _boundary_text(r) -> str:
    if r is None:
        return "—"
    if r.status != "ok":
        return "failed"
    if r.bracket == "unstable_at_min":
        return f"< {r.point.amp_min:g}"
    if r.bracket == "stable_at_max":
        return f"≥ {r.point.amp_max:g}"
    return f"{r.boundary:.5g}"


def _band_text(r) -> str:
    """The boundary of a scanned point: a band when stable and unstable amplitudes interleave."""
    if r is None or r.status != "ok":
        return _boundary_text(r)
    b = r.band
    if r.bracket != "bracketed" or b is None or b.first_failure is None or b.last_success is None:
        return _boundary_text(r)
    if b.interleaved:
        return f"band [{b.first_failure:.6g}, {b.last_success:.6g}]"
    return f"[{b.last_success:.6g}, {b.first_failure:.6g}]"


def _n_convergence_text(d) -> list[str]:
    out = []
    for g in (3.0, 5.0):
        acc = sorted((r for r in d["bvn"].results if r.point.settings.scheme == "accurate" and r.band
                      and r.band.lo is not None
                      and plants.from_spec(r.point.plant).param("gamma") == g), key=lambda r: r.point.settings.n)
        if len(acc) >= 2:
            los = [r.band.lo for r in acc]
            his = [r.band.hi for r in acc]
            spread = (max(his) / min(los) - 1) * 100
            inter = [r.point.settings.n for r in acc if r.band.interleaved]
            out.append(f"- γ = {g:g}: over n = {[r.point.settings.n for r in acc]} the boundary lies in "
                       f"[{min(los):.6g}, {max(his):.6g}] (spread {spread:.2f} % of the union of the bands; "
                       f"bisection tolerance {acc[0].point.rtol * 100:g} %, scan resolution "
                       f"{acc[0].band.resolution * 100:.2g} %); "
                       + (f"stable and unstable amplitudes interleave at n = {inter}." if inter else
                          "no interleaving was found in the scan window."))
    evals = [(r, e) for r in d["bvn"].results for e in r.evaluations]
    late = max((e.blew_up_at for _, e in evals if e.blew_up_at is not None), default=None)
    out.append(f"- Near the boundary the runs linger before deciding: the latest blow-up among these "
               f"{len(d['bvn'].results)} points (horizon 10) came at t = {_fmt(late, '.3g')}.")
    return out


def _findings(d) -> list[str]:
    out = []
    cv = {(c.gamma, c.amplitude, c.controller, c.scheme): c.verdicts for c in d["case_verdicts"]}
    hz = d["horizons"]
    for g, a in ((3.0, 0.39), (5.0, 0.05)):
        for scheme in ("paper", "accurate n=200"):
            v = cv[(g, a, "gs-exact", scheme)]
            fails = [h for h, s in zip(hz, v.stable) if not s]
            holds = ("at no horizon in " + ", ".join(f"{h:g}" for h in hz)) if not fails else \
                ("for horizons T ≤ " + f"{max(fails):g}" if v.settle_time is not None else "at every horizon")
            out.append(f"- GS (exact kernel), γ = {g:g}, u₀ = {a:g}, {scheme} scheme: the paper's 'fails' holds "
                       f"{holds} (Ω drops below 1 % of Ω(u₀) for good at t = {_fmt(v.settle_time, '.3g')}; "
                       f"blow-up: {_fmt(v.blew_up_at, '.4g')}).")
    for g, a in ((3.0, 0.37), (5.0, 0.03)):
        for scheme in ("paper", "accurate n=200"):
            v = cv[(g, a, "gs-exact", scheme)]
            out.append(f"- GS, γ = {g:g}, u₀ = {a:g}, {scheme}: stable at T = 10: {v.stable[hz.index(10.0)]}.")
    if 4.0 in hz:
        for scheme in ("paper", "accurate n=200"):
            lin, gs = cv[(3.0, 0.38, "linear", scheme)], cv[(3.0, 0.38, "gs-exact", scheme)]
            j = hz.index(4.0)
            out.append(f"- γ = 3, u₀ = 0.38 (Fig. `gainScheduleLinear`, left, where the paper calls the linear "
                       f"controller poor next to GS), {scheme}: Ω(u(4)) = {_fmt(lin.omega_at[j], '.3g')} (linear) vs "
                       f"{_fmt(gs.omega_at[j], '.3g')} (GS); blow-up linear {_fmt(lin.blew_up_at, '.4g')}, "
                       f"GS {_fmt(gs.blew_up_at, '.4g')}.")
    for a in (0.03, 0.04, 0.05):
        for scheme in ("paper", "accurate n=200"):
            v = cv[(5.0, a, "linear", scheme)]
            out.append(f"- linear, γ = 5, u₀ = {a:g}, {scheme}: blow-up at t = {_fmt(v.blew_up_at, '.4g')}, "
                       f"stable at T = 10: {v.stable[hz.index(10.0)]}.")
    for g in (3.0, 5.0):
        n_max = max(r.point.settings.n or 0 for r in d["bvn"].results)
        acc = _boundary_of(d["bvn"], g, "accurate", n=n_max)
        pap = _boundary_of(d["bvn"], g, "paper")
        pap_k = _boundary_of(d["bvn"], g, "paper", kernel="trapezoid")
        acc_l = [r for r in d["rows"] if r["controller"] == "linear" and r["shape"] == "const"
                 and plants.from_spec(r["plant"]).param("gamma") == g]
        lin = acc_l[0]["boundary"] if acc_l else None
        out.append(f"- boundary amplitude (const, T = 10), γ = {g:g}, GS: accurate scheme (n = {n_max}, dt = h = "
                   f"1/{n_max}, bisection to {acc.point.rtol * 100:g} %, scan resolution "
                   f"{_fmt(acc.band.resolution * 100 if acc.band and acc.band.resolution else None, '.2g')} %): "
                   f"**{_band_text(acc)}**; paper scheme (dt = 1e-4) {_band_text(pap)} (with the trapezoid kernel "
                   f"instead of the notebook recursion: {_band_text(pap_k)}); linear feedback (accurate, n = 100, "
                   f"bisection to 1 %) A* = {_fmt(lin, '.4g')}.")
    # one number for the γ = 3 GS boundary: the other tables measure the same thing more coarsely
    acc3 = _boundary_of(d["bvn"], 3.0, "accurate", n=max(r.point.settings.n or 0 for r in d["bvn"].results))
    others = []
    for label, r in (("the γ-sweep (n = 100, 1 %)", next((x for x in d["sweep"].results if x.point.controller == "gs-exact"
                                                          and x.point.shape == "const"
                                                          and plants.from_spec(x.point.plant).param("gamma") == 3.0),
                                                         None)),
                     ("the horizon table (n = 200, 0.5 %, T = 10)", _boundary_of(d["bvh"], 3.0, "accurate", horizon=10.0))):
        if r is not None and r.boundary is not None:
            others.append(f"{label}: [{r.boundary:.5g}, {r.unstable_at:.5g}]")
    if acc3 is not None and acc3.band is not None and acc3.band.lo is not None:
        out.append(f"- the γ = 3 GS boundary, reconciled: **{_band_text(acc3)}** (accurate scheme, n = "
                   f"{acc3.point.settings.n}, dt = 1/{acc3.point.settings.n}, T = 10, ‖u‖_L2 > 100 blow-up, "
                   f"Ω(T) ≤ 1 % Ω(u₀)); the coarser bisections elsewhere in this report bracket the same boundary "
                   f"at their own grid and tolerance — " + "; ".join(others) + ".")
    bs = d["blowup"]
    out.append(f"- blow-up criterion ‖u‖_L2 > {bs.blowup_l2:g} (grid-independent; the accurate scheme's ‖u‖ converges at "
               f"second order): γ = {bs.gamma:g}, u₀ = {bs.amplitude:g}, {bs.controller} blows up at t = "
               + ", ".join(f"{_fmt(t, '.4g')} (n = {n})" for n, t in zip(bs.ns, bs.t_l2))
               + f"; the old rule Ω > {bs.blowup_omega:g} gives "
               + ", ".join(f"{_fmt(t, '.4g')} (n = {n})" for n, t in zip(bs.ns, bs.t_omega)) + ".")
    ab = d["above"]
    se = [a for a in ab if a.outcome == "settled_elsewhere"]
    verb = "most runs do not blow up but settle" if 2 * len(se) > len(ab) else \
        ("some runs do not blow up but settle" if se else "no run settles")
    out.append(f"- above the linear controller's γ = 3 boundary {verb} on a second "
               f"equilibrium: " + ", ".join(
                   f"u₀ = {a.amplitude:g}: {a.outcome.replace('_', ' ')}"
                   + (f" (u(0, T) = {a.u0_final:.4g}, ‖u(T)‖ = {a.l2_final:.3g})" if a.outcome == 'settled_elsewhere'
                      else (f" at t = {a.blew_up_at:.3g}" if a.blew_up_at is not None else "")) for a in ab)
               + f" (accurate scheme, T = 10; {len(se)} of {len(ab)} settle elsewhere). 'Settled elsewhere' is its own "
               "outcome: not converged, no blow-up, u(0, t) and ‖u‖ within 10 % of their level over the last 2 time "
               "units, and ‖u(T)‖ ≥ ‖u₀‖.")
    j = d["jump"]
    out.append(f"- constant initial data are incompatible with the feedback: γ = {j.gamma:g}, u₀ = {j.amplitude:g} "
               f"gives u₀(1) = {j.u0_at_1:g} but U(0) = {j.U0:.4g} (jump {abs(j.u0_at_1 - j.U0):.4g}); "
               f"max_t Ω over t ∈ [0, 2]: " + ", ".join(f"n={n}: {o:.4g}" for n, o in zip(j.ns, j.omega_max))
               + f" (Ω(u₀) = {j.omega_initial:.4g}; the accurate scheme's Ω is the broken H¹ norm, the jump left out, "
               "so it converges). The true H¹ norm Ω of the theorems is infinite along these trajectories while the "
               "jump is inside the domain, and the jump never leaves for good (it returns to x = 1 each time it "
               "reaches x = 0, with the size the kernel's jump in ν gives it), so Theorems 3/5 do not apply to the "
               "paper's own cases.")
    open_ok = [r for r in d["rows"] if r["controller"] == "open" and r["status"] == "ok"
               and r["bracket"] != "unstable_at_min"]
    for r in open_ok:
        out.append(f"- the open loop itself is locally stable for {r['plant']} (shape {r['shape']}: "
                   f"A* = {_fmt(r['boundary'], '.4g')}), so the sweep over γ ∈ [3, 8] mixes plants that need "
                   "no feedback near 0 with plants that do.")
    ok = [r for r in d["rows"] if r["status"] == "ok" and theory_log10(r, "full-kernel", "ratio") is not None]
    if ok:
        fk = [theory_log10(r, "full-kernel", "ratio") for r in ok]
        go = [g for g in (theory_log10(r, "gain-only", "ratio") for r in ok) if g is not None]
        out.append(f"- conservatism: Ω(u₀) at the empirical boundary exceeds the theorems' Ω₀ by 10^{min(fk):.0f} "
                   f"to 10^{max(fk):.0f} (full-kernel, Theorem 3)"
                   + (f" and 10^{min(go):.0f} to 10^{max(go):.0f} (gain-only, Theorem 5)" if go else "") + ".")
    return out


def write(out_dir: pathlib.Path, quick: bool) -> list[pathlib.Path]:
    """Compute (:func:`workbench.studies.roa.compute`) and write ``roa.md``, its figures,
    ``roa_data.json`` and ``roa_summary.json``."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    d = compute(quick)
    files = _figures(d, out_dir)
    md = _md_cases(d, quick) + _md_boundaries(d) + _md_theory(d) + _md_jump_and_convergence(d)
    f = out_dir / "roa.md"
    write_text(f, "\n".join(md) + "\n", "report")
    files.append(f)
    data = _data(d)
    f = out_dir / "roa_data.json"
    write_text(f, json.dumps(data, allow_nan=False, separators=(",", ":")), "report")
    files.append(f)
    f = out_dir / "roa_summary.json"
    write_text(f, json.dumps({"version": 1, "headline": _headline(data["rows"])}, allow_nan=False, indent=1) + "\n", "report")
    files.append(f)
    return files


def _figures(d: dict, out_dir: pathlib.Path) -> list[pathlib.Path]:
    """The report's figures (drawn from the computed ``d``), in the page's order."""
    files = []
    f = out_dir / "roa_openloop.png"
    _fig_surfaces(d["open"], [(3.0, 0, "γ = 3, u₀ = 0.38"), (5.0, 0, "γ = 5, u₀ = 0.04")], f,
                  "Open loop (U = 0), paper scheme: a limit cycle")
    files.append(f)
    save(plot_omega([(f"γ = {g:g}", r.t, r.omega[0]) for g, r in d["open"].items()],
                    title="open loop: Ω(u(t)) (paper scheme)"), out_dir / "roa_openloop_omega.png")
    files.append(out_dir / "roa_openloop_omega.png")
    f = out_dir / "roa_gs_paper_cases.png"
    _fig_surfaces(d["gs_paper"], [(3.0, 0, "GS γ = 3, u₀ = 0.37"), (3.0, 2, "GS γ = 3, u₀ = 0.39"),
                                  (5.0, 0, "GS γ = 5, u₀ = 0.03"), (5.0, 2, "GS γ = 5, u₀ = 0.05")], f,
                  "Gain scheduling with the exact kernel, paper scheme (Fig. gainScheduleROA)")
    files.append(f)
    f = out_dir / "roa_linear_paper_cases.png"
    _fig_surfaces(d["lin_paper"], [(3.0, 1, "linear γ = 3, u₀ = 0.38"), (5.0, 1, "linear γ = 5, u₀ = 0.04")], f,
                  "Linear feedback k(·, 0), paper scheme (Fig. gainScheduleLinear)")
    files.append(f)
    f = out_dir / "roa_cases_omega.png"
    _fig_cases(d, f)
    files.append(f)
    f = out_dir / "roa_boundary_vs_gamma.png"
    _fig_sweep(d, f)
    files.append(f)
    f = out_dir / "roa_theory.png"
    _fig_theory(d, f)
    files.append(f)
    f = out_dir / "roa_convergence.png"
    _fig_convergence(d, f)
    files.append(f)
    f = out_dir / "roa_bands.png"
    if _fig_bands(d, f):
        files.append(f)
    return files


def _md_cases(d: dict, quick: bool) -> list[str]:
    """The page's head, findings, the open loop and the paper's linear / gain-scheduled cases."""
    crit = ("stable = no blow-up (‖u‖_L2 ≤ 100: a grid-independent norm) and Ω(u(T)) ≤ 0.01·Ω(u₀); "
            "a failure is *blew up*, *settled elsewhere* (on another equilibrium) or *not settled*")
    md = ["# Regions of attraction: simulation against Theorems 3 and 5", "",
          f"Generated by `workbench report roa{' --quick' if quick else ''}`. Criterion everywhere: {crit}, "
          "over the stated horizon T. Paper scheme = the notebook's Euler/upwind on 100 nodes, dt = 1e-4, "
          "notebook kernel recursion; accurate scheme = characteristics at CFL 1, trapezoid source and "
          "boundary law on the smooth pieces, both one-sided values kept at the node carrying the jump of the "
          "incompatible data, kernel applied just before and after the jump reaches x = 0, project kernel solver "
          "(second order on the paper's constant data too; see the convergence section). Every number here is "
          "deterministic: rows of a batch run independently in the compiled loop, so threads do not change them.", "",
          "## Findings", ""] + _findings(d) + [""]
    md += ["## Open loop", "", "![open loop](roa_openloop.png)", "", "![open-loop Ω](roa_openloop_omega.png)", ""]
    for g, r in d["open"].items():
        late = r.omega[0, r.t >= 5]
        md.append(f"- γ = {g:g}: Ω(u₀) = {r.omega_initial[0]:.4g}; for t ∈ [5, 10] Ω stays in "
                  f"[{np.nanmin(late):.3g}, {np.nanmax(late):.3g}] (no decay, no blow-up).")
    md += ["", "## Linear vs gain-scheduled feedback at the paper's cases", "",
           "![GS](roa_gs_paper_cases.png)", "", "![linear](roa_linear_paper_cases.png)", "",
           "![Ω](roa_cases_omega.png)", "", "Verdict against the horizon T (settle time = last time Ω > 1 % Ω(u₀)):", ""]
    md += _verdict_table(d) + [""]
    return md


def _md_boundaries(d: dict) -> list[str]:
    """The boundary amplitude against the horizon and the grid (with the bands)."""
    md = []
    md += ["## Boundary amplitude against the horizon and the grid", "",
           "| γ | scheme | " + " | ".join(f"A*(T={h:g})" for h in d["bvh_horizons"]) + " |",
           "|---|---|" + "---|" * len(d["bvh_horizons"])]
    for g in (3.0, 5.0):
        for scheme in sorted({r.point.settings.scheme for r in d["bvh"].results}):
            vals = [_boundary_of(d["bvh"], g, scheme, horizon=h) for h in d["bvh_horizons"]]
            md.append(f"| {g:g} | {scheme} | " + " | ".join(_boundary_text(v) for v in vals) + " |")
    md += ["", f"Bisection to hi/lo ≤ 1 + {d['bvn'].results[0].point.rtol:g}, then {d['bvn_scan']} amplitudes evenly "
           f"spaced over [lo·(1 − {d['bvn_width']:g}), hi·(1 + {d['bvn_width']:g})]; first failure = smallest "
           "unstable amplitude tried, last success = largest stable one. Where first failure < last success the "
           "stable and unstable amplitudes interleave and the boundary is that band; otherwise it lies in "
           "[last success, first failure].", "",
           "| γ | scheme | kernel | n | dt | bisection [lo, hi] | first failure | last success | boundary | "
           "scan resolution | outcomes of the failures |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in d["bvn"].results:
        s_ = r.point.settings
        b = r.band
        outc = {}
        for e in r.evaluations:
            if not e.stable:
                outc[e.outcome] = outc.get(e.outcome, 0) + 1
        md.append(f"| {plants.from_spec(r.point.plant).param('gamma'):g} | {s_.scheme} | "
                  f"{s_.kernel or ('notebook' if s_.scheme == 'paper' else 'trapezoid')} | {s_.n or 99} | "
                  f"{_fmt(s_.dt if s_.scheme == 'paper' and s_.dt else (1e-4 if s_.scheme == 'paper' else 1 / s_.n), '.3g')} | "
                  f"[{_fmt(r.boundary, '.6g')}, {_fmt(r.unstable_at, '.6g')}] | "
                  f"{_fmt(b.first_failure if b else None, '.6g')} | {_fmt(b.last_success if b else None, '.6g')} | "
                  f"{_band_text(r)} | {_fmt(b.resolution * 100 if b and b.resolution else None, '.2g')} % | "
                  + ", ".join(f"{k}: {v}" for k, v in sorted(outc.items(), key=lambda kv: str(kv[0]))) + " |")
    md += ["", "![bands](roa_bands.png)", ""] + _n_convergence_text(d)
    return md


def _md_theory(d: dict) -> list[str]:
    """The boundary against γ, and the empirical Ω at the boundary against the theorems' Ω₀."""
    md = []
    md += ["", "## Boundary amplitude against γ (accurate scheme, n = 100, T = 10, bisection to 1 %)", "",
           "![boundary vs gamma](roa_boundary_vs_gamma.png)", "", "## Empirical against theoretical Ω", "",
           f"Theory: `workbench.constants.optimal_c` (printed constants) at the best c, maximised over "
           f"B_ν ∈ {list(d['B_list'])}; gap = log10 Ω(u₀ at A*) − log10 Ω₀, in decades. M = smallest constant with "
           "Ω(u(t)) ≤ M Ω(u₀) e^{−ct/2} on the sampled boundary run, at that approach's c.", "",
           "![theory](roa_theory.png)", "",
           "| plant | shape | controller | bracket | A* | Ω(u₀)* | log10 Ω₀ FK (c, B_ν) | log10 Ω₀ GO (c, B_ν) | "
           "gap FK (decades) | gap GO (decades) | M FK | M GO |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in d["rows"]:
        if r["status"] != "ok":
            md.append(f"| {r['plant']} | {r['shape']} | {r['controller']} | FAILED: {r['error']} |||||||||")
            continue
        th = {ap: r["theory"][ap] or {} for ap in ("full-kernel", "gain-only")}
        fk, go = (f"{_fmt(theory_log10(r, ap, 'Omega0'), '.2f')} ({_fmt(th[ap].get('c'), '.3g')}, "
                  f"{_fmt(th[ap].get('B_nu'), 'g')})" for ap in ("full-kernel", "gain-only"))
        md.append(f"| {r['plant']} | {r['shape']} | {r['controller']} | {r['bracket']} | {_fmt(r['boundary'])} | "
                  f"{_fmt(r['Omega0_boundary'])} | {fk} | {go} | {_fmt(theory_log10(r, 'full-kernel', 'ratio'), '.1f')} | "
                  f"{_fmt(theory_log10(r, 'gain-only', 'ratio'), '.1f')} | {_fmt(th['full-kernel'].get('M'), '.3g')} | "
                  f"{_fmt(th['gain-only'].get('M'), '.3g')} |")
    md += _tightened_table(d)
    th_status = {sp: th.get("status") for sp, th in d["theory"].items()}
    if any(s != "ok" for s in th_status.values()):
        md += ["", f"Theory unavailable for some plants: {th_status}"]
    return md


def _md_jump_and_convergence(d: dict) -> list[str]:
    """The compatibility jump of constant data, the accurate scheme's convergence, blow-up times."""
    md = []
    j = d["jump"]
    md += ["", "## The compatibility jump of constant initial data", "",
           f"γ = {j.gamma:g}, u₀ = {j.amplitude:g}, {j.controller}: u₀(1) = {j.u0_at_1:g}, U(0) = {j.U0:.6g}. "
           "max_t Ω over t ∈ [0, 2] on the accurate scheme (broken H¹ norm: the carried jump is left out of "
           "‖u_x‖², so the values converge with n; a scheme that smears the jump over a cell adds ≈ jump²/h):", "",
           "| n | max Ω | increment over the previous n |", "|---|---|---|"]
    md += [f"| {n} | {o:.5g} | {_fmt(o - j.omega_max[i - 1] if i else None, '.4g')} |"
           for i, (n, o) in enumerate(zip(j.ns, j.omega_max))]
    md += ["", "## Convergence of the accurate scheme", "", "![convergence](roa_convergence.png)", ""]
    for st in (d["conv_closed"], d["conv_self"], *d["conv_const"]):
        md.append(f"- {st.name}: n = {list(st.ns)}, errors = {[float(f'{e:.3g}') for e in st.errors]}, "
                  f"observed orders = {[round(o, 2) for o in st.orders]}")
    md += ["", "Constant (incompatible) initial data, the paper's cases: the jump rides on x + t = m; the scheme keeps "
           "both one-sided values at its node, integrates the source and the boundary law over the smooth pieces, and "
           "applies the kernel at u(0, m⁻) and at u(0, m⁺) when the jump reaches x = 0, so the state and the trace "
           "u(0, t) self-converge at second order past two arrivals (T = 2.5; differences between successive grids "
           "on the coarse nodes / time levels). Before this, the quadrature across the jump made these runs first "
           "order (the γ = 5 GS boundary moved 0.034846 → 0.035052 over n = 100 … 1600)."]
    bs = d["blowup"]
    md += ["", "### Blow-up times against the grid", "",
           f"γ = {bs.gamma:g}, u₀ = {bs.amplitude:g}, {bs.controller}, accurate scheme:", "",
           f"| n | t (‖u‖_L2 > {bs.blowup_l2:g}) | t (Ω > {bs.blowup_omega:g}, the old rule) |", "|---|---|---|"]
    md += [f"| {n} | {_fmt(a, '.4g')} | {_fmt(b, '.4g')} |" for n, a, b in zip(bs.ns, bs.t_l2, bs.t_omega)]
    return md


def _data(d: dict) -> dict:
    """``roa_data.json``: the rows, the theory and every table's numbers."""
    return {"version": 1, "rows": d["rows"], "theory": d["theory"], "theory_tightened": d["theory_tight"],
            "theory_sharp": d.get("theory_sharp", {}),
            "case_verdicts": [{"gamma": c.gamma, "amplitude": c.amplitude, "controller": c.controller,
                               "scheme": c.scheme, "horizons": list(c.verdicts.horizons),
                               "stable": list(c.verdicts.stable), "settle_time": c.verdicts.settle_time,
                               "blew_up_at": c.verdicts.blew_up_at} for c in d["case_verdicts"]],
            "boundary_vs_horizon": [r.to_json() for r in d["bvh"].results],
            "boundary_vs_n": [r.to_json() for r in d["bvn"].results],
            "blowup_times": {"gamma": d["blowup"].gamma, "amplitude": d["blowup"].amplitude, "ns": list(d["blowup"].ns),
                             "t_l2": list(d["blowup"].t_l2), "t_omega": list(d["blowup"].t_omega),
                             "blowup_l2": d["blowup"].blowup_l2, "blowup_omega": d["blowup"].blowup_omega},
            "outcomes_above_linear_gamma3": [vars(a) for a in d["above"]],
            "convergence_constant_data": [{"name": c.name, "ns": list(c.ns), "differences": list(c.errors),
                                           "orders": list(c.orders)} for c in d["conv_const"]]}


def _headline(rows) -> list[list[str]]:
    """Index rows: the gs-exact constant-data boundary per γ and its gap to Ω₀ (decades)."""
    out = []
    for r in rows:
        if r["controller"] != "gs-exact" or r["shape"] != "const" or r["status"] != "ok" or r["boundary"] is None:
            continue
        fk, go = theory_log10(r, "full-kernel", "ratio"), theory_log10(r, "gain-only", "ratio")
        gap = (f"{fk:.1f} / {go:.1f} decades above Ω₀ (full-kernel / gain-only, printed)"
               if fk is not None and go is not None else "")
        out.append([f"gs-exact boundary, {r['plant']}, u₀ = A (scheme {r['scheme']}, n = {r['n']})",
                    f"A* = {r['boundary']:.4g}, Ω(u₀)* = {r['Omega0_boundary']:.3g}", gap + " ([roa](roa.md))"])
    return out
