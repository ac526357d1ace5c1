"""Linear bounds of an MLP's tangent and of k̂_ν, k̂_x, k̂_xν on cells
(enclose/network/linear_tangent.py) against exact Arb values, with no slack.

References are independent of the code under test: the MLP and its forward-mode tangent
evaluated in Arb ball arithmetic (200 bits) at float points inside the cells, and the
DeepONet by :class:`workbench.certify.enclose.network.exact.ArbNetwork`; a bound must contain
the ball (``ball − lo ≥ 0`` and ``hi − ball ≥ 0`` decided in Arb).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import torch
from flint import arb, arb_mat, ctx

from workbench import plants
from workbench.certify.enclose.network import linear_tangent as lt
from workbench.certify.enclose.network.exact import ArbNetwork
from workbench.certify.enclose.network.mlp import layers_of
from workbench.certify.enclose.network.provider import NetworkProvider
from workbench.certify.enclose.plant_forms import beta_family

from .test_certify import _net
from .test_linear_bounds import _inside, _random_mlp

torch.set_num_threads(1)


def _arb_act(z):
    """tanh, tanh', tanh'', tanh''' on a ball."""
    t = z.tanh()
    q = 1 - t * t
    return t, q, -2 * t * q, q * (6 * t * t - 2), 8 * t * q * (3 * q - 1)  # tanh⁗ = 8tq(3q − 1)


def _arb_jet(pairs, u, final_act, act=None):
    """[y, y', …] of the MLP along the Arb input jet u = [u, u', …] (lists of arb; order ≤ 4);
    ``act`` (default tanh, :func:`_arb_act`) maps a ball z to σ and its first four derivatives at z."""
    act = _arb_act if act is None else act
    zs = [arb_mat([[x] for x in v]) for v in u]
    for k, (W, b) in enumerate(pairs):
        Wm = arb_mat([[arb(float(w)) for w in row] for row in W])
        zs = [Wm * z for z in zs]
        zs[0] = zs[0] + arb_mat([[arb(float(x))] for x in b])
        if k < len(pairs) - 1 or final_act:
            rows = range(zs[0].nrows())
            s = [act(zs[0][i, 0]) for i in rows]
            new = [arb_mat([[s[i][0]] for i in rows])]
            if len(zs) > 1:
                new.append(arb_mat([[s[i][1] * zs[1][i, 0]] for i in rows]))
            if len(zs) > 2:
                new.append(arb_mat([[s[i][2] * zs[1][i, 0] ** 2 + s[i][1] * zs[2][i, 0]] for i in rows]))
            if len(zs) > 3:
                new.append(arb_mat([[s[i][3] * zs[1][i, 0] ** 3 + 3 * s[i][2] * zs[1][i, 0] * zs[2][i, 0]
                                     + s[i][1] * zs[3][i, 0]] for i in rows]))
            if len(zs) > 4:  # σ⁗z'⁴ + 6σ'''z'²z'' + σ''(3z''² + 4z'z''') + σ'z⁗
                new.append(arb_mat([[s[i][4] * zs[1][i, 0] ** 4 + 6 * s[i][3] * zs[1][i, 0] ** 2 * zs[2][i, 0]
                                     + s[i][2] * (3 * zs[2][i, 0] ** 2 + 4 * zs[1][i, 0] * zs[3][i, 0])
                                     + s[i][1] * zs[4][i, 0]] for i in rows]))
            zs = new
    return [[z[i, 0] for i in range(z.nrows())] for z in zs]


def _box(c, s, e, r):
    w = np.abs(s) * r + e
    return lt.next_down(c - w), lt.next_up(c + w)


def _check_jet(rng, pairs, lams, forms, r, final_act, samples=6):
    """Bounds of λ_mᵀy^{(m)} (one pass for all m in ``lams``) contain the Arb values at sampled
    δ, ε; ``forms``: the input jet's affine forms (c, s, e), one per order.  Returns (misses, bounds)."""
    n, d = forms[0][0].shape
    out = lt.mlp_jet_bounds(layers_of(pairs), "tanh", [_box(*f, r) for f in forms], forms, r, lams, final_act)
    misses = 0
    for c in range(n):
        for t in range(samples):
            delta = float(r[c, 0] * (rng.uniform(-1, 1) if t >= 2 else (-1.0) ** t))
            u = [[arb(float(fc[c, j])) + arb(float(fs[c, j])) * arb(delta) + arb(float(rng.uniform(-1, 1) * fe[c, j]))
                  for j in range(d)] for fc, fs, fe in forms]
            ys = _arb_jet(pairs, u, final_act)
            for m_, lam in lams.items():
                lo, hi = out[m_]
                lc = lam[min(c, lam.shape[0] - 1)]
                for s in range(lc.shape[0]):
                    val = sum((arb(float(lc[s, q])) * ys[m_][q] for q in range(len(ys[m_]))), arb(0))
                    misses += not _inside(val, lo[c, s], hi[c, s])
    return misses, out


def _random_forms(rng, d, n, orders=4, big_r=False):
    forms = [(rng.standard_normal((n, d)) * (2 if k == 0 else 1), rng.standard_normal((n, d)),
              np.abs(rng.standard_normal((n, d))) * 10.0 ** rng.uniform(-6, -1)) for k in range(orders)]
    r = 10.0 ** rng.uniform(-4, 0 if big_r else -1, (n, 1))
    return forms, r


