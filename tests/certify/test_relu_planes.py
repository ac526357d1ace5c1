"""Two-sided ReLU planes (linear_tangent.relax_relu) and the ReLU derivatives k̂_ν, k̂_x, k̂_xν on
cells that they bound (issue 42, item 1), against exact references with no slack.

References are independent of the code under test: the planes are checked in exact rational
arithmetic (fractions.Fraction) at the corners, at 0 and at random points of random boxes, for
every Clarke derivative s ∈ {0, ½, 1} allowed there; the networks in Arb ball arithmetic (200
bits), relu and its derivative decided on the ball (a sample whose pre-activation ball meets 0
is a kink: it is skipped, as it has measure zero and the Clarke set there is covered by the
plane test).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import torch
from flint import arb, arb_mat, ctx

from workbench import plants
from workbench.certify.enclose.network import linear_tangent as lt
from workbench.certify.enclose.network.mlp import layers_of
from workbench.certify.enclose.network.provider import NetworkProvider
from workbench.certify.enclose.plant_forms import beta_family

from .test_certify import _net
from .test_linear_bounds import _inside, _random_mlp
from .test_linear_tangent import _arb_jet, _box

torch.set_num_threads(1)


class _Kink(Exception):
    """A sample whose pre-activation ball meets 0: relu' is not decided there."""


def _random_boxes(rng, n):
    """Boxes of every kind: straddling 0 or one-signed (kinds 0, 4, 5), [0, w] (1), [−w, 0] (2), a point (3)."""
    lo = rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 1, n)
    w = np.abs(rng.standard_normal(n)) * 10.0 ** rng.uniform(-3, 1, n)
    kind = rng.integers(0, 6, n)
    lo = np.where(kind == 1, 0.0, np.where(kind == 2, -w, lo))
    hi = np.where(kind == 2, 0.0, np.where(kind == 3, lo, lo + w))
    return lo, hi


def _samples(rng, lo, hi, k=5):
    pts = [lo, hi, np.clip(0.0, lo, hi)] + [rng.uniform(lo, hi) for _ in range(k)]
    return pts


def test_relu_planes_hold_on_the_box():
    """relu(z) and s·z' (s the Clarke derivative at z: 1 on z > 0, 0 on z < 0, any of 0, ½, 1 at
    z = 0) lie between the lower and upper planes, decided exactly in rationals, at the corners,
    at 0 and at random points of 500 random boxes of every kind."""
    rng = np.random.default_rng(7)
    n = 500
    lo, hi = _random_boxes(rng, n)
    dlo, dhi = _random_boxes(rng, n)
    planes = lt.relax_relu([(lo, hi), (dlo, dhi)])
    assert len(planes) == 2
    checked = 0
    for z in _samples(rng, lo, hi):
        for dz in _samples(rng, dlo, dhi):
            for i in range(n):
                zi, di = Fraction(float(z[i])), Fraction(float(dz[i]))
                ss = [Fraction(1)] if zi > 0 else [Fraction(0)] if zi < 0 else [Fraction(0), Fraction(1, 2), Fraction(1)]
                h0 = max(zi, Fraction(0))
                for j, values in ((0, [h0]), (1, [s * di for s in ss])):
                    (su, cu), (sl, cl) = planes[j]["upper"], planes[j]["lower"]
                    var = zi if j == 0 else di
                    k = j
                    for h in values:
                        assert h - Fraction(float(su[k][i])) * var <= Fraction(float(cu[i])), (j, i, "upper")
                        assert h - Fraction(float(sl[k][i])) * var >= Fraction(float(cl[i])), (j, i, "lower")
                        checked += 1
    assert checked > 2 * n * 64
    # the planes are tight where the neuron is stable, and the chord is exact at the box's ends
    on = lo > 0
    assert np.all(planes[1]["upper"][0][1][on] == 1.0) and np.all(planes[1]["upper"][1][on] == 0.0)
    assert np.all(planes[1]["lower"][0][1][on] == 1.0) and np.all(planes[1]["lower"][1][on] == 0.0)
    with pytest.raises(ValueError, match="orders ≤ 1"):
        lt.relax_relu([(lo, hi), (dlo, dhi), (dlo, dhi)])


def _arb_relu(z):
    """relu and its derivatives (0 past the first) at the ball z; raises _Kink where the ball meets 0."""
    if z > 0:
        return z, 1, 0, 0, 0
    if z < 0:
        return z * 0, 0, 0, 0, 0
    raise _Kink


def _arb_relu_jet(pairs, u, final_act):
    """[y, y'] of a ReLU MLP along the Arb input jet u = [u, u'] (lists of arb; raises _Kink)."""
    return _arb_jet(pairs, u, final_act, act=_arb_relu)


