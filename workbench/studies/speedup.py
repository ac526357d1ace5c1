"""The paper's Table I (kernel time vs dx) side by side, and its closed-loop timing — computed here.

Used by ``workbench bench speedup`` (a printed table) and the ``operator`` report
(``speedup.md``, ``speedup.json``, a figure).  Compute only: no drawing, no Markdown.

Part 1 — one kernel k(·, ν) at dx = 0.01, 0.001, 0.0005, 0.0001 (n = 1/dx), per method:

* ``notebook`` — the paper's "analytical" column: the notebook's first-order recursion
  written as in the notebook (a Python loop, built-in ``sum`` over a numpy slice;
  :func:`notebook_loop`, ``workbench.kernels.notebook_loop``), on β at x_1 … x_n (the notebook's
  ``spatial`` grid), compared at those points;
* ``fft``      — the project's trapezoid solver (:func:`workbench.kernels.kernel_from_samples`,
  O(n log n), second order) on x_0 … x_n;
* ``operator`` — the trained paper DeepONet (``models/paper_solver``, fitted to the true
  kernel; β read at its 100 sensors, trunk evaluated at the n points x_1 … x_n, float64,
  one CPU thread).  The paper timed a freshly built *untrained* network per dx on a GPU;
* ``table``    — ``gs-table``: k tabulated once on a ν-grid of step 0.01 (FFT solves at
  that n) and interpolated linearly in ν; the time is one lookup (the table is built once).

Errors are the max |k̂ − k| over the method's points against a converged reference
(Romberg, ~1e-11, one solve at the finest n; the coarser grids are subsets), maximised over
three cases (γ, ν) = (3, 0.333), (5, −0.777), (7, 1.234) of the paper's Chebyshev family
(off the table's ν-grid, inside the network's training range).  Times are medians of
repeats for the first case.

The **equal-accuracy** rows give each method's time to reach max error 1e-3: searched for
the FFT solver (and the table, whose rows it solves), extrapolated from the observed order
for the notebook loop (its time grows like n²), "never" for the network (its error is the
training error, independent of dx).

Part 2 — the closed loop timed like the paper's run: paper scheme, n = 100 nodes,
dt = 1e-5, T = 4 (400,000 steps; ``--quick``: T = 0.04, scaled), γ = 3, u₀ = 0.37, with
``gs-exact`` (compiled), ``gs-table`` (compiled) and ``gs-operator`` (the network trained on
the notebook's targets, ``models/paper_notebook``, on the numpy loop at ~1 ms per step, so
run to T = 0.4 and scaled), against the notebook's
reported kernel time ≈177 s (exact) and ≈101 s (operator); the per-step kernel cost of each
method × 400,000 is shown beside the wall time of the whole run.

Timings are on this machine's shared CPU cores; the load average is recorded with them.
"""

from __future__ import annotations

import os
import pathlib
import time

import numpy as np

from .. import kernels, plants
from ..kernels import notebook_loop
from ..timing import median_time as _median

PAPER_TABLE = {  # dx: (analytical s, neural operator s, speedup) — the paper's Table I
    0.01: (0.043, 0.028, 1.53),
    0.001: (2.6, 0.029, 90.0),
    0.0005: (10.0, 0.030, 333.0),
    0.0001: (245.0, 0.057, 4298.0),
}
PAPER_LOOP_S = {"gs-exact": 177.0, "gs-operator": 101.0}  # the notebook's kernel time in the closed loop
CASES = ((3.0, 0.333), (5.0, -0.777), (7.0, 1.234))
TARGET = 1e-3
TABLE_STEP = 0.01
OPERATOR_T_MAX = 0.4  # the numpy-loop gs-operator run is cut here and scaled to 400,000 steps
REPO = pathlib.Path(__file__).resolve().parents[2]
MODELS = {"solver": REPO / "models" / "paper_solver", "notebook": REPO / "models" / "paper_notebook"}


def _load() -> list[float]:
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:  # pragma: no cover - platform without getloadavg
        return []


def load_paper_model(which: str):
    """The committed paper-size network (``which`` = solver | notebook), or None if absent."""
    from ..operator.io import load_model

    path = MODELS[which]
    if not (path / "weights.safetensors").exists():
        return None, str(path)
    return load_model(path), str(path.relative_to(REPO))


def _untrained():
    import torch

    from ..operator.model import OperatorModel, paper_config

    torch.manual_seed(0)
    return OperatorModel(paper_config(), metadata={"note": "untrained"})