@pytest.mark.parametrize("final_act", [False, True])
def test_jet_bounds_contain_exact_values_on_random_cells(final_act):
    """Bounds of the value and of the tangents of orders 1–3 of random small tanh MLPs (depth
    1–3, width 2–8, weights up to 3/√fan-in) contain the Arb values at random points of random
    cells, ends included."""
    ctx.prec = 200
    rng = np.random.default_rng(100 + final_act)
    for trial in range(12):
        d = int(rng.integers(1, 5))
        pairs = _random_mlp(rng, "tanh", d)
        n = int(rng.integers(1, 4))
        forms, r = _random_forms(rng, d, n, big_r=trial % 3 == 0)
        w = pairs[-1][0].shape[0]
        lams = {0: rng.standard_normal((n, int(rng.integers(1, 3)), w)),
                1: rng.standard_normal((1, int(rng.integers(1, 3)), w)),
                2: rng.standard_normal((n, int(rng.integers(1, 3)), w)),
                3: rng.standard_normal((n, int(rng.integers(1, 3)), w))}
        if trial % 4 == 1:
            del lams[2], lams[3]  # the order-1 forward pass alone
            forms = forms[:2]
        misses, out = _check_jet(rng, pairs, lams, forms, r, final_act)
        assert misses == 0, (final_act, trial)
        for lo, hi in out.values():
            assert np.all(np.isfinite(lo)) and np.all(lo <= hi)


def test_planes_hold_on_the_box():
    """h^{(j)} − Σ_k slope_jk z^{(k)} ∈ [mid − rad, mid + rad], j ≤ 3, at the corners and at
    random points of random boxes (wide, narrow, saturated, straddling 0), decided in Arb;
    :func:`tangent_relaxation` is the j = 1 plane."""
    ctx.prec = 200
    rng = np.random.default_rng(7)
    n = 60
    c = rng.standard_normal(n) * np.where(rng.random(n) < 0.2, 10.0, 2.0)
    w = 10.0 ** rng.uniform(-8, 0.5, n)
    dc, ec, fc = (rng.standard_normal(n) * 3 for _ in range(3))
    dw, ew, fw = (10.0 ** rng.uniform(-8, 0.5, n) for _ in range(3))
    boxes = [(c - w, c + w), (dc - dw, dc + dw), (ec - ew, ec + ew), (fc - fw, fc + fw)]
    planes = lt.relax_layer("tanh", boxes)
    al, be, cL, cU = lt.tangent_relaxation("tanh", *boxes[0], *boxes[1])
    assert np.all(al == planes[1]["slopes"][0]) and np.all(be == planes[1]["slopes"][1])
    bad = 0
    for j in range(n):
        corners = [(a, b, e, f) for a in boxes[0] for b in boxes[1] for e in boxes[2] for f in boxes[3]]
        pts = [tuple(x[j] for x in v) for v in corners]
        pts += [tuple(rng.uniform(b[0][j], b[1][j]) for b in boxes) for _ in range(6)]
        for pt in pts:
            z, zp, zpp, z3 = (arb(float(v)) for v in pt)
            s0, s1, s2, s3, _ = _arb_act(z)
            h = [s0, s1 * zp, s2 * zp ** 2 + s1 * zpp, s3 * zp ** 3 + 3 * s2 * zp * zpp + s1 * z3]
            for order, q in enumerate(planes):
                g = h[order] - sum((arb(float(sl[j])) * (z, zp, zpp, z3)[k] for k, sl in q["slopes"].items()), arb(0))
                lo = lt.next_down(q["mid"][j] - q["rad"][j])
                hi = lt.next_up(q["mid"][j] + q["rad"][j])
                bad += not _inside(g, lo, hi)
            bad += not _inside(h[1] - arb(float(al[j])) * z - arb(float(be[j])) * zp, cL[j], cU[j])
    assert bad == 0
    # and the planes are tight: the intercept range is second order in the box (|σ''| ≤ 0.77 on
    # Z·Y, |σ'''|/2 ≤ 1 on Z²·z'), plus rounding
    assert np.all(cU - cL <= 2 * w * dw + 1.5 * w * w * (np.abs(dc) + dw) + 1e-12)


def _faa_di_bruno(s, z):
    """[h, h', h'', h''', h⁗] of h = σ∘z from s = [σ, σ', …, σ⁗](z) and z = [z, z', …, z⁗] (arb)."""
    return [s[0], s[1] * z[1], s[2] * z[1] ** 2 + s[1] * z[2],
            s[3] * z[1] ** 3 + 3 * s[2] * z[1] * z[2] + s[1] * z[3],
            s[4] * z[1] ** 4 + 6 * s[3] * z[1] ** 2 * z[2] + s[2] * (3 * z[2] ** 2 + 4 * z[1] * z[3]) + s[1] * z[4]]


