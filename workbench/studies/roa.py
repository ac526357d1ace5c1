"""The studies behind the ``roa`` report (computing only; ``report/roa.py`` draws them).

* the paper's cases (Section X, Figs. `gs-openloop`, `gainScheduleROA`, `gainScheduleLinear`):
  γ = 3 with u₀ ∈ {0.37, 0.38, 0.39}, γ = 5 with u₀ ∈ {0.03, 0.04, 0.05}, open loop at
  0.38 / 0.04, linear vs gain-scheduled feedback, on both schemes, with the verdict at
  several horizons (the paper calls 0.39 and 0.05 failures without naming a horizon);
* the boundary amplitude against the horizon;
* the compatibility jump of constant initial data: u₀(1) = A but the feedback sets
  u(1, 0⁺) = U(0) = ∫₀¹ k(1-y, A) A dy, so the solution has a jump travelling at speed 1
  and Ω(u(t)) (an H¹ norm, eq. `u_norm_def`) is infinite until the jump leaves; on a grid
  its ‖u_x‖² part grows like jump²/h.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from .. import plants, roa
from . import convergence
from ..simulate import controllers as ctl
from ..simulate import initial, schemes
from ..simulate.run import simulate

PAPER_CASES = {3.0: (0.37, 0.38, 0.39), 5.0: (0.03, 0.04, 0.05)}
OPEN_LOOP_CASES = {3.0: 0.38, 5.0: 0.04}
PAPER_SETTINGS = roa.SimSettings(scheme="paper", n=None)


def spec(gamma: float) -> str:
    return plants.to_spec(plants.chebyshev(gamma))


def open_loop_runs(T: float = 10.0) -> dict:
    """The open-loop runs of Fig. `gs-openloop` (paper scheme), with the state recorded."""
    out = {}
    x = schemes.grid("paper")
    for g, a in OPEN_LOOP_CASES.items():
        out[g] = simulate(plants.chebyshev(g), "open", initial.initial_condition(f"const:{a}", x), scheme="paper",
                          T=T, record_state=True)
    return out


def paper_case_runs(controller: str, T: float = 10.0) -> dict:
    """The three amplitudes of each γ under ``controller`` on the paper scheme (state recorded)."""
    out = {}
    x = schemes.grid("paper")
    for g, amps in PAPER_CASES.items():
        u0 = np.array([initial.initial_condition(f"const:{a}", x) for a in amps])
        out[g] = simulate(plants.chebyshev(g), controller, u0, scheme="paper", T=T, record_state=True)
    return out


@dataclass(frozen=True)
class CaseVerdict:
    gamma: float
    amplitude: float
    controller: str
    scheme: str
    verdicts: roa.HorizonVerdicts


def paper_case_verdicts(horizons, settings_list, controllers=("linear", "gs-exact"),
                        fraction: float = 1e-2) -> list[CaseVerdict]:
    """Verdict at each horizon for every paper case, controller and scheme setting."""
    out = []
    for s in settings_list:
        for g, amps in PAPER_CASES.items():
            for c in controllers:
                pt = roa.RoaPoint(spec(g), "const", c, settings=s, criterion=roa.Criterion(max(horizons), fraction))
                for a in amps:
                    out.append(CaseVerdict(g, a, c, s.scheme if s.scheme == "paper" else f"accurate n={s.n}",
                                           roa.horizon_verdicts(pt, a, horizons)))
    return out


def boundary_vs_horizon(gammas, horizons, settings_list, controller: str = "gs-exact", shape: str = "const",
                        rtol: float = 5e-3, workers: int | None = None) -> roa.RoaResult:
    """Bisection boundary for each (γ, horizon, scheme setting)."""
    pts = [roa.RoaPoint(spec(g), shape, controller, settings=s, criterion=roa.Criterion(T), rtol=rtol)
           for s in settings_list for g in gammas for T in horizons]
    return roa.roa_sweep(pts, workers=workers)


def boundary_vs_n(gammas, ns, controller: str = "gs-exact", shape: str = "const", rtol: float = 2e-3,
                  workers: int | None = None, include_paper: bool = True, scan: int = 0,
                  scan_width: float = 0.005) -> roa.RoaResult:
    """Bisection boundary on the accurate scheme for each grid n (is the ROA converged in n?),
    and on the paper scheme with its own and with the project's kernel; with ``scan`` > 0 a
    fine scan around each result turns it into a band (``roa.Band``)."""
    kw = dict(rtol=rtol, scan=scan, scan_width=scan_width)
    pts = [roa.RoaPoint(spec(g), shape, controller, settings=roa.SimSettings("accurate", n), **kw)
           for g in gammas for n in ns]
    if include_paper:
        pts += [roa.RoaPoint(spec(g), shape, controller, settings=PAPER_SETTINGS, **kw) for g in gammas]
        # the paper scheme with the project's kernel: separates the kernel recursion's error
        # from the scheme's numerical diffusion
        pts += [roa.RoaPoint(spec(g), shape, controller, settings=roa.SimSettings("paper", None, kernel="trapezoid"),
                             **kw) for g in gammas]
    return roa.roa_sweep(pts, workers=workers)


@dataclass(frozen=True)
class BlowupStudy:
    """Blow-up time of one case against n under the ‖u‖_L2 criterion and the old Ω > 1e8 rule."""

    gamma: float
    amplitude: float
    controller: str
    ns: tuple[int, ...]
    t_l2: tuple[float | None, ...]
    t_omega: tuple[float | None, ...]
    blowup_l2: float
    blowup_omega: float


def blowup_time_study(gamma: float = 3.0, amplitude: float = 0.39, controller: str = "gs-exact",
                      ns=(100, 200, 400, 800), T: float = 10.0, blowup_l2: float = 100.0,
                      blowup_omega: float = 1e8) -> BlowupStudy:
    p = plants.chebyshev(gamma)
    tl, to = [], []
    for n in ns:
        u0 = np.full(n + 1, amplitude)
        a = simulate(p, controller, u0, scheme="accurate", n=n, T=T, blowup_l2=blowup_l2)
        b = simulate(p, controller, u0, scheme="accurate", n=n, T=T, blowup_l2=1e300, blowup_omega=blowup_omega)
        tl.append(None if np.isnan(a.blew_up_at[0]) else float(a.blew_up_at[0]))
        to.append(None if np.isnan(b.blew_up_at[0]) else float(b.blew_up_at[0]))
    return BlowupStudy(gamma, amplitude, controller, tuple(ns), tuple(tl), tuple(to), blowup_l2, blowup_omega)


@dataclass(frozen=True)
class OutcomeRow:
    amplitude: float
    outcome: str
    u0_final: float | None
    l2_final: float | None
    blew_up_at: float | None


def outcomes_above(gamma: float = 3.0, controller: str = "linear", amplitudes=(0.42, 0.45, 0.5, 0.6, 0.8),
                   n: int = 200, T: float = 10.0) -> list[OutcomeRow]:
    """What runs above a boundary do: blow up, or settle on another equilibrium."""
    p = plants.chebyshev(gamma)
    u0 = np.array([np.full(n + 1, a) for a in amplitudes])
    r = simulate(p, controller, u0, scheme="accurate", n=n, T=T)

    def fin(v):
        v = float(v)
        return v if np.isfinite(v) else None

    return [OutcomeRow(float(a), r.outcome(i), fin(r.u_final[i, 0]) if r.outcome(i) != "blew_up" else None,
                       fin(r.l2_final[i]) if r.outcome(i) != "blew_up" else None,
                       None if np.isnan(r.blew_up_at[i]) else float(r.blew_up_at[i]))
            for i, a in enumerate(amplitudes)]


@dataclass(frozen=True)
class JumpStudy:
    """Compatibility jump of u₀ = A and the growth of max_t Ω with the grid."""

    gamma: float
    amplitude: float
    controller: str
    u0_at_1: float
    U0: float
    ns: tuple[int, ...]
    omega_max: tuple[float, ...]
    omega_initial: float


def jump_study(gamma: float = 3.0, amplitude: float = 0.37, controller: str = "gs-exact",
               ns=(100, 200, 400, 800), T: float = 2.0) -> JumpStudy:
    """max_t Ω against n.  The accurate scheme carries the jump with both one-sided values and
    its Ω is the broken H¹ norm (the jump left out), so max Ω converges; the true H¹ norm of
    the solution is infinite while the jump is inside the domain."""
    plant = plants.chebyshev(gamma)
    n_ref = ns[-1]
    x = schemes.grid("accurate", n_ref)
    u0 = np.full((1, n_ref + 1), amplitude)
    bound = ctl.bind(ctl.Controller(controller), plant, "accurate", x)
    k = bound.kernel(np.array([amplitude]), plant.beta(x[None, :], np.array([[amplitude]])), plant)
    U0 = float(schemes.trapezoid_boundary(k, u0, 1.0 / n_ref, end=u0[:, -1])[0])
    oms = []
    for n in ns:
        r = simulate(plant, controller, np.full(n + 1, amplitude), scheme="accurate", n=n, T=T)
        oms.append(float(r.omega_max[0]))
    return JumpStudy(gamma, amplitude, controller, amplitude, U0, tuple(ns), tuple(oms), 2 * amplitude**2)


# ---------------------------------------------------------------------------
# Everything the roa report shows
# ---------------------------------------------------------------------------


def _log(msg: str) -> None:
    print(f"[roa] {msg}", file=sys.stderr, flush=True)


def compute(quick: bool) -> dict:
    """Everything the report shows (no plotting)."""
    d: dict = {"quick": quick}
    _log("open loop and paper cases")
    d["open"] = open_loop_runs(T=10.0)
    d["gs_paper"] = paper_case_runs("gs-exact", T=10.0)
    d["lin_paper"] = paper_case_runs("linear", T=10.0)
    horizons = (1.0, 2.0, 3.0, 4.0, 6.0, 10.0) if quick else (1.0, 2.0, 3.0, 4.0, 6.0, 10.0, 20.0, 40.0)
    acc = roa.SimSettings("accurate", 200)
    d["horizons"] = horizons
    d["case_verdicts"] = paper_case_verdicts(horizons, [PAPER_SETTINGS, acc])

    _log("boundary vs horizon")
    hz = (2.0, 10.0) if quick else (2.0, 4.0, 10.0, 20.0)
    d["bvh_horizons"] = hz
    d["bvh"] = boundary_vs_horizon(
        (3.0, 5.0), hz, [roa.SimSettings("accurate", 200)] + ([] if quick else [PAPER_SETTINGS]))

    _log("boundary vs grid (bisection, then a fine scan: bands)")
    d["bvn_scan"] = 9 if quick else 41
    d["bvn_width"] = 0.005
    d["bvn"] = boundary_vs_n((3.0, 5.0), (100, 200) if quick else (100, 200, 400), include_paper=not quick,
                                         scan=d["bvn_scan"], scan_width=d["bvn_width"])

    _log("blow-up times and outcomes above the boundary")
    d["blowup"] = blowup_time_study(ns=(100, 200) if quick else (100, 200, 400, 800), T=5.0)
    d["above"] = outcomes_above(amplitudes=(0.45, 0.6) if quick else (0.42, 0.45, 0.5, 0.6, 0.8),
                                            n=100 if quick else 200)

    _log("sweep over gamma")
    gammas = (3.0, 5.0) if quick else (3.0, 4.0, 5.0, 6.0, 7.0, 8.0)
    shapes = ("const",) if quick else ("const", "sin:1", "random:1")
    ctrls = ("linear", "gs-exact") if quick else ("open", "linear", "gs-exact", "gs-table")
    d["gammas"], d["shapes"], d["ctrls"] = gammas, shapes, ctrls
    pts = roa.sweep_points([spec(g) for g in gammas], shapes, ctrls,
                           settings=roa.SimSettings("accurate", 100), criterion=roa.Criterion(10.0, 1e-2))
    d["sweep"] = roa.roa_sweep(pts)

    _log("theory (constants engine)")
    B_list = (0.1,) if quick else (0.01, 0.05, 0.1, 0.2, 0.5, 1.0)
    d["B_list"] = B_list
    d["theory"] = {spec(g): roa.theory_omega0(plants.chebyshev(g), B_list) for g in gammas}
    d["rows"] = roa.summary_rows(d["sweep"], d["theory"])
    d["B_list_tight"] = (0.1,) if quick else (0.01, 0.1)
    d["theory_tight"] = {spec(g): roa.theory_omega0(plants.chebyshev(g), d["B_list_tight"], "tightened")
                         for g in gammas}
    _log("sharp region (Lemma S, docs/sharp_roa.md)")
    d["theory_sharp"] = {spec(g): roa.theory_sharp(plants.chebyshev(g), 0.1) for g in (gammas[:1] if quick else gammas)}

    _log("jump and convergence studies")
    d["jump"] = jump_study(ns=(100, 200, 400) if quick else (100, 200, 400, 800))
    d["conv_closed"] = convergence.closed_form_convergence(ns=(25, 50, 100) if quick else (25, 50, 100, 200, 400))

    def u0_compatible(x):  # zeroth-order compatible smooth data (see tests/test_simulate.py)
        return 0.2 * (1 - x) ** 3 * np.cos(2 * x) + 0.2 * _compat_c() * x**3

    d["conv_self"] = convergence.self_convergence(plants.chebyshev(3.0), u0_compatible,
                                                  ns=(50, 100, 200) if quick else (50, 100, 200, 400, 800),
                                                  name="self-convergence, Chebyshev γ = 3, gs-exact, T = 0.6")
    ns_c = (50, 100, 200) if quick else (50, 100, 200, 400, 800)
    d["conv_const"] = [convergence.constant_data_convergence(g, a, ns=ns_c, T=2.5, norm=norm)
                       for g, a in ((3.0, 0.37), (5.0, 0.03)) for norm in ("state", "trace")]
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
