"""Benchmark `certify`: the three targets of the certify issue, measured side by side.

1. The paper-size DeepONet (branch [101, 512, 256, 256], trunk [1, 128, 256]) on a 256 × 256
   (x, ν) grid, all four error terms (float evaluation of k̂ and its derivatives against the
   reference kernel) — and the rigorous bounds on the same 256 × 256 cells: target ≤ 60 s.
2. Rigorous upper ≤ 1.05 × lower for the k and k_ν terms of the paper-size network (branch and
   bound): target ≤ 10 min.
3. The shipped PASS example re-certified from scratch: target ≤ 5 min; then the same on a
   local two-process Dask cluster (``--scheduler``; no target, for the overhead on 2 cores).

The paper-size network is the committed ``models/paper_notebook`` (ReLU) when present, else a
seeded random one of the same size.  ``--quick`` shrinks the grids and budgets.
"""

from __future__ import annotations

import json
import math
import pathlib
import time

import numpy as np

from .. import plants
from ..certify import recertify
from ..certify.providers import NetworkProvider, kernel_provider
from ..certify.search.branch_bound import grid_bounds, sup_bounds
from ..kernels import solve_kernel

ROOT = pathlib.Path(__file__).resolve().parents[2]
PLANT = plants.chebyshev(3.0)
B_NU = 0.1


def _paper_model():
    from ..operator.io import load_model
    from ..operator.model import DeepONet, OperatorModel, paper_config

    path = ROOT / "models" / "paper_notebook"
    if (path / "model.json").exists():
        return load_model(path), str(path.relative_to(ROOT))
    import torch

    torch.manual_seed(0)
    cfg = paper_config("relu")
    return OperatorModel(cfg, DeepONet(cfg), {}), "random paper-size ReLU network (seed 0)"


def _pass_certificate():
    for f in sorted((ROOT / "models").glob("*/certificate*.json")):
        c = json.loads(f.read_text())
        if c.get("verdict") == "PASS":
            return f, c
    return None, None


def run_json(quick: bool) -> dict:
    from ..operator.model import derivatives

    model, name = _paper_model()
    n = 64 if quick else 256
    rows = []
    # 1a. float: all four terms on an n x n grid
    t0 = time.perf_counter()
    nus = np.linspace(-B_NU, B_NU, n)
    sol = solve_kernel(PLANT, nus, n=2 * (n - 1))
    xs = sol.x[::2]
    d = derivatives(model, PLANT, nus, x=xs)
    errs = {t: float(np.max(np.abs(getattr(sol, t)[:, ::2] - d[t]))) for t in ("k", "k_nu", "k_x", "k_xnu")}
    rows.append({"task": f"{name}: float error of all four terms on a {n}×{n} grid", "seconds": time.perf_counter() - t0,
                 "target_s": 60.0, "detail": {k: round(v, 6) for k, v in errs.items()}})
    # 1b. rigorous: the gain-only terms (a ReLU network has no C¹ k̂_xν) on n x n cells
    kern = kernel_provider(PLANT, B_NU)
    net = NetworkProvider(model, PLANT)
    t0 = time.perf_counter()
    gb = grid_bounds(kern, net, np.linspace(0, 1, n + 1), np.linspace(-B_NU, B_NU, n + 1), ("k", "k_nu"),
                     {"k": 1, "k_nu": 0})
    rows.append({"task": f"rigorous cell bounds of |k̃|, |k̃_ν| on {n}×{n} cells", "seconds": time.perf_counter() - t0,
                 "target_s": 60.0, "detail": {t: [float(np.max(gb.lower[t])), float(np.max(gb.upper[t]))]
                                              for t in ("k", "k_nu")}})
    # 2. branch and bound to 1.05 for k and k_nu
    t0 = time.perf_counter()
    sb = sup_bounds(kern, net, (-B_NU, B_NU), taylor_order={"k": 1, "k_nu": 0}, terms=("k", "k_nu"), sums={},
                    start=(32, 8) if quick else (128, 16), ratio=1.05, max_seconds=60 if quick else 600)
    rows.append({"task": "branch and bound, |k̃| and |k̃_ν| to upper ≤ 1.05 × lower", "seconds": time.perf_counter() - t0,
                 "target_s": 600.0, "detail": {t: {"lower": b.lower, "upper": b.upper, "ratio": b.ratio}
                                               for t, b in sb.terms.items()} | {"cells": sb.cells,
                                                                               "converged": sb.converged}})
    # 3. the shipped PASS certificate from scratch
    f, c = _pass_certificate()
    if c is not None:
        t0 = time.perf_counter()
        new = recertify(c, quick=quick, cert_path=f)
        rows.append({"task": f"re-certify {f.relative_to(ROOT)} from scratch", "seconds": time.perf_counter() - t0,
                     "target_s": 300.0, "detail": {"verdict": str(new.verdict), "shipped": c["verdict"],
                                                   "sums": {a: [b.lower, b.upper] for a, b in new.bounds.sums.items()}}})
        # 4. the same on a local two-process Dask cluster (the --scheduler path; no target)
        from distributed import LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                          silence_logs=40) as cluster:
            t0 = time.perf_counter()
            on = recertify(c, quick=quick, cert_path=f, scheduler=cluster.scheduler_address)
            seconds = time.perf_counter() - t0
        # the same bounds when neither run was cut by its time budget (then both refine the same cells)
        if "budget" in (on.bounds.stopped, new.bounds.stopped):
            same = "n/a (a time budget ended a run)"
        else:
            same = all(math.isclose(on.bounds.sums[a].upper, b.upper, rel_tol=1e-9) for a, b in new.bounds.sums.items())
        rows.append({"task": "the same on a local Dask cluster (2 worker processes, --scheduler)", "seconds": seconds,
                     "target_s": None, "detail": {"verdict": str(on.verdict), "cells": on.bounds.cells,
                                                  "in-process cells": new.bounds.cells, "stopped": on.bounds.stopped,
                                                  "same bounds as in-process": same}})
    rows.extend(tightness_rows(quick))
    return {"rows": rows, "quick": quick}


