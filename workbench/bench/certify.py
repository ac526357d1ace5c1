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
from ..certify.recipe import Budget, Recipe
from ..certify.enclose.kernel import DEFAULT_ANCHOR_SPACING
from ..certify.enclose.kernel_provider import clear_shared_kernel_models, kernel_provider
from ..certify.enclose.network.provider import NetworkProvider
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
    """The first shipped single-plant PASS certificate, read in the current format (an older file
    migrated: :func:`..certify.check.read_certificate`), and its path."""
    from ..certify.check import read_certificate

    for f in sorted((ROOT / "models").glob("*/certificate*.json")):
        c = read_certificate(f)
        if c.get("verdict") == "PASS" and c["kind"] == "single":  # one plant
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
        clear_shared_kernel_models()  # every timed run from a cold start (no models of an earlier one)
        t0 = time.perf_counter()
        new = recertify(c, quick=quick, cert_path=f)
        rows.append({"task": f"re-certify {f.relative_to(ROOT)} from scratch", "seconds": time.perf_counter() - t0,
                     "target_s": 300.0, "detail": {"verdict": str(new.verdict), "shipped": c["verdict"],
                                                   "sums": {a: [b.lower, b.upper] for a, b in new.bounds.sums.items()}}})
        # 4. the same on a local two-process Dask cluster (the --scheduler path; no target)
        with _two_worker_cluster() as cluster:
            clear_shared_kernel_models()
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
    rows.extend(decision_rows(quick))
    rows.extend(decision_rows(quick, cases=((0.89, "PASS"),), bump_hx=1 / 512))  # issue 42's close call
    rows.extend(recipe_rows(quick))
    rows.extend(tight_rows(quick))
    rows.extend(own_plant_rows(quick))
    rows.extend(family_rows(quick))
    rows.extend(leaf_cost_rows(quick))
    rows.extend(remainder_rows(quick))
    return {"rows": rows, "quick": quick}


def _two_worker_cluster():
    """The benches' local Dask cluster: 2 worker processes of one thread each (one per core)."""
    from distributed import LocalCluster

    return LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40)


