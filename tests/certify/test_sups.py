"""The sup bounds of sups.py on synthetic 'networks' whose error is known in closed form.

The kernel is the exponential family's closed form; the 'network' is that kernel plus
ε·sin(3x + 2ν), both enclosed rigorously by SympyProvider (Arb).  Then k − k̂ = -ε sin(θ),
θ = 3x + 2ν ∈ [-0.2, 3.2] on D = [0,1] × [-0.1, 0.1], so the sups are known exactly:
|k̃| → ε, |k̃_ν| → 2ε, |k̃_x| → 3ε, |k̃_xν| → 6ε, the four-term sum ε·max(7|sin θ| + 5|cos θ|)
= √74 ε, the gain-only sum ε·max(|sin θ| + 2|cos θ|) = √5 ε (both maxima lie inside).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from workbench import plants
from workbench.certify.enclose.sympy_provider import SympyProvider
from workbench.certify.search.branch_bound import grid_bounds, sup_bounds
from workbench.certify.search.cells import ZeroProvider

X, NU = plants.X, plants.NU
A0, A1, L0, L1 = 1.0, 0.5, -1.0, 1.0
KERNEL = -(A0 + A1 * NU) * sp.exp((L0 + L1 * NU + A0 + A1 * NU) * X)
EPS = 1e-3
EXACT = {"k": EPS, "k_nu": 2 * EPS, "k_x": 3 * EPS, "k_xnu": 6 * EPS}
EXACT_SUMS = {"full-kernel": math.sqrt(74) * EPS, "gain-only": math.sqrt(5) * EPS}


def _providers(eps=EPS):
    return SympyProvider(KERNEL), SympyProvider(KERNEL + sp.Float(eps) * sp.sin(3 * X + 2 * NU))


def test_closed_form_provider_encloses_the_exponential_kernel():
    k = plants.exponential(A0, A1, L0, L1).closed_form_kernel
    prov = SympyProvider(KERNEL)
    xs, nus = np.linspace(0, 1, 7), np.linspace(-0.1, 0.1, 3)
    got = prov.points(xs, nus, [(0, 0), (0, 1), (1, 0), (1, 1)])
    ref = k(xs[None, :], nus[:, None])
    for o, r in zip([(0, 0), (0, 1), (1, 0), (1, 1)], ref):
        lo, hi = got[o]
        assert np.all(lo <= r + 1e-15) and np.all(r - 1e-15 <= hi)
        assert np.max(hi - lo) < 1e-12


# the default run refines to a coarser ratio (the same soundness and convergence, fewer Arb cells);
# the tight one is behind -m slow
RATIOS = [1.2, pytest.param(1.05, marks=pytest.mark.slow)]


@pytest.mark.parametrize("ratio", RATIOS)
def test_known_sups_lie_inside_the_bounds_and_refinement_reaches_the_ratio(ratio):
    kern, net = _providers()
    sb = sup_bounds(kern, net, (-0.1, 0.1), start=(16, 4), ratio=ratio, max_seconds=1e4)
    for t, v in EXACT.items():
        b = sb.terms[t]
        assert b.lower <= v * (1 + 1e-12) and v <= b.upper, (t, b, v)
    for s, v in EXACT_SUMS.items():
        b = sb.sums[s]
        assert b.lower <= v * (1 + 1e-12) and v <= b.upper, (s, b, v)
    assert sb.converged, sb.rounds[-1]
    assert all(b.upper <= ratio * b.lower for b in list(sb.terms.values()) + list(sb.sums.values()))


@pytest.mark.parametrize("ratio", RATIOS)
def test_third_order_bounds_contain_the_known_sups_and_are_tighter(ratio):
    """The order-3 form (centre second derivatives, cell third derivatives) holds the exact sups
    with no slack and reaches the ratio, and is tighter than the order-2 form on a coarse grid."""
    kern, net = _providers()
    runs = {}
    for order in (2, 3):
        sb = sup_bounds(kern, net, (-0.1, 0.1), taylor_order=order, start=(16, 4), ratio=ratio, max_seconds=1e4)
        for t, v in EXACT.items():
            b = sb.terms[t]
            assert b.lower <= v * (1 + 1e-12) and v <= b.upper, (order, t, b, v)
        for s, v in EXACT_SUMS.items():
            assert sb.sums[s].lower <= v * (1 + 1e-12) and v <= sb.sums[s].upper, (order, s)
        assert sb.converged and sb.taylor_order == order
        gb = grid_bounds(kern, net, np.linspace(0, 1, 17), np.linspace(-0.1, 0.1, 5), tuple(EXACT), order)
        runs[order] = {t: float(np.max(gb.upper[t])) for t in EXACT}
    # on the same coarse grid the order-3 form's excess over the exact sup is < ¼ of the order-2
    # form's for every term (k's and k̂'s curvatures, O(1) each, cancel at the centres; the order-2
    # remainder adds them up over the cell)
    assert all(runs[3][t] - v < 0.25 * (runs[2][t] - v) for t, v in EXACT.items()), runs


def test_order_zero_and_one_bounds_are_sound_too():
    kern, net = _providers()
    for order in (0, 1):
        gb = grid_bounds(kern, net, np.linspace(0, 1, 33), np.linspace(-0.1, 0.1, 5), ("k", "k_nu"), order)
        assert np.max(gb.upper["k"]) >= EXACT["k"] and np.max(gb.upper["k_nu"]) >= EXACT["k_nu"]


def test_a_spoiled_network_is_seen():
    kern, net = _providers(eps=0.5)
    sb = sup_bounds(kern, net, (-0.1, 0.1), terms=("k",), start=(8, 2), max_seconds=30)
    assert sb.terms["k"].lower > 0.45


def test_the_taylor_remainder_is_what_makes_the_bound_sound():
    """D = -ε (x - 1/2)² on one cell centred at x = 1/2: value and gradient vanish at the centre,
    so a bound without the remainder would say 0; the order-2 bound must give ≥ ε/4 = sup|D|."""
    kern = SympyProvider(KERNEL)
    net = SympyProvider(KERNEL + sp.Float(EPS) * (X - sp.Rational(1, 2)) ** 2)
    gb = grid_bounds(kern, net, np.array([0.0, 1.0]), np.array([-0.1, 0.1]), ("k",), 2)
    pts = kern.points(np.array([0.5]), np.array([0.0]), [(0, 0), (1, 0), (0, 1)])
    npt = net.points(np.array([0.5]), np.array([0.0]), [(0, 0), (1, 0), (0, 1)])
    first_order = sum(max(abs(pts[o][0][0, 0] - npt[o][1][0, 0]), abs(pts[o][1][0, 0] - npt[o][0][0, 0]))
                      for o in [(0, 0), (1, 0), (0, 1)])
    assert first_order < 1e-12 < EPS / 4 <= gb.upper["k"][0, 0]


# the default case refines to its ratio (no clock involved); the slow one is the old 60 s run to 1.001,
# which stops on its time budget (the ratio is out of reach in minutes) and is held to 1.001 × the sup
@pytest.mark.parametrize("ratio, seconds", [(1.05, None), pytest.param(1.001, 60.0, marks=pytest.mark.slow)])
def test_zero_network_bounds_the_kernel_sups(ratio, seconds):
    kern = SympyProvider(KERNEL)
    sb = sup_bounds(kern, ZeroProvider(), (-0.1, 0.1), start=(16, 4), ratio=ratio, max_seconds=seconds or 1e4)
    assert seconds is not None or sb.converged, sb.rounds[-1]
    k = plants.exponential(A0, A1, L0, L1).closed_form_kernel
    xs, nus = np.linspace(0, 1, 401), np.linspace(-0.1, 0.1, 41)
    ref = [np.max(np.abs(v)) for v in k(xs[None, :], nus[:, None])]
    for t, r in zip(("k", "k_nu", "k_x", "k_xnu"), ref):
        assert sb.terms[t].lower <= r * (1 + 1e-9) <= sb.terms[t].upper * (1 + 1e-9)
        assert sb.terms[t].upper <= ratio * r + 1e-12


@pytest.mark.parametrize("bad", [(0.1, -0.1), (float("nan"), 0.1), (0.0, float("inf"))])
def test_bad_nu_range_is_refused(bad):
    kern, net = _providers()
    with pytest.raises(ValueError, match="nu_range"):
        sup_bounds(kern, net, bad)


def test_an_order_zero_bound_refines_both_directions():
    """Order 0 carries no direction (its x and ν shares tie): the uniform phase then halves
    the direction with fewer cells, so the grid stays balanced instead of only splitting x
    (which left a ReLU network's k̃_ν, whose jumps are in ν, at upper/lower = 2.7)."""
    kern, net = _providers()
    sb = sup_bounds(kern, net, (-0.1, 0.1), taylor_order=0, terms=("k",), sums={}, start=(8, 2), ratio=1.0,
                    max_uniform_cells=256, max_cells=256, local_search=False)
    assert (len(sb.grid.x_edges) - 1, len(sb.grid.nu_edges) - 1) == (16, 16)
    assert [r["cells"] for r in sb.rounds] == [16, 32, 64, 128, 256]


# ----------------------------------------------------------------------------- depth and honest counts
H, X0, NU0, WX, WN = 1e-3, 0.31416, 0.02718, 1e-4, 2e-5  # a bump 2500× narrower than the start cells
_S = ((X - sp.Float(X0)) / sp.Float(WX)) ** 2 + ((NU - sp.Float(NU0)) / sp.Float(WN)) ** 2
# H (2/(1+s) − 1/(1+2s)): decreasing in s ≥ 0, max H at the centre; its interval extension over
# a cell around the centre reaches 2H, so upper < 1.1 H needs cells of radius ≲ w/4 there
BUMP = sp.Float(H) * (2 / (1 + _S) - 1 / (1 + 2 * _S))


def _bump_bounds(threshold, **kw):
    """sup |0 − bump| = H at (X0, NU0); refine until it is decided against ``threshold``."""
    def decided(summary):
        lo, up = summary["k"]
        return up < threshold or lo >= threshold
    kw = dict(taylor_order=0, terms=("k",), sums={}, start=(4, 2), ratio=1.0001, max_uniform_cells=8,
              max_cells=20000, local_search=False, stop_when=decided, max_seconds=120) | kw
    return sup_bounds(ZeroProvider(), SympyProvider(BUMP), (-0.1, 0.1), **kw)


@pytest.mark.parametrize("threshold, verdict", [(1.1 * H, "pass"), (0.9 * H, "fail")])
def test_a_bump_far_below_the_start_grid_is_resolved_to_a_decided_verdict(threshold, verdict):
    """The bump is 1/2500 of a start cell: only refinement several levels deep (a leaf of a
    leaf of a leaf …) decides it; one level of 4 × 4 splits leaves the cell 160× too wide."""
    sb = _bump_bounds(threshold)
    b = sb.terms["k"]
    assert sb.stopped == "every verdict decided", (sb.stopped, b, sb.cells)
    assert b.lower <= H <= b.upper
    assert (b.upper < threshold) if verdict == "pass" else (b.lower >= threshold)
    widths = sb.leaves[:, 1] - sb.leaves[:, 0]
    assert widths.min() < 0.25 / 4**3  # deeper than three levels below the start grid


def test_cell_counts_are_the_leaves_of_a_partition_of_D():
    sb = _bump_bounds(1.1 * H)
    L = sb.leaves
    assert sb.cells == len(L) == sb.rounds[-1]["cells"]
    assert np.all(L[:, 0] < L[:, 1]) and np.all(L[:, 2] < L[:, 3])
    assert L[:, [0, 2]].min(axis=0).tolist() == [0.0, -0.1] and L[:, [1, 3]].max(axis=0).tolist() == [1.0, 0.1]
    area = np.sum((L[:, 1] - L[:, 0]) * (L[:, 3] - L[:, 2]))
    assert area == pytest.approx(0.2, rel=1e-12)  # disjoint leaves that cover D
    rng = np.random.default_rng(0)
    for x, nu in zip(rng.uniform(0, 1, 200), rng.uniform(-0.1, 0.1, 200)):
        inside = (L[:, 0] <= x) & (x <= L[:, 1]) & (L[:, 2] <= nu) & (nu <= L[:, 3])
        assert inside.sum() == 1  # (random points avoid the edges almost surely)
    # every round's count: the start grid plus s² − 1 per split leaf
    assert all((r["cells"] - 8) % 15 == 0 for r in sb.rounds)


def test_the_budget_is_checked_inside_the_uniform_phase(monkeypatch):
    """The budget is checked between the blocks of every phase: on a fake clock where each block
    of cells costs one second, no block starts after the deadline, and the time is used (a uniform
    doubling that its measured cost says would outlast the budget is not started; the leaves'
    first round, its cost not yet known, goes in chunks until the deadline; no wall-clock timing
    in the test)."""
    from workbench.certify.search import branch_bound as bb

    kern, net = _providers()
    clock = {"t": 0.0, "late": 0, "blocks": 0}

    class FakeTime:
        @staticmethod
        def perf_counter():
            return clock["t"]

    class SlowCells:  # the kernel provider, one fake second per block of cells
        max_order = kern.max_order

        def points(self, *a):
            return kern.points(*a)

        def cells(self, *a):
            clock["late"] += clock["t"] >= 10.0
            clock["blocks"] += 1
            clock["t"] += 1.0
            return kern.cells(*a)

    monkeypatch.setattr(bb, "time", FakeTime)
    sb = sup_bounds(SlowCells(), net, (-0.1, 0.1), start=(16, 4), ratio=1.0, max_seconds=10.0, block_cells=16,
                    local_search=False)
    assert sb.stopped == "budget" and clock["blocks"] >= 8 and clock["late"] == 0 and clock["t"] <= 10.0, clock


# ----------------------------------------------------------------------------- verdict-driven refinement
class _SplitSpy:
    """A runner that records each leaf the worst-leaf phase splits (a block of split × split
    cells) and evaluates the blocks here."""

    def __init__(self, kern, net, split=4):
        from workbench.certify.search.runners import LocalRunner

        self.inner, self.split, self.leaves = LocalRunner(kern, net), split, []
        self.preferred_blocks = 1

    def __call__(self, blocks, terms, taylor_order):
        for xe, ne in blocks:
            if len(xe) == len(ne) == self.split + 1:
                self.leaves.append((xe[0], xe[-1], ne[0], ne[-1]))
        return self.inner(blocks, terms, taylor_order)


def _gain_only_run(targets):
    kern, net = _providers()
    T = 1.02 * EXACT_SUMS["gain-only"]
    spy = _SplitSpy(kern, net)
    sb = sup_bounds(kern, net, (-0.1, 0.1), taylor_order=2, terms=("k", "k_nu"),
                    sums={"gain-only": ("k", "k_nu")}, start=(8, 2), ratio=1.0001, max_uniform_cells=16,
                    max_cells=6000, local_search=False, runner=spy, max_seconds=120,
                    stop_when=lambda s: s["gain-only"][1] < T,
                    targets=(lambda s: {"gain-only": T}) if targets else None)
    return sb, spy.leaves, T, kern, net


def _leaf_upper(kern, net, leaf):
    x0, x1, n0, n1 = leaf
    gb = grid_bounds(kern, net, np.array([x0, x1]), np.array([n0, n1]), ("k", "k_nu"), 2)
    return float(gb.upper["k"][0, 0]) + float(gb.upper["k_nu"][0, 0])


def test_verdict_driven_refinement_splits_only_the_cells_above_the_threshold():
    """With ``targets`` a leaf is split only when its sum upper bound exceeds the threshold, and
    the run ends decided, with a sound upper (≥ the exact sup √5 ε); steered by the ratio
    instead, the same run splits leaves already below the threshold (for the single terms)."""
    sb, split, T, kern, net = _gain_only_run(targets=True)
    b = sb.sums["gain-only"]
    assert sb.stopped == "every verdict decided", (sb.stopped, b, sb.cells)
    assert EXACT_SUMS["gain-only"] <= b.upper < T
    assert split and all(_leaf_upper(kern, net, leaf) > T for leaf in split)
    sb_r, split_r, *_ = _gain_only_run(targets=False)
    assert any(_leaf_upper(kern, net, leaf) <= T for leaf in split_r)


# ----------------------------------------------------------------------------- precise centres
class _WidePoints(SympyProvider):
    """The closed-form 'network' whose point enclosures of the orders ≤ (1, 1) are widened by
    ±w (a float rounding allowance the size of a tenth of the error), with the exact ones as
    ``precise_points`` (what NetworkProvider's Arb pass gives)."""

    def __init__(self, expr, w):
        super().__init__(expr)
        self.w = float(w)
        self.precise_calls = 0

    def points(self, xs, nus, orders):
        out = super().points(xs, nus, orders)
        return {o: ((lo - self.w, hi + self.w) if max(o) <= 1 else (lo, hi)) for o, (lo, hi) in out.items()}

    def precise_points(self, xs, nus, orders):
        self.precise_calls += 1
        return super().points(xs, nus, orders)


def _precise_run(precise, uniform=16, max_cells=4000, **kw):
    kern = SympyProvider(KERNEL)
    net = _WidePoints(KERNEL + sp.Float(EPS) * sp.sin(3 * X + 2 * NU), 0.1 * EPS)
    sb = sup_bounds(kern, net, (-0.1, 0.1), taylor_order=2, terms=("k",), sums={}, start=(8, 2), ratio=1.02,
                    max_uniform_cells=uniform, max_cells=max_cells, local_search=False, max_seconds=120,
                    batch_leaves=True, precise_leaves=precise, **kw)
    return sb, net


def test_precise_leaves_reach_a_ratio_the_point_allowance_forbids_and_replay_by_cells():
    """k − k̂ = −ε sin(3x + 2ν), sup ε.  With the centres' allowance ±ε/10, every float-centred
    upper is ≥ (the centre's |D|) + ε/10, so no refinement reaches upper ≤ 1.02 × lower; with
    ``precise_leaves`` the split leaves are bounded with exact centres and it does, the bounds
    still holding the exact sup.  Every round splits, so a run cut early replays bit-identically
    from its uniform cells and cell count (what ``--check`` gives it)."""
    from workbench.certify.check import replay_of

    blunt, _ = _precise_run(False)
    assert not blunt.converged and blunt.terms["k"].upper >= 1.1 * EPS
    sb, net = _precise_run(True)
    b = sb.terms["k"]
    assert sb.converged and b.lower <= EPS * (1 + 1e-12) and EPS <= b.upper <= 1.02 * b.lower, b
    assert net.precise_calls > 0
    counts = [r["cells"] for r in sb.rounds]
    assert all(c1 > c0 for c0, c1 in zip(counts, counts[1:]))  # every round split a leaf
    assert sb.cells == len(sb.leaves) == counts[-1]
    # a run cut early (as by its budget) replays to its own partition
    cut, _ = _precise_run(True, max_cells=sb.cells - 15 * 4)
    assert not cut.converged and cut.cells < sb.cells
    rep = replay_of({"branch_and_bound": {"rounds": list(cut.rounds), "cells": cut.cells}})
    again, _ = _precise_run(True, uniform=rep["uniform_cells"], max_cells=rep["cells"])
    assert again.cells == cut.cells
    assert (again.terms["k"].lower, again.terms["k"].upper) == (cut.terms["k"].lower, cut.terms["k"].upper)


# ----------------------------------------------------------------------------- the end of the uniform phase
class _GridState:
    """What _Refinement.bad_cells_cheaper_as_leaves reads of a state: one term's per-cell uppers."""

    def __init__(self, up):
        from types import SimpleNamespace

        self.up, self.gb, self.best_lower = up, SimpleNamespace(upper={"k": up}), {"k": 1e-9}

    def quantity_upper(self, q):
        return self.up

    def max_upper(self, q):
        return float(self.up.max())


def _bad_cells(n_bad, n=1000):
    up = np.full(n, 0.5)
    up[:n_bad] = 2.0  # above the threshold 1
    return _GridState(up.reshape(40, 25))


@pytest.mark.parametrize("split, n_bad, ends", [
    (4, 25, True), (4, 26, False),    # 5 × 16 per bad cell against 2 per cell: ≤ 1000 / 40
    (4, 100, False),                  # 1/10 bad (the γ ∈ [3.5, 4] box at 65 536 cells): another doubling
    (2, 100, True), (2, 101, False),  # 5 × 4 per bad cell: ≤ 1000 / 10
    (4, 0, True),
])
def test_the_uniform_phase_ends_when_the_bad_cells_are_cheaper_as_leaves(split, n_bad, ends):
    """The uniform phase ends once splitting the cells above their threshold into split × split
    leaves, each leaf cell priced at LEAF_CELL_COST uniform cells, costs no more than the next
    grid (two cells per cell)."""
    from workbench.certify.search import branch_bound as bb

    assert bb.LEAF_CELL_COST == 5.0  # the priced constant these counts are worked out for
    run = bb._Refinement(None, None, (-0.1, 0.1), ("k",), {}, 2, 1.05, 10.0, None, lambda m: {"k": 1.0}, None,
                         None, 1, True)
    assert run.bad_cells_cheaper_as_leaves(_bad_cells(n_bad), split) is ends


def test_without_targets_or_adaptive_uniform_the_uniform_phase_runs_on():
    from workbench.certify.search import branch_bound as bb

    run = bb._Refinement(None, None, (-0.1, 0.1), ("k",), {}, 2, 1.05, 10.0, None, None, None, None, 1, False)
    assert run.bad_cells_cheaper_as_leaves(_bad_cells(0), 4) is False
