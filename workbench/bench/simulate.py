"""Benchmark of the simulator and the ROA sweeps (issue targets; a printed table, never a test).

Targets (issues 11/12; the 2-core development machine):

* the paper's GS run with the exact kernel, 100 nodes, dt = 1e-5, T = 4 (400 000 steps;
  the notebook spent ≈177 s on kernel solves alone): ``gs-exact`` ≤ 5 s, ``gs-table`` ≤ 3 s;
* 64 trajectories batched, gs-exact, dt = 1e-4, T = 10: ≤ 10 s (rows run in parallel
  threads of the compiled loop; was 27 s);
* the paper-scheme ROA sweep of 6 γ × 3 shapes × 4 controllers: ≤ 30 s (was 70 s);
* the accurate-scheme sweep of the same points: ≤ 600 s (processes and Dask);
* issue 43: the same 64 batched gs-exact trajectories on the accurate scheme (n = 100, T = 10):
  ≤ 10 s; and a formula plant (``--beta``, the compiled interpreter of ``simulate._program``)
  within 1.5× of the chebyshev plant's time per step, at n = 100 and n = 800, and at n = 400
  with T = 5.  The formula is the chebyshev β itself, ``5*cos((3+nu)*acos(x))``, so both runs
  take the same trajectory and the ratio is the interpreter's cost alone (a second table).

Measured once for issue 23 at full size (2-core machine, load 0.9 → 3.1): 64 batched
gs-exact trajectories 27.0 s wall, 30.9 s CPU — 4.83 µs CPU per step and trajectory, the same
as one trajectory alone (4.75 µs), so the batch scales; the target would need ≤ 3.1 µs on two
free cores: missed on CPU (CPU / 2 = 15.5 s), and on that run the job had 57 % of the two
cores.  The paper-scheme ROA sweep (72 points): 121 s wall, 122 s CPU, 639 simulations × 0.19 s
CPU, gs-exact's 176 of them 55 % of the CPU: missed on CPU (CPU / 2 = 61 s, 2× the target) and
its two processes ran about one core's worth.  The per-step CPU time measured then is 1.9× the
2.5 µs below: on a shared machine CPU time grows too (shared caches, hyper-threads), so compare
µs per step on a quiet machine before calling it a regression.  The ``note`` column says which
of the two (CPU, or the cores' share) decides each target.

What made the runs faster (measured in CPU time per step and trajectory, which the load
of a shared machine changes little): rows in parallel (``prange``, ×2 on 2 free cores; the
one-row runs of a sweep stay on the calling thread), a branch-free polynomial cos that
numba vectorises for the β row (0.88 → 0.25 µs per row of 100), four partial sums in the
kernel recursion (2.5 → 2.0 µs per solve), and, on the paper scheme, no copy of a fixed or
tabulated kernel row, one pass for Ω and ‖u‖, and a multiplication by 1/h: gs-exact
3.9 → 2.5 µs, linear / gs-table 0.67 → 0.51 µs per step and trajectory.  The parallel
layout won for the batch; a first try at vectorising across trajectories (a micro-benchmark
of the kernel recursion) was no faster and was not pursued.

Also shown: the numpy reference engine per step (why the loop is compiled) and the
notebook's kernel recursion per solve (re-implemented in ``bench.kernels``), both
extrapolated to 400 000 steps.  Every wall time is printed with the CPU time of the
process and the load average, since other jobs share the cores: a target is judged on
the wall time.  A warm-up run precedes every timing (numba's on-disk cache load).
"""

from __future__ import annotations

import os
import time

import numpy as np

from .. import plants, roa
from ..simulate import grid, initial_condition, simulate
from ..kernels import notebook_loop


def _time(fn, repeat: int = 1) -> tuple[float, float]:
    best = (float("inf"), float("inf"))
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        best = min(best, (time.perf_counter() - t0, time.process_time() - c0))
    return best


def _load() -> str:
    try:
        return "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        return "load average unknown"


def _note(est: float, quiet: float, target: float, cores: int, wall: float, cpu: float, detail: str,
          load: str) -> str:
    """Why a target is met or missed, from this run's numbers: the CPU the work took (its own
    cost, which the load changes little) against the wall time the shared cores gave it."""
    share = cpu / (cores * wall) if wall > 0 else float("nan")  # 1.0: the work had all its cores
    head = f"{detail}; " if detail else ""
    if est <= target:
        return head + f"met with {target - est:.1f} s to spare"
    if quiet <= target:
        return (head + f"missed on the wall clock only: its CPU time / {cores} cores is {quiet:.1f} s ≤ {target:g} s, "
                f"but it got {share:.0%} of {cores} cores ({load}): other jobs held the rest")
    short = f"; it also got only {share:.0%} of {cores} cores ({load})" if share < 0.9 else ""
    return (head + f"missed on CPU: even with {cores} free cores its CPU time needs {quiet:.1f} s, "
            f"{quiet / target:.2f}× the target{short}")