@pytest.mark.parametrize("final_act", [False, True])
def test_relu_jet_bounds_contain_exact_values_on_random_cells(final_act):
    """Bounds of λᵀy and λᵀy' of random small ReLU MLPs (depth 1–3, width 2–8) over random
    cells of the input path contain the Arb values at random points, ends included."""
    ctx.prec = 200
    rng = np.random.default_rng(300 + final_act)
    inside = 0
    for trial in range(16):
        d = int(rng.integers(1, 5))
        pairs = _random_mlp(rng, "relu", d)
        n = int(rng.integers(1, 4))
        forms = [(rng.standard_normal((n, d)) * (2 if k == 0 else 1), rng.standard_normal((n, d)),
                  np.abs(rng.standard_normal((n, d))) * 10.0 ** rng.uniform(-6, -1)) for k in range(2)]
        r = 10.0 ** rng.uniform(-3, 0, (n, 1))
        w = pairs[-1][0].shape[0]
        lams = {0: rng.standard_normal((n, 2, w)), 1: rng.standard_normal((1, 3, w))}
        out = lt.mlp_jet_bounds(layers_of(pairs), "relu", [_box(*f, r) for f in forms], forms, r, lams, final_act)
        for c in range(n):
            for t in range(8):
                delta = float(r[c, 0] * (rng.uniform(-1, 1) if t >= 2 else (-1.0) ** t))
                u = [[arb(float(fc[c, j])) + arb(float(fs[c, j])) * arb(delta) + arb(float(rng.uniform(-1, 1) * fe[c, j]))
                      for j in range(d)] for fc, fs, fe in forms]
                try:
                    ys = _arb_relu_jet(pairs, u, final_act)
                except _Kink:
                    continue
                for m_, lam in lams.items():
                    lo, hi = out[m_]
                    lc = lam[min(c, lam.shape[0] - 1)]
                    for s in range(lc.shape[0]):
                        val = sum((arb(float(lc[s, q])) * ys[m_][q] for q in range(len(ys[m_]))), arb(0))
                        assert _inside(val, lo[c, s], hi[c, s]), (final_act, trial, m_, c, s)
                        inside += 1
        for lo, hi in out.values():
            assert np.all(np.isfinite(lo)) and np.all(lo <= hi)
    assert inside > 400
    with pytest.raises(ValueError, match="orders ≤ 1"):
        lt.mlp_jet_bounds(layers_of(pairs), "relu", [_box(*f, r) for f in forms] * 2, forms * 2, r,
                          {2: lams[0]}, final_act)


def _arb_relu_parts(model, plant, xs, nus):
    """The Arb jets of a ReLU DeepONet's trunk at each x ([φ, φ'] or None at a kink) and branch
    at each ν ([g, g_ν] or None), and its output bias: k̂ = Σ_q g_q φ_q + b."""
    from workbench.certify.enclose.beta import family_functions

    cfg = model.config
    layers = [[(lin.weight.detach().double().numpy(), lin.bias.detach().double().numpy()) for lin in mlp.linears]
              for mlp in (model.net.branch, model.net.trunk)]
    fam, params = beta_family(plant)
    beta = family_functions(fam, params, max_nu_order=3)
    grid = [float(v) for v in cfg.grid]

    def jet(pairs, u, final_act):
        try:
            return _arb_relu_jet(pairs, u, final_act)
        except _Kink:
            return None

    trunks = []
    for x in xs:
        t, dt = (arb(grid[0] + grid[-1]) - arb(float(x)), arb(-1)) if cfg.output_reversed else (arb(float(x)), arb(1))
        trunks.append(jet(layers[1], [[t], [dt]], True))
    branches = []
    for nu in nus:
        nb = arb(float(nu))
        u = [[beta[k](arb(s), nb) for s in grid] for k in ("beta", "beta_nu")]
        u[0].insert(cfg.nu_index, nb)
        u[1].insert(cfg.nu_index, arb(1))
        branches.append(jet(layers[0], u, False))
    return trunks, branches, arb(float(model.net.b.detach().double()))


ORDERS = [(0, 1), (1, 0), (1, 1)]