def test_fourth_order_planes_hold_on_the_box():
    """The planes of a jet to order 4 (M = 4: σ⁗ ranged by σ⁽⁵⁾, the lower orders' σ''' by
    second-order Taylor with σ⁽⁵⁾): h^{(j)} − Σ_k slope_jk z^{(k)} ∈ [mid − rad, mid + rad],
    j ≤ 4, at the 32 corners and at random points of random boxes, decided in Arb (200 bits),
    h⁗ = σ⁗z'⁴ + 6σ'''z'²z'' + σ''(3z''² + 4z'z''') + σ'z⁗ written out here."""
    import itertools

    ctx.prec = 200
    rng = np.random.default_rng(17)
    n = 40
    cs = [rng.standard_normal(n) * np.where(rng.random(n) < 0.2, 10.0, 2.0)] + [rng.standard_normal(n) * 3
                                                                                for _ in range(4)]
    ws = [10.0 ** rng.uniform(-8, 0.5, n) for _ in range(5)]
    boxes = [(c - w, c + w) for c, w in zip(cs, ws)]
    planes = lt.relax_layer("tanh", boxes)
    assert len(planes) == 5 and sorted(planes[4]["slopes"]) == [0, 1, 2, 3, 4]
    bad = 0
    for j in range(n):
        pts = [tuple(b[side][j] for b, side in zip(boxes, sides)) for sides in itertools.product((0, 1), repeat=5)]
        pts += [tuple(rng.uniform(b[0][j], b[1][j]) for b in boxes) for _ in range(4)]
        for pt in pts:
            z = [arb(float(v)) for v in pt]
            h = _faa_di_bruno(_arb_act(z[0]), z)
            for order, q in enumerate(planes):
                g = h[order] - sum((arb(float(sl[j])) * z[k] for k, sl in q["slopes"].items()), arb(0))
                bad += not _inside(g, lt.next_down(q["mid"][j] - q["rad"][j]), lt.next_up(q["mid"][j] + q["rad"][j]))
    assert bad == 0


def _cancelling_case(rng, where: str):
    """Large numbers whose contributions cancel, so that a float evaluation is wrong by far more
    than the rounding of the result: ``where`` = "weights": the two rows of W₂ (~1e12) agree to
    30 bits, so λᵀW₂ for λ = ±0.1 is ~1e12·2⁻³⁰ while its float evaluation is wrong by ~1e-5;
    "bias": the same for the output biases b₂ (moderate W₂).  The first layer is moderate with
    one pre-activation and one tangent cancelling to ~0."""
    d = 4
    W1 = rng.standard_normal((3, d))
    u = rng.standard_normal(d) * 3
    v = rng.standard_normal(d)
    W1[0, -1] = -(W1[0, :-1] @ u[:-1]) / u[-1]
    W1[1, -1] = -(W1[1, :-1] @ v[:-1]) / v[-1]
    big = 1e12 if where == "weights" else 1.0
    row = rng.standard_normal(3) * big
    W2 = np.stack([row, row * (1 + rng.uniform(-1, 1, 3) * 2.0**-30)])
    b2 = np.array([0.5, -0.5])
    if where == "bias":
        b2 = rng.standard_normal() * 1e12 * np.array([1.0, 1.0 + rng.uniform(-1, 1) * 2.0**-30])
    return [(W1, rng.standard_normal(3)), (W2, b2)], u, v


def test_rounding_is_covered_where_the_float_error_exceeds_the_true_error(monkeypatch):
    """On point cells (r = 0, no input radius) the bounds' width is rounding allowance and
    second-order relaxation terms only: they contain the exact value; with the rounding terms
    of this module's back-substitution dropped (γ_k = 0), the same bounds miss it, for the
    cancelling weights and for the cancelling biases alike (so this test can fail)."""
    ctx.prec = 200

    def run(where):
        rng = np.random.default_rng(11)
        misses = 0
        for _ in range(10):
            pairs, u, v = _cancelling_case(rng, where)
            z = np.zeros((1, 4))
            forms = [(u[None, :], z, z), (v[None, :], z, z), (v[None, ::-1].copy(), z, z), (-v[None, :], z, z)]
            lam = np.array([[[0.1, -0.1]]])
            m, _ = _check_jet(rng, pairs, {k: lam for k in range(4)}, forms, np.zeros((1, 1)), False, samples=1)
            misses += m
        return misses

    assert run("weights") == 0 and run("bias") == 0
    monkeypatch.setattr(lt, "gamma_up", lambda k: 0.0)
    assert run("weights") > 0 and run("bias") > 0


def test_a_wide_input_is_bounded_through_the_first_layer():
    """Input wider than the first layer (the branch's case: the input step runs on z₁'s affine
    forms): with large input radii, the bounds still contain every sampled Arb value."""
    ctx.prec = 200
    rng = np.random.default_rng(21)
    for trial in range(6):
        sizes = (6, 2, int(rng.integers(2, 5)), 2)
        pairs = [(rng.standard_normal((o, i)) * 2 / np.sqrt(i), rng.standard_normal(o))
                 for i, o in zip(sizes, sizes[1:])]
        n = 2
        forms = [(rng.standard_normal((n, 6)), rng.standard_normal((n, 6)), np.full((n, 6), 10.0 ** -rng.uniform(1, 3)))
                 for _ in range(4)]
        r = np.full((n, 1), 1e-6)
        lams = {m_: rng.standard_normal((n, 2, 2)) for m_ in range(4)}
        misses, _ = _check_jet(rng, pairs, lams, forms, r, trial % 2 == 0, samples=8)
        assert misses == 0, trial


def _deeponet_cells(seed, n_nu=3, n_x=4, scale=2.0, cross_slopes=False):
    rng = np.random.default_rng(seed)
    model = _net("tanh", seed, width=6, scale=scale)
    plant = plants.exponential()
    prov = NetworkProvider(model, plant, linear=True, linear_jet=True, cross_slopes=cross_slopes)
    nu0 = rng.uniform(-0.1, 0.08)
    x0 = rng.uniform(0.0, 0.9)
    ne = np.sort(np.concatenate([[nu0], nu0 + np.cumsum(rng.uniform(0.001, 0.006, n_nu))]))
    xe = np.sort(np.concatenate([[x0], x0 + np.cumsum(rng.uniform(0.002, 0.03, n_x))]))
    return model, plant, prov, xe, ne


ORDERS = [(a, b) for a in range(4) for b in range(4)]


