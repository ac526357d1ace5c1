"""Linear bounds of an MLP's tangent and of k̂_ν, k̂_x, k̂_xν on cells
(enclose/network/linear_tangent.py) against exact Arb values, with no slack.

References are independent of the code under test: the MLP and its forward-mode tangent
evaluated in Arb ball arithmetic (200 bits) at float points inside the cells, and the
DeepONet by :class:`workbench.certify.enclose.network.exact.ArbNetwork`; a bound must contain
the ball (``ball − lo ≥ 0`` and ``hi − ball ≥ 0`` decided in Arb).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from flint import arb, arb_mat, ctx

from workbench import plants
from workbench.certify.enclose.network import linear_tangent as lt
from workbench.certify.enclose.network.exact import ArbNetwork
from workbench.certify.enclose.network.mlp import layers_of
from workbench.certify.providers import NetworkProvider, beta_family

from .test_certify import _net
from .test_linear_bounds import _inside, _random_mlp

torch.set_num_threads(1)


def _arb_jet(pairs, u, v, final_act):
    """(y, y') of the MLP at the Arb input u along the Arb tangent v (lists of arb)."""
    z = arb_mat([[x] for x in u])
    zp = arb_mat([[x] for x in v])
    for k, (W, b) in enumerate(pairs):
        Wm = arb_mat([[arb(float(w)) for w in row] for row in W])
        z = Wm * z + arb_mat([[arb(float(x))] for x in b])
        zp = Wm * zp
        if k < len(pairs) - 1 or final_act:
            t = [z[i, 0].tanh() for i in range(z.nrows())]
            zp = arb_mat([[(1 - t[i] * t[i]) * zp[i, 0]] for i in range(z.nrows())])
            z = arb_mat([[x] for x in t])
    return [z[i, 0] for i in range(z.nrows())], [zp[i, 0] for i in range(zp.nrows())]


def _box(c, s, e, r):
    w = np.abs(s) * r + e
    return lt.next_down(c - w), lt.next_up(c + w)


def _check_jet(rng, pairs, lam0, lam1, U, V, r, final_act, samples=6):
    """Bounds of λ0ᵀy and λ1ᵀy' (one pass) contain the Arb values at sampled δ, ε; returns
    (misses, bounds)."""
    (uc, us, ue), (vc, vs, ve) = U, V
    n, d = uc.shape
    out = lt.mlp_jet_bounds(layers_of(pairs), "tanh", [_box(*U, r), _box(*V, r)], [U, V], r, {0: lam0, 1: lam1},
                            final_act)
    misses = 0
    for c in range(n):
        for t in range(samples):
            delta = float(r[c, 0] * (rng.uniform(-1, 1) if t >= 2 else (-1.0) ** t))
            u = [arb(float(uc[c, j])) + arb(float(us[c, j])) * arb(delta) + arb(float(rng.uniform(-1, 1) * ue[c, j]))
                 for j in range(d)]
            v = [arb(float(vc[c, j])) + arb(float(vs[c, j])) * arb(delta) + arb(float(rng.uniform(-1, 1) * ve[c, j]))
                 for j in range(d)]
            y, yp = _arb_jet(pairs, u, v, final_act)
            for m_, lam, vals in ((0, lam0, y), (1, lam1, yp)):
                lo, hi = out[m_]
                lc = lam[min(c, lam.shape[0] - 1)]
                for s in range(lc.shape[0]):
                    val = sum((arb(float(lc[s, q])) * vals[q] for q in range(len(vals))), arb(0))
                    misses += not _inside(val, lo[c, s], hi[c, s])
    return misses, out


def _random_case(rng, d, n, big_r=False):
    U = (rng.standard_normal((n, d)) * 2, rng.standard_normal((n, d)),
         np.abs(rng.standard_normal((n, d))) * 10.0 ** rng.uniform(-6, -1))
    V = (rng.standard_normal((n, d)), rng.standard_normal((n, d)),
         np.abs(rng.standard_normal((n, d))) * 10.0 ** rng.uniform(-6, -1))
    r = 10.0 ** rng.uniform(-4, 0 if big_r else -1, (n, 1))
    return U, V, r


@pytest.mark.parametrize("final_act", [False, True])
def test_jet_bounds_contain_exact_values_on_random_cells(final_act):
    """Value and tangent bounds of random small tanh MLPs (depth 1–3, width 2–8, weights up to
    3/√fan-in) contain the Arb values at random points of random cells, ends included."""
    ctx.prec = 200
    rng = np.random.default_rng(100 + final_act)
    for trial in range(12):
        d = int(rng.integers(1, 5))
        pairs = _random_mlp(rng, "tanh", d)
        n = int(rng.integers(1, 4))
        U, V, r = _random_case(rng, d, n, big_r=trial % 3 == 0)
        w = pairs[-1][0].shape[0]
        lam0 = rng.standard_normal((n, int(rng.integers(1, 3)), w))
        lam1 = rng.standard_normal((1, int(rng.integers(1, 3)), w))
        misses, out = _check_jet(rng, pairs, lam0, lam1, U, V, r, final_act)
        assert misses == 0, (final_act, trial)
        for lo, hi in out.values():
            assert np.all(np.isfinite(lo)) and np.all(lo <= hi)


def test_tangent_relaxation_planes_hold_on_the_box():
    """c^L ≤ σ'(z) z' − αz − βz' ≤ c^U at the corners and at random points of random boxes
    (wide, narrow, saturated, straddling 0), decided in Arb."""
    ctx.prec = 200
    rng = np.random.default_rng(7)
    n = 60
    c = rng.standard_normal(n) * np.where(rng.random(n) < 0.2, 10.0, 2.0)
    w = 10.0 ** rng.uniform(-8, 0.5, n)
    lo, hi = c - w, c + w
    dc = rng.standard_normal(n) * 3
    dw = 10.0 ** rng.uniform(-8, 0.5, n)
    dlo, dhi = dc - dw, dc + dw
    al, be, cL, cU = lt.tangent_relaxation("tanh", lo, hi, dlo, dhi)
    bad = 0
    for j in range(n):
        pts = [(lo[j], dlo[j]), (lo[j], dhi[j]), (hi[j], dlo[j]), (hi[j], dhi[j])]
        pts += [(rng.uniform(lo[j], hi[j]), rng.uniform(dlo[j], dhi[j])) for _ in range(6)]
        for z, zp in pts:
            t = arb(float(z)).tanh()
            g = (1 - t * t) * arb(float(zp)) - arb(float(al[j])) * arb(float(z)) - arb(float(be[j])) * arb(float(zp))
            bad += not _inside(g, cL[j], cU[j])
    assert bad == 0
    # and the planes are tight: the intercept range is second order in the box (|σ''| ≤ 0.77 on
    # Z·Y, |σ'''|/2 ≤ 1 on Z²·z'), plus rounding
    assert np.all(cU - cL <= 2 * w * dw + 1.5 * w * w * (np.abs(dc) + dw) + 1e-12)


def _cancelling_case(rng):
    """Large output weights whose contributions cancel: the two rows of W₂ (~1e12) agree to 30
    bits, so λᵀW₂ for λ = ±0.1 is ~1e12·2⁻³⁰ while its float evaluation is wrong by ~1e-5; the
    first layer is moderate with one pre-activation and one tangent cancelling to ~0."""
    d = 4
    W1 = rng.standard_normal((3, d))
    u = rng.standard_normal(d) * 3
    v = rng.standard_normal(d)
    W1[0, -1] = -(W1[0, :-1] @ u[:-1]) / u[-1]
    W1[1, -1] = -(W1[1, :-1] @ v[:-1]) / v[-1]
    row = rng.standard_normal(3) * 1e12
    W2 = np.stack([row, row * (1 + rng.uniform(-1, 1, 3) * 2.0**-30)])
    return [(W1, rng.standard_normal(3)), (W2, np.array([0.5, -0.5]))], u, v


def test_rounding_is_covered_where_the_float_error_exceeds_the_true_error(monkeypatch):
    """On point cells (r = 0, no input radius) the bounds' width is rounding allowance and
    second-order relaxation terms only: they contain the exact value; with the rounding terms
    of this module's back-substitution dropped (γ_k = 0), the same bounds miss it (so this
    test can fail)."""
    ctx.prec = 200

    def run():
        rng = np.random.default_rng(11)
        misses = 0
        for _ in range(10):
            pairs, u, v = _cancelling_case(rng)
            z = np.zeros((1, 4))
            U, V = (u[None, :], z, z), (v[None, :], z, z)
            lam = np.array([[[0.1, -0.1]]])
            m, _ = _check_jet(rng, pairs, lam, lam, U, V, np.zeros((1, 1)), False, samples=1)
            misses += m
        return misses

    assert run() == 0
    monkeypatch.setattr(lt, "gamma_up", lambda k: 0.0)
    assert run() > 0


def _deeponet_cells(seed, n_nu=3, n_x=4, scale=2.0):
    rng = np.random.default_rng(seed)
    model = _net("tanh", seed, width=6, scale=scale)
    plant = plants.exponential()
    prov = NetworkProvider(model, plant, linear=True, linear_tangent=True)
    nu0 = rng.uniform(-0.1, 0.08)
    x0 = rng.uniform(0.0, 0.9)
    ne = np.sort(np.concatenate([[nu0], nu0 + np.cumsum(rng.uniform(0.001, 0.006, n_nu))]))
    xe = np.sort(np.concatenate([[x0], x0 + np.cumsum(rng.uniform(0.002, 0.03, n_x))]))
    return model, plant, prov, xe, ne


ORDERS = [(0, 0), (0, 1), (1, 0), (1, 1)]


def test_kernel_jet_bounds_contain_the_arb_network_on_random_cells(monkeypatch):
    """k̂, k̂_ν, k̂_x, k̂_xν over (ν-cell, x-cell) pairs from the linear bounds alone (not
    intersected with the Taylor form) contain the Arb DeepONet at random points of each cell,
    ends included."""
    calls = []
    real = lt.kernel_linear

    def spy(*a, **k):
        out = real(*a, **k)
        calls.append(out)
        return out

    monkeypatch.setattr(lt, "kernel_linear", spy)
    for seed in range(3):
        model, plant, prov, xe, ne = _deeponet_cells(60 + seed)
        calls.clear()
        prov.cells(xe, ne, ORDERS)
        lin = calls[-1]
        assert sorted(lin) == ORDERS
        fam, params = beta_family(plant)
        ref = ArbNetwork(model, fam, params, prec=200)
        rng = np.random.default_rng(seed)
        for j in range(len(ne) - 1):
            nus = np.concatenate([[ne[j], ne[j + 1]], rng.uniform(ne[j], ne[j + 1], 2)])
            for i in range(len(xe) - 1):
                xs = np.concatenate([[xe[i], xe[i + 1]], rng.uniform(xe[i], xe[i + 1], 2)])
                pts = ref.points(xs, nus, ORDERS)  # outward floats of the Arb balls
                for o in ORDERS:
                    lo, hi = lin[o]
                    p_lo, p_hi = pts[o]
                    assert np.all(lo[j, i] <= p_lo) and np.all(p_hi <= hi[j, i]), (seed, o, j, i)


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
    lin = NetworkProvider(model, plant, linear=True, linear_tangent=True).cells(xe, ne, ORDERS)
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


def test_the_switch_is_off_by_default_and_tanh_only():
    """Off by default (shipped tanh certificates replay with today's bounds); a ReLU network
    ignores it (the tangent planes need σ'')."""
    model, plant, _, _, _ = _deeponet_cells(3)
    assert not NetworkProvider(model, plant).linear_tangent
    assert NetworkProvider(model, plant, linear_tangent=True).linear_tangent
    relu = _net("relu", 3, width=6)
    assert not NetworkProvider(relu, plant, linear_tangent=True).linear_tangent
    with pytest.raises(ValueError, match="tanh"):
        lt.tangent_relaxation("relu", np.zeros(1), np.ones(1), np.zeros(1), np.ones(1))
