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

Default size: about 2–4 minutes on the 2-core development machine (``--quick``: well under
a minute).  Computing is in ``workbench.roa``, ``workbench.studies.roa`` and
``workbench.studies.convergence``; this module tabulates and draws.
"""

from __future__ import annotations

import json
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .. import plants, roa  # noqa: E402
from ..studies import convergence  # noqa: E402
from ..studies import roa as roa_studies  # noqa: E402
from ..simulate.plot import plot_omega  # noqa: E402


def _log(msg: str) -> None:
    print(f"[roa] {msg}", file=sys.stderr, flush=True)


def compute(quick: bool) -> dict:
    """Everything the report shows (no plotting)."""
    d: dict = {"quick": quick}
    _log("open loop and paper cases")
    d["open"] = roa_studies.open_loop_runs(T=10.0)
    d["gs_paper"] = roa_studies.paper_case_runs("gs-exact", T=10.0)
    d["lin_paper"] = roa_studies.paper_case_runs("linear", T=10.0)
    horizons = (1.0, 2.0, 3.0, 4.0, 6.0, 10.0) if quick else (1.0, 2.0, 3.0, 4.0, 6.0, 10.0, 20.0, 40.0)
    acc = roa.SimSettings("accurate", 200)
    d["horizons"] = horizons
    d["case_verdicts"] = roa_studies.paper_case_verdicts(horizons, [roa_studies.PAPER_SETTINGS, acc])

    _log("boundary vs horizon")
    hz = (2.0, 10.0) if quick else (2.0, 4.0, 10.0, 20.0)
    d["bvh_horizons"] = hz
    d["bvh"] = roa_studies.boundary_vs_horizon(
        (3.0, 5.0), hz, [roa.SimSettings("accurate", 200)] + ([] if quick else [roa_studies.PAPER_SETTINGS]))

    _log("boundary vs grid")
    d["bvn"] = roa_studies.boundary_vs_n((3.0, 5.0), (100, 200) if quick else (100, 200, 400), include_paper=not quick)

    _log("sweep over gamma")
    gammas = (3.0, 5.0) if quick else (3.0, 4.0, 5.0, 6.0, 7.0, 8.0)
    shapes = ("const",) if quick else ("const", "sin:1", "random:1")
    ctrls = ("linear", "gs-exact") if quick else ("open", "linear", "gs-exact", "gs-table")
    d["gammas"], d["shapes"], d["ctrls"] = gammas, shapes, ctrls
    pts = roa.sweep_points([roa_studies.spec(g) for g in gammas], shapes, ctrls,
                           settings=roa.SimSettings("accurate", 100), criterion=roa.Criterion(10.0, 1e-2))
    d["sweep"] = roa.roa_sweep(pts)

    _log("theory (constants engine)")
    B_list = (0.1,) if quick else (0.01, 0.05, 0.1, 0.2, 0.5, 1.0)
    d["B_list"] = B_list
    d["theory"] = {roa_studies.spec(g): roa.theory_omega0(plants.chebyshev(g), B_list) for g in gammas}
    d["rows"] = roa.summary_rows(d["sweep"], d["theory"])
    d["B_list_tight"] = (0.1,) if quick else (0.01, 0.1)
    d["theory_tight"] = {roa_studies.spec(g): roa.theory_omega0(plants.chebyshev(g), d["B_list_tight"], "tightened")
                         for g in gammas}

    _log("jump and convergence studies")
    d["jump"] = roa_studies.jump_study(ns=(100, 200, 400) if quick else (100, 200, 400, 800))
    d["conv_closed"] = convergence.closed_form_convergence(ns=(25, 50, 100) if quick else (25, 50, 100, 200, 400))

    def u0_compatible(x):  # zeroth-order compatible smooth data (see tests/test_simulate.py)
        return 0.2 * (1 - x) ** 3 * np.cos(2 * x) + 0.2 * _compat_c() * x**3

    d["conv_self"] = convergence.self_convergence(plants.chebyshev(3.0), u0_compatible,
                                                  ns=(50, 100, 200) if quick else (50, 100, 200, 400, 800),
                                                  name="self-convergence, Chebyshev γ = 3, gs-exact, T = 0.6")
    return d


def _compat_c() -> float:
    """c with u₀ = 0.2[(1-x)³cos 2x + c x³] satisfying u₀(1) = ∫ k(1-y, u₀(0)) u₀(y) dy (γ = 3)."""
    from .. import kernels

    p = plants.chebyshev(3.0)
    nf = 4000
    xf = np.arange(nf + 1) / nf
    kf = kernels.kernel_from_samples(p.beta(xf, 0.2), 1 / nf)[::-1]
    w = np.full(nf + 1, 1 / nf)
    w[[0, -1]] /= 2
    s = np.cos(2 * xf) * (1 - xf) ** 3
    return float(np.sum(w * kf * s) / (1 - np.sum(w * kf * xf**3)))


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
    ax.set_title(title, fontsize=9)


def _fig_surfaces(runs: dict, labels, path: pathlib.Path, suptitle: str) -> None:
    n = len(labels)
    fig = plt.figure(figsize=(5 * n, 4))
    for i, (g, r, title) in enumerate(labels):
        ax = fig.add_subplot(1, n, i + 1, projection="3d")
        _surface(ax, runs[g], r, title)
    fig.suptitle(suptitle)
    with np.errstate(over="ignore"):  # mplot3d's projection can overflow on degenerate views (seen once)
        fig.tight_layout()
        fig.savefig(path, dpi=100)
    plt.close(fig)


def _fig_cases(d, path):
    schemes_seen = sorted({cv.scheme for cv in d["case_verdicts"]}, key=lambda s: s != "paper")
    fig, axes = plt.subplots(len(schemes_seen), 2, figsize=(12, 4.0 * len(schemes_seen)), squeeze=False)
    for row, scheme in zip(axes, schemes_seen):
        for ax, g in zip(row, roa_studies.PAPER_CASES):
            for c, style in (("linear", "--"), ("gs-exact", "-")):
                for cv in d["case_verdicts"]:
                    if cv.gamma == g and cv.controller == c and cv.scheme == scheme:
                        om = np.array([np.nan if v is None else v for v in cv.verdicts.omega], dtype=float)
                        ax.semilogy(cv.verdicts.t, np.where(om > 0, om, np.nan), style,
                                    label=f"{c} u₀={cv.amplitude}")
            ax.set_title(f"γ = {g:g}, {scheme} scheme: Ω(u(t)) (curves end at blow-up)", fontsize=9)
            ax.set_xlabel("t")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _fig_sweep(d, path):
    rows = [r for r in d["rows"] if r["status"] == "ok"]
    shapes = d["shapes"]
    fig, axes = plt.subplots(1, len(shapes), figsize=(5 * len(shapes), 4), squeeze=False)
    for ax, s in zip(axes[0], shapes):
        for c in d["ctrls"]:
            pts = [(plants.from_spec(r["plant"]).params[0][1], r["boundary"]) for r in rows
                   if r["shape"] == s and r["controller"] == c and r["boundary"] is not None]
            if pts:
                g, a = zip(*sorted(pts))
                ax.semilogy(g, a, "o-", label=c)
        ax.set_xlabel("γ")
        ax.set_ylabel("boundary amplitude A*")
        ax.set_title(f"shape {s} (accurate scheme n = 100, T = 10)", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _tightened_table(d) -> list[str]:
    """Printed vs tightened theory Ω₀ per plant, against the largest empirical Ω(u₀)* of the sweep."""
    md = ["", "### Printed against tightened constants", "",
          "Tightened = the corrected chain with the a-priori kernel bounds replaced by the measured sups of "
          f"this plant (and l = -β), `optimal_c(..., variant='tightened')`, best over B_ν ∈ {list(d['B_list_tight'])}. "
          "Gap = log10(largest Ω(u₀) at an empirical boundary over shapes and feedback controllers) − log10 Ω₀.", "",
          "| plant | largest Ω(u₀)* (controller, shape) | log10 Ω₀ FK printed | FK tightened | GO printed | "
          "GO tightened | gap FK tightened | gap GO tightened |", "|---|---|---|---|---|---|---|---|"]
    for spec, tight in d["theory_tight"].items():
        rows = [r for r in d["rows"] if r["plant"] == spec and r["status"] == "ok" and r["controller"] != "open"
                and r.get("Omega0_boundary") is not None]
        best = max(rows, key=lambda r: r["Omega0_boundary"], default=None)
        printed = d["theory"].get(spec, {})

        def lg(th, ap):
            v = (th or {}).get(ap)
            return None if not v else v["log10_Omega0"]

        emp = None if best is None else math.log10(best["Omega0_boundary"])
        gaps = [None if emp is None or lg(tight, ap) is None else emp - lg(tight, ap)
                for ap in ("full-kernel", "gain-only")]
        where = "—" if best is None else f"{_fmt(best['Omega0_boundary'], '.3g')} ({best['controller']}, {best['shape']})"
        md.append(f"| {spec} | {where} | {_fmt(lg(printed, 'full-kernel'), '.2f')} | "
                  f"{_fmt(lg(tight, 'full-kernel'), '.2f')} | {_fmt(lg(printed, 'gain-only'), '.2f')} | "
                  f"{_fmt(lg(tight, 'gain-only'), '.2f')} | {_fmt(gaps[0], '.1f')} | {_fmt(gaps[1], '.1f')} |")
    errs = [e for th in d["theory_tight"].values() for e in th.get("errors", [])]
    if errs:
        md += ["", "Tightened chains that failed (recorded, not hidden): " + "; ".join(errs)]
    return md


def _fig_theory(d, path):
    rows = [r for r in d["rows"] if r["status"] == "ok" and r["Omega0_boundary"]]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for c in d["ctrls"]:
        for s in d["shapes"]:
            pts = [(dict(plants.from_spec(r["plant"]).params)["gamma"], math.log10(r["Omega0_boundary"])) for r in rows
                   if r["controller"] == c and r["shape"] == s]
            if pts:
                g, v = zip(*sorted(pts))
                ax.plot(g, v, "o-", ms=3, label=f"empirical {c}, {s}")
    for key, variant, color in (("theory", "printed", "k"), ("theory_tight", "tightened", "tab:red")):
        for approach, style in (("full-kernel", "--"), ("gain-only", ":")):
            pts = [(dict(plants.from_spec(sp).params)["gamma"], th[approach]["log10_Omega0"])
                   for sp, th in d[key].items() if th.get("status") == "ok" and th.get(approach)]
            if pts:
                g, v = zip(*sorted(pts))
                ax.plot(g, v, style, color=color, label=f"theory Ω₀, {approach}, {variant} (best c, B_ν)")
    ax.set_xlabel("γ")
    ax.set_ylabel("log10 Ω")
    ax.set_title("Ω(u₀) at the empirical boundary vs the theorems' Ω₀", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _fig_convergence(d, path):
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for st in (d["conv_closed"], d["conv_self"]):
        ax.loglog(st.ns, st.errors, "o-", label=st.name)
    ns = np.array(d["conv_closed"].ns, dtype=float)
    ax.loglog(ns, d["conv_closed"].errors[0] * (ns[0] / ns) ** 2, "k:", label="h² guide")
    ax.set_xlabel("n (h = dt = 1/n)")
    ax.set_ylabel("max nodal error / difference")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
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
        if (dict(plants.from_spec(p.plant).params)["gamma"] == gamma and p.settings.scheme == scheme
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


def _n_convergence_text(d) -> list[str]:
    out = []
    for g in (3.0, 5.0):
        acc = sorted((r for r in d["bvn"].results if r.point.settings.scheme == "accurate" and r.boundary
                      and dict(plants.from_spec(r.point.plant).params)["gamma"] == g), key=lambda r: r.point.settings.n)
        if len(acc) >= 2:
            vals = [r.boundary for r in acc]
            spread = (max(vals) / min(vals) - 1) * 100
            out.append(f"- γ = {g:g}: A* over n = {[r.point.settings.n for r in acc]} lies in "
                       f"[{min(vals):.5g}, {max(vals):.5g}] (spread {spread:.2f} %, bisection tolerance "
                       f"{acc[0].point.rtol * 100:g} %).")
    evals = [(r, e) for r in d["bvn"].results for e in r.evaluations]
    late = max((e.blew_up_at for _, e in evals if e.blew_up_at is not None), default=None)
    nonmono = sum(1 for r in d["bvn"].results
                  if any(a.stable and not b.stable and b.amplitude < a.amplitude
                         for a in r.evaluations for b in r.evaluations))
    mono = ("none of them met a stable amplitude above an unstable one" if nonmono == 0 else
            f"{nonmono} of them met a stable amplitude above an unstable one: stability is not monotone in "
            "the amplitude near the boundary, so A* is only meaningful to about the spread above")
    out.append(f"- Near the boundary the runs linger before deciding: the latest blow-up among these "
               f"{len(d['bvn'].results)} bisections (horizon 10) came at t = {_fmt(late, '.3g')}; {mono}.")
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
        acc = _boundary_of(d["bvn"], g, "accurate", n=max(r.point.settings.n or 0 for r in d["bvn"].results))
        pap = _boundary_of(d["bvn"], g, "paper")
        pap_k = _boundary_of(d["bvn"], g, "paper", kernel="accurate")
        acc_l = [r for r in d["rows"] if r["controller"] == "linear" and r["shape"] == "const"
                 and dict(plants.from_spec(r["plant"]).params)["gamma"] == g]
        lin = acc_l[0]["boundary"] if acc_l else None
        out.append(f"- boundary amplitude (const, T = 10), γ = {g:g}: GS on the accurate scheme "
                   f"A* = {_fmt(acc.boundary, '.4g')} (n = {acc.point.settings.n}), on the paper scheme "
                   f"A* = {_fmt(pap.boundary if pap else None, '.4g')} (with the project's kernel instead of the "
                   f"notebook recursion: {_fmt(pap_k.boundary if pap_k else None, '.4g')}); linear feedback "
                   f"(accurate, n = 100) "
                   f"A* = {_fmt(lin, '.4g')}.")
    j = d["jump"]
    out.append(f"- constant initial data are incompatible with the feedback: γ = {j.gamma:g}, u₀ = {j.amplitude:g} "
               f"gives u₀(1) = {j.u0_at_1:g} but U(0) = {j.U0:.4g} (jump {abs(j.u0_at_1 - j.U0):.4g}); "
               f"max_t Ω on the grid grows with n: " + ", ".join(f"n={n}: {o:.4g}" for n, o in zip(j.ns, j.omega_max))
               + f" (Ω(u₀) = {j.omega_initial:.4g}). The H¹ norm Ω of the theorems is infinite along these "
               "trajectories until the jump has left the domain, so Theorems 3/5 do not apply to the paper's own cases.")
    open_ok = [r for r in d["rows"] if r["controller"] == "open" and r["status"] == "ok"
               and r["bracket"] != "unstable_at_min"]
    for r in open_ok:
        out.append(f"- the open loop itself is locally stable for {r['plant']} (shape {r['shape']}: "
                   f"A* = {_fmt(r['boundary'], '.4g')}), so the sweep over γ ∈ [3, 8] mixes plants that need "
                   "no feedback near 0 with plants that do.")
    ok = [r for r in d["rows"] if r["status"] == "ok" and r["log10_ratio_full-kernel"] is not None]
    if ok:
        fk = [r["log10_ratio_full-kernel"] for r in ok]
        go = [r["log10_ratio_gain-only"] for r in ok if r["log10_ratio_gain-only"] is not None]
        out.append(f"- conservatism: Ω(u₀) at the empirical boundary exceeds the theorems' Ω₀ by 10^{min(fk):.0f} "
                   f"to 10^{max(fk):.0f} (full-kernel, Theorem 3)"
                   + (f" and 10^{min(go):.0f} to 10^{max(go):.0f} (gain-only, Theorem 5)" if go else "") + ".")
    return out


def write(out_dir: pathlib.Path, quick: bool) -> list[pathlib.Path]:
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    d = compute(quick)
    files = []

    f = out_dir / "roa_openloop.png"
    _fig_surfaces(d["open"], [(3.0, 0, "γ = 3, u₀ = 0.38"), (5.0, 0, "γ = 5, u₀ = 0.04")], f,
                  "Open loop (U = 0), paper scheme: a limit cycle")
    files.append(f)
    plot_omega([(f"γ = {g:g}", r.t, r.omega[0]) for g, r in d["open"].items()], out_dir / "roa_openloop_omega.png",
               title="open loop: Ω(u(t)) (paper scheme)")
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

    crit = "stable = no blow-up (Ω ≤ 1e8) and Ω(u(T)) ≤ 0.01·Ω(u₀)"
    md = ["# Regions of attraction: simulation against Theorems 3 and 5", "",
          f"Generated by `workbench report roa{' --quick' if quick else ''}`. Criterion everywhere: {crit}, "
          "over the stated horizon T. Paper scheme = the notebook's Euler/upwind on 100 nodes, dt = 1e-4, "
          "notebook kernel recursion; accurate scheme = characteristics at CFL 1, trapezoid source and "
          "boundary law, project kernel solver (second order; see the convergence section).", "",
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

    md += ["## Boundary amplitude against the horizon and the grid", "",
           "| γ | scheme | " + " | ".join(f"A*(T={h:g})" for h in d["bvh_horizons"]) + " |",
           "|---|---|" + "---|" * len(d["bvh_horizons"])]
    for g in (3.0, 5.0):
        for scheme in sorted({r.point.settings.scheme for r in d["bvh"].results}):
            vals = [_boundary_of(d["bvh"], g, scheme, horizon=h) for h in d["bvh_horizons"]]
            md.append(f"| {g:g} | {scheme} | " + " | ".join(_boundary_text(v) for v in vals) + " |")
    md += ["", "| γ | scheme | kernel | n | A* (T = 10) | A* bracket |", "|---|---|---|---|---|---|"]
    for r in d["bvn"].results:
        s_ = r.point.settings
        md.append(f"| {dict(plants.from_spec(r.point.plant).params)['gamma']:g} | {s_.scheme} | "
                  f"{s_.kernel or ('paper' if s_.scheme == 'paper' else 'accurate')} | {s_.n or 99} | "
                  f"{_boundary_text(r)} | [{_fmt(r.boundary, '.5g')}, {_fmt(r.unstable_at, '.5g')}] |")
    md += [""] + _n_convergence_text(d)

    md += ["", "## Boundary amplitude against γ (accurate scheme, n = 100, T = 10, bisection to 1 %)", "",
           "![boundary vs gamma](roa_boundary_vs_gamma.png)", "", "## Empirical against theoretical Ω", "",
           f"Theory: `workbench.constants.optimal_c` (printed constants) at the best c, maximised over "
           f"B_ν ∈ {list(d['B_list'])}; ratio = log10 Ω(u₀ at A*) − log10 Ω₀. M = smallest constant with "
           "Ω(u(t)) ≤ M Ω(u₀) e^{−ct/2} on the sampled boundary run, at that approach's c.", "",
           "![theory](roa_theory.png)", "",
           "| plant | shape | controller | bracket | A* | Ω(u₀)* | log10 Ω₀ FK (c, B_ν) | log10 Ω₀ GO (c, B_ν) | "
           "ratio FK | ratio GO | M FK | M GO |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in d["rows"]:
        if r["status"] != "ok":
            md.append(f"| {r['plant']} | {r['shape']} | {r['controller']} | FAILED: {r['error']} |||||||||")
            continue
        fk = (f"{_fmt(r['log10_Omega0_full-kernel'], '.2f')} ({_fmt(r['c_full-kernel'], '.3g')}, "
              f"{_fmt(r['B_nu_full-kernel'], 'g')})")
        go = (f"{_fmt(r['log10_Omega0_gain-only'], '.2f')} ({_fmt(r['c_gain-only'], '.3g')}, "
              f"{_fmt(r['B_nu_gain-only'], 'g')})")
        md.append(f"| {r['plant']} | {r['shape']} | {r['controller']} | {r['bracket']} | {_fmt(r['boundary'])} | "
                  f"{_fmt(r['Omega0_boundary'])} | {fk} | {go} | {_fmt(r['log10_ratio_full-kernel'], '.1f')} | "
                  f"{_fmt(r['log10_ratio_gain-only'], '.1f')} | {_fmt(r['M_full-kernel'], '.3g')} | "
                  f"{_fmt(r['M_gain-only'], '.3g')} |")
    md += _tightened_table(d)
    th_status = {sp: th.get("status") for sp, th in d["theory"].items()}
    if any(s != "ok" for s in th_status.values()):
        md += ["", f"Theory unavailable for some plants: {th_status}"]

    j = d["jump"]
    md += ["", "## The compatibility jump of constant initial data", "",
           f"γ = {j.gamma:g}, u₀ = {j.amplitude:g}, {j.controller}: u₀(1) = {j.u0_at_1:g}, U(0) = {j.U0:.6g}. "
           "max_t Ω over t ∈ [0, 2] on the accurate scheme (the increments double with n: the discrete "
           "‖u_x‖² of a jump is ≈ jump²/h):", "", "| n | max Ω | increment over the previous n |", "|---|---|---|"]
    md += [f"| {n} | {o:.5g} | {_fmt(o - j.omega_max[i - 1] if i else None, '.4g')} |"
           for i, (n, o) in enumerate(zip(j.ns, j.omega_max))]
    md += ["", "## Convergence of the accurate scheme", "", "![convergence](roa_convergence.png)", ""]
    for st in (d["conv_closed"], d["conv_self"]):
        md.append(f"- {st.name}: n = {list(st.ns)}, errors = {[float(f'{e:.3g}') for e in st.errors]}, "
                  f"observed orders = {[round(o, 2) for o in st.orders]}")
    md += ["", "For constant (incompatible) initial data the nodal error is first order (the boundary quadrature "
           "crosses the jump); what matters for the ROA is that the boundary amplitude is converged in n "
           "(section on the grid above)."]
    f = out_dir / "roa.md"
    f.write_text("\n".join(md) + "\n")
    files.append(f)

    data = {"rows": d["rows"], "theory": d["theory"], "theory_tightened": d["theory_tight"],
            "case_verdicts": [{"gamma": c.gamma, "amplitude": c.amplitude, "controller": c.controller,
                               "scheme": c.scheme, "horizons": list(c.verdicts.horizons),
                               "stable": list(c.verdicts.stable), "settle_time": c.verdicts.settle_time,
                               "blew_up_at": c.verdicts.blew_up_at} for c in d["case_verdicts"]],
            "boundary_vs_horizon": [r.to_json() for r in d["bvh"].results],
            "boundary_vs_n": [r.to_json() for r in d["bvn"].results]}
    f = out_dir / "roa_data.json"
    f.write_text(json.dumps(data, allow_nan=False, indent=1))
    files.append(f)
    return files