def _arb_deeponet(model, plant, xs, nus, orders=None):
    """{(a, b): list over ν of lists over x of arb} of ∂_x^a ∂_ν^b k̂ for (a, b) in ``orders``
    (default ORDERS: a, b ≤ 3; up to 4), in Arb: the branch along the input jet [u, u_ν, u_νν, …]
    (β and its ν-derivatives at the sensors, ν, 1, 0, … at ``nu_index``), the trunk along
    [t, t', 0, …] — independent of the code under test."""
    from workbench.certify.enclose.beta import family_functions

    orders = ORDERS if orders is None else orders
    top = max(max(o) for o in orders)
    cfg = model.config
    layers = [[(lin.weight.detach().double().numpy(), lin.bias.detach().double().numpy()) for lin in mlp.linears]
              for mlp in (model.net.branch, model.net.trunk)]
    fam, params = beta_family(plant)
    beta = family_functions(fam, params, max_nu_order=max(top, 3))
    grid = [float(v) for v in cfg.grid]
    bias = arb(float(model.net.b.detach().double()))
    trunks = []
    for x in xs:
        if cfg.output_reversed:
            t, dt = arb(grid[0] + grid[-1]) - arb(float(x)), arb(-1)
        else:
            t, dt = arb(float(x)), arb(1)
        trunks.append(_arb_jet(layers[1], [[t], [dt]] + [[arb(0)]] * (top - 1), True))
    out = {o: [] for o in orders}
    for nu in nus:
        nb = arb(float(nu))
        u = [[beta[k](arb(s), nb) for s in grid] for k in ["beta", "beta_nu"] + [f"beta_nu{m}" for m in range(2, top + 1)]]
        for k, ins in enumerate([nb, arb(1)] + [arb(0)] * (top - 1)):
            u[k].insert(cfg.nu_index, ins)
        g = _arb_jet(layers[0], u, False)
        for (a, b) in orders:
            out[(a, b)].append([sum((g[b][q] * ph[a][q] for q in range(len(g[b]))), bias if a == b == 0 else arb(0))
                                for ph in trunks])
    return out


def test_the_arb_references_are_the_derivatives():
    """The test's own Arb references: the MLP jet [y, y', y''] matches central differences of
    y along the path u + u'δ + ½u''δ² (step 2⁻⁶⁰ at 200 bits), and the DeepONet jet agrees with
    :class:`ArbNetwork` on the orders that has (≤ (1, 1))."""
    ctx.prec = 200
    rng = np.random.default_rng(3)
    pairs = _random_mlp(rng, "tanh", 3)
    u = [[arb(float(v)) for v in rng.standard_normal(3)] for _ in range(3)]
    ys = _arb_jet(pairs, u, True)
    h = arb(2.0**-60)

    def at(d):
        return _arb_jet(pairs, [[u[0][j] + u[1][j] * d + u[2][j] * d * d / 2 for j in range(3)]], True)[0]

    yp, y0, ym = at(h), at(arb(0)), at(-h)
    for q in range(len(y0)):
        assert abs(float(((yp[q] - ym[q]) / (2 * h) - ys[1][q]).mid())) < 1e-20
        assert abs(float(((yp[q] - 2 * y0[q] + ym[q]) / (h * h) - ys[2][q]).mid())) < 1e-20
    # orders 3 and 4 along u + u'δ + u''δ²/2 + u'''δ³/6 + u⁗δ⁴/24: 5-point stencils, step 2⁻³⁰ (O(h²) ≈ 1e-18)
    u4 = [[arb(float(v)) for v in rng.standard_normal(3)] for _ in range(5)]
    ys4 = _arb_jet(pairs, u4, True)
    h = arb(2.0**-30)

    def at4(d):
        return _arb_jet(pairs, [[u4[0][j] + u4[1][j] * d + u4[2][j] * d ** 2 / 2 + u4[3][j] * d ** 3 / 6
                                 + u4[4][j] * d ** 4 / 24 for j in range(3)]], True)[0]

    f = {k: at4(k * h) for k in (-2, -1, 0, 1, 2)}
    for q in range(len(f[0])):
        d3 = (f[2][q] - 2 * f[1][q] + 2 * f[-1][q] - f[-2][q]) / (2 * h ** 3)
        d4 = (f[2][q] - 4 * f[1][q] + 6 * f[0][q] - 4 * f[-1][q] + f[-2][q]) / h ** 4
        assert abs(float((d3 - ys4[3][q]).mid())) < 1e-15
        assert abs(float((d4 - ys4[4][q]).mid())) < 1e-15
        assert abs(float(ys4[4][q].mid())) > 1e-6  # a real fourth derivative, not 0
    model, plant, _, xe, ne = _deeponet_cells(60)
    fam, params = beta_family(plant)
    low = [(0, 0), (0, 1), (1, 0), (1, 1)]
    pts = ArbNetwork(model, fam, params, prec=200).points(xe[:2], ne[:2], low)
    ref = _arb_deeponet(model, plant, xe[:2], ne[:2])
    for o in low:
        for j in range(2):
            for i in range(2):
                assert _inside(ref[o][j][i], pts[o][0][j, i], pts[o][1][j, i]), o


def _spy_kernel_linear(monkeypatch) -> list:
    """The results of every ``kernel_linear`` call (the linear bounds alone, before the
    provider intersects them with the Taylor form), appended as they come."""
    calls = []
    real = lt.kernel_linear

    def spy(*a, **k):
        out = real(*a, **k)
        calls.append(out)
        return out

    monkeypatch.setattr(lt, "kernel_linear", spy)
    return calls