# ----------------------------------------------------------------------------- issue 21: tightness targets
def _width_ratios(model, xe, ne, orders, linear: bool, samples: int = 9):
    """Median and max of (enclosure width / sampled range) per order over the cells xe × ne, and
    µs per cell of ``NetworkProvider.cells`` (a warm call first); every sample must lie inside."""
    from ..operator.model import derivatives

    net = NetworkProvider(model, PLANT, linear=linear)
    net.cells(xe[:3], ne[:3], orders)
    t0 = time.perf_counter()
    enc = net.cells(xe, ne, orders)
    us = (time.perf_counter() - t0) / ((len(xe) - 1) * (len(ne) - 1)) * 1e6
    nx, nn = len(xe) - 1, len(ne) - 1
    xs = np.concatenate([np.linspace(xe[i], xe[i + 1], samples) for i in range(nx)])
    nus = np.concatenate([np.linspace(ne[j], ne[j + 1], samples) for j in range(nn)])
    d = derivatives(model, PLANT, nus, x=xs)
    names = {(0, 0): "k", (0, 1): "k_nu", (1, 0): "k_x", (1, 1): "k_xnu"}
    out = {}
    for o in orders:
        v = d[names[o]].reshape(nn, samples, nx, samples)
        vmin, vmax = v.min(axis=(1, 3)), v.max(axis=(1, 3))
        lo, hi = enc[o]
        if not (np.all(lo <= vmin) and np.all(vmax <= hi)):
            raise AssertionError(f"an enclosure of {names[o]} misses a sample: unsound")
        ratio = (hi - lo) / np.maximum(vmax - vmin, 1e-300)
        out[names[o]] = (float(np.median(ratio)), float(np.max(ratio)))
    return out, us


def _target(value: float, limit: float) -> dict:
    return {"target": f"≤ {limit:g}", "measured": round(value, 3), "met": bool(value <= limit)}


def tightness_rows(quick: bool) -> list[dict]:
    """Issue 21's cell targets: the Chebyshev tanh network on fine cells (x-width 1/1024,
    ν-width 1/640: median width ratio ≤ 3 for k̂, ≤ 6 for k̂_ν, ≤ 100 µs per cell) and the
    ReLU paper network on coarse 64 × 8 cells (max ratio ≤ 2), each with the linear bounds
    and without (today's Taylor/affine forms alone)."""
    from ..operator.io import load_model

    rows = []
    cheb = ROOT / "models" / "chebyshev_g3_fullkernel"
    if (cheb / "model.json").exists():
        m = load_model(cheb)
        nx, nn = (16, 8) if quick else (32, 16)
        xe = 0.37 + np.arange(nx + 1) / 1024
        ne = -0.031 + np.arange(nn + 1) / 640
        for linear in (True, False):
            t0 = time.perf_counter()
            r, us = _width_ratios(m, xe, ne, [(0, 0), (0, 1)], linear)
            rows.append({"task": f"tanh fine cells ({nx * nn}, 1/1024 × 1/640), k̂ and k̂_ν, "
                                 + ("linear ∩ Taylor bounds" if linear else "Taylor/affine bounds only"),
                         "seconds": time.perf_counter() - t0, "target_s": None,
                         "detail": {"k median ratio": _target(r["k"][0], 3.0), "k max ratio": round(r["k"][1], 3),
                                    "k_nu median ratio": _target(r["k_nu"][0], 6.0),
                                    "k_nu max ratio": round(r["k_nu"][1], 3),
                                    "µs per cell": _target(us, 100.0)}})
    model, name = _paper_model()
    if model.config.activation == "relu":
        xe, ne = np.linspace(0, 1, 65), np.linspace(-B_NU, B_NU, 9)
        for linear in (True, False):
            t0 = time.perf_counter()
            r, us = _width_ratios(model, xe, ne, [(0, 0), (0, 1)], linear, samples=9 if quick else 17)
            rows.append({"task": f"{name}: coarse 64 × 8 cells, k̂ and k̂_ν, "
                                 + ("linear ∩ Taylor bounds" if linear else "Taylor/affine bounds only"),
                         "seconds": time.perf_counter() - t0, "target_s": None,
                         "detail": {"k max ratio": _target(r["k"][1], 2.0), "k median ratio": round(r["k"][0], 3),
                                    "k_nu max ratio": round(r["k_nu"][1], 3),
                                    "k_nu median ratio": round(r["k_nu"][0], 3), "µs per cell": round(us, 1)}})
    return rows


def run(quick: bool) -> str:
    d = run_json(quick)
    lines = ["| task | seconds | target | result |", "|---|---|---|---|"]
    for r in d["rows"]:
        if r["target_s"] is None:
            target = "—"
        else:
            target = f"≤ {r['target_s']:g} s " + ("met" if r["seconds"] <= r["target_s"] else "MISSED")
        lines.append(f"| {r['task']} | {r['seconds']:.1f} | {target} | {json.dumps(r['detail'])} |")
    return "\n".join(lines)