class _Reference:
    """Converged k on x_i = i/N for every case (Romberg), subsampled to coarser grids."""

    def __init__(self, N: int):
        self.N = N
        self.k = []
        for g, nu in CASES:
            sol = kernels.solve_kernel(plants.chebyshev(g), [nu], N, method="reference", tol=1e-11, quantities=("k",))
            self.k.append(sol.k[0])

    def on(self, case: int, n: int) -> np.ndarray:
        if self.N % n:
            raise ValueError(f"n = {n} does not divide the reference grid {self.N}")
        return self.k[case][:: self.N // n]


def _fft_err(n: int, ref: _Reference | None = None) -> float:
    errs = []
    for c, (g, nu) in enumerate(CASES):
        p = plants.chebyshev(g)
        x = np.arange(n + 1) / n
        k = kernels.kernel_from_samples(p.beta(x, nu), 1.0 / n)
        exact = ref.on(c, n) if ref is not None else kernels.solve_kernel(
            p, [nu], n, method="reference", tol=1e-11, quantities=("k",)).k[0]
        errs.append(float(np.max(np.abs(k - exact))))
    return max(errs)


def _table_rows(p, nu: float, n: int, step: float) -> tuple[np.ndarray, np.ndarray]:
    """The two table rows bracketing ν (a table of step ``step`` anchored at ν = 0) and a lookup table."""
    j = np.floor(nu / step)
    nus = np.array([j * step, (j + 1) * step])
    x = np.arange(n + 1) / n
    return nus, kernels.kernel_from_samples(p.beta(x[None, :], nus[:, None]), 1.0 / n)


def _table_err(n: int, step: float, ref: _Reference | None = None) -> float:
    from ..simulate.controllers import table_lookup

    errs = []
    for c, (g, nu) in enumerate(CASES):
        p = plants.chebyshev(g)
        nus, rows = _table_rows(p, nu, n, step)
        k = table_lookup(nus, rows, np.array([nu]))[0]
        exact = ref.on(c, n) if ref is not None else kernels.solve_kernel(
            p, [nu], n, method="reference", tol=1e-11, quantities=("k",)).k[0]
        errs.append(float(np.max(np.abs(k - exact))))
    return max(errs)


def _smallest(fn_err, lo: int = 8) -> int:
    """Smallest n (bisection over integers; errors fall monotonically here) with fn_err(n) <= TARGET."""
    hi = lo
    while fn_err(hi) > TARGET:
        lo, hi = hi, hi * 2
        if hi > 2**17:
            raise RuntimeError("error target not reached below n = 2^17")
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if fn_err(mid) <= TARGET else (mid, hi)
    return hi


def table1(quick: bool, model, model_label: str) -> dict:
    """Part 1: rows per dx, and the equal-accuracy comparison."""
    import torch

    from ..simulate.controllers import table_lookup

    dxs = (0.01, 0.001, 0.0005) if quick else (0.01, 0.001, 0.0005, 0.0001)
    ns = [int(round(1 / dx)) for dx in dxs]
    ref = _Reference(max(ns) if quick else 10_000)
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    rows = []
    try:
        for dx, n in zip(dxs, ns):
            x_all = np.arange(n + 1) / n
            xs = x_all[1:]  # the notebook's spatial grid linspace(dx, 1, n)
            errs = {m: 0.0 for m in ("notebook", "fft", "operator", "table")}
            times = {}
            for c, (g, nu) in enumerate(CASES):
                p = plants.chebyshev(g)
                beta_all = p.beta(x_all, nu)
                exact = ref.on(c, n)
                first = c == 0
                reps = 1 if n >= 10_000 else (3 if n >= 1000 else 20)
                # notebook loop (the paper's "analytical" column)
                if first:  # median of a few runs (one at n = 10⁴: seconds each)
                    nb_reps = 1 if n >= 10_000 else (3 if n >= 2000 else 7)
                    ts = []
                    for _ in range(nb_reps):
                        t0 = time.perf_counter()
                        kn = notebook_loop(beta_all[1:], 1.0 / n)
                        ts.append(time.perf_counter() - t0)
                    times["notebook"] = float(np.median(ts))
                else:
                    kn = kernels.notebook_kernel(beta_all[1:], 1.0 / n)[0]  # the same recursion, vectorised
                errs["notebook"] = max(errs["notebook"], float(np.max(np.abs(kn - exact[1:]))))
                # FFT solver
                kf = kernels.kernel_from_samples(beta_all, 1.0 / n)
                errs["fft"] = max(errs["fft"], float(np.max(np.abs(kf - exact))))
                if first:
                    times["fft"] = _median(lambda: kernels.kernel_from_samples(beta_all, 1.0 / n), max(reps, 5))
                # network: β at its sensors, trunk at the n points
                sensors = p.samples(model.grid, [nu])["beta"]
                nus = np.array([nu])
                ko = model.predict_at(sensors, nus, xs)[0]
                errs["operator"] = max(errs["operator"], float(np.max(np.abs(ko - exact[1:]))))
                if first:
                    times["operator"] = _median(lambda: model.predict_at(sensors, nus, xs), max(reps, 5))
                    # what a simulator does: trunk features at its fixed grid computed once
                    net = model.net64()
                    with torch.no_grad():
                        feats = net.trunk_features(torch.from_numpy(model.trunk_points(xs)).reshape(-1, 1))
                    from ..operator.model import branch_input
                    u = torch.from_numpy(branch_input(sensors, nus, model.config.nu_index))

                    def cached():
                        with torch.no_grad():
                            return (net.branch(u) @ feats.T + net.b).numpy()

                    times["operator_cached"] = _median(cached, max(reps, 5))
                # gs-table: a lookup in FFT rows at ν-step 0.01
                tnu, trows = _table_rows(p, nu, n, TABLE_STEP)
                kt = table_lookup(tnu, trows, nus)[0]
                errs["table"] = max(errs["table"], float(np.max(np.abs(kt - exact))))
                if first:
                    times["table"] = _median(lambda: table_lookup(tnu, trows, nus), 50)
            pa, po, ps = PAPER_TABLE[dx]
            row = {
                "dx": dx, "n": n,
                "paper_analytical_s": pa, "paper_operator_s": po, "paper_speedup": ps,
                "notebook_s": times["notebook"], "fft_s": times["fft"],
                "operator_s": times["operator"], "operator_cached_s": times["operator_cached"], "table_s": times["table"],
                **{f"{m}_err": errs[m] for m in ("notebook", "fft", "operator", "table")},
            }
            row["speedup_operator_vs_notebook"] = row["notebook_s"] / row["operator_s"]
            row["speedup_fft_vs_notebook"] = row["notebook_s"] / row["fft_s"]
            row["fastest"] = min(("notebook", "fft", "operator", "table"), key=lambda m: row[f"{m}_s"])
            row["most_accurate"] = min(("notebook", "fft", "operator", "table"), key=lambda m: row[f"{m}_err"])
            rows.append(row)

        # equal accuracy: time to reach max error TARGET
        eq = {}
        n_fft = _smallest(_fft_err)
        beta = plants.chebyshev(CASES[0][0]).beta(np.arange(n_fft + 1) / n_fft, CASES[0][1])
        eq["fft"] = {"n": n_fft, "s": _median(lambda: kernels.kernel_from_samples(beta, 1.0 / n_fft), 20),
                     "err": _fft_err(n_fft), "how": "searched"}
        # the table's error is the FFT error at n plus the ν-interpolation error: halve the
        # ν-step until a fine n meets the target, then search n
        step, n_probe = TABLE_STEP, 4 * n_fft
        while _table_err(n_probe, step) > TARGET and step > 1e-5:
            step /= 2
        n_tab = _smallest(lambda n: _table_err(n, step))
        p0 = plants.chebyshev(CASES[0][0])
        tnu, trows = _table_rows(p0, CASES[0][1], n_tab, step)
        eq["table"] = {"n": n_tab, "nu_step": step, "s": _median(lambda: table_lookup(tnu, trows, np.array([CASES[0][1]])), 50),
                       "err": _table_err(n_tab, step), "how": "searched",
                       "table_rows_for_nu_in_[-5,5]": int(round(10 / step)) + 1}
        a, b = rows[-2], rows[-1]
        order = float(np.log(a["notebook_err"] / b["notebook_err"]) / np.log(b["n"] / a["n"]))
        n_nb = int(np.ceil(b["n"] * (b["notebook_err"] / TARGET) ** (1.0 / order)))
        eq["notebook"] = {"n": n_nb, "s": b["notebook_s"] * (n_nb / b["n"]) ** 2, "err": TARGET,
                          "order": order, "how": f"extrapolated from n = {a['n']}, {b['n']} (error ~ n^-{order:.2f}, time ~ n^2)"}
        floor = min(r["operator_err"] for r in rows)
        eq["operator"] = {"n": None, "s": None, "err": floor, "how": f"never: error floor {floor:.3g} (training error)"}
        reached = [m for m in ("fft", "table", "notebook") if eq[m]["s"] is not None]
        eq["fastest"] = min(reached, key=lambda m: eq[m]["s"])
    finally:
        torch.set_num_threads(before)
    return {"rows": rows, "equal_accuracy": eq, "reference_n": ref.N, "model": model_label,
            "cases": [list(c) for c in CASES]}


def closed_loop(quick: bool, model, model_label: str, T: float | None = None) -> dict:
    """Part 2: the paper's closed-loop run, timed per controller (``T`` overrides the horizon)."""
    import torch

    from ..simulate import controllers as ctl
    from ..simulate import grid, initial_condition, simulate
    from ..simulate.schemes import paper_kernel

    T = (0.04 if quick else 4.0) if T is None else float(T)
    dt = 1e-5
    steps = int(round(T / dt))
    p3 = plants.chebyshev(3.0)
    x = grid("paper")
    u0 = initial_condition("const:0.37", x)
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    out = {"T": T, "dt": dt, "steps": steps, "scaled_to_steps": 400_000, "model": model_label, "runs": {}}
    try:
        simulate(p3, "gs-exact", u0, scheme="paper", dt=dt, T=0.001)  # warm-up (numba cache)
        beta = p3.beta(x, 0.37)
        per_step = {
            "notebook-loop": _median(lambda: notebook_loop(beta, 0.01), 50),
            "gs-exact": _median(lambda: paper_kernel(beta[None, :]), 200),
        }
        op = ctl.make("gs-operator", predict=model.predict, grid_x=model.grid)
        bound = ctl.bind(op, p3, "paper", x)
        per_step["gs-operator"] = _median(lambda: bound.kernel(np.array([0.37]), beta[None, :], p3), 200)
        tab = ctl.bind(ctl.make("gs-table"), p3, "paper", x)
        per_step["gs-table"] = _median(lambda: tab.kernel(np.array([0.37]), beta[None, :], p3), 200)
        finals, open_wall = {}, {}
        T_open = min(T, 0.04)
        for engine in ("numba", "numpy"):  # the loop without a kernel, per engine (scaled to T)
            t0 = time.perf_counter()
            simulate(p3, "open", u0, scheme="paper", dt=dt, T=T_open, engine=engine)
            open_wall[engine] = (time.perf_counter() - t0) * T / T_open
        # gs-operator runs on the numpy loop (~1 ms per step here): its run is cut to
        # T_op = min(T, 0.4) and scaled; gs-exact is rerun to T_op for the comparison
        T_op = min(T, OPERATOR_T_MAX)
        for name, c, Tc in (("gs-exact", "gs-exact", T), ("gs-table", "gs-table", T), ("gs-operator", op, T_op)):
            t0 = time.perf_counter()
            res = simulate(p3, c, u0, scheme="paper", dt=dt, T=Tc)
            wall = time.perf_counter() - t0
            finals[name] = res.u_final[0]
            if Tc != T:
                finals["gs-exact@op"] = simulate(p3, "gs-exact", u0, scheme="paper", dt=dt, T=Tc).u_final[0]
            sc = 400_000 / int(round(Tc / dt))
            base = open_wall.get(res.engine, 0.0) * Tc / T
            out["runs"][name] = {
                "engine": res.engine, "T": Tc, "wall_s": wall, "wall_s_scaled": wall * sc,
                "open_loop_wall_s_scaled": base * sc,
                "kernel_share_s_scaled": max(0.0, wall - base) * sc,
                "kernel_s_per_step": per_step[name], "kernel_s_scaled": per_step[name] * 400_000,
                "paper_kernel_s": PAPER_LOOP_S.get(name),
                "l2_final": float(res.l2[0, -1]),
            }
        for name in ("gs-table", "gs-operator"):
            ref = finals["gs-exact@op"] if (name == "gs-operator" and "gs-exact@op" in finals) else finals["gs-exact"]
            out["runs"][name]["max_abs_diff_vs_gs_exact_at_T"] = float(np.max(np.abs(finals[name] - ref)))
        out["notebook_loop_kernel_s_scaled"] = per_step["notebook-loop"] * 400_000
    finally:
        torch.set_num_threads(before)
    return out


def compute(quick: bool, loop_T: float | None = None) -> dict:
    """Everything the bench prints, as one JSON-able object (``loop_T``: closed-loop horizon)."""
    load0 = _load()
    model, label = load_paper_model("solver")
    if model is None:
        model, label = _untrained(), f"UNTRAINED paper-size network ({label} missing)"
    nb_model, nb_label = load_paper_model("notebook")
    if nb_model is None:
        nb_model, nb_label = model, label
    t0 = time.perf_counter()
    res = table1(quick, model, label)
    res["closed_loop"] = closed_loop(quick, nb_model, nb_label, loop_T)
    res["machine"] = {"cpus": os.cpu_count(), "loadavg_start": load0, "loadavg_end": _load(),
                      "seconds": time.perf_counter() - t0}
    res["quick"] = bool(quick)
    return res


__all__ = ["notebook_loop", "compute", "closed_loop", "table1", "load_paper_model", "PAPER_TABLE", "PAPER_LOOP_S", "CASES", "TARGET"]