@pytest.mark.parametrize("cross_slopes", [False, True])
def test_kernel_jet_bounds_contain_the_arb_network_on_random_cells(monkeypatch, cross_slopes):
    """∂_x^a ∂_ν^b k̂, a, b ≤ 3, over (ν-cell, x-cell) pairs from the linear bounds alone (not
    intersected with the Taylor form) contain the Arb DeepONet at random points of each cell,
    ends included; with the cross term bounded through the slope vectors too."""
    ctx.prec = 200
    calls = _spy_kernel_linear(monkeypatch)
    for seed in range(3):
        model, plant, prov, xe, ne = _deeponet_cells(60 + seed, cross_slopes=cross_slopes)
        calls.clear()
        prov.cells(xe, ne, ORDERS)
        lin = calls[-1]
        assert sorted(lin) == ORDERS
        _assert_cells_contain_arb(model, plant, xe, ne, lin, np.random.default_rng(seed), 2, (seed,))


def _assert_cells_contain_arb(model, plant, xe, ne, lin, rng, samples, where, block=()):
    """Every (ν-cell j, x-cell i) of the grid xe × ne: the bounds ``lin[o][…][(*block, j, i)]``
    contain the Arb DeepONet at the cell's corners and ``samples`` random points per side."""
    for j in range(len(ne) - 1):
        nus = np.concatenate([[ne[j], ne[j + 1]], rng.uniform(ne[j], ne[j + 1], samples)])
        for i in range(len(xe) - 1):
            xs = np.concatenate([[xe[i], xe[i + 1]], rng.uniform(xe[i], xe[i + 1], samples)])
            ref = _arb_deeponet(model, plant, xs, nus)
            for o in ORDERS:
                lo, hi = lin[o]
                at = tuple(block) + (j, i)
                for row in ref[o]:
                    for v in row:
                        assert _inside(v, lo[at], hi[at]), (*where, o, at)


ORDERS4 = [(a, b) for a in range(5) for b in range(5)]


def test_fourth_order_jet_bounds_contain_exact_values_on_random_cells():
    """Bounds of the value and of the tangents of orders 1–4 of random small tanh MLPs from one
    order-4 pass (the planes of :func:`test_fourth_order_planes_hold_on_the_box`) contain the
    Arb values at random points of random cells, ends included."""
    ctx.prec = 200
    rng = np.random.default_rng(400)
    for trial in range(8):
        d = int(rng.integers(1, 5))
        pairs = _random_mlp(rng, "tanh", d)
        n = int(rng.integers(1, 3))
        forms, r = _random_forms(rng, d, n, orders=5, big_r=trial % 3 == 0)
        w = pairs[-1][0].shape[0]
        lams = {m_: rng.standard_normal((n, int(rng.integers(1, 3)), w)) for m_ in range(5)}
        misses, out = _check_jet(rng, pairs, lams, forms, r, trial % 2 == 1, samples=4)
        assert misses == 0, trial
        for lo, hi in out.values():
            assert np.all(np.isfinite(lo)) and np.all(lo <= hi)


def test_fourth_order_kernel_jet_bounds_contain_the_arb_network(monkeypatch):
    """With ``linear_jet_order=4`` the linear bounds alone of ∂_x^a ∂_ν^b k̂, a, b ≤ 4 (the
    third-order form's remainders ∂_ν⁴ k̂, ∂_x⁴ k̂, ∂_x ∂_ν⁴ k̂, …) contain the Arb DeepONet at
    random points of each cell; the default (3) leaves the orders with a 4 to the Taylor form."""
    ctx.prec = 200
    calls = _spy_kernel_linear(monkeypatch)
    rng = np.random.default_rng(44)
    for seed in range(2):
        model, plant, _, xe, ne = _deeponet_cells(90 + seed, n_nu=2, n_x=2)
        prov = NetworkProvider(model, plant, linear_jet=True, linear_jet_order=4)
        calls.clear()
        prov.cells(xe, ne, ORDERS4)
        lin = calls[-1]
        assert sorted(lin) == ORDERS4
        for j in range(len(ne) - 1):
            nus = np.concatenate([[ne[j], ne[j + 1]], rng.uniform(ne[j], ne[j + 1], 1)])
            for i in range(len(xe) - 1):
                xs = np.concatenate([[xe[i], xe[i + 1]], rng.uniform(xe[i], xe[i + 1], 1)])
                ref = _arb_deeponet(model, plant, xs, nus, ORDERS4)
                for o in ORDERS4:
                    lo, hi = lin[o]
                    assert all(_inside(v, lo[j, i], hi[j, i]) for row in ref[o] for v in row), (seed, o, j, i)
        calls.clear()
        NetworkProvider(model, plant, linear_jet=True).cells(xe, ne, ORDERS4)
        assert sorted(calls[-1]) == ORDERS
    with pytest.raises(ValueError, match="linear_jet_order"):
        NetworkProvider(model, plant, linear_jet=True, linear_jet_order=5)