def run(quick: bool) -> str:
    loads = [_load()]
    p3 = plants.chebyshev(3.0)
    x = grid("paper")
    u0 = initial_condition("const:0.37", x)
    T_paper = 0.4 if quick else 4.0
    steps = int(round(T_paper / 1e-5))
    rows = []  # (case, wall, cpu, full-size estimate, target or None)
    simulate(p3, "gs-exact", u0, scheme="paper", dt=1e-5, T=0.01)  # warm-up (numba cache load)
    for name, target in (("gs-exact", 5.0), ("gs-table", 3.0), ("linear", None), ("open", None)):
        t, c = _time(lambda: simulate(p3, name, u0, scheme="paper", dt=1e-5, T=T_paper))
        scale = 400_000 / steps
        rows.append((f"paper GS run, {name}, numba, {steps} steps", t, c, t * scale, target,
                     f"{c / steps * 1e6:.2f} µs CPU per step"))
    n_np = 500 if quick else 2000
    t, c = _time(lambda: simulate(p3, "gs-exact", u0, scheme="paper", dt=1e-5, T=n_np * 1e-5, engine="numpy"))
    rows.append((f"paper GS run, gs-exact, numpy reference, {n_np} steps", t, c, t * 400_000 / n_np, None))
    beta = p3.beta(x, 0.37)
    m = 200
    t, c = _time(lambda: [notebook_loop(beta, 0.01) for _ in range(m)])
    rows.append(("notebook kernel recursion (Python), one solve at n = 100, × 400 000", t / m, c / m,
                 t / m * 400_000, None))

    batch = 16 if quick else 64
    T_b = 1.0 if quick else 10.0
    U0 = np.array([initial_condition(f"random:{s}:0.2", x) for s in range(batch)])
    simulate(p3, "gs-exact", U0[:2], scheme="paper", dt=1e-4, T=0.01)  # warm-up of the parallel loop
    for name, target in (("gs-exact", 10.0), ("gs-table", None), ("linear", None)):
        t, c = _time(lambda: simulate(p3, name, U0, scheme="paper", dt=1e-4, T=T_b))
        scale = (64 / batch) * (10.0 / T_b)
        per = c / (batch * round(T_b / 1e-4)) * 1e6
        rows.append((f"{batch} trajectories batched, {name}, dt = 1e-4, T = {T_b:g}", t, c, t * scale, target,
                     f"{per:.2f} µs CPU per step and trajectory"))
    xa = grid("accurate", 100)
    Ua = np.array([initial_condition(f"random:{s}:0.2", xa) for s in range(batch)])
    simulate(p3, "gs-exact", Ua[:2], scheme="accurate", n=100, T=0.1)  # warm-up
    T_a = 2.0 if quick else 10.0
    t, c = _time(lambda: simulate(p3, "gs-exact", Ua, scheme="accurate", n=100, T=T_a))
    per = c / (batch * round(T_a * 100)) * 1e6
    rows.append((f"{batch} trajectories batched, gs-exact, accurate n = 100, T = {T_a:g}", t, c,
                 t * (64 / batch) * (10.0 / T_a), 10.0, f"{per:.2f} µs CPU per step and trajectory"))
    loads.append(_load())

    gammas = (3.0, 5.0) if quick else (3.0, 4.0, 5.0, 6.0, 7.0, 8.0)
    shapes = ("const",) if quick else ("const", "sin:1", "random:1")
    ctrls = ("linear", "gs-exact") if quick else ("open", "linear", "gs-exact", "gs-table")
    specs = [plants.to_spec(plants.chebyshev(g)) for g in gammas]
    n_pts = len(gammas) * len(shapes) * len(ctrls)
    full = 72 / n_pts
    for label, s, target in (("paper dt = 1e-4", roa.SimSettings("paper", None), 30.0),
                             ("accurate n = 100", roa.SimSettings("accurate", 100), 600.0)):
        pts = roa.sweep_points(specs, shapes, ctrls, settings=s, criterion=roa.Criterion(10.0, 1e-2))
        t0, c0 = time.perf_counter(), time.process_time()
        res = roa.roa_sweep(pts, workers=2, progress=False)
        t = time.perf_counter() - t0
        c = sum(r.cpu_s for r in res.results)  # the workers' CPU time
        sims = sum(len(r.evaluations) for r in res.results)
        rows.append((f"ROA sweep {len(gammas)}γ×{len(shapes)} shapes×{len(ctrls)} ctrls, {label}, 2 processes "
                     f"({sims} runs, {len(res.failed)} failed)", t, c, t * full, target,
                     f"{sims} runs × {c / max(sims, 1):.3g} s CPU each; wall − CPU/2 = {t - c / 2:.1f} s "
                     "(process start, imports, idle tail)"))
    if not quick:
        from distributed import LocalCluster

        pts = roa.sweep_points(specs, shapes, ctrls, settings=roa.SimSettings("accurate", 100))
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
            t0, c0 = time.perf_counter(), time.process_time()
            res = roa.roa_sweep(pts, scheduler=cl.scheduler_address, progress=False)
            t = time.perf_counter() - t0
            c = sum(r.cpu_s for r in res.results)
        rows.append((f"ROA sweep, accurate n = 100, Dask LocalCluster 2 workers ({len(res.failed)} failed)", t, c, t,
                     600.0))
    loads.append(_load())

    w = max(len(r[0]) for r in rows)
    lines = [f"{'case':<{w}}  {'wall s':>9}  {'CPU s':>9}  {'full size s':>11}  {'quiet est. s':>12}  "
             f"{'target s':>8}  {'verdict (wall / quiet est.)':<27}  note", "-" * (w + 150)]
    for name, t, c, est, target, *detail in rows:
        cores = 2 if ("batched" in name or "sweep" in name) else 1
        quiet = c * (est / t if t > 0 else 1.0) / cores
        if target is None:
            verdict, tgt, note = "", "", ""
        else:
            verdict = ("met" if est <= target else "MISSED") + " / " + ("met" if quiet <= target else "missed")
            tgt = f"≤ {target:g}"
            note = _note(est, quiet, target, cores, t, c, detail[0] if detail else "", loads[-1])
        lines.append(f"{name:<{w}}  {t:>9.3f}  {c:>9.3f}  {est:>11.2f}  {quiet:>12.2f}  {tgt:>8}  {verdict:<27}  {note}")
    lines += ["", "'full size' = the wall time scaled to the issue's size (400k steps, 64 trajectories × T = 10, "
              "72 ROA points); equal to the wall time when the run already has that size. A target is met when "
              "the full-size wall time is at most the target; 'quiet est.' = the CPU time scaled the same way and divided by the "
              "cores the job can use (2 for batched runs and sweeps): what a quiet machine would give. CPU s = CPU time of the work (all threads; "
              "for sweeps the sum over the worker processes): on 2 free cores a parallel job's wall time is about "
              "CPU s / 2.",
              "note: why a target is met or missed — the work's CPU time divided by the cores it can use says what it "
              "costs; the share of those cores it got (CPU / (cores × wall)) says how much the other jobs took.",
              f"machine: {os.cpu_count()} cores; " + " → ".join(loads) + " (start → after the batched runs → end). "
              "With other jobs on the cores the wall times are longer than on a quiet machine.", ""]
    lines += formula_table(quick)
    return "\n".join(lines)


