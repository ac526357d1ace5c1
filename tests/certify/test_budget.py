"""Budgets that hold (issue 42): the search ends by its deadline, the last round included; a run
its clock cut replays exactly from its recorded partition; a budget too small for the first grid
is refused with what it would take; the kernel's models built ahead change no enclosure.

The timing tests run on a fake clock (each block of cells costs a fixed number of fake seconds),
so they assert the search's decisions, not this machine's speed.
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.errors import BudgetTooSmall
from workbench.certify.search import branch_bound as bb
from workbench.certify.search.branch_bound import finish_reserve, sup_bounds
from workbench.certify.search.cells import ZeroProvider

EPS = 1e-3


class _Sine:
    """A cheap stand-in network: ε sin(3x + 2ν) and its derivatives, enclosed on cells by the value
    at the centre ± the next derivative's bound times the radii (enough for the search's logic;
    the soundness of real enclosures is tested elsewhere)."""

    max_order = 9

    def __init__(self, clock=None, cost=0.0, per_cell=0.0):
        self.clock, self.cost, self.per_cell = clock, cost, per_cell
        self.blocks, self.late_blocks, self.stop = 0, 0, None

    @staticmethod
    def _value(a, b, x, nu):
        th = 3 * x + 2 * nu
        phase = [np.sin, np.cos, lambda t: -np.sin(t), lambda t: -np.cos(t)][(a + b) % 4]
        return EPS * 3.0**a * 2.0**b * phase(th)

    def points(self, xs, nus, orders):
        X, N = np.meshgrid(np.asarray(xs, float), np.asarray(nus, float))
        return {o: (self._value(*o, X, N) - 1e-15, self._value(*o, X, N) + 1e-15) for o in orders}

    def cells(self, x_edges, nu_edges, orders):
        if self.clock is not None:
            self.blocks += 1
            self.late_blocks += self.stop is not None and self.clock["t"] >= self.stop
            self.clock["t"] += self.cost + self.per_cell * (len(x_edges) - 1) * (len(nu_edges) - 1)
        xe, ne = np.asarray(x_edges, float), np.asarray(nu_edges, float)
        xc, nc = 0.5 * (xe[:-1] + xe[1:]), 0.5 * (ne[:-1] + ne[1:])
        X, N = np.meshgrid(xc, nc)
        rx, rn = np.meshgrid(0.5 * np.diff(xe), 0.5 * np.diff(ne))
        out = {}
        for a, b in orders:
            v = self._value(a, b, X, N)
            r = EPS * 3.0**a * 2.0**b * (3 * rx + 2 * rn) + 1e-15
            out[(a, b)] = (v - r, v + r)
        return out


def _clock(monkeypatch):
    clock = {"t": 0.0}

    class FakeTime:
        @staticmethod
        def perf_counter():
            return clock["t"]

    monkeypatch.setattr(bb, "time", FakeTime)
    return clock


def test_the_finish_reserve_is_a_small_bounded_part_of_the_window():
    assert finish_reserve(60.0) == pytest.approx(2.4) and finish_reserve(600.0) == 10.0
    assert finish_reserve(10.0) == 1.0 and finish_reserve(2.0) == 0.5 and finish_reserve(0.0) == 0.0


def test_a_round_of_leaves_is_cut_to_end_by_the_deadline(monkeypatch):
    """Each block costs 0.25 fake s: the uniform grid that would not end in time is not started,
    the last round of leaves is cut to what fits, and the search ends by its deadline."""
    clock = _clock(monkeypatch)
    net = _Sine(clock, cost=0.25)
    net.stop = 20.0 - finish_reserve(20.0)
    sb = sup_bounds(ZeroProvider(), net, (-0.1, 0.1), terms=("k", "k_nu"), sums={}, taylor_order=1,
                    start=(16, 4), ratio=1.0, max_seconds=20.0, block_cells=16, local_search=True)
    assert sb.stopped == "budget"
    assert net.late_blocks == 0, "a block started after the refinement's stop"
    assert clock["t"] <= 20.0, clock  # the deadline, the closing local search included
    assert sb.cells > 64 and net.blocks * 0.25 >= 0.6 * 20.0, (sb.cells, net.blocks)  # the budget was used


def test_a_round_whose_cost_was_measured_is_cut_before_it_starts(monkeypatch):
    """Cells cost 1 fake ms each: the first rounds run whole (one call each), and the round that
    the measured cost says would outlast the stop is cut to the leaves that fit, in one call."""
    clock = _clock(monkeypatch)
    net = _Sine(clock, per_cell=1e-3)
    rounds = []

    def spy(row):
        rounds.append((row.get("cells"), clock["t"]))

    net.stop = 100.0 - finish_reserve(100.0)
    sb = sup_bounds(ZeroProvider(), net, (-0.1, 0.1), terms=("k", "k_nu"), sums={}, taylor_order=1, start=(16, 4),
                    ratio=1.0, max_seconds=100.0, block_cells=16, local_search=True, progress=spy)
    assert sb.stopped == "budget" and net.late_blocks == 0 and clock["t"] <= 100.0
    grown = [b - a for (a, _), (b, _) in zip(rounds, rounds[1:]) if a and b and b > a]
    assert grown.count(64 * 15) >= 3, grown  # whole rounds of 64 leaves
    assert grown[-1] < 64 * 15 and grown[-1] % 15 == 0, grown  # the last one cut
    assert clock["t"] >= 100.0 - finish_reserve(100.0) - 1.1, clock  # ... to what fits: at most a round early


def test_a_run_its_clock_cut_replays_exactly_from_its_partition(monkeypatch):
    """--check replays by the cell counts: the cut last round must be reached again, leaf for leaf."""
    clock = _clock(monkeypatch)
    kw = dict(terms=("k", "k_nu"), sums={}, taylor_order=1, start=(16, 4), ratio=1.0, block_cells=16,
              local_search=False)
    cut = sup_bounds(ZeroProvider(), _Sine(clock, cost=0.25), (-0.1, 0.1), max_seconds=9.0, **kw)
    from workbench.certify.check import replay_of

    part = replay_of({"branch_and_bound": {"rounds": list(cut.rounds), "cells": cut.cells}})
    split_leaves, rest = divmod(cut.cells - part["uniform_cells"], 15)
    assert cut.stopped == "budget" and rest == 0 and split_leaves > 0
    assert split_leaves % 64 != 0, "the test needs a cut last round (not a whole number of rounds)"
    replay = sup_bounds(ZeroProvider(), _Sine(), (-0.1, 0.1), max_seconds=1e6,
                        max_uniform_cells=part["uniform_cells"], max_cells=part["cells"], **kw)
    assert replay.cells == cut.cells
    np.testing.assert_array_equal(np.sort(replay.leaves, axis=0), np.sort(cut.leaves, axis=0))
    for t in cut.terms:
        assert (replay.terms[t].lower, replay.terms[t].upper) == (cut.terms[t].lower, cut.terms[t].upper)


class _SlowKernel(ZeroProvider):
    """ZeroProvider with a ``prepare`` that costs ``each`` fake seconds per ν-piece (of ``pieces``)."""

    def __init__(self, clock, pieces: int, each: float):
        self.clock, self.pieces, self.each, self.calls = clock, pieces, each, []

    def prepare(self, nu_edges, orders, deadline=None, progress=None):
        self.calls.append((len(nu_edges), tuple(orders), deadline))
        for i in range(self.pieces):
            if deadline is not None and self.clock["t"] >= deadline:
                return i, self.pieces
            self.clock["t"] += self.each
            if progress is not None:
                progress(i + 1, self.pieces)
        return self.pieces, self.pieces


def test_a_budget_that_ends_in_the_kernels_models_is_refused_with_what_it_would_take(monkeypatch):
    clock = _clock(monkeypatch)
    kern = _SlowKernel(clock, pieces=100, each=0.5)
    rows = []
    with pytest.raises(BudgetTooSmall, match=r"40 of 100 ν-pieces.*--max-seconds") as err:
        sup_bounds(kern, _Sine(), (-0.1, 0.1), terms=("k",), sums={}, taylor_order=1, start=(16, 4),
                   max_seconds=20.0, progress=rows.append)
    assert "at least about 85 s" in str(err.value)  # 1.5 × 0.5 s × 100 + 10
    assert kern.calls and kern.calls[0][2] == 20.0, kern.calls  # prepared to the run's deadline
    assert rows and rows[-1]["stage"] == "kernel models" and rows[-1]["done"] == 40
    # with time enough, the same kernel is prepared once and the search runs
    clock["t"] = 0.0
    sb = sup_bounds(_SlowKernel(clock, pieces=100, each=0.5), _Sine(), (-0.1, 0.1), terms=("k",), sums={},
                    taylor_order=1, start=(16, 4), max_seconds=200.0, ratio=2.0)
    assert sb.cells >= 64


def test_a_budget_that_ends_in_the_first_grid_is_refused(monkeypatch):
    clock = _clock(monkeypatch)
    with pytest.raises(BudgetTooSmall, match="first cell grid"):
        sup_bounds(ZeroProvider(), _Sine(clock, cost=1.0), (-0.1, 0.1), terms=("k",), sums={}, taylor_order=1,
                   start=(16, 4), block_cells=16, max_seconds=2.5)


def test_the_kernels_models_built_ahead_change_no_enclosure():
    """prepare_cells fills only caches keyed by their own inputs: kernel_cells gives the same bits."""
    from workbench.certify.enclose import kernel as ke
    from workbench.certify.enclose.kernel_provider import clear_shared_kernel_models, kernel_provider
    from workbench import plants

    x_edges, nu_edges = np.linspace(0, 1, 5), np.linspace(-0.01, 0.01, 3)
    orders = [(0, 0), (1, 0), (0, 1), (1, 1)]
    got = []
    for ahead in (False, True):
        clear_shared_kernel_models()
        kern = kernel_provider(plants.chebyshev(3.0), 0.01, anchor_spacing=2.0**-8)
        if ahead:
            done, total = kern.prepare(nu_edges, orders)
            assert done == total == 6  # two ν-cells of width 0.01, in pieces of ≤ 0.004
            assert len(kern.pb._anchor_models) >= 1 and len(kern.pb._models) == 0  # no per-ν model
        got.append(kern.cells(x_edges, nu_edges, orders))
    for o in orders:
        for side in (0, 1):
            np.testing.assert_array_equal(got[0][o][side], got[1][o][side])
    clear_shared_kernel_models()
    plain = kernel_provider(plants.chebyshev(3.0), 0.01, anchor_spacing=None)
    assert ke.prepare_cells(plain.pb, nu_edges) == (0, 0)  # nothing order-independent to build without anchors


def test_the_cli_budget_is_the_whole_runs_and_a_familys_boxes_share_it():
    """--max-seconds T: one certification gets T; a family's n boxes share 0.9 T (a tenth kept for the
    family's own work); without the flag each box gets the 600 s default; --quick is T = 60 with the
    default recipe (not the coarse one it used to be); --max-cells is recorded."""
    from workbench import plants
    from workbench.certify.recipe import Recipe
    from workbench.cli import build_parser
    from workbench.commands.certify import FAMILY_SHARE, _recipe_and_budget

    model, plant = "models/chebyshev_g3_fullkernel", plants.chebyshev(3.0)

    def budget(argv, box=False, share=1):
        args = build_parser().parse_args(["certify", model, *argv])
        return _recipe_and_budget(args, model, plant, box=box, share=share)

    assert budget(["--max-seconds", "120"])[1].seconds == 120.0
    assert budget(["--max-seconds", "120"], box=True, share=5)[1].seconds == pytest.approx(120 * FAMILY_SHARE / 5)
    assert budget([], box=True, share=5)[1].seconds == 600.0
    recipe, quick = budget(["--quick"])
    assert quick.seconds == 60.0 and recipe == Recipe.for_model(model, plant)
    assert budget(["--quick", "--max-seconds", "30"])[1].seconds == 30.0
    assert budget(["--max-cells", "5000"])[1].cells == 5000
    with pytest.raises(Exception, match="--max-cells"):
        budget(["--max-cells", "0"])


def test_a_family_whose_box_share_is_too_small_says_per_box_and_what_to_give(monkeypatch, capsys):
    from workbench.certify import family as family_module
    from workbench.cli import main

    def too_small(*a, **kw):
        raise BudgetTooSmall("the time budget (10.8 s for the search) ended while the true kernel's models were "
                             "built; give a budget of at least about 47 s (--max-seconds)")

    monkeypatch.setattr(family_module, "certify_family", too_small)
    rc = main(["certify", "models/chebyshev_family_g3-4", "--plant", "chebyshev", "--gamma", "3:4", "--boxes", "5",
               "--max-seconds", "60", "--c", "1"])
    err = capsys.readouterr().err
    assert rc == 3 and "10.8 s per box (5 boxes sharing the budget)" in err and "multiply by the number of boxes" in err