def test_points_with_the_linear_jet_contain_the_arb_network_and_are_tighter():
    """``points`` with ``linear_jet`` (cells of radius 0) contain the Arb DeepONet at every point,
    orders ≤ (3, 3), on random networks; on the shipped network (large cancelling output weights)
    their width — all rounding allowance — is ≥ 50× below the interval pass's."""
    import pathlib

    from workbench.operator.io import load_model

    ctx.prec = 200
    rng = np.random.default_rng(5)
    for seed in range(2):
        model, plant, prov, xe, ne = _deeponet_cells(80 + seed)
        xs, nus = rng.uniform(0, 1, 3), rng.uniform(-0.1, 0.1, 2)
        pts = prov.points(xs, nus, ORDERS)
        ref = _arb_deeponet(model, plant, xs, nus)
        for o in ORDERS:
            for j in range(len(nus)):
                for i in range(len(xs)):
                    assert _inside(ref[o][j][i], pts[o][0][j, i], pts[o][1][j, i]), (seed, o, j, i)
    path = pathlib.Path(__file__).resolve().parents[2] / "models" / "chebyshev_g3_fullkernel"
    model, plant = load_model(path), plants.chebyshev(3.0)
    xs, nus = np.linspace(0.01, 0.99, 5), np.linspace(-0.09, 0.09, 3)
    lin = NetworkProvider(model, plant, linear_jet=True).points(xs, nus, ORDERS)
    base = NetworkProvider(model, plant).points(xs, nus, ORDERS)
    for o in ORDERS:
        assert np.all(lin[o][0] >= base[o][0]) and np.all(lin[o][1] <= base[o][1])
        assert np.median((base[o][1] - base[o][0]) / (lin[o][1] - lin[o][0])) >= 50.0, o


def test_kernel_jet_bounds_are_tight_on_small_cells():
    """Width of k̂_ν, k̂_x, k̂_xν over fine cells of the shipped tanh network (large cancelling
    least-squares output weights): the linear bounds within 4× the sampled range, where the
    Taylor/affine form alone is ≥ 20× wider still."""
    import pathlib

    from workbench.operator.io import load_model
    from workbench.operator.model import derivatives

    path = pathlib.Path(__file__).resolve().parents[2] / "models" / "chebyshev_g3_fullkernel"
    model, plant = load_model(path), plants.chebyshev(3.0)
    xe = 0.37 + np.arange(5) / 1024
    ne = -0.031 + np.arange(3) / 640
    lin = NetworkProvider(model, plant, linear=True, linear_jet=True).cells(xe, ne, ORDERS)
    base = NetworkProvider(model, plant, linear=True).cells(xe, ne, ORDERS)
    xs = np.linspace(xe[0], xe[-1], 4 * 8 + 1)
    nus = np.linspace(ne[0], ne[-1], 2 * 8 + 1)
    d = derivatives(model, plant, nus, x=xs)
    names = {(0, 1): "k_nu", (1, 0): "k_x", (1, 1): "k_xnu"}
    for o, name in names.items():
        lo, hi = lin[o]
        blo, bhi = base[o]
        assert np.all(lo >= blo) and np.all(hi <= bhi)
        for j in range(2):
            for i in range(4):
                v = d[name][8 * j:8 * j + 9, 8 * i:8 * i + 9]
                assert lo[j, i] <= v.min() and v.max() <= hi[j, i]
                assert hi[j, i] - lo[j, i] <= 4.0 * (v.max() - v.min()), (name, j, i)
        assert np.median((bhi - blo) / (hi - lo)) > 20.0, name


def test_the_switch_is_off_by_default_and_for_tanh_and_relu():
    """Off by default (shipped certificates replay with today's bounds); a ReLU network takes it
    (its two-sided planes, tests/certify/test_relu_planes.py), a SiLU one ignores it; the single
    Taylor plane needs σ'' (tanh), and a ReLU jet stops at order 1."""
    model, plant, _, _, _ = _deeponet_cells(3)
    assert not NetworkProvider(model, plant).linear_jet
    assert NetworkProvider(model, plant, linear_jet=True).linear_jet
    assert NetworkProvider(_net("relu", 3, width=6), plant, linear_jet=True).linear_jet
    assert not NetworkProvider(_net("silu", 3, width=6), plant, linear_jet=True).linear_jet
    with pytest.raises(ValueError, match="tanh"):
        lt.tangent_relaxation("relu", np.zeros(1), np.ones(1), np.zeros(1), np.ones(1))
    with pytest.raises(ValueError, match=r"ReLU networks \(orders ≤ 1\)"):
        lt._check_act("relu", 2)


def _random_blocks(rng, L, sx=2, sn=2):
    out = []
    for _ in range(L):
        x0, n0 = rng.uniform(0.0, 0.9), rng.uniform(-0.1, 0.08)
        out.append((x0 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.002, 0.02, sx))]),
                    n0 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.001, 0.005, sn))])))
    return out


def test_blocked_kernel_jet_bounds_contain_the_arb_network(monkeypatch):
    """The leaves of a refinement round evaluated together (``cells_blocks``: kernel_linear
    with ``blocks``, each cell's back-substitution carrying only its own block's weight
    vectors): the linear bounds alone contain the Arb DeepONet at random points of every cell
    of every block, ends included."""
    ctx.prec = 200
    calls = []
    real = lt.kernel_linear

    def spy(*a, **k):
        out = real(*a, **k)
        calls.append((k.get("blocks"), out))
        return out

    monkeypatch.setattr(lt, "kernel_linear", spy)
    for seed in range(2):
        model, plant, prov, _, _ = _deeponet_cells(70 + seed)
        rng = np.random.default_rng(seed)
        blocks = _random_blocks(rng, 3)
        calls.clear()
        prov.cells_blocks(blocks, ORDERS)
        L, lin = calls[-1]
        assert L == 3 and sorted(lin) == ORDERS and lin[(0, 0)][0].shape == (3, 2, 2)
        for l, (xe, ne) in enumerate(blocks):
            _assert_cells_contain_arb(model, plant, xe, ne, lin, rng, 1, (seed,), block=(l,))