FORMULA = "5*cos((3+nu)*acos(x))"  # the chebyshev plant γ = 3, A = 5, as a formula
# (n, controller, T): n = 100 runs longer, so the run's fixed costs do not swamp 500 short steps
FORMULA_CASES = ((100, "linear", 20.0), (800, "linear", 5.0), (100, "gs-exact", 20.0), (800, "gs-exact", 5.0),
                 (400, "linear", 5.0), (400, "gs-exact", 5.0))
FORMULA_TARGET = 1.5


def formula_table(quick: bool) -> list[str]:
    """A formula plant against the chebyshev plant it equals, one trajectory, accurate scheme:
    CPU µs per step (best of three runs, the two plants alternating, so a change of load hits
    both; one trajectory runs on the calling thread, so its CPU time is its own, which other
    jobs on the cores change less than the wall time)."""
    cheb = plants.chebyshev(3.0, 5.0)
    formula = plants.expression(FORMULA)
    head = (f"formula plant {FORMULA!r} (compiled interpreter) vs the chebyshev plant (its own compiled formula), "
            "accurate scheme, one trajectory u₀ = sin:1:0.2; CPU µs per step, best of 3 alternating runs; "
            f"target: ratio ≤ {FORMULA_TARGET:g}")
    lines = [head, f"{'n':>5}  {'controller':<9}  {'T':>4}  {'steps':>6}  {'chebyshev µs':>12}  {'formula µs':>10}  "
             f"{'ratio':>6}  {'target':>6}  verdict", "-" * 86]
    for n, ctrl, T in FORMULA_CASES:
        T = min(T, 1.0) if quick else T
        x = grid("accurate", n)
        u0 = initial_condition("sin:1:0.2", x)
        best = {"chebyshev": float("inf"), "formula": float("inf")}
        steps = 0
        for p in (cheb, formula):
            simulate(p, ctrl, u0, scheme="accurate", n=n, T=0.05)  # warm-up (the compiled loop's cache)
        for _ in range(3):
            for key, p in (("chebyshev", cheb), ("formula", formula)):
                c0 = time.process_time()
                r = simulate(p, ctrl, u0, scheme="accurate", n=n, T=T)
                best[key] = min(best[key], time.process_time() - c0)
                assert r.engine == "numba", r.engine_note  # a fallback would time the numpy loop
                steps = r.steps
        us = {k: v / steps * 1e6 for k, v in best.items()}
        ratio = us["formula"] / us["chebyshev"]
        verdict = "met" if ratio <= FORMULA_TARGET else "MISSED"
        lines.append(f"{n:>5}  {ctrl:<9}  {T:>4g}  {steps:>6}  {us['chebyshev']:>12.2f}  {us['formula']:>10.2f}  "
                     f"{ratio:>6.2f}  {'≤ ' + format(FORMULA_TARGET, 'g'):>6}  {verdict}")
    lines += ["", "CPU µs per step include the run's fixed costs (binding the controller, records, the final norms); at "
              "n = 800 with gs-exact the O(n²) kernel solve dominates both plants. " + _load() + "."]
    return lines
