"""Back-substituted linear bounds (enclose/network/linear.py) against exact Arb values, with no slack.

References are independent of the code under test: the MLP and the DeepONet evaluated in Arb
ball arithmetic (200 bits; :class:`workbench.certify.enclose.network.exact.ArbNetwork` for the
DeepONet) at float points inside the cells, and a bound must contain the ball (``ball − lo ≥ 0``
and ``hi − ball ≥ 0`` decided in Arb).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from flint import arb, arb_mat, ctx

from workbench import plants
from workbench.certify.enclose.network import linear
from workbench.certify.enclose.network.exact import ArbNetwork
from workbench.certify.enclose.network.mlp import layers_of
from workbench.certify.enclose.network.provider import NetworkProvider
from workbench.certify.enclose.plant_forms import beta_family
from workbench.operator.model import MLP

from .test_certify import _net

torch.set_num_threads(1)


def _random_mlp(rng, act, n_in, scale=None):
    depth = int(rng.integers(1, 4))
    sizes = (n_in, *[int(w) for w in rng.integers(2, 9, size=depth)], int(rng.integers(1, 4)))
    mlp = MLP(sizes, act).double()
    scale = rng.uniform(1.0, 3.0) if scale is None else scale
    with torch.no_grad():
        for lin in mlp.linears:
            lin.weight.copy_(torch.from_numpy(rng.standard_normal(tuple(lin.weight.shape)) * scale
                                              / np.sqrt(lin.weight.shape[1])))
            lin.bias.copy_(torch.from_numpy(rng.standard_normal(tuple(lin.bias.shape))))
    return [(lin.weight.detach().numpy().copy(), lin.bias.detach().numpy().copy()) for lin in mlp.linears]


def _arb_mlp(pairs, act, u, final_act=False):
    z = arb_mat([[arb(float(v))] for v in u])
    for k, (W, b) in enumerate(pairs):
        z = arb_mat([[arb(float(w)) for w in row] for row in W]) * z + arb_mat([[arb(float(v))] for v in b])
        if k < len(pairs) - 1 or final_act:
            z = arb_mat([[(z[i, 0].tanh() if act == "tanh" else (z[i, 0] if z[i, 0] > 0 else arb(0)))]
                         for i in range(z.nrows())])
    return [z[i, 0] for i in range(z.nrows())]


def _inside(v: arb, lo: float, hi: float) -> bool:
    return bool((v - arb(float(lo))) >= 0 and (arb(float(hi)) - v) >= 0)


def _check_mlp(rng, act, pairs, lam, u_c, u_s, u_e, r, final_act, samples=5):
    """Bounds of λᵀ MLP(u_c + u_s δ + ε) contain the Arb values at sampled δ, ε (returns misses)."""
    n, d = u_c.shape
    u_lo = linear.next_down(u_c - (np.abs(u_s) * r + u_e))
    u_hi = linear.next_up(u_c + (np.abs(u_s) * r + u_e))
    lo, hi = linear.mlp_linear_bounds(layers_of(pairs), act, (u_lo, u_hi), (u_c, u_s, u_e), r, lam, final_act)
    misses = 0
    for c in range(n):
        for _ in range(samples):
            delta = float(rng.uniform(-1, 1) * r[c, 0]) if rng.random() < 0.7 else float(np.sign(rng.random() - .5)
                                                                                            * r[c, 0])
            eps = rng.uniform(-1, 1, d) * u_e[c]
            # the input as an exact ball: u_c + u_s δ + ε, every operation in Arb
            u = [arb(float(u_c[c, j])) + arb(float(u_s[c, j])) * arb(delta) + arb(float(eps[j])) for j in range(d)]
            z = arb_mat([[v] for v in u])
            for k, (W, b) in enumerate(pairs):
                z = arb_mat([[arb(float(w)) for w in row] for row in W]) * z + arb_mat([[arb(float(v))] for v in b])
                if k < len(pairs) - 1 or final_act:
                    z = arb_mat([[(z[i, 0].tanh() if act == "tanh" else z[i, 0].max(arb(0)) if hasattr(arb, "max")
                                   else (z[i, 0] if z[i, 0] > 0 else arb(0)))] for i in range(z.nrows())])
            out = [z[i, 0] for i in range(z.nrows())]
            lam_c = lam[min(c, lam.shape[0] - 1)]
            for s in range(lam_c.shape[0]):
                v = sum((arb(float(lam_c[s, q])) * out[q] for q in range(len(out))), arb(0))
                misses += not _inside(v, lo[c, s], hi[c, s])
    return misses, lo, hi


@pytest.mark.parametrize("act", ["tanh", "relu"])
@pytest.mark.parametrize("final_act", [False, True])
def test_linear_bounds_contain_exact_values_on_random_cells(act, final_act):
    ctx.prec = 200
    rng = np.random.default_rng({"tanh": 1, "relu": 2}[act] + 10 * final_act)
    for trial in range(12):
        d = int(rng.integers(1, 5))
        pairs = _random_mlp(rng, act, d)
        n = int(rng.integers(1, 4))
        u_c = rng.standard_normal((n, d)) * 2
        u_s = rng.standard_normal((n, d))
        u_e = np.abs(rng.standard_normal((n, d))) * 10.0 ** rng.uniform(-6, -1)
        r = (10.0 ** rng.uniform(-4, 0, (n, 1)))
        lam = rng.standard_normal((n, int(rng.integers(1, 3)), pairs[-1][0].shape[0]))
        misses, lo, hi = _check_mlp(rng, act, pairs, lam, u_c, u_s, u_e, r, final_act)
        assert misses == 0, (act, trial)
        assert np.all(np.isfinite(lo)) and np.all(lo <= hi)


def _cancelling_mlp(rng, act):
    """Large weights whose contributions cancel: the exact first pre-activation is tiny, the
    float one wrong by many ulp, and the output weights ±1e8 cancel in λᵀ W₂."""
    d = 4
    W1 = rng.standard_normal((3, d)) * 1e8
    u = rng.standard_normal(d) * 3
    W1[0, -1] = -(W1[0, :-1] @ u[:-1]) / u[-1]
    b1 = np.zeros(3)
    W2 = np.array([[1e8, 1e8, 1.0], [1e8 * (1 + 2.0**-30), 1e8, -1.0]])
    return [(W1, b1), (W2, np.array([0.5, -0.5]))], u


@pytest.mark.parametrize("act", ["tanh", "relu"])
def test_rounding_is_covered_where_the_float_error_exceeds_the_true_error(act, monkeypatch):
    """On a point cell (r = 0, no input radius) the bound's width is all rounding allowance:
    it contains the exact value; with the rounding terms of the back-substitution dropped
    (γ_k = 0), the same bound misses it (so this test can fail)."""
    ctx.prec = 200
    rng = np.random.default_rng(5 + (act == "relu"))

    def run():
        misses = 0
        for _ in range(10):
            pairs, u = _cancelling_mlp(rng, act)
            lam = np.array([[[1.0, -1.0]]])
            r = np.zeros((1, 1))
            m, lo, hi = _check_mlp(rng, act, pairs, lam, u[None, :], np.zeros((1, 4)), np.zeros((1, 4)), r, False,
                                   samples=1)
            misses += m
        return misses

    assert run() == 0
    monkeypatch.setattr(linear, "gamma_up", lambda k: 0.0)
    rng = np.random.default_rng(5 + (act == "relu"))
    assert run() > 0


def _deeponet_cells(act, seed, n_nu=3, n_x=4):
    rng = np.random.default_rng(seed)
    model = _net(act, seed, width=6, scale=2.0)
    plant = plants.exponential()
    prov = NetworkProvider(model, plant, linear=True)
    nu0 = rng.uniform(-0.1, 0.08)
    x0 = rng.uniform(0.0, 0.9)
    ne = np.sort(np.concatenate([[nu0], nu0 + np.cumsum(rng.uniform(0.001, 0.006, n_nu))]))
    xe = np.sort(np.concatenate([[x0], x0 + np.cumsum(rng.uniform(0.002, 0.03, n_x))]))
    return model, plant, prov, xe, ne


@pytest.mark.parametrize("act", ["tanh", "relu"])
def test_linear_kernel_bounds_contain_the_arb_network_on_random_cells(act, monkeypatch):
    """k̂ over (ν-cell, x-cell) pairs from the linear bounds alone (not intersected with the
    Taylor form) contains the Arb DeepONet at random points of each cell, ends included."""
    calls = []
    real = linear.kernel_order0

    def spy(*a, **k):
        out = real(*a, **k)
        calls.append(out)
        return out

    monkeypatch.setattr(linear, "kernel_order0", spy)
    for seed in range(3):
        model, plant, prov, xe, ne = _deeponet_cells(act, 40 + seed)
        calls.clear()
        prov.cells(xe, ne, [(0, 0)])
        lo, hi = calls[-1]
        fam, params = beta_family(plant)
        ref = ArbNetwork(model, fam, params, prec=200)
        rng = np.random.default_rng(seed)
        for j in range(len(ne) - 1):
            nus = np.concatenate([[ne[j], ne[j + 1]], rng.uniform(ne[j], ne[j + 1], 2)])
            for i in range(len(xe) - 1):
                xs = np.concatenate([[xe[i], xe[i + 1]], rng.uniform(xe[i], xe[i + 1], 2)])
                p_lo, p_hi = ref.points(xs, nus, [(0, 0)])[(0, 0)]  # outward floats of the Arb balls
                assert np.all(lo[j, i] <= p_lo) and np.all(p_hi <= hi[j, i]), (act, seed, j, i)


@pytest.mark.parametrize("act", ["tanh", "relu"])
def test_linear_bounds_are_tight_on_small_cells(act):
    """Width of k̂ over a small cell: the linear bounds within 3× the sampled range (the
    Taylor/affine form alone is far wider on networks with large output weights)."""
    from workbench.operator.model import derivatives

    model, plant, _, _, _ = _deeponet_cells(act, 7)
    xe = 0.4 + np.arange(5) / 1024
    ne = -0.03 + np.arange(3) / 640
    lo, hi = NetworkProvider(model, plant, linear=True).cells(xe, ne, [(0, 0)])[(0, 0)]
    xs = np.linspace(xe[0], xe[-1], 4 * 8 + 1)
    nus = np.linspace(ne[0], ne[-1], 2 * 8 + 1)
    k = derivatives(model, plant, nus, x=xs)["k"]
    for j in range(2):
        for i in range(4):
            v = k[8 * j:8 * j + 9, 8 * i:8 * i + 9]
            assert lo[j, i] <= v.min() and v.max() <= hi[j, i]
            assert hi[j, i] - lo[j, i] <= 3.0 * (v.max() - v.min()) + 1e-12


def test_silu_is_refused():
    """The lines of :func:`linear.relaxation` rest on tanh's convexity pattern (convex on z ≤ 0,
    concave on z ≥ 0); SiLU is concave–convex–concave, and the same construction misses SiLU's
    values on about a quarter of random intervals: refused, not silently unsound."""
    with pytest.raises(ValueError, match="tanh and relu"):
        linear.relaxation("silu", np.array([-3.0]), np.array([1.0]))
    with pytest.raises(ValueError, match="tanh and relu"):
        NetworkProvider(_net("silu", 1, width=4), plants.exponential(), linear=True)
    NetworkProvider(_net("silu", 1, width=4), plants.exponential())  # the default: no linear bounds