@pytest.mark.parametrize("linear_jet", [True, False])
def test_blocks_evaluated_together_give_each_blocks_own_bounds(linear_jet):
    """:func:`blocks_bounds` (one network pass for all the leaves) gives every block the
    bounds :func:`block_bounds` gives it alone — the same formulas on the same enclosures, so
    equal but for the rounding of a differently shaped product (here: equal to 1e-13)."""
    from workbench.certify.enclose.kernel_provider import kernel_provider
    from workbench.certify.search.cells import TERMS, block_bounds, blocks_bounds

    model, plant, _, _, _ = _deeponet_cells(80)
    net = NetworkProvider(model, plant, linear_jet=linear_jet)
    kern = kernel_provider(plant, 0.1)
    blocks = _random_blocks(np.random.default_rng(5), 5, sx=4, sn=4)
    together = blocks_bounds(kern, net, blocks, tuple(TERMS), 2)
    assert len(together) == len(blocks)
    for (xe, ne), got in zip(blocks, together):
        alone = block_bounds(kern, net, xe, ne, tuple(TERMS), 2)
        for key in ("upper", "lower", "mid", "rem_x", "rem_nu"):
            for t in TERMS:
                assert got[key][t].shape == (4, 4)
                np.testing.assert_allclose(got[key][t], alone[key][t], rtol=1e-13, atol=0)


def test_precise_points_of_blocks_are_each_blocks_arb_values():
    """``precise_points_blocks`` (the leaves' centres in Arb, ``precise_leaves``): block by block
    the values of ``precise_points`` (orders ≤ (1, 1) from the Arb pass, the others from one
    float pass), and they contain the independent Arb DeepONet of this test file."""
    ctx.prec = 200
    rng = np.random.default_rng(8)
    model, plant, prov, _, _ = _deeponet_cells(12)
    centres = [(rng.uniform(0, 1, 2), rng.uniform(-0.1, 0.1, 2)) for _ in range(3)]
    orders = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (0, 2)]
    got = prov.precise_points_blocks(centres, orders)
    for l, (xs, ns) in enumerate(centres):
        one = prov.precise_points(xs, ns, orders)
        ref = _arb_deeponet(model, plant, xs, ns, orders)
        for o in orders:
            assert np.array_equal(got[o][0][l], one[o][0]) and np.array_equal(got[o][1][l], one[o][1]), (l, o)
            for j in range(2):
                for i in range(2):
                    assert _inside(ref[o][j][i], got[o][0][l, j, i], got[o][1][l, j, i]), (l, o, j, i)



def test_the_cross_term_through_the_slopes_holds_and_binds_on_coarse_cells(monkeypatch):
    """On coarse cells (a 4 × 3 grid over the whole domain), where the cross term (P − w)ᵀ(G − v)
    is most of the width: the bounds with it also bounded through the slope vectors contain the Arb
    DeepONet at each cell's corners and random points, lie inside the bounds without it, and are
    narrower in total width (measured 1.41 and 1.15 here, the mean over the four orders; 92.5 → 32.8 median ratio on the shipped
    network's 64 × 8 grid, bench certify)."""
    ctx.prec = 200
    calls = _spy_kernel_linear(monkeypatch)
    xe, ne = np.linspace(0.0, 1.0, 5), np.linspace(-0.1, 0.1, 4)
    gains = []
    for seed in range(2):
        model = _net("tanh", 90 + seed, width=6, scale=3.0)
        plant = plants.exponential()
        got = {}
        for cs in (False, True):
            calls.clear()
            NetworkProvider(model, plant, linear_jet=True, cross_slopes=cs).cells(xe, ne, ORDERS)
            got[cs] = calls[-1]
        for o in ORDERS:
            (lo, hi), (blo, bhi) = got[True][o], got[False][o]
            assert np.all(lo >= blo) and np.all(hi <= bhi), (seed, o)
        gains.append(np.mean([np.sum(got[False][o][1] - got[False][o][0]) / np.sum(got[True][o][1] - got[True][o][0])
                              for o in ORDERS]))
        _assert_cells_contain_arb(model, plant, xe, ne, got[True], np.random.default_rng(seed), 2, (seed,))
    assert min(gains) > 1.05 and max(gains) > 1.3, gains


