"""Rigorous lower and upper bounds of the error sups over D, refined by branch and bound.

Lower bound: at any point p, |D(p)| ≥ mig(D(p)) (the smallest |·| over the point's
enclosure), so max over evaluated points of mig is a lower bound of the sup — of each term,
and of each sum with the terms taken at the same point.  The points are the cell centres,
then a local search (a fine grid around the best centre, zoomed twice).

Refinement ("branch and bound"): start from a uniform grid of cells; while some quantity has
upper > ratio × lower and the budget allows, split: a uniform doubling in the direction whose
remainder dominates while the grid is small, then the worst leaves of the partition, best
first and to any depth (each leaf carries its own bounds and is replaced by an s × s
sub-grid of new leaves, which are split again when they are the worst).  The cell count is
the number of leaves.  The time budget is checked between blocks in every phase.  Every
round's (lower, upper) is recorded for the convergence figure.


Every upper bound is the max over a partition of D of the per-cell bounds of :mod:`.cells`;
every lower bound is a mignitude at an evaluated point.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ...errors import BudgetTooSmall
from ..arith.floats import fsub, mig, up_nonneg
from .cells import GridBounds, Provider, SUMS, TERMS
from .runners import LocalRunner


def grid_bounds(kernel: Provider, network: Provider, x_edges, nu_edges, terms, taylor_order,
                block_cells: int = 2**17, runner=None, deadline: float | None = None) -> GridBounds | None:
    """Per-cell upper bounds and centre lower bounds of every term on the cell grid
    (evaluated in blocks of ν-rows of about ``block_cells`` cells, to bound memory; with a
    ``runner`` of :mod:`.runners`, in at least ``runner.preferred_blocks`` blocks).

    ``deadline`` (a ``time.perf_counter()`` value): the blocks go to the runner
    ``runner.preferred_blocks`` at a time and None is returned once the deadline has passed
    between two such batches (the grid is then incomplete, so it is no partition of D).
    """
    x_edges = np.asarray(x_edges, dtype=float)
    nu_edges = np.asarray(nu_edges, dtype=float)
    nx, nn = len(x_edges) - 1, len(nu_edges) - 1
    rows = max(1, block_cells // max(nx, 1))
    runner = runner or LocalRunner(kernel, network)
    rows = max(1, min(rows, math.ceil(nn / runner.preferred_blocks)))
    blocks = [(x_edges, nu_edges[j0:min(nn, j0 + rows) + 1]) for j0 in range(0, nn, rows)]
    if deadline is None:
        parts = runner(blocks, terms, taylor_order)
    else:
        parts, step = [], max(1, int(runner.preferred_blocks))
        for b0 in range(0, len(blocks), step):
            if time.perf_counter() >= deadline:
                return None
            parts.extend(runner(blocks[b0:b0 + step], terms, taylor_order))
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
    leaves: np.ndarray | None = field(default=None, repr=False, compare=False)  # (cells, 4): x0, x1, ν0, ν1

    def to_json(self) -> dict:
        return {"terms": {k: v.to_json() for k, v in self.terms.items()},
                "sums": {k: v.to_json() for k, v in self.sums.items()},
                "cells": self.cells, "taylor_order": self.taylor_order, "converged": self.converged,
                "seconds": self.seconds, "rounds": list(self.rounds), "stopped": self.stopped}


# ----------------------------------------------------------------------------- refinement
class _State:
    """The best lower bounds found so far (each quantity's largest mignitude, and where)."""

    def __init__(self, gb: GridBounds, terms, sums):
        self.gb = gb
        self.terms = terms
        self.sums = sums
        self.upper = {t: gb.upper[t].copy() for t in terms}  # the uniform grid's per-cell uppers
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

    def max_upper(self, q) -> float:
        return float(np.max(self.quantity_upper(q)))

    def snapshot(self, cells: int, seconds: float, uppers=None) -> dict:
        """One round's [lower, upper] per quantity; the uppers from ``uppers`` (the leaves of the
        partition) when given, else from this uniform grid."""
        src = self if uppers is None else uppers
        row = {"cells": cells, "seconds": round(seconds, 3)}
        for q in list(self.terms) + list(self.sums):
            row[q] = [self.best_lower.get(q, 0.0), src.max_upper(q)]
        return row


class _Leaves:
    """The partition of D as leaves, each a cell [x0, x1] × [n0, n1] with its own per-term
    upper bounds (and per-sum uppers: the sum of the leaf's term uppers, rounded up).

    A split leaf is removed (its uppers set to 0, ``alive`` False) and its s × s children are
    appended, so the leaves always tile D and ``count`` is the number of leaves.  The worst
    leaf is found best-first from a heap keyed by −score, score = max over quantities of
    (leaf upper) / (ratio × best lower): a key is computed with the lower bounds of its
    push, and lower bounds only grow, so a stale key is ≥ the true score; a popped leaf whose
    recomputed score is below the next key is pushed back (lazy re-keying).  Ties are broken
    by the leaf index, so the order of splits is deterministic.
    """

    def __init__(self, state: _State, terms, sums):
        gb = state.gb
        self.terms, self.sums = tuple(terms), dict(sums)
        nx, nn = len(gb.x_edges) - 1, len(gb.nu_edges) - 1
        X0, N0 = np.meshgrid(gb.x_edges[:-1], gb.nu_edges[:-1])
        X1, N1 = np.meshgrid(gb.x_edges[1:], gb.nu_edges[1:])
        self.n = nx * nn
        cap = max(1024, 2 * self.n)
        self.edges = np.zeros((cap, 4))
        self.edges[: self.n] = np.stack([X0.ravel(), X1.ravel(), N0.ravel(), N1.ravel()], axis=1)
        self.up = {q: np.zeros(cap) for q in list(self.terms) + list(self.sums)}
        for q in self.up:
            self.up[q][: self.n] = state.quantity_upper(q).ravel()
        self.alive = np.zeros(cap, dtype=bool)
        self.alive[: self.n] = True
        self.count = self.n
        self.heap: list = []

    def _grow(self, need: int):
        cap = len(self.alive)
        if need <= cap:
            return
        new = max(need, 2 * cap)
        self.edges = np.concatenate([self.edges, np.zeros((new - cap, 4))])
        for q in self.up:
            self.up[q] = np.concatenate([self.up[q], np.zeros(new - cap)])
        self.alive = np.concatenate([self.alive, np.zeros(new - cap, dtype=bool)])

    def scores(self, idx, denom: dict) -> np.ndarray:
        with np.errstate(over="ignore"):  # a score past the float range is inf: the worst leaf
            return np.max(np.stack([self.up[q][idx] / denom[q] for q in self.up]), axis=0)

    def push(self, idx, denom: dict):
        for i, s in zip(idx.tolist(), self.scores(idx, denom).tolist()):
            heapq.heappush(self.heap, (-s, i))

    def pop_worst(self, k: int, denom: dict) -> list[int]:
        """Up to ``k`` alive leaves of score > 1, worst first (their true scores, re-keyed)."""
        out = []
        while self.heap and len(out) < k:
            key, i = heapq.heappop(self.heap)
            if not self.alive[i]:
                continue
            s = float(self.scores(np.array([i]), denom)[0])
            if s <= 1.0:
                if -key <= 1.0:
                    break
                heapq.heappush(self.heap, (-s, i))  # re-keyed; it may still be > 1 for no leaf
                continue
            if self.heap and s < -self.heap[0][0]:
                heapq.heappush(self.heap, (-s, i))
                continue
            out.append(i)
        return out

    def replace(self, i: int, xe, ne, sub: dict):
        """Leaf i → the sub-grid xe × ne with the per-term uppers of ``sub`` (:func:`.cells.block_bounds`)."""
        sx, sn = len(xe) - 1, len(ne) - 1
        m = sx * sn
        self._grow(self.n + m)
        X0, N0 = np.meshgrid(xe[:-1], ne[:-1])
        X1, N1 = np.meshgrid(xe[1:], ne[1:])
        rows = np.arange(self.n, self.n + m)
        self.edges[rows] = np.stack([X0.ravel(), X1.ravel(), N0.ravel(), N1.ravel()], axis=1)
        for t in self.terms:
            self.up[t][rows] = np.asarray(sub["upper"][t], dtype=float).ravel()
        for s, ts in self.sums.items():
            acc = np.zeros(m)
            for t in ts:
                acc = up_nonneg(acc + self.up[t][rows])
            self.up[s][rows] = acc
        self.alive[rows] = True
        self.alive[i] = False
        for q in self.up:
            self.up[q][i] = 0.0  # uppers are ≥ 0: a dead leaf never is the max
        self.n += m
        self.count += m - 1
        return rows

    def max_upper(self, q) -> float:
        return float(np.max(self.up[q][: self.n]))

    def partition(self) -> np.ndarray:
        """(count, 4) array of the leaves' [x0, x1, n0, n1]."""
        return self.edges[: self.n][self.alive[: self.n]].copy()


def sup_bounds(kernel: Provider, network: Provider, nu_range: tuple[float, float], *, taylor_order=2,
               terms=tuple(TERMS), sums=None, start=(64, 8), ratio: float = 1.05, max_uniform_cells: int = 2**20,
               max_cells: int = 2**21, worst_cells_per_round: int = 64, split: int = 4, max_seconds: float = 600.0,
               local_search: bool = True, stop_when=None, targets=None, progress=None, runner=None,
               block_cells: int = 2**15, batch_leaves: bool = False, adaptive_uniform: bool = False,
               precise_leaves: bool = False, deadline: float | None = None) -> SupBounds:
    """Lower and upper bounds of each term's and each sum's sup over [0,1] × nu_range.

    Refines until every quantity has upper ≤ ``ratio`` × lower, or ``stop_when({quantity:
    (lower, upper)})`` returns True (e.g. every verdict is decided), or ``max_cells`` leaves or
    ``max_seconds`` are spent (checked between blocks of every phase).  The uniform phase
    halves the cells in the direction (x or ν) whose share of the worst cell's Taylor
    remainder is larger (on a tie, as for an order-0 bound, the direction with fewer cells),
    up to ``max_uniform_cells`` or half the time; then the partition's worst leaves are split
    into ``split`` × ``split`` sub-grids, best-first and to any depth (:class:`_Leaves`).
    ``targets({quantity: (lower, upper)}) -> {quantity: threshold}`` (verdict-driven
    refinement): when given, a leaf is worth splitting only if its upper bound of one of the
    returned quantities exceeds that quantity's threshold (e.g. a sum's ε*), worst
    (upper / threshold) first; the quantities left out (the single terms, a decided approach)
    then steer no split, so all the cells go to the bounds a verdict waits on.  Without it a
    leaf is scored by upper / (``ratio`` × lower) over every quantity.  The thresholds may only
    grow or drop out as the run goes on (the heap's stale keys stay ≥ the true scores).
    ``batch_leaves``: each round's split leaves are evaluated together
    (:func:`.cells.blocks_bounds`, one network pass for all of them: 15–26× faster per cell than
    one leaf at a time on a tanh DeepONet); the bounds are the same formulas, so only their
    last bits can differ from a run without it (which is why a certificate records it).
    ``adaptive_uniform``: the uniform phase also ends once splitting the cells that still need it
    (upper above the quantity's threshold, or above ``ratio`` × lower) as leaves is predicted to
    cost no more than the next grid (at most 1/40 of them with ``split`` 4,
    :meth:`_Refinement.bad_cells_cheaper_as_leaves`), as it always does with ``targets``.
    ``precise_leaves``: the worst-leaf phase evaluates the network's values and first
    derivatives at the sub-cells' centres in Arb (:func:`.cells.block_bounds`' ``precise``),
    which removes the float rounding allowance from the Taylor form's undivided |D(p)| term
    (it held ``--tight`` at upper / lower ≈ 1.09 on k_ν of the shipped γ = 3 network).  A
    uniform-phase leaf gets Arb centres by being split (tried and dropped: bounding it again
    unsplit first, which refines nothing and costs ~40% of a split).  A round always splits,
    so a replay by the cell count stays exact.
    ``progress(round_dict)`` is called after each round (the dict also carries
    ``seconds_left``), and ``progress({"stage": ..., "done": i, "total": n})`` while the kernel's
    models for the first grid are built.  ``runner`` (:mod:`.runners`) evaluates the cell blocks
    elsewhere, e.g. on a Dask cluster; it must hold the same two providers.

    The budget (issue 42): ``deadline`` (a ``time.perf_counter()`` value; default now +
    ``max_seconds``) is when the whole search must have ended, its closing local search included.
    The refinement stops :func:`finish_reserve` before it; a uniform grid is not started, and a
    round of leaves is cut to the leaves, when the time measured so far says it would not end in
    time (a cut round is the last: a replay by the cell count reaches the same leaves).  If the
    deadline comes before the first grid is bounded — on a large ν-range the kernel's models for it
    take most of a minute, and they are built first (``kernel.prepare``) so that this can be told
    early — there is no partition of D and no upper bound: :class:`..errors.BudgetTooSmall`.
    """
    nu_lo, nu_hi = float(nu_range[0]), float(nu_range[1])
    if not (math.isfinite(nu_lo) and math.isfinite(nu_hi) and nu_lo < nu_hi):
        raise ValueError(f"nu_range must be finite (lo, hi) with lo < hi, got {nu_range!r}")
    terms = tuple(terms)
    sums = {k: v for k, v in SUMS.items() if set(v) <= set(terms)} if sums is None else sums
    run = _Refinement(kernel, network, (nu_lo, nu_hi), terms, sums, taylor_order, ratio, max_seconds, stop_when,
                      targets, progress, runner or LocalRunner(kernel, network), block_cells, adaptive_uniform,
                      deadline, local_search)
    state, gb, out_of_time = run.uniform_phase(start, max_uniform_cells, local_search, split)
    leaves, out_of_time = run.leaf_phase(state, out_of_time, max_cells, worst_cells_per_round, split,
                                         batch_leaves, precise_leaves)
    if local_search:
        _local_search(kernel, network, state, terms, sums, nu_lo, nu_hi, gb)
        run.record(state, leaves.count, leaves)
    return run.result(state, leaves, gb)


class _Refinement:
    """The branch and bound of :func:`sup_bounds`: its settings, the rounds recorded so far, and
    the two phases (uniform grids, then the worst leaves split to any depth)."""

    def __init__(self, kernel, network, nu_range, terms, sums, taylor_order, ratio, max_seconds, stop_when,
                 targets, progress, runner, block_cells, adaptive_uniform, deadline=None, local_search=True):
        self.t0 = time.perf_counter()
        self.deadline = self.t0 + float(max_seconds) if deadline is None else float(deadline)
        self.max_seconds = self.deadline - self.t0
        # the refinement ends this much before the deadline, for the closing local search
        self.stop_at = self.deadline - (finish_reserve(self.max_seconds) if local_search else 0.0)
        self.kernel, self.network, self.runner = kernel, network, runner
        self.nu_lo, self.nu_hi = nu_range
        self.terms, self.sums, self.taylor_order = terms, sums, taylor_order
        self.quantities = list(terms) + list(sums)
        self.ratio, self.stop_when, self.targets, self.progress = ratio, stop_when, targets, progress
        self.block_cells, self.adaptive_uniform = block_cells, adaptive_uniform
        self.rounds = []

    def prepare_kernel(self, nu_edges) -> None:
        """The kernel's models for the first grid (:meth:`.enclose.kernel_provider.SeriesKernelProvider.prepare`),
        built here before it up to the deadline, when the cells are bounded in this process."""
        prepare = getattr(self.kernel, "prepare", None)
        if prepare is None or not isinstance(self.runner, LocalRunner):
            return
        from .cells import required_orders

        t = time.perf_counter()
        report = None
        if self.progress:
            def report(i, n):
                self.progress({"stage": "kernel models", "done": i, "total": n,
                               "seconds": round(time.perf_counter() - self.t0, 3),
                               "seconds_left": max(0.0, self.deadline - time.perf_counter())})
        done, total = prepare(nu_edges, sorted(required_orders(self.taylor_order, self.terms)[1]), self.deadline,
                              report)
        if done < total:
            each = (time.perf_counter() - t) / max(done, 1)
            raise BudgetTooSmall(f"the time budget ({self.max_seconds:.3g} s for the search) ended while the true "
                                 f"kernel's models for the first cell grid were built ({done} of {total} ν-pieces, "
                                 f"about {each:.2g} s each), so there is no upper bound to report: give a budget of "
                                 f"at least about {1.5 * each * total + 10:.0f} s (--max-seconds)")

    def chunks_by_deadline(self, blocks, extra) -> list:
        """The sub-grids of a round whose cost is not known yet, in growing chunks (1, 2, 4, … leaves,
        each sized by the cost per leaf measured on the last) until the refinement's stop: the results
        of the chunks that ended (the leaves they split are the round's; up to the rounding of a
        differently shaped product, :func:`.cells.blocks_bounds`, what one call gives, and what a
        replay of that many leaves evaluates in one).  The stop is passed by at most one leaf's cost."""
        subs, b0, size, each = [], 0, 1, 0.0
        while b0 < len(blocks):
            left = self.stop_at - time.perf_counter()
            if each > 0.0:
                size = min(size, int(left / (SAFETY * each)))
            if left <= 0.0 or size < 1:
                break
            t = time.perf_counter()
            part = blocks[b0:b0 + size]
            subs.extend(self.runner(part, self.terms, self.taylor_order, **extra))
            each = (time.perf_counter() - t) / len(part)
            b0 += len(part)
            size *= 2
        return subs

    def grid(self, nx, nn):
        return np.linspace(0.0, 1.0, nx + 1), np.linspace(self.nu_lo, self.nu_hi, nn + 1)

    def summary(self, state, leaves=None) -> dict:
        src = leaves if leaves is not None else state
        return {q: (state.best_lower.get(q, 0.0), src.max_upper(q)) for q in self.quantities}

    def done(self, state, leaves=None) -> bool:
        summ = self.summary(state, leaves)
        if all(up <= self.ratio * lo for lo, up in summ.values()):
            return True
        return bool(self.stop_when and self.stop_when(summ))

    def denominators(self, state, leaves=None) -> dict:
        """What a leaf's upper bound of each quantity is divided by to score it: ratio × lower,
        or with ``targets`` the quantity's threshold (inf for a quantity that steers no split)."""
        if self.targets is None:
            return {q: max(self.ratio * state.best_lower.get(q, 0.0), 1e-300) for q in self.quantities}
        goal = self.targets(self.summary(state, leaves))
        # (an ε* ball whose lower end is 0 — a B̆ so large that ε* is below its enclosure's width —
        # steers like the smallest positive threshold instead of dividing by 0)
        return {q: max(float(goal[q]), 1e-300) if q in goal else math.inf for q in self.quantities}

    def record(self, state, cells, leaves=None):
        row = state.snapshot(cells, time.perf_counter() - self.t0, leaves)  # not the stale uniform-grid uppers
        self.rounds.append(row)
        if self.progress:
            self.progress(dict(row, seconds_left=max(0.0, self.deadline - time.perf_counter())))

    def bad_cells_cheaper_as_leaves(self, state, split: int = 4) -> bool:
        """With ``targets`` or ``adaptive_uniform``: splitting the cells that exceed their
        quantity's threshold (or ``ratio`` × lower) as leaves, ``split`` × ``split`` each, is
        predicted to cost no more than the next uniform grid (2 cells per cell): the uniform phase
        ends.  A leaf's sub-grid costs :data:`LEAF_CELL_COST` × its cells in uniform-grid cells, so
        with split 4 this is at most 1/40 of the cells bad.  (It was 1/8, which priced a leaf's
        cells as a uniform grid's: on the box γ ∈ [3.5, 4] of the shipped γ ∈ [3, 8] network the
        phase then ended at 65 536 cells with 11 % of them bad, and 105 000 leaf cells took 420 s
        where one more doubling, 45 s, decides the box.)  The rule only ends the phase later than
        the old one did, so a replay of a certificate made with it, capped at its recorded uniform
        count, reaches the same grid."""
        if self.targets is None and not self.adaptive_uniform:
            return False
        den = self.denominators(state)
        bad = np.zeros(state.gb.upper[self.terms[0]].shape, dtype=bool)
        for q in self.quantities:
            if math.isfinite(den[q]):
                bad |= state.quantity_upper(q) > den[q]
        return LEAF_CELL_COST * split * split * int(np.count_nonzero(bad)) <= 2 * bad.size

    def finer_grid(self, state, gb, nx, nn) -> tuple[int, int]:
        """The next uniform grid: the worst quantity's worst cell halved in the direction that
        carries more of its remainder (steered by upper / (ratio × lower) over every quantity, also
        with ``targets``: on a family box of the shipped network the sum's own worst cell chose the
        direction that left the upper 1.6× higher at the same cell count); a tie (an order-0 term
        carries no direction) halves the direction with fewer cells."""
        den = {q: max(self.ratio * state.best_lower.get(q, 0.0), 1e-300) for q in self.quantities}
        worst = max(self.quantities, key=lambda q: state.max_upper(q) / den[q])
        ts = self.sums.get(worst, (worst,))
        up = state.quantity_upper(worst)
        j, i = np.unravel_index(int(np.argmax(up)), up.shape)
        share_x = sum(float(gb.rem_x[t][j, i]) for t in ts)
        share_n = sum(float(gb.rem_nu[t][j, i]) for t in ts)
        return (2 * nx, nn) if (share_x > share_n or (share_x == share_n and nx <= nn)) else (nx, 2 * nn)

    def uniform_phase(self, start, max_uniform_cells, local_search, split: int = 4):
        """Uniform grids from ``start``, each halved in one direction (the first grid is always
        evaluated whole: it is the coarsest partition), until done, the cell limit, half the time,
        or few bad cells (their ``split`` × ``split`` leaves cheaper than the next grid); (the state,
        the last whole grid's bounds, whether the clock ended it)."""
        kernel, network, terms = self.kernel, self.network, self.terms
        nx, nn = int(start[0]), int(start[1])
        self.prepare_kernel(self.grid(nx, nn)[1])
        t_grid = time.perf_counter()
        gb = grid_bounds(kernel, network, *self.grid(nx, nn), terms, self.taylor_order,
                         block_cells=self.block_cells, runner=self.runner, deadline=self.deadline)
        if gb is None:
            raise BudgetTooSmall(f"the time budget ({self.max_seconds:.3g} s for the search) ended before the first "
                                 f"cell grid ({nx} x {nn}) was bounded, so there is no upper bound to report: give a "
                                 "larger budget (--max-seconds)")
        grid_seconds = time.perf_counter() - t_grid
        state = _State(gb, terms, self.sums)
        if local_search:
            _precise_lower(kernel, network, state, gb, terms)
        self.record(state, nx * nn)
        self.per_cell = grid_seconds / (nx * nn)
        while (not self.done(state) and 2 * nx * nn <= max_uniform_cells
               and time.perf_counter() - self.t0 < self.max_seconds / 2
               and not self.bad_cells_cheaper_as_leaves(state, split)
               and time.perf_counter() + SAFETY * 2 * grid_seconds < self.stop_at):  # the next grid ends in time
            mx, mn = self.finer_grid(state, gb, nx, nn)
            t_grid = time.perf_counter()
            new_gb = grid_bounds(kernel, network, *self.grid(mx, mn), terms, self.taylor_order,
                                 block_cells=self.block_cells, runner=self.runner, deadline=self.stop_at)
            if new_gb is None:  # the budget ended inside the grid: keep the last whole partition
                return state, gb, True
            grid_seconds = time.perf_counter() - t_grid
            self.per_cell = grid_seconds / (mx * mn)
            nx, nn, gb = mx, mn, new_gb
            state = _merge_lower(_State(gb, terms, self.sums), state)
            if local_search:
                _precise_lower(kernel, network, state, gb, terms)
            self.record(state, nx * nn)
        return state, gb, False

    def leaf_phase(self, state, out_of_time, max_cells, worst_cells_per_round, split, batch_leaves, precise_leaves):
        """Split the worst leaves into ``split`` × ``split`` sub-grids, best-first and to any depth,
        ``worst_cells_per_round`` a round, until done, ``max_cells`` leaves or the deadline; (the
        leaves, whether the clock ended the run)."""
        leaves = _Leaves(state, self.terms, self.sums)
        leaves.push(np.arange(leaves.n), self.denominators(state, leaves))
        batch = max(1, int(worst_cells_per_round))
        extra = ({"batch": True} if batch_leaves else {}) | ({"precise": True} if precise_leaves else {})
        per_leaf = None  # seconds per leaf, measured on the last round
        guess = FIRST_ROUND_FACTOR * self.per_cell * split * split  # before any round: from the uniform grid
        while (not out_of_time and not self.done(state, leaves) and leaves.count + split * split - 1 <= max_cells
               and time.perf_counter() < self.stop_at):
            room = (max_cells - leaves.count) // max(split * split - 1, 1)
            want = min(batch, room)
            fits = int((self.stop_at - time.perf_counter()) / max(SAFETY * (per_leaf or guess), 1e-12))
            if per_leaf is not None and fits < 1:
                out_of_time = True
                break
            # a round predicted to outlast the deadline: cut to what fits (its cost measured), or, before
            # any round has been timed, evaluated in chunks until the deadline; a cut round is the last
            chunked = per_leaf is None and fits < want
            cut = per_leaf is not None and fits < want
            t_round = time.perf_counter()
            picked = leaves.pop_worst(min(want, fits) if cut else want, self.denominators(state, leaves))
            if not picked:
                break
            blocks = [(np.linspace(leaves.edges[i, 0], leaves.edges[i, 1], split + 1),
                       np.linspace(leaves.edges[i, 2], leaves.edges[i, 3], split + 1)) for i in picked]
            if chunked:
                subs = self.chunks_by_deadline(blocks, extra)
                if len(subs) < len(picked):  # the deadline came: the leaves not split go back
                    leaves.push(np.array(picked[len(subs):], dtype=int), self.denominators(state, leaves))
                    picked, blocks, cut = picked[:len(subs)], blocks[:len(subs)], True
                if not picked:
                    out_of_time = True
                    break
            else:
                subs = self.runner(blocks, self.terms, self.taylor_order, **extra)
            for i, (xe, ne), sub in zip(picked, blocks, subs):
                state._offer(sub["lower"], 0.5 * (xe[:-1] + xe[1:]), 0.5 * (ne[:-1] + ne[1:]))
            den = self.denominators(state, leaves)
            for i, (xe, ne), sub in zip(picked, blocks, subs):
                leaves.push(leaves.replace(i, xe, ne, sub), den)
            self.record(state, leaves.count, leaves)
            per_leaf = (time.perf_counter() - t_round) / len(picked)
            if cut:
                out_of_time = True
                break
        if time.perf_counter() >= self.stop_at and not self.done(state, leaves):
            out_of_time = True
        return leaves, out_of_time

    def result(self, state, leaves, gb) -> "SupBounds":
        """The bounds of every term and sum, and why the refinement stopped."""
        def bound(q):
            return Bound(state.best_lower.get(q, 0.0), leaves.max_upper(q), state.best_at.get(q, (0.0, 0.0)))

        term_bounds = {t: bound(t) for t in self.terms}
        sum_bounds = {s: bound(s) for s in self.sums}
        converged = all(b.upper <= self.ratio * b.lower
                        for b in list(term_bounds.values()) + list(sum_bounds.values()))
        if converged:
            stopped = "ratio reached"
        elif self.stop_when and self.stop_when(self.summary(state, leaves)):
            stopped = "every verdict decided"
        else:
            stopped = "budget"
        return SupBounds(term_bounds, sum_bounds, leaves.count, tuple(self.rounds), self.taylor_order, converged,
                         time.perf_counter() - self.t0, gb, stopped, leaves.partition())


SAFETY = 1.25  # a round's or a grid's time is predicted as this × the time measured for its kind of work
# A leaf's split × split sub-grid costs 5–17.5× per cell what a cell of a uniform grid does: the uniform
# grid shares each ν-cell's and each x-cell's network pass and kernel model with its whole row or column, a
# leaf with its few sub-cells.  Measured: 56 ms a 4 × 4 leaf in the leaf rounds of the box γ ∈ [3.5, 4] of
# chebyshev_family_g3-8 against 0.7 ms a cell of its 256 × 256 grid (5×); `workbench bench certify`'s
# leaf_cost rows, 64 leaves scattered over the grid (more ν-rows, so more kernel shifts, than a round's
# clustered worst leaves), 8.3× on that box and 17.5× on the shipped γ = 3 network.  Two uses of the ratio:
# FIRST_ROUND_FACTOR predicts the first round of leaves before any is timed; a round it predicts to outlast
# the deadline is evaluated in growing chunks, the deadline checked between them
# (_Refinement.chunks_by_deadline).  A leaf costlier than it predicts (up to 17.5× measured) lets that one
# round run past the stop by the excess.
FIRST_ROUND_FACTOR = 10.0
# LEAF_CELL_COST, the lowest measured, prices the end of the uniform phase
# (_Refinement.bad_cells_cheaper_as_leaves), so the phase ends no later than the leaves' cost says.
LEAF_CELL_COST = 5.0


def finish_reserve(window: float) -> float:
    """Seconds kept at the end of a search window of ``window`` s for its closing local search
    (:func:`_local_search`: 1–3 s measured on the shipped networks): 4 % of the window, at least 1 s
    and at most 10 s, never more than a quarter of the window."""
    return min(max(0.04 * window, 1.0), 10.0, 0.25 * max(window, 0.0))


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