@pytest.mark.parametrize("seed", [0, 1])
def test_relu_derivative_cells_contain_the_arb_network_and_are_tighter(seed):
    """k̂_ν, k̂_x, k̂_xν of a small ReLU DeepONet on coarse cells: with the two-sided planes
    (linear_jet) every cell contains the Arb network at its corners and at random points, and the
    bounds are inside the interval pass's and tighter in total width."""
    ctx.prec = 200
    rng = np.random.default_rng(50 + seed)
    model = _net("relu", 40 + seed, width=16, scale=2.0)
    plant = plants.exponential()
    xe, ne = np.linspace(0.0, 1.0, 9), np.linspace(-0.1, 0.1, 5)
    new = NetworkProvider(model, plant, linear_jet=True).cells(xe, ne, ORDERS)
    old = NetworkProvider(model, plant, linear_jet=False).cells(xe, ne, ORDERS)
    for o in ORDERS:
        assert np.all(new[o][0] >= old[o][0]) and np.all(new[o][1] <= old[o][1]), o
    gain = {o: np.sum(old[o][1] - old[o][0]) / np.sum(new[o][1] - new[o][0]) for o in ORDERS}
    assert max(gain.values()) > 1.4, gain  # measured 2.03 and 1.64 (the total width over the cells)
    inside = 0
    for j in range(len(ne) - 1):
        nus = np.concatenate([ne[j:j + 2], rng.uniform(ne[j], ne[j + 1], 2)])
        for i in range(len(xe) - 1):
            xs = np.concatenate([xe[i:i + 2], rng.uniform(xe[i], xe[i + 1], 2)])
            trunks, branches, _ = _arb_relu_parts(model, plant, xs, nus)
            for ph in trunks:
                for g in branches:
                    if ph is None or g is None:
                        continue  # a kink
                    for a, b in ORDERS:
                        v = sum((g[b][q] * ph[a][q] for q in range(len(g[b]))), arb(0))
                        assert _inside(v, new[(a, b)][0][j, i], new[(a, b)][1][j, i]), (seed, (a, b), j, i)
                        inside += 1
    assert inside > 800


def test_a_relu_recipe_takes_the_planes_and_an_old_one_replays_without():
    """Recipe.default turns the planes on for a ReLU network; the recorded linear_jet is what the
    certificate's provider applies: a recipe made before them (linear_jet false) gives the interval
    pass's bounds, unchanged, and today's default recipe the planes' (inside them, and tighter)."""
    from workbench.certify.recipe import PlantBox, Recipe

    model = _net("relu", 41, width=16, scale=2.0)
    plant = plants.exponential()
    new, old = Recipe.default("relu", plant), Recipe.default("relu", plant, linear_jet=False)
    assert new.linear_jet and not new.cross_slopes and not old.linear_jet
    xe, ne = np.linspace(0.0, 1.0, 9), np.linspace(-0.1, 0.1, 5)
    box = PlantBox.of(plant)
    a = NetworkProvider.for_recipe(model, box, old).cells(xe, ne, ORDERS)
    b = NetworkProvider.for_recipe(model, box, new).cells(xe, ne, ORDERS)
    interval = NetworkProvider(model, plant, linear_jet=False).cells(xe, ne, ORDERS)
    for o in ORDERS:
        assert np.array_equal(a[o][0], interval[o][0]) and np.array_equal(a[o][1], interval[o][1])
        assert np.all(b[o][0] >= a[o][0]) and np.all(b[o][1] <= a[o][1])
    assert any(np.sum(b[o][1] - b[o][0]) < np.sum(a[o][1] - a[o][0]) for o in ORDERS)


def test_the_two_sided_constant_covers_its_float_sum_exactly():
    """The signed constant Σ_j C_j c_j of a two-sided step (C_j of both signs, large and cancelling)
    is within the allowance e of its float sum d, decided exactly in rationals; with the sum's
    rounding dropped it is not (so this test can fail)."""
    rng = np.random.default_rng(5)

    class Acc:
        def add(self, d=None, e=None):
            self.d, self.e = d, e

    worst = 0.0
    for _ in range(50):
        w = int(rng.integers(2, 9))
        coef = rng.standard_normal((1, 3, w)) * 10.0 ** rng.uniform(0, 16, (1, 3, w))
        coef[..., 1] = -coef[..., 0] * (1 + rng.uniform(-1, 1) * 2.0**-40)
        cu, cl = rng.uniform(0, 2, (1, w)), -rng.uniform(0, 2, (1, w))
        su, sl = rng.uniform(0, 1, (1, w)), rng.uniform(0, 1, (1, w))
        q = {"upper": ({1: su}, cu), "lower": ({1: sl}, cl)}
        acc, new = Acc(), [None, None]
        lt._two_sided(acc, coef, q, [0, 1], [np.zeros((1, w)), np.zeros((1, w))], new)
        for s in range(3):
            exact = sum(Fraction(float(coef[0, s, j])) * Fraction(float(cu[0, j] if coef[0, s, j] > 0 else cl[0, j]))
                        for j in range(w))
            err = abs(Fraction(float(acc.d[0, s])) - exact)
            assert err <= Fraction(float(acc.e[0, s])), (w, s)
            worst = max(worst, float(err))
    assert worst > 1e-3  # the float sums do err: the allowance is what covers them