def test_the_cross_term_bound_holds_at_its_extreme_points_exactly():
    """:func:`_cross_by_slopes` alone, on explicit affine features: G(δν) = gc + gs δν + ge∘t_ν and
    P(δx) = pc + ps δx + pe∘t_x (|δ| ≤ r, t ∈ [−1, 1]^p), the back-substituted bounds of psᵀG and
    gsᵀP written out exactly.  The cross term (P − pc)ᵀ(G − gc), decided in rationals, lies inside
    the returned bound at random points and at the points where each of its two bounds is attained
    (t_x = sign(G − gc), δx = r_x sign(psᵀ(G − gc)), and the same with the roles exchanged), so a
    bound that drops a term of either side misses."""
    rng = np.random.default_rng(12)
    F = Fraction
    for trial in range(40):
        p = int(rng.integers(1, 7))
        q = lambda *shape: rng.integers(-8, 9, shape) / 8.0  # small dyadic numbers: exact products
        gc, gs, pc, ps = q(1, p), q(1, p), q(1, p), q(1, p)
        if trial % 4 == 0:
            ps[:] = 0.0  # the slope part vanishes: only the remainder terms bound C
        ge, pe = np.abs(q(1, p)), np.abs(q(1, p))
        rn, rx = np.array([[0.25]]), np.array([[0.125]])
        # one-sided: G's remainder only below its centre (t_ν ∈ [−1, 0], gs = 0, ps ≥ 0), so psᵀ(G − gc)
        # is ≤ 0 and its back-substituted bound is not symmetric about psᵀgc (both of its ends count)
        one_sided = trial % 5 == 2
        if one_sided:
            gs[:], ps[:] = 0.0, np.abs(ps)

        def dot(a, b):
            return sum(F(float(x)) * F(float(y)) for x, y in zip(a, b))

        def span(c, s, e, r, lam):  # exact bounds of λᵀ(c + s δ + e∘t) over the cell, as floats outward
            mid = dot(lam, c)
            rad = abs(dot(lam, s)) * F(float(r)) + sum(abs(F(float(l))) * F(float(x)) for l, x in zip(lam, e))
            return np.nextafter(float(mid - rad), -np.inf), np.nextafter(float(mid + rad), np.inf)

        b2 = span(gc[0], gs[0], ge[0], rn[0, 0], ps[0])
        if one_sided:
            m0 = dot(ps[0], gc[0])
            neg = sum(min(F(0), -F(float(a)) * F(float(b))) for a, b in zip(ps[0], ge[0]))
            b2 = (np.nextafter(float(m0 + neg), -np.inf), np.nextafter(float(m0), np.inf))
        t2 = span(pc[0], ps[0], pe[0], rx[0, 0], gs[0])
        wide = trial % 3 == 0  # interval enclosures that say nothing: the affine deviation must serve
        big = np.full((1, p), 1e300)
        g_iv = (-big, big) if wide else (lt.next_down(gc - (np.abs(gs) * rn + ge)), lt.next_up(gc + (np.abs(gs) * rn + ge)))
        p_iv = (-big, big) if wide else (lt.next_down(pc - (np.abs(ps) * rx + pe)), lt.next_up(pc + (np.abs(ps) * rx + pe)))
        inf = np.full((1, 1), np.inf)
        lo, hi = lt._cross_by_slopes((-inf, inf), (np.array([[b2[0]]]), np.array([[b2[1]]])),
                                     (np.array([[t2[0]]]), np.array([[t2[1]]])), (gc, gs, ge), g_iv, rn,
                                     (pc, ps, pe), p_iv, rx)
        for k in range(12):
            dn = F(float(rn[0, 0])) * F(int(rng.integers(-4, 5)), 4)
            tn = [F(int(v), 2) for v in rng.integers(-2, 1 if one_sided else 3, p)]
            dg = [F(float(gs[0, j])) * dn + F(float(ge[0, j])) * tn[j] for j in range(p)]
            dxv = F(float(rx[0, 0])) * F(int(rng.integers(-4, 5)), 4)
            tx = [F(int(v), 2) for v in rng.integers(-2, 3, p)]
            if k % 3 == 1:  # the extreme point of the first bound: ε_P along sign(ΔG), δx along psᵀΔG
                tx = [F(1) if d > 0 else F(-1) for d in dg]
                dxv = F(float(rx[0, 0])) * (1 if dot(ps[0], [float(d) for d in dg]) >= 0 else -1)
            dp = [F(float(ps[0, j])) * dxv + F(float(pe[0, j])) * tx[j] for j in range(p)]
            if k % 3 == 2 and not one_sided:  # the extreme point of the second bound
                tn = [F(1) if d > 0 else F(-1) for d in dp]
                dn = F(float(rn[0, 0])) * (1 if sum(F(float(gs[0, j])) * dp[j] for j in range(p)) >= 0 else -1)
                dg = [F(float(gs[0, j])) * dn + F(float(ge[0, j])) * tn[j] for j in range(p)]
            c = sum(a * b for a, b in zip(dp, dg))
            assert F(float(lo[0, 0])) <= c <= F(float(hi[0, 0])), (trial, k)


def test_the_cross_term_through_the_slopes_applies_to_coarse_uniform_grids_only(monkeypatch):
    """cross_slopes changes a uniform grid of at most CROSS_SLOPES_MAX_CELLS cells (tighter) and
    nothing else: a larger grid and a batch of leaves get exactly the bounds without it."""
    from workbench.certify.enclose.network import provider as pv

    model = _net("tanh", 91, width=6, scale=3.0)
    plant = plants.exponential()
    on, off = (NetworkProvider(model, plant, linear_jet=True, cross_slopes=cs) for cs in (True, False))
    xe, ne = np.linspace(0.0, 1.0, 9), np.linspace(-0.1, 0.1, 5)
    a, b = on.cells(xe, ne, ORDERS), off.cells(xe, ne, ORDERS)
    assert any(np.sum(a[o][1] - a[o][0]) < np.sum(b[o][1] - b[o][0]) for o in ORDERS)
    monkeypatch.setattr(pv, "CROSS_SLOPES_MAX_CELLS", 31)  # this 32-cell grid is now "fine"
    a = on.cells(xe, ne, ORDERS)
    assert all(np.array_equal(a[o][0], b[o][0]) and np.array_equal(a[o][1], b[o][1]) for o in ORDERS)
    blocks = _random_blocks(np.random.default_rng(3), 2)
    a, b = on.cells_blocks(blocks, ORDERS), off.cells_blocks(blocks, ORDERS)
    assert all(np.array_equal(a[o][0], b[o][0]) and np.array_equal(a[o][1], b[o][1]) for o in ORDERS)
    with pytest.raises(ValueError, match="not blocks"):
        lt.kernel_linear(model, *([None] * 7), ORDERS, blocks=2, cross_slopes=True)