# ----------------------------------------------------------------------------- issue 21: tightness targets
def _width_ratios(model, xe, ne, orders, linear: bool, samples: int = 9, linear_jet: bool = False,
                  timed=None, repeats: int = 3, cross_slopes: bool = False):
    """Median and max of (enclosure width / sampled range) per order over the cells xe × ne, and
    µs per cell of ``NetworkProvider.cells`` for the orders ``timed`` (default: all; a warm
    call first, then the fastest of ``repeats`` calls: the machine may be shared); every sample
    must lie inside."""
    from ..operator.model import derivatives

    net = NetworkProvider(model, PLANT, linear=linear, linear_jet=linear_jet, cross_slopes=cross_slopes)
    timed = orders if timed is None else timed
    net.cells(xe[:3], ne[:3], timed)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        net.cells(xe, ne, timed)
        best = min(best, time.perf_counter() - t0)
    us = best / ((len(xe) - 1) * (len(ne) - 1)) * 1e6
    enc = net.cells(xe, ne, orders)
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
    and without (today's Taylor/affine forms alone); for the tanh network also with the linear
    bounds of k̂'s jet (``NetworkProvider(linear_jet=True)``), whose time per cell is for k̂
    and k̂_ν as in the other rows, and what that buys a certification: the cell upper bounds of
    the four error terms on one grid, with and without it."""
    from ..operator.io import load_model

    rows = []
    cheb = ROOT / "models" / "chebyshev_g3_fullkernel"
    if (cheb / "model.json").exists():
        m = load_model(cheb)
        nx, nn = (16, 8) if quick else (32, 16)
        xe = 0.37 + np.arange(nx + 1) / 1024
        ne = -0.031 + np.arange(nn + 1) / 640
        orders = [(0, 0), (0, 1), (1, 0), (1, 1)]
        names = {True: "linear ∩ Taylor bounds for k̂, k̂_ν, k̂_x, k̂_xν (linear_jet)",
                 False: "linear ∩ Taylor bounds for k̂", None: "Taylor/affine bounds only"}
        for tangent in (True, False, None):
            t0 = time.perf_counter()
            r, us = _width_ratios(m, xe, ne, orders, tangent is not None, linear_jet=bool(tangent),
                                  timed=[(0, 0), (0, 1)])
            rows.append({"task": f"tanh fine cells ({nx * nn}, 1/1024 × 1/640): " + names[tangent],
                         "seconds": time.perf_counter() - t0, "target_s": None,
                         "detail": {"k median ratio": _target(r["k"][0], 3.0), "k max ratio": round(r["k"][1], 3),
                                    "k_nu median ratio": _target(r["k_nu"][0], 6.0),
                                    "k_nu max ratio": round(r["k_nu"][1], 3),
                                    "k_x median ratio": round(r["k_x"][0], 3),
                                    "k_xnu median ratio": round(r["k_xnu"][0], 3),
                                    "µs per cell (k̂ and k̂_ν)": _target(us, 100.0)}})
        # issue 42's coarse tanh row: 64 × 8 cells over the whole domain, with the cross term through the
        # slope vectors (cross_slopes, certify's default on grids this coarse) and without; CROWN's medians
        crown = {"k": 68.8, "k_nu": 133.0, "k_x": 34.3, "k_xnu": 48.2}
        for cs in (True, False):
            t0 = time.perf_counter()
            r, us = _width_ratios(m, np.linspace(0, 1, 65), np.linspace(-B_NU, B_NU, 9), orders, True,
                                  samples=9 if quick else 17, linear_jet=True, cross_slopes=cs)
            rows.append({"task": "tanh coarse 64 × 8 cells: linear jet, cross term "
                                 + ("through the slopes too (cross_slopes)" if cs else "by affine forms only"),
                         "seconds": time.perf_counter() - t0, "target_s": None,
                         "detail": {**{f"{t} median ratio (CROWN {c})": _target(r[t][0], c) for t, c in crown.items()},
                                    **{f"{t} max ratio": round(r[t][1], 3) for t in crown},
                                    "µs per cell (4 orders)": round(us, 1)}})
        # what it buys a certification: the cell upper bounds of the four error terms (Taylor order 2)
        kern = kernel_provider(PLANT, B_NU)
        n = 64 if quick else 256
        xg, ng = np.linspace(0.0, 1.0, n + 1), np.linspace(-B_NU, B_NU, n // 4 + 1)
        terms4 = ("k", "k_nu", "k_x", "k_xnu")
        grid_bounds(kern, NetworkProvider(m, PLANT), xg[:3], ng[:3], terms4, 2)  # the kernel's one-time tables
        for lj in (False, True):
            t0 = time.perf_counter()
            gb = grid_bounds(kern, NetworkProvider(m, PLANT, linear_jet=lj), xg, ng, terms4, 2)
            rows.append({"task": f"tanh network: upper bounds of sup |k − k̂| and derivatives on {n} × {n // 4} cells "
                                 "(Taylor order 2), " + ("linear jet bounds (linear_jet)" if lj else "default bounds"),
                         "seconds": time.perf_counter() - t0, "target_s": None,
                         "detail": {t: float(f"{np.max(gb.upper[t]):.4g}") for t in terms4}})
    model, name = _paper_model()
    if model.config.activation == "relu":
        xe, ne = np.linspace(0, 1, 65), np.linspace(-B_NU, B_NU, 9)
        # issue 42's ReLU derivative rows: the two-sided planes (linear_jet) against the interval pass,
        # the targets auto_LiRPA's CROWN on the same cells (max width ÷ sampled range, the table)
        crown = {"k_nu": 3.26, "k_x": 1.68, "k_xnu": 3.65}
        four = [(0, 0), (0, 1), (1, 0), (1, 1)]
        for lj in (True, False):
            t0 = time.perf_counter()
            r, us = _width_ratios(model, xe, ne, four, True, samples=9 if quick else 33, linear_jet=lj)
            rows.append({"task": f"{name}: coarse 64 × 8 cells, k̂_ν, k̂_x, k̂_xν, "
                                 + ("two-sided ReLU planes (linear_jet)" if lj else "interval pass ∩ pattern hull"),
                         "seconds": time.perf_counter() - t0, "target_s": None,
                         "detail": {**{f"{t} max ratio (CROWN {c})": _target(r[t][1], c) for t, c in crown.items()},
                                    **{f"{t} median ratio": round(r[t][0], 3) for t in crown},
                                    "µs per cell (4 orders)": round(us, 1)}})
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
            # a row whose detail says whether its goal was reached ("met": verdict, ratio) needs that too
            met = r["seconds"] <= r["target_s"] and r["detail"].get("met", True) is not False
            target = f"≤ {r['target_s']:g} s " + ("met" if met else "MISSED")
        lines.append(f"| {r['task']} | {r['seconds']:.1f} | {target} | {json.dumps(r['detail'])} |")
    return "\n".join(lines)


# ----------------------------------------------------------------------------- issue 21: close calls decided
_P = np.array([1.0, 0.0, -5.0, 0.0, 10.0, 0.0, -10.0, 0.0, 5.0, 0.0, -1.0])  # (1 − s²)⁵: exact integers


def _poly_range(c, lo, hi):
    from ..certify.arith.floats import fadd, fmul

    acc = (np.full_like(lo, c[-1]), np.full_like(lo, c[-1]))
    for coef in c[-2::-1]:
        acc = fadd(fmul(acc, (lo, hi)), (coef, coef))
    return acc


def _bump_1d(j: int, s_lo, s_hi):
    """Enclosure of P^{(j)}(s) over [s_lo, s_hi], P = (1 − s²)⁵ on |s| ≤ 1 and 0 outside
    (C⁴: P, …, P⁗ vanish at ±1, so j ≤ 4 is the derivative of a C⁴ function: the third-order
    Taylor form of the k_x and k_xν terms asks for x-order 4)."""
    c = np.polynomial.polynomial.polyder(_P, j) if j else _P  # integer coefficients: exact
    lo, hi = np.maximum(s_lo, -1.0), np.minimum(s_hi, 1.0)
    meet = lo <= hi
    r = _poly_range(c, np.where(meet, lo, 0.0), np.where(meet, hi, 0.0))
    out_lo, out_hi = np.where(meet, r[0], 0.0), np.where(meet, r[1], 0.0)
    part = (s_lo < -1.0) | (s_hi > 1.0)  # the cell reaches the zero outside
    return np.where(part, np.minimum(out_lo, 0.0), out_lo), np.where(part, np.maximum(out_hi, 0.0), out_hi)


class BumpedProvider:
    """k̂ + A·P((x − m_x)/h_x)·P((ν − m_ν)/h_ν): a network provider plus a smooth (C⁴) bump,
    enclosed rigorously (interval Horner on exact integer coefficients; h_x, h_ν powers of 2,
    so s = (x − m)/h and the chain-rule factors h^{-a} are exact up to the rounded x − m)."""

    def __init__(self, base, A, mx, hx, mn, hn):
        self.base, self.A, self.mx, self.hx, self.mn, self.hn = base, float(A), mx, hx, mn, hn
        self.max_order = base.max_order

    def _bump(self, x_lo, x_hi, n_lo, n_hi, orders):
        from ..certify.arith.floats import fmul, fscale, fsub

        sx = fscale(1.0 / self.hx, fsub((x_lo, x_hi), (self.mx, self.mx)))
        sn = fscale(1.0 / self.hn, fsub((n_lo, n_hi), (self.mn, self.mn)))
        out = {}
        for a, b in orders:
            px = _bump_1d(a, *sx)
            pn = _bump_1d(b, *sn)
            f = self.A * self.hx ** -a * self.hn ** -b  # hx, hn powers of two: exact
            prod = fmul((pn[0][:, None], pn[1][:, None]), (px[0][None, :], px[1][None, :]))
            out[(a, b)] = fscale(f, prod)
        return out

    def _add(self, base, bump):
        from ..certify.arith.floats import fadd

        return {o: fadd(base[o], bump[o]) for o in base}

    def points(self, xs, nus, orders):
        xs, nus = np.asarray(xs, float), np.asarray(nus, float)
        return self._add(self.base.points(xs, nus, orders), self._bump(xs, xs, nus, nus, orders))

    def precise_points(self, xs, nus, orders):
        xs, nus = np.asarray(xs, float), np.asarray(nus, float)
        return self._add(self.base.precise_points(xs, nus, orders), self._bump(xs, xs, nus, nus, orders))

    def cells(self, x_edges, nu_edges, orders):
        xe, ne = np.asarray(x_edges, float), np.asarray(nu_edges, float)
        return self._add(self.base.cells(xe, ne, orders), self._bump(xe[:-1], xe[1:], ne[:-1], ne[1:], orders))

    @property
    def evaluates_blocks(self) -> bool:
        return getattr(self.base, "evaluates_blocks", False)

    def cells_blocks(self, blocks, orders):
        """:meth:`cells` of equal-shape blocks at once (the base network's one pass, plus the bump per block)."""
        base = self.base.cells_blocks(blocks, orders)
        bumps = [self._bump(xe[:-1], xe[1:], ne[:-1], ne[1:], orders) for xe, ne in
                 ((np.asarray(x, float), np.asarray(n, float)) for x, n in blocks)]
        return self._add(base, {o: (np.stack([b[o][0] for b in bumps]), np.stack([b[o][1] for b in bumps]))
                                for o in orders})

    def points_blocks(self, centres, orders):
        base = self.base.points_blocks(centres, orders)
        bumps = [self._bump(xs, xs, ns, ns, orders) for xs, ns in
                 ((np.asarray(x, float), np.asarray(n, float)) for x, n in centres)]
        return self._add(base, {o: (np.stack([b[o][0] for b in bumps]), np.stack([b[o][1] for b in bumps]))
                                for o in orders})

    def dense(self, xs, nus):
        """Float values of the bump's four terms (k, k_ν, k_x, k_xν) on a grid (not rigorous)."""
        sx, sn = (xs - self.mx) / self.hx, (nus - self.mn) / self.hn
        P = [np.where(np.abs(s) <= 1, np.polynomial.polynomial.polyval(s, np.polynomial.polynomial.polyder(_P, j)), 0.0)
             for s in (sx,) for j in (0, 1)]
        Q = [np.where(np.abs(sn) <= 1, np.polynomial.polynomial.polyval(sn, np.polynomial.polynomial.polyder(_P, j)), 0.0)
             for j in (0, 1)]
        A = self.A
        return {"k": A * np.outer(Q[0], P[0]), "k_nu": A / self.hn * np.outer(Q[1], P[0]),
                "k_x": A / self.hx * np.outer(Q[0], P[1]), "k_xnu": A / (self.hx * self.hn) * np.outer(Q[1], P[1])}


def _dense_sum(model, bump, n_nu=81, n_x=2**14):
    """An independent dense estimate of sup (|k̃| + |k̃_ν| + |k̃_x| + |k̃_xν|) for k̂ + bump: the
    reference kernel solver against the float network and the bump, on the bump's support
    (dense) and on a coarse grid of all of D."""
    from ..operator.model import derivatives

    best = 0.0
    for nus, step in ((np.linspace(bump.mn - bump.hn, bump.mn + bump.hn, n_nu), 1),
                      (np.linspace(-B_NU, B_NU, 17), 64)):
        sol = solve_kernel(PLANT, nus, n=n_x)
        xs = sol.x[::step]
        d = derivatives(model, PLANT, nus, x=xs)
        b = bump.dense(xs, nus)
        s = sum(np.abs(getattr(sol, t)[:, ::step] - d[t] - b[t]) for t in ("k", "k_nu", "k_x", "k_xnu"))
        best = max(best, float(np.max(s)))
    return best


def decision_rows(quick: bool, taylor_order: int = 3, linear_jet_order: int | None = None, start=(64, 8),
                  cases=((0.9, "PASS"), (1.1, "FAIL")), bump_hx: float = 1 / 256) -> list[dict]:
    """Issue 21: the shipped Chebyshev network plus a bump inside one start cell, its four-term
    error made 0.9 ε* and 1.1 ε* (best c of the shipped certificate) by a dense evaluation;
    target: PASS and FAIL, each within 5 min.  ``taylor_order``: the cells' form (certify's
    default 3; 2 for a comparison); ``linear_jet_order``: certify's default for the verdict
    search (3) unless given; ``start``: the start grid (the recipe's default (64, 8)); ``cases``:
    (fraction of ε*, the verdict wanted); ``bump_hx``: the bump's x half-width (a power of two;
    1/512 is issue 42's close call, x-width 0.004, a quarter of a start cell)."""
    import flint

    from ..certify.check import read_certificate
    from ..certify.search.cells import SUMS, TERMS
    from ..operator.io import load_model

    path = ROOT / "models" / "chebyshev_g3_fullkernel"
    cert = path / "certificate_printed.json"
    if not cert.exists():
        return []
    best = read_certificate(cert)["best"]["full-kernel"]
    eps_lo, eps_hi = (float(flint.arb(s)) for s in best["eps_star_enclosure"])
    eps_lo, eps_hi = np.nextafter(eps_lo, 0.0), np.nextafter(eps_hi, np.inf)
    model = load_model(path)
    # certify's defaults: anchored kernel models, linear jet, the third-order Taylor form
    kern = kernel_provider(PLANT, B_NU, anchor_spacing=DEFAULT_ANCHOR_SPACING, x_order=4 if taylor_order == 3 else 3)
    net = NetworkProvider(model, PLANT, linear_jet=True, linear_jet_order=linear_jet_order or 3)
    rows = []
    for frac, want in cases:
        target = frac * float(flint.arb(best["eps_star_enclosure"][0]))
        A = 1e-6
        for _ in range(3):  # the sum is ≈ affine in A: secant steps on the dense estimate
            b = BumpedProvider(net, A, 0.5 + 1 / 128, bump_hx, 0.0125, 1 / 128)
            s = _dense_sum(model, b, n_nu=41 if quick else 81, n_x=2**13 if quick else 2**14)
            A *= target / s
        b = BumpedProvider(net, A, 0.5 + 1 / 128, bump_hx, 0.0125, 1 / 128)
        dense = _dense_sum(model, b, n_nu=41 if quick else 81, n_x=2**13 if quick else 2**14)

        def decided(summary):
            lo, up = summary["full-kernel"]
            return up < eps_lo or lo >= eps_hi

        t0 = time.perf_counter()
        sb = sup_bounds(kern, b, (-B_NU, B_NU), taylor_order=taylor_order, terms=tuple(TERMS),
                        sums={"full-kernel": SUMS["full-kernel"]}, start=start, ratio=1.0001,
                        max_seconds=300.0, stop_when=decided,
                        targets=lambda summary: {"full-kernel": eps_lo},  # certify's default search, "verdict"
                        batch_leaves=True, adaptive_uniform=True)
        sec = time.perf_counter() - t0
        s = sb.sums["full-kernel"]
        verdict = "PASS" if s.upper < eps_lo else "FAIL" if s.lower >= eps_hi else "UNDECIDED"
        grid = "" if tuple(start) == (64, 8) else f", start {start[0]}×{start[1]}"
        width = "" if bump_hx == 1 / 256 else f" of x-width {2 * bump_hx:.4f}"
        rows.append({"task": f"chebyshev network + bump{width}, dense four-term sup = {dense / eps_lo:.3f} ε*: {want} wanted"
                             f"{grid}",
                     "seconds": sec, "target_s": 300.0,
                     "detail": {"verdict": verdict, "met": verdict == want, "lower": s.lower, "upper": s.upper,
                                "dense": dense, "eps_star": eps_lo, "cells": sb.cells, "stopped": sb.stopped,
                                # a dense sample is ≤ the sup ≤ upper (the rigorous lower may exceed it)
                                "dense ≤ upper": bool(dense <= s.upper), "lower / dense": s.lower / dense}})
    return rows


def recipe_rows(quick: bool) -> list[dict]:
    """docs/recipe.md's two defaults without a figure of their own: the start grid (the 0.9 ε*
    decision of :func:`decision_rows` from other grids) and β's tolerance (the rigorous B̆ of the
    paper's plant at three tolerances: time, and ε* at the shipped certificate's best c)."""
    from ..certify.search.beta_sups import rigorous_bounds
    from ..constants import constants

    rows = []
    for tol in (1e-3, 1e-4, 1e-5):
        t0 = time.perf_counter()
        rb = rigorous_bounds("chebyshev", {"gamma": 3.0, "amplitude": 5.0}, B_NU, tol_rel=tol, lipschitz=False)
        seconds = time.perf_counter() - t0
        r = constants("full-kernel", 1.7179487179487178, rb.upper_strings, repr(B_NU), "printed", None)
        rows.append({"task": f"rigorous B̆ of chebyshev γ = 3 at beta_tol {tol:g}", "seconds": seconds, "target_s": None,
                     "detail": {"log10 eps_star (c = 1.718, full-kernel printed)": round(r.eps_star.log10, 6),
                                "B_beta_x upper": rb.sups["beta_x"].upper}})
    for start in ([(32, 8)] if quick else [(16, 4), (32, 8), (128, 16)]):
        rows.extend(decision_rows(quick, start=start, cases=((0.9, "PASS"),)))
    return rows


def tight_rows(quick: bool) -> list[dict]:
    """Issue 21: the shipped Chebyshev network (γ = 3) refined as ``certify --tight`` does, with
    certify's default bounds (linear jet to order 4, anchored kernel models, third-order Taylor form, Arb centres for
    the split leaves): every one of the four error terms to upper ≤ 1.05 × lower; target ≤ 10 min (``quick``: 60 s,
    start 16 × 4)."""
    from ..certify.search.cells import TERMS
    from ..operator.io import load_model

    path = ROOT / "models" / "chebyshev_g3_fullkernel"
    if not (path / "model.json").exists():
        return []
    kern = kernel_provider(PLANT, B_NU, anchor_spacing=DEFAULT_ANCHOR_SPACING, x_order=4)  # certify's default
    net = NetworkProvider(load_model(path), PLANT, linear_jet=True, linear_jet_order=4)
    t0 = time.perf_counter()
    sb = sup_bounds(kern, net, (-B_NU, B_NU), taylor_order=3, terms=tuple(TERMS), sums={},
                    start=(16, 4) if quick else (64, 8), ratio=1.05, max_seconds=60.0 if quick else 600.0,
                    batch_leaves=True, adaptive_uniform=True, precise_leaves=True)
    return [{"task": "chebyshev network (γ = 3), all four terms to upper ≤ 1.05 × lower (--tight, linear jet)",
             "seconds": time.perf_counter() - t0, "target_s": 600.0,
             "detail": {t: {"lower": float(f"{b.lower:.6g}"), "upper": float(f"{b.upper:.6g}"),
                            "ratio": round(b.ratio, 4)} for t, b in sb.terms.items()}
             | {"cells": sb.cells, "converged": sb.converged, "stopped": sb.stopped, "met": sb.converged}}]


# ----------------------------------------------------------------------------- issue 20: your own plant
OWN_BETA = "3+2*x*cos(nu)"


def own_plant_rows(quick: bool) -> list[dict]:
    """Issue 20: ``fit`` for a smooth expression plant (β = 3 + 2x·cos ν, B_ν = 0.1; target ≤ 60 s)
    and ``certify`` of that network, full-kernel at c = 1, to a decided verdict (target ≤ 5 min).
    ``quick``: fit --quick sizes and a 30 s certify budget (the verdict may stay UNDECIDED)."""
    import tempfile

    from ..certify import certify
    from ..operator.single_plant import fit_single_plant

    plant = plants.expression(OWN_BETA)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "net"
        t0 = time.perf_counter()
        sizes = dict(n_x=120, n_nu=40, eval_n=129) if quick else {}
        res = fit_single_plant(plant, B_NU, out, **sizes)
        rows.append({"task": f"fit {plants.to_spec(plant)}, B_ν = {B_NU:g}{' (--quick sizes)' if quick else ''}",
                     "seconds": time.perf_counter() - t0, "target_s": 60.0,
                     "detail": {"dense four-term": res["dense"]["four_term"], "dense two-term": res["dense"]["two_term"]}})
        t0 = time.perf_counter()
        recipe = Recipe.for_model(str(out), plant, ratio=1.5 if quick else 1.05, start=(16, 4) if quick else (64, 8))
        cert = certify(str(out), plant, B_NU, approaches=("full-kernel",), cs=(1.0,), recipe=recipe,
                       budget=Budget(30.0 if quick else 300.0), progress=None)
        verdict = str(cert.verdict)
        rows.append({"task": f"certify that network, full-kernel, c = 1, to a decided verdict"
                             f"{' (30 s budget)' if quick else ''}",
                     "seconds": time.perf_counter() - t0, "target_s": 300.0,
                     "detail": {"verdict": verdict, "decided": verdict in ("PASS", "FAIL"),
                                "budget_s": 30.0 if quick else 300.0}})
    return rows


# ----------------------------------------------------------------------------- issue 22: a plant family
FAMILY_MODEL = ROOT / "models" / "chebyshev_family_g3-4"


def family_rows(quick: bool) -> list[dict]:
    """Issue 22: the shipped family network certified over its range γ ∈ [3, 4] (4 boxes,
    full-kernel, printed constants, 300 s per box; the issue's target is ≤ 30 min for γ ∈ [3, 8],
    which no shipped network covers), then the same on a local two-process Dask cluster (each
    box one task): the same boxes and bounds when no box's time budget cut either run (then both refine the same
    cells).  ``quick``: the box [3, 3.25] alone, 60 s, start 16 × 4."""
    from ..certify.family import certify_family
    from ..operator.family import FamilyRange

    if not (FAMILY_MODEL / "model.json").exists():
        return []
    fam = FamilyRange("chebyshev", "gamma", 3.0, 3.25 if quick else 4.0, (("amplitude", 5.0),))
    recipe = Recipe.for_model(str(FAMILY_MODEL), fam.plant_at(fam.lo), box=True, start=(16, 4) if quick else (64, 8))
    kw = dict(boxes=1 if quick else 4, approaches=("full-kernel",), cs=tuple(np.linspace(0.5, 10, 40)),
              budget=Budget(60.0 if quick else 300.0), recipe=recipe, progress=None)
    clear_shared_kernel_models()
    t0 = time.perf_counter()
    local = certify_family(str(FAMILY_MODEL), fam, B_NU, **kw)
    rows = [{"task": f"family certificate, {fam.text}, {kw['boxes']} box(es), full-kernel printed",
             "seconds": time.perf_counter() - t0, "target_s": 1800.0,
             "detail": {"verdict": str(local.verdict), "met": str(local.verdict) == "PASS",
                        "boxes": [{"range": [b.lo, b.hi], "verdict": str(b.verdict),
                                   "upper": float(f"{b.certificate.bounds.sums['full-kernel'].upper:.4g}"),
                                   "cells": b.certificate.bounds.cells, "stopped": b.certificate.bounds.stopped}
                                  for b in local.boxes]}}]
    with _two_worker_cluster() as cluster:
        clear_shared_kernel_models()
        t0 = time.perf_counter()
        on = certify_family(str(FAMILY_MODEL), fam, B_NU, scheduler=cluster.scheduler_address, **kw)
        seconds = time.perf_counter() - t0
    same = []
    for a, b in zip(local.boxes, on.boxes):
        if "budget" in (a.certificate.bounds.stopped, b.certificate.bounds.stopped):
            same.append("n/a (a time budget ended a run)")
        else:
            same.append((a.lo, a.hi) == (b.lo, b.hi) and a.certificate.bounds.cells == b.certificate.bounds.cells
                        and all(a.certificate.bounds.sums[k].upper == b.certificate.bounds.sums[k].upper
                                and a.certificate.bounds.sums[k].lower == b.certificate.bounds.sums[k].lower
                                for k in a.certificate.bounds.sums))
    rows.append({"task": "the same family certificate on a local Dask cluster (2 worker processes, --scheduler)",
                 "seconds": seconds, "target_s": None,
                 "detail": {"verdict": str(on.verdict), "same boxes and bounds as in-process, per box": same}})
    if not quick:
        rows.extend(family_one_network_rows())
        rows.extend(family_chain_rows())
    return rows


FAMILY_ONE_NETWORK = "chebyshev_family_g3-8"


def _default_providers(path, plant, box=None):
    """The true kernel's and the network's providers of a default certification of the checkpoint
    at ``path`` (:func:`..certify.certificate.settings` and :func:`..certify.certificate.enclosures`)
    and the search's Taylor order and ν-range."""
    from ..certify import certificate as C

    s = C.settings(str(path), plant, B_NU, ("full-kernel",), (1.0,), "printed", box=box)
    enc = C.enclosures(s, {})
    return enc.kernel, enc.network, s.recipe.cell_orders(s.activation), s.W


def leaf_cost_rows(quick: bool) -> list[dict]:
    """What a leaf's cell costs against a uniform grid's (:data:`..certify.search.branch_bound.LEAF_CELL_COST`,
    which prices the end of the uniform phase): on the shipped γ = 3 network (and, without
    ``quick``, the box γ ∈ [3.5, 4] of the γ ∈ [3, 8] network, whose measurement set it), the
    seconds per cell of one uniform grid and of 64 of its cells split 4 × 4 as one round of leaves
    (the kernel's models of the grid's rows built before either is timed)."""
    from ..certify.recipe import PlantBox
    from ..certify.search.branch_bound import LEAF_CELL_COST
    from ..certify.search.cells import required_orders
    from ..certify.search.runners import LocalRunner
    from ..operator.family import FamilyRange

    cases = [("chebyshev_g3_fullkernel", PLANT, None, (128, 32) if quick else (256, 64))]
    fam_path = ROOT / "models" / FAMILY_ONE_NETWORK
    if not quick and (fam_path / "model.json").exists():
        fam = FamilyRange("chebyshev", "gamma", 3.0, 8.0, (("amplitude", 5.0),))
        centre, _ = fam.box_plant(3.5, 4.0)
        cases.append((FAMILY_ONE_NETWORK, centre, PlantBox.of(centre, {"gamma": (3.5, 4.0)}), (256, 256)))
    rows, terms = [], ("k", "k_nu", "k_x", "k_xnu")
    for name, plant, box, (nx, nn) in cases:
        path = ROOT / "models" / name
        if not (path / "model.json").exists():
            continue
        if box is not None:
            from ..operator.io import load_model

            box = box.resolve(load_model(path))
        kern, net, order, W = _default_providers(path, plant, box)
        xe, ne = np.linspace(0.0, 1.0, nx + 1), np.linspace(-W, W, nn + 1)
        t_start = time.perf_counter()
        kern.prepare(ne, sorted(required_orders(order, terms)[1]))
        t0 = time.perf_counter()
        grid_bounds(kern, net, xe, ne, terms, order)
        uniform = (time.perf_counter() - t0) / (nx * nn)
        rng = np.random.default_rng(0)
        cells = rng.choice(nx * nn, size=64, replace=False)
        blocks = [(np.linspace(xe[c % nx], xe[c % nx + 1], 5), np.linspace(ne[c // nx], ne[c // nx + 1], 5))
                  for c in cells]
        t0 = time.perf_counter()
        LocalRunner(kern, net)(blocks, terms, order, batch=True)
        leaf = (time.perf_counter() - t0) / (64 * 16)
        rows.append({"task": f"{name}{'' if box is None else ', box gamma in [3.5, 4]'}: a leaf cell against a "
                             f"uniform {nx} x {nn} grid's cell",
                     "seconds": time.perf_counter() - t_start, "target_s": None,
                     "detail": {"uniform ms per cell": round(uniform * 1e3, 3),
                                "leaf ms per cell": round(leaf * 1e3, 3), "ratio": round(leaf / uniform, 2),
                                "LEAF_CELL_COST": LEAF_CELL_COST}})
    return rows


def family_one_network_rows() -> list[dict]:
    """Issue 22's target, ≤ 30 min for γ ∈ [3, 8] on the 2 cores, for the one network of the
    whole range (:data:`FAMILY_ONE_NETWORK`): 10 boxes of width 0.5, full-kernel printed, 600 s per
    box at most, the boxes as tasks on a 2-process Dask cluster."""
    path = ROOT / "models" / FAMILY_ONE_NETWORK
    if not (path / "model.json").exists():
        return []
    with _two_worker_cluster() as cluster:
        t0 = time.perf_counter()
        _, cert = _certify_family_printed(path, 10, cluster.scheduler_address)
        seconds = time.perf_counter() - t0
    return [{"task": f"gamma in [3, 8] by one network ({FAMILY_ONE_NETWORK}), 10 boxes as Dask tasks "
                     "(2 worker processes), full-kernel printed",
             "seconds": seconds, "target_s": 1800.0,
             "detail": {"verdict": str(cert.verdict), "met": str(cert.verdict) == "PASS",
                        "boxes": [{"range": [b.lo, b.hi], "verdict": str(b.verdict), "upper": _box_upper(b),
                                   "cells": b.certificate.bounds.cells} for b in cert.boxes]}}]


def _certify_family_printed(path, boxes: int, scheduler):
    """(the family range of the checkpoint at ``path``, its family certificate): ``boxes`` boxes,
    full-kernel printed at c ∈ linspace(0.5, 10, 40), 600 s per box at most (``certify --gamma``'s
    defaults), the boxes as tasks on ``scheduler`` — the family benches' one setting."""
    from ..certify.family import certify_family
    from ..operator.family import family_of_model
    from ..operator.io import load_model

    fam = family_of_model(load_model(path))
    return fam, certify_family(str(path), fam, B_NU, boxes=boxes, approaches=("full-kernel",),
                               cs=tuple(np.linspace(0.5, 10, 40)), budget=Budget(600.0), progress=None,
                               scheduler=scheduler)


def _box_upper(box) -> float:
    """A family box's full-kernel upper bound, to 3 significant digits (the bench tables)."""
    return float(f"{box.certificate.bounds.sums['full-kernel'].upper:.3g}")


FAMILY_CHAIN = tuple(f"chebyshev_family_g{g}-{g + 1}" for g in range(3, 8))


def family_chain_rows() -> list[dict]:
    """Issue 22's target, ≤ 30 min for γ ∈ [3, 8] on the 2 cores, for the five unit networks of
    :data:`FAMILY_CHAIN` (the one network of the whole range: :func:`family_one_network_rows`),
    each certified over its own range (4 boxes each, full-kernel printed, 600 s per box at most, the
    defaults of ``certify --gamma``), the 20 boxes as tasks on a 2-process Dask cluster.  PASS
    when every box passes: then every γ ∈ [3, 8] is certified by the network of its unit."""
    paths = [ROOT / "models" / n for n in FAMILY_CHAIN]
    if not all((p / "model.json").exists() for p in paths):
        return []
    detail, verdicts = [], []
    with _two_worker_cluster() as cluster:
        t0 = time.perf_counter()
        for p in paths:
            t1 = time.perf_counter()
            fam, cert = _certify_family_printed(p, 4, cluster.scheduler_address)
            verdicts.append(str(cert.verdict))
            detail.append({"network": p.name, "range": [fam.lo, fam.hi], "verdict": str(cert.verdict),
                           "seconds": round(time.perf_counter() - t1, 1),
                           "uppers": [_box_upper(b) for b in cert.boxes]})
        seconds = time.perf_counter() - t0
    met = all(v == "PASS" for v in verdicts)
    return [{"task": "gamma in [3, 8] by the five shipped unit family networks, 20 boxes as Dask tasks "
                     "(2 worker processes), full-kernel printed",
             "seconds": seconds, "target_s": 1800.0, "detail": {"met": met, "networks": detail}}]


# ----------------------------------------------------------------------------- issue 42: what the fine cells pay for
REMAINDER_ORDERS = ((4, 1), (3, 2), (2, 3), (1, 4))  # the cubic remainder of k̃_xν (search/cells.py, order 3)


def remainder_rows(quick: bool) -> list[dict]:
    """What bounds a fine cell (issue 42, item 2; docs/cell_bounds.md, section 3): on cells of the
    256 × 64 grid over x ∈ [0, 1], |ν| ≤ 0.1 (certify's defaults for a box: the anchored kernel to
    x-order 4, the network's linear jet to order 4), per order of k̃_xν's cubic remainder, the
    kernel's and the network's cell widths ÷ the range of their rigorous point values sampled on
    9 × 9 points of the cell, and the remainder's factor sup_C |D| = mag(k(C) − k̂(C)) ÷ the largest
    sampled |k − k̂| (the points' midpoints).  Medians over the cells, no target: a diagnosis."""
    from ..operator.io import load_model

    path = ROOT / "models" / "chebyshev_g3_fullkernel"
    if not (path / "model.json").exists():
        return []
    kern = kernel_provider(PLANT, B_NU, anchor_spacing=DEFAULT_ANCHOR_SPACING, x_order=4)
    net = NetworkProvider(load_model(path), PLANT, linear_jet=True, linear_jet_order=4)
    xe, ne = np.linspace(0.0, 1.0, 257), np.linspace(-B_NU, B_NU, 65)
    picks = [(128, 32)] if quick else [(10, 5), (64, 16), (128, 32), (192, 48), (250, 60)]
    t0 = time.perf_counter()
    per = {o: {"kernel": [], "network": [], "interval |D| / sampled |D|": []} for o in REMAINDER_ORDERS}
    for i, j in picks:
        x_e, n_e = xe[i:i + 2], ne[j:j + 2]
        kc, nc = kern.cells(x_e, n_e, REMAINDER_ORDERS), net.cells(x_e, n_e, REMAINDER_ORDERS)
        xs, ns = np.linspace(x_e[0], x_e[1], 9), np.linspace(n_e[0], n_e[1], 9)
        kp, npt = kern.points(xs, ns, REMAINDER_ORDERS), net.points(xs, ns, REMAINDER_ORDERS)
        for o in REMAINDER_ORDERS:
            km, nm = 0.5 * (kp[o][0] + kp[o][1]), 0.5 * (npt[o][0] + npt[o][1])
            for name, c, m in (("kernel", kc[o], km), ("network", nc[o], nm)):
                if not (np.all(c[0] <= m.min()) and np.all(m.max() <= c[1])):
                    raise AssertionError(f"a cell enclosure of order {o} ({name}) misses a sampled value: unsound")
                per[o][name].append(float((c[1] - c[0]).item() / max(m.max() - m.min(), 1e-300)))
            mag = max(abs(kc[o][1] - nc[o][0]).item(), abs(kc[o][0] - nc[o][1]).item())
            per[o]["interval |D| / sampled |D|"].append(mag / max(float(np.abs(km - nm).max()), 1e-300))
    detail = {f"({a},{b})": {k: float(f"{np.median(v):.3g}") for k, v in d.items()} for (a, b), d in per.items()}
    return [{"task": "fine cells (256 × 64): the cubic remainder of k̃_xν, width ÷ sampled range (kernel, network) and "
                     "interval |D| ÷ sampled |D|", "seconds": time.perf_counter() - t0, "target_s": None,
             "detail": detail | {"cells": len(picks)}}]
