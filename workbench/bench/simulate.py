"""Benchmark of the simulator and the ROA sweeps (issue targets; a printed table, never a test).

Targets (one core unless stated):

* the paper's GS run with the exact kernel, 100 nodes, dt = 1e-5, T = 4 (400 000 steps;
  the notebook spent ≈177 s on kernel solves alone): ``gs-exact`` ≤ 5 s, ``gs-table`` ≤ 3 s;
* 64 trajectories batched, dt = 1e-4, T = 10: ≤ 20 s;
* an ROA sweep of 6 γ × 3 shapes × 4 controllers: ≤ 10 min on the 2-core machine.

Also shown: the numpy reference engine per step (why the loop is compiled) and the
notebook's kernel recursion per solve (re-implemented in ``bench.kernels``), both
extrapolated to 400 000 steps.  The first compiled call of a session includes numba's
load of its on-disk cache; a warm-up run precedes every timing.
"""

from __future__ import annotations

import time

import numpy as np

from .. import plants, roa
from ..simulate import controllers as ctl
from ..simulate import grid, initial_condition, simulate
from .kernels import notebook_loop


def _time(fn, repeat: int = 1) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run(quick: bool) -> str:
    p3 = plants.chebyshev(3.0)
    x = grid("paper")
    u0 = initial_condition("const:0.37", x)
    T_paper = 0.4 if quick else 4.0
    steps = int(round(T_paper / 1e-5))
    rows = []
    simulate(p3, "gs-exact", u0, scheme="paper", dt=1e-5, T=0.01)  # warm-up (numba cache load)
    for name, target in (("gs-exact", 5.0), ("gs-table", 3.0), ("linear", None), ("open", None)):
        t = _time(lambda: simulate(p3, name, u0, scheme="paper", dt=1e-5, T=T_paper))
        scale = 400_000 / steps
        rows.append((f"paper GS run, {name}, numba, {steps} steps", t, t * scale,
                     f"≤ {target:g} s" if target else ""))
    n_np = 500 if quick else 2000
    t = _time(lambda: simulate(p3, "gs-exact", u0, scheme="paper", dt=1e-5, T=n_np * 1e-5, engine="numpy"))
    rows.append((f"paper GS run, gs-exact, numpy reference, {n_np} steps", t, t * 400_000 / n_np, "(reference)"))
    beta = p3.beta(x, 0.37)
    m = 200
    t = _time(lambda: [notebook_loop(beta, 0.01) for _ in range(m)]) / m
    rows.append(("notebook kernel recursion, one solve at n = 100", t, t * 400_000, "paper: ≈177 s"))

    batch = 8 if quick else 64
    T_b = 1.0 if quick else 10.0
    U0 = np.array([initial_condition(f"random:{s}:0.2", x) for s in range(batch)])
    for name, target in (("gs-exact", 20.0), ("gs-table", None), ("linear", None)):
        t = _time(lambda: simulate(p3, name, U0, scheme="paper", dt=1e-4, T=T_b))
        scale = (64 / batch) * (10.0 / T_b)
        rows.append((f"{batch} trajectories batched, {name}, dt = 1e-4, T = {T_b:g}", t, t * scale,
                     f"≤ {target:g} s" if target else ""))

    gammas = (3.0, 5.0) if quick else (3.0, 4.0, 5.0, 6.0, 7.0, 8.0)
    shapes = ("const",) if quick else ("const", "sin:1", "random:1")
    ctrls = ("linear", "gs-exact") if quick else ("open", "linear", "gs-exact", "gs-table")
    specs = [plants.to_spec(plants.chebyshev(g)) for g in gammas]
    n_pts = len(gammas) * len(shapes) * len(ctrls)
    full = 72 / n_pts
    sweeps = [("accurate n = 100", roa.SimSettings("accurate", 100))]
    if not quick:
        sweeps.append(("paper dt = 1e-4", roa.SimSettings("paper", None)))
    for label, s in sweeps:
        pts = roa.sweep_points(specs, shapes, ctrls, settings=s, criterion=roa.Criterion(10.0, 1e-2))
        t0 = time.perf_counter()
        res = roa.roa_sweep(pts, workers=2, progress=False)
        t = time.perf_counter() - t0
        sims = sum(len(r.evaluations) for r in res.results)
        rows.append((f"ROA sweep {len(gammas)}γ×{len(shapes)} shapes×{len(ctrls)} ctrls, {label}, 2 processes "
                     f"({sims} runs, {len(res.failed)} failed)", t, t * full, "≤ 600 s"))
    if not quick:
        from distributed import LocalCluster

        pts = roa.sweep_points(specs, shapes, ctrls, settings=roa.SimSettings("accurate", 100))
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
            t0 = time.perf_counter()
            res = roa.roa_sweep(pts, scheduler=cl.scheduler_address, progress=False)
            t = time.perf_counter() - t0
        rows.append((f"ROA sweep, accurate n = 100, Dask LocalCluster 2 workers ({len(res.failed)} failed)", t, t,
                     "≤ 600 s"))

    w = max(len(r[0]) for r in rows)
    lines = [f"{'case':<{w}}  {'measured s':>11}  {'full size s':>11}  target",
             "-" * (w + 40)]
    for name, t, est, target in rows:
        lines.append(f"{name:<{w}}  {t:>11.3f}  {est:>11.2f}  {target}")
    lines.append("")
    lines.append("'full size' = the measured time scaled to the issue's size (400k steps, 64 trajectories × T = 10, "
                 "72 ROA points); equal to the measured time when the run already has that size.")
    return "\n".join(lines)
