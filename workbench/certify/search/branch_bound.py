"""Rigorous lower and upper bounds of the error sups over D, refined by branch and bound.

Lower bound: at any point p, |D(p)| ≥ mig(D(p)) (the smallest |·| over the point's
enclosure), so max over evaluated points of mig is a lower bound of the sup — of each term,
and of each sum with the terms taken at the same point.  The points are the cell centres,
then a local search (a fine grid around the best centre, zoomed twice).

Refinement ("branch and bound"): start from a uniform grid of cells; while some quantity has
upper > ratio × lower and the budget allows, split: a uniform doubling in the direction whose
remainder dominates while the grid is small, then the worst cells one by one (each replaced
by an s × s sub-grid).  Every round's (lower, upper) is recorded for the convergence figure.


Every upper bound is the max over a partition of D of the per-cell bounds of :mod:`.cells`;
every lower bound is a mignitude at an evaluated point.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..arith.floats import fsub, mig, up_nonneg
from .cells import GridBounds, Provider, SUMS, TERMS
from .runners import LocalRunner


def grid_bounds(kernel: Provider, network: Provider, x_edges, nu_edges, terms, taylor_order,
                block_cells: int = 2**17, runner=None) -> GridBounds:
    """Per-cell upper bounds and centre lower bounds of every term on the cell grid
    (evaluated in blocks of ν-rows of about ``block_cells`` cells, to bound memory; with a
    ``runner`` of :mod:`.runners`, in at least ``runner.preferred_blocks`` blocks)."""
    x_edges = np.asarray(x_edges, dtype=float)
    nu_edges = np.asarray(nu_edges, dtype=float)
    nx, nn = len(x_edges) - 1, len(nu_edges) - 1
    rows = max(1, block_cells // max(nx, 1))
    runner = runner or LocalRunner(kernel, network)
    rows = max(1, min(rows, math.ceil(nn / runner.preferred_blocks)))
    blocks = [(x_edges, nu_edges[j0:min(nn, j0 + rows) + 1]) for j0 in range(0, nn, rows)]
    parts = runner(blocks, terms, taylor_order)
    merged = {k: {t: np.concatenate([p[k][t] for p in parts], axis=0) for t in terms} for k in parts[0]}
    return GridBounds(x_edges, nu_edges, merged["upper"], merged["lower"], merged["mid"], merged["rem_x"],
                      merged["rem_nu"])


# ----------------------------------------------------------------------------- the result
@dataclass(frozen=True)
class Bound:
    """lower ≤ sup ≤ upper of one quantity, with where the lower bound was attained."""

    lower: float
    upper: float
    argmax: tuple[float, float]  # (x, ν) of the best lower bound

    @property
    def ratio(self) -> float:
        return self.upper / self.lower if self.lower > 0 else math.inf

    def to_json(self) -> dict:
        return {"lower": self.lower, "upper": self.upper, "argmax": list(self.argmax),
                "ratio": None if not math.isfinite(self.ratio) else self.ratio}


@dataclass(frozen=True)
class SupBounds:
    """Bounds of every term and sum, the cell count, and the refinement history."""

    terms: dict  # name → Bound
    sums: dict  # approach → Bound
    cells: int
    rounds: tuple  # ({"cells": n, "seconds": t, quantity: [lower, upper], ...}, ...)
    taylor_order: object  # int, or dict term → int
    converged: bool
    seconds: float
    grid: GridBounds | None = field(default=None, repr=False, compare=False)
    stopped: str = ""  # "ratio reached" | "every verdict decided" | "budget"

    def to_json(self) -> dict:
        return {"terms": {k: v.to_json() for k, v in self.terms.items()},
                "sums": {k: v.to_json() for k, v in self.sums.items()},
                "cells": self.cells, "taylor_order": self.taylor_order, "converged": self.converged,
                "seconds": self.seconds, "rounds": list(self.rounds), "stopped": self.stopped}


# ----------------------------------------------------------------------------- refinement
class _State:
    """The current partition: a uniform grid plus refined cells (each with its own sub-bounds)."""

    def __init__(self, gb: GridBounds, terms, sums):
        self.gb = gb
        self.terms = terms
        self.sums = sums
        # per-cell upper of each quantity; refined cells get overwritten with their children's max
        self.upper = {t: gb.upper[t].copy() for t in terms}
        self.best_lower = {}
        self.best_at = {}
        xc = 0.5 * (gb.x_edges[:-1] + gb.x_edges[1:])
        nc = 0.5 * (gb.nu_edges[:-1] + gb.nu_edges[1:])
        self._offer(gb.lower, xc, nc)

    def _offer(self, lower: dict, xc, nc):
        quantities = dict(lower)
        for s, ts in self.sums.items():
            quantities[s] = sum(lower[t] for t in ts)
        for q, arr in quantities.items():
            j, i = np.unravel_index(int(np.argmax(arr)), arr.shape)
            v = float(arr[j, i])
            if v > self.best_lower.get(q, -1.0):
                self.best_lower[q] = v
                self.best_at[q] = (float(xc[i]), float(nc[j]))

    def sum_upper(self, s) -> np.ndarray:
        out = np.zeros_like(next(iter(self.upper.values())))
        for t in self.sums[s]:
            out = up_nonneg(out + self.upper[t])
        return out

    def quantity_upper(self, q) -> np.ndarray:
        return self.upper[q] if q in self.upper else self.sum_upper(q)

    def snapshot(self, cells: int, seconds: float) -> dict:
        row = {"cells": cells, "seconds": round(seconds, 3)}
        for q in list(self.terms) + list(self.sums):
            row[q] = [self.best_lower.get(q, 0.0), float(np.max(self.quantity_upper(q)))]
        return row


def sup_bounds(kernel: Provider, network: Provider, nu_range: tuple[float, float], *, taylor_order=2,
               terms=tuple(TERMS), sums=None, start=(64, 8), ratio: float = 1.05, max_uniform_cells: int = 2**20,
               max_cells: int = 2**21, worst_cells_per_round: int = 64, split: int = 4, max_seconds: float = 600.0,
               local_search: bool = True, stop_when=None, progress=None, runner=None) -> SupBounds:
    """Lower and upper bounds of each term's and each sum's sup over [0,1] × nu_range.

    Refines until every quantity has upper ≤ ``ratio`` × lower, or ``stop_when({quantity:
    (lower, upper)})`` returns True (e.g. every verdict is decided), or ``max_cells`` cells or
    ``max_seconds`` are spent.  The uniform phase halves the cells in the direction (x or ν)
    whose share of the worst cell's Taylor remainder is larger (on a tie, as for an order-0
    bound, the direction with fewer cells).  ``progress(round_dict)`` is
    called after each round.  ``runner`` (:mod:`.runners`) evaluates the cell blocks
    elsewhere, e.g. on a Dask cluster; it must hold the same two providers.
    """
    t0 = time.perf_counter()
    nu_lo, nu_hi = float(nu_range[0]), float(nu_range[1])
    if not (math.isfinite(nu_lo) and math.isfinite(nu_hi) and nu_lo < nu_hi):
        raise ValueError(f"nu_range must be finite (lo, hi) with lo < hi, got {nu_range!r}")
    terms = tuple(terms)
    sums = {k: v for k, v in SUMS.items() if set(v) <= set(terms)} if sums is None else sums
    quantities = list(terms) + list(sums)
    runner = runner or LocalRunner(kernel, network)
    nx, nn = int(start[0]), int(start[1])
    rounds = []

    def grid(nx, nn):
        return np.linspace(0.0, 1.0, nx + 1), np.linspace(nu_lo, nu_hi, nn + 1)

    def summary(state) -> dict:
        return {q: (state.best_lower.get(q, 0.0), float(np.max(state.quantity_upper(q)))) for q in quantities}

    def done(state) -> bool:
        summ = summary(state)
        if all(up <= ratio * lo for lo, up in summ.values()):
            return True
        return bool(stop_when and stop_when(summ))

    def record(state, cells):
        rounds.append(state.snapshot(cells, time.perf_counter() - t0))
        if progress:
            progress(rounds[-1])

    # uniform phase
    gb = grid_bounds(kernel, network, *grid(nx, nn), terms, taylor_order, runner=runner)
    state = _State(gb, terms, sums)
    if local_search:
        _precise_lower(kernel, network, state, gb, terms)
    cells = nx * nn
    record(state, cells)
    while not done(state) and 2 * nx * nn <= max_uniform_cells and time.perf_counter() - t0 < max_seconds / 2:
        # the worst quantity's worst cell: which direction carries more of its remainder?
        def badness(q):
            lo = state.best_lower.get(q, 0.0)
            return float(np.max(state.quantity_upper(q))) / max(ratio * lo, 1e-300)
        worst = max(quantities, key=badness)
        ts = sums.get(worst, (worst,))
        up = state.quantity_upper(worst)
        j, i = np.unravel_index(int(np.argmax(up)), up.shape)
        share_x = sum(float(gb.rem_x[t][j, i]) for t in ts)
        share_n = sum(float(gb.rem_nu[t][j, i]) for t in ts)
        # a tie (an order-0 term carries no direction) halves the direction with fewer cells
        if share_x > share_n or (share_x == share_n and nx <= nn):
            nx *= 2
        else:
            nn *= 2
        gb = grid_bounds(kernel, network, *grid(nx, nn), terms, taylor_order, runner=runner)
        state = _merge_lower(_State(gb, terms, sums), state)
        if local_search:
            _precise_lower(kernel, network, state, gb, terms)
        cells = nx * nn
        record(state, cells)

    # worst-cell phase: replace the worst cells by s × s sub-grids
    while not done(state) and cells < max_cells and time.perf_counter() - t0 < max_seconds:
        score = None
        for q in quantities:
            u = state.quantity_upper(q) / max(ratio * state.best_lower.get(q, 0.0), 1e-300)
            score = u if score is None else np.maximum(score, u)
        order = np.argsort(score, axis=None)[::-1][:worst_cells_per_round]
        order = [o for o in order if score.flat[o] > 1.0]
        if not order:
            break
        blocks, where = [], []
        for flat in order:
            j, i = np.unravel_index(int(flat), score.shape)
            blocks.append((np.linspace(gb.x_edges[i], gb.x_edges[i + 1], split + 1),
                           np.linspace(gb.nu_edges[j], gb.nu_edges[j + 1], split + 1)))
            where.append((j, i))
        subs = runner(blocks, terms, taylor_order)
        for (j, i), (xe, ne), sub in zip(where, blocks, subs):
            for t in terms:
                state.upper[t][j, i] = float(np.max(sub["upper"][t]))
            # a sum on a refined cell: max over sub-cells of the sub-cell sums (≤ the sum of maxima)
            state._offer(sub["lower"], 0.5 * (xe[:-1] + xe[1:]), 0.5 * (ne[:-1] + ne[1:]))
            cells += split * split - 1
        record(state, cells)

    if local_search:
        _local_search(kernel, network, state, terms, sums, nu_lo, nu_hi, gb)
        record(state, cells)

    term_bounds = {t: Bound(state.best_lower.get(t, 0.0), float(np.max(state.upper[t])), state.best_at.get(t, (0.0, 0.0)))
                   for t in terms}
    sum_bounds = {s: Bound(state.best_lower.get(s, 0.0), float(np.max(state.sum_upper(s))), state.best_at.get(s, (0.0, 0.0)))
                  for s in sums}
    converged = all(b.upper <= ratio * b.lower for b in list(term_bounds.values()) + list(sum_bounds.values()))
    if converged:
        stopped = "ratio reached"
    elif stop_when and stop_when(summary(state)):
        stopped = "every verdict decided"
    else:
        stopped = "budget"
    return SupBounds(term_bounds, sum_bounds, cells, tuple(rounds), taylor_order, converged,
                     time.perf_counter() - t0, gb, stopped)


def _precise_lower(kernel, network, state, gb: GridBounds, terms, k: int = 8) -> None:
    """Lower bounds at the centres where |D| looks largest, with the network evaluated in Arb
    (``network.precise_points``) when its float enclosures are too wide to give any (their
    rounding allowance can exceed a very accurate network's error)."""
    if not hasattr(network, "precise_points"):
        return
    xc = 0.5 * (gb.x_edges[:-1] + gb.x_edges[1:])
    nc = 0.5 * (gb.nu_edges[:-1] + gb.nu_edges[1:])
    cand = set()
    score = sum(gb.mid[t] / max(float(np.max(gb.mid[t])), 1e-300) for t in terms)
    for arr in [gb.mid[t] for t in terms] + [score]:
        for flat in np.argsort(arr, axis=None)[::-1][:k]:
            j, i = np.unravel_index(int(flat), arr.shape)
            cand.add((float(xc[i]), float(nc[j])))
    orders = sorted({TERMS[t] for t in terms})
    for x, nu in sorted(cand):
        kp = kernel.points(np.array([x]), np.array([nu]), orders)
        npp = network.precise_points(np.array([x]), np.array([nu]), orders)
        low = {t: mig(fsub(kp[TERMS[t]], npp[TERMS[t]])) for t in terms}
        state._offer(low, np.array([x]), np.array([nu]))


def _merge_lower(new: _State, old: _State) -> _State:
    for q, v in old.best_lower.items():
        if v > new.best_lower.get(q, -1.0):
            new.best_lower[q] = v
            new.best_at[q] = old.best_at[q]
    return new


def _local_search(kernel, network, state, terms, sums, nu_lo, nu_hi, gb, n: int = 9, zooms: int = 3) -> None:
    """Raise each quantity's lower bound by fine grids around its best point (zoomed)."""
    pts = sorted({TERMS[t] for t in terms})
    hx = float(np.max(np.diff(gb.x_edges)))
    hn = float(np.max(np.diff(gb.nu_edges)))
    for q in list(terms) + list(sums):
        if q not in state.best_at:
            continue
        x0, n0 = state.best_at[q]
        rx, rn = hx, hn
        for _ in range(zooms):
            xs = np.clip(np.linspace(x0 - rx, x0 + rx, n), 0.0, 1.0)
            ns = np.clip(np.linspace(n0 - rn, n0 + rn, n), nu_lo, nu_hi)
            evaluate = getattr(network, "precise_points", network.points)
            kp, npt = kernel.points(xs, ns, pts), evaluate(xs, ns, pts)
            low = {t: mig(fsub(kp[TERMS[t]], npt[TERMS[t]])) for t in terms}
            state._offer(low, xs, ns)
            x0, n0 = state.best_at[q]
            rx, rn = rx / 4, rn / 4
