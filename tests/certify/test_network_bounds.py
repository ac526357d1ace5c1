"""Rigorous DeepONet enclosures (workbench.certify.arith, .enclose.network).

References are independent of the code under test: torch autograd in float64 (nested
``torch.autograd.grad``) for values and derivatives at dense samples, arb ball
arithmetic (python-flint, 200 bits) for exact values at points, and Python
``Fraction`` for exact matrix products.  Two mutation tests break the propagation on
purpose (rounding term dropped, σ' taken at the midpoint) and check that the checks
used here catch it.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import torch
from flint import arb, ctx

from workbench.certify.arith import floats, intervals
from workbench.certify.enclose.network import activations, float_path, mlp
from workbench.certify.enclose.network import (
    Enclosure,
    activation_range,
    branch_input_derivs,
    branch_taylor,
    kernel_derivative,
    kernel_derivatives_points,
    kernel_enclosures,
    matmul,
    mlp_taylor,
    trunk_taylor,
)
from workbench.operator import model as model_module
from workbench.operator.model import MLP, ModelConfig, OperatorModel

torch.set_num_threads(1)

ACTS = ("relu", "tanh", "silu")


def _max_order(act):
    return {"relu": 1, "tanh": 4, "silu": 3}[act]


# ---------------------------------------------------------------------------
# helpers: random networks, polynomial inputs, torch references
# ---------------------------------------------------------------------------


def random_mlp(rng, act, n_in=None):
    """Random MLP: 1–3 hidden layers of width 2–8, weights of gain 1–3, random biases."""
    depth = int(rng.integers(1, 4))
    n_in = int(rng.integers(1, 5)) if n_in is None else n_in
    sizes = (n_in, *[int(w) for w in rng.integers(2, 9, size=depth)], int(rng.integers(1, 4)))
    mlp = MLP(sizes, act).double()
    scale = rng.uniform(1.0, 3.0)
    with torch.no_grad():
        for lin in mlp.linears:
            fan_in = lin.weight.shape[1]
            lin.weight.copy_(torch.from_numpy(rng.standard_normal(tuple(lin.weight.shape)) * scale / np.sqrt(fan_in)))
            lin.bias.copy_(torch.from_numpy(rng.standard_normal(tuple(lin.bias.shape))))
    return mlp


def poly_jet_enclosures(P, s_lo, s_hi):
    """Rigorous enclosures of z^{(m)}(s), m = 0..max(deg, 5), over [s_lo, s_hi] for z = Σ_k P[k] s^k
    (k ≤ deg; the derivatives past deg are 0)."""
    n = s_lo.size
    S = Enclosure(s_lo[:, None], s_hi[:, None])
    deg = P.shape[0] - 1
    out = []
    for m in range(deg + 1):
        # z^{(m)} = Σ_{k≥m} k!/(k−m)! P[k] s^{k−m}, by Horner in interval arithmetic
        acc = Enclosure.point(P[deg] * float(math.perm(deg, m)))
        for k in range(deg - 1, m - 1, -1):
            acc = Enclosure.point(P[k] * float(math.perm(k, m))) + S * acc
        if acc.lo.ndim == 1:
            acc = Enclosure(np.broadcast_to(acc.lo, (n, P.shape[1])).copy(), np.broadcast_to(acc.hi, (n, P.shape[1])).copy())
        out.append(acc)
    out += [Enclosure.zeros((n, P.shape[1])) for _ in range(deg + 1, 6)]
    return out


def torch_poly_jets(mlp, P, s, order):
    """y(s) = mlp(z(s)) and d^m y/ds^m at the samples s by nested reverse-mode autograd."""
    s_t = torch.tensor(s, dtype=torch.float64, requires_grad=True)
    Pt = torch.from_numpy(P)
    sc = s_t[:, None]
    z = sum(sc**k * Pt[k] for k in range(Pt.shape[0]))
    cur = mlp(z)
    out = [cur.detach().numpy().copy()]
    for _ in range(order):
        cols = []
        for i in range(cur.shape[1]):
            (g,) = torch.autograd.grad(cur[:, i].sum(), s_t, create_graph=True, allow_unused=True)
            cols.append(torch.zeros_like(s_t) if g is None else g)
        cur = torch.stack(cols, 1)
        out.append(cur.detach().numpy().copy())
    return out


def property_violations(act, n_nets, seed, tol_rel=1e-9):
    """Check enclosures against torch samples for ``n_nets`` random networks; list the misses.

    ``tol_rel`` allows for torch's own float64 error: nested autograd of SiLU networks was
    seen 1e-11 (relative) off the exact arb value at order 3.  The exact containment at
    points is checked against arb with no tolerance in :func:`test_point_enclosures_contain_exact_values`.
    """
    rng = np.random.default_rng(seed)
    order = _max_order(act)
    bad = []
    n_s = 17
    for net_i in range(n_nets):
        mlp = random_mlp(rng, act)
        n_in = mlp.linears[0].weight.shape[1]
        P = rng.standard_normal((5, n_in)) * rng.uniform(0.2, 2.0)
        n_cells = 4
        s_lo = rng.uniform(-1.0, 1.0, n_cells)
        h = rng.choice([1e-3, 0.05, 0.3, 1.0], size=n_cells)
        h[0] = 0.0  # a point cell
        s_hi = s_lo + h
        jet = mlp_taylor(mlp, poly_jet_enclosures(P, s_lo, s_hi)[: order + 1], order)
        samples = np.concatenate([np.linspace(a, b, n_s) for a, b in zip(s_lo, s_hi)])
        ref = torch_poly_jets(mlp, P, samples, order)
        for m in range(order + 1):
            e = jet[m]
            lo = np.repeat(e.lo, n_s, axis=0)
            hi = np.repeat(e.hi, n_s, axis=0)
            tol = tol_rel * (1.0 + np.maximum(np.abs(lo), np.abs(hi)))
            miss = (ref[m] < lo - tol) | (ref[m] > hi + tol)
            if miss.any():
                bad.append((net_i, m, float(np.max(np.maximum(lo - ref[m], ref[m] - hi)))))
            # point cell: tight and containing the torch value
            w = e.width()[0]
            # order 4 sums four Faà di Bruno terms that cancel down to ~1e-2 of their size
            if np.any(w > (1e-10 if m < 4 else 1e-8) * (1.0 + e.mag()[0])):
                bad.append((net_i, m, "point cell not tight", float(np.max(w))))
        if act == "relu":
            # Clarke/Lebourg: difference quotients over a cell lie in the order-1 enclosure
            for c in range(1, n_cells):
                if h[c] < 0.05:
                    continue
                sl = slice(c * n_s, (c + 1) * n_s)
                dq = np.diff(ref[0][sl], axis=0) / np.diff(samples[sl])[:, None]
                e = jet[1]
                tol = 1e-9 * (1.0 + e.mag()[c])
                if np.any(dq < e.lo[c] - tol) or np.any(dq > e.hi[c] + tol):
                    bad.append((net_i, "difference quotient", c))
    return bad


# ---------------------------------------------------------------------------
# interval primitives and the rounding-safe matrix product
# ---------------------------------------------------------------------------


def _exact_product_in(enc, A, B):
    """Exact rational A @ B inside enc (A, B float arrays)."""
    n, k = A.shape
    m = B.shape[1]
    for i in range(n):
        for j in range(m):
            exact = sum(Fraction(float(A[i, t])) * Fraction(float(B[t, j])) for t in range(k))
            if not (Fraction(float(enc.lo[i, j])) <= exact <= Fraction(float(enc.hi[i, j]))):
                return False
    return True


def cancellation_products_enclosed():
    """Point products whose float result is wrong by many ulp (catastrophic cancellation)."""
    rng = np.random.default_rng(7)
    cases = [(np.array([[1e16, 1.0, -1e16]]), np.ones((3, 1)))]
    for _ in range(20):
        A = rng.standard_normal((3, 6)) * 10.0 ** rng.integers(-3, 12, size=(3, 6))
        B = rng.standard_normal((6, 2))
        B[-1] = -(A[0, :-1] @ B[:-1]) / A[0, -1]  # row 0 of A @ B nearly cancels
        cases.append((A, B))
    ok = True
    for A, B in cases:
        ok &= _exact_product_in(matmul(Enclosure.point(A), B), A, B)
        ok &= _exact_product_in(matmul(A, Enclosure.point(B)), A, B)
        ok &= _exact_product_in(matmul(Enclosure.point(A), Enclosure.point(B)), A, B)
    return bool(ok)


def test_matmul_covers_rounding_on_cancellation():
    assert cancellation_products_enclosed()


def test_dropping_the_rounding_term_is_caught(monkeypatch):
    monkeypatch.setattr(intervals, "gamma_up", lambda k: 0.0)
    monkeypatch.setattr(mlp, "gamma_up", lambda k: 0.0)
    assert not cancellation_products_enclosed()


def test_interval_matmul_contains_members(rng):
    for _ in range(20):
        n, k, m = rng.integers(1, 6, size=3)
        Am = rng.standard_normal((n, k)) * 10.0 ** rng.integers(-2, 3)
        Ar = np.abs(rng.standard_normal((n, k))) * 10.0 ** rng.integers(-8, 0)
        Bm = rng.standard_normal((k, m))
        Br = np.abs(rng.standard_normal((k, m))) * 10.0 ** rng.integers(-8, 0)
        A = Enclosure.from_mid_rad(Am, Ar)
        B = Enclosure.from_mid_rad(Bm, Br)
        C = A @ B
        W = rng.standard_normal((k, m))
        D = A @ W
        for _ in range(5):
            a = A.lo + (A.hi - A.lo) * rng.uniform(0, 1, A.shape)
            a = np.clip(a, A.lo, A.hi)
            b = np.clip(B.lo + (B.hi - B.lo) * rng.uniform(0, 1, B.shape), B.lo, B.hi)
            assert _exact_product_in(C, a, b)
            assert _exact_product_in(D, a, W)
        # corners attain the rump bound: radius not more than ~2x the true one
        true_rad = np.abs(Am) @ Br + Ar @ (np.abs(Bm) + Br)
        assert np.all(C.rad() <= 2.0 * true_rad + 1e-12 * (1 + np.abs(Am) @ np.abs(Bm)))


def test_enclosure_basics():
    e = Enclosure(np.array([-1.0, 2.0]), np.array([3.0, 5.0]))
    np.testing.assert_array_equal(e.mag(), [3.0, 5.0])
    np.testing.assert_array_equal(e.mig(), [0.0, 2.0])
    np.testing.assert_array_equal(e.width(), [np.nextafter(4.0, 5), np.nextafter(3.0, 4)])
    s = e * e
    assert s.lo[0] <= -3.0 and s.hi[0] >= 9.0 and s.lo[1] <= 4.0 and s.hi[1] >= 25.0
    assert e.sq().lo[0] == 0.0
    c = (np.array([1.0, 1.0]) - e).hull(e)
    assert c.lo[0] <= -2.0
    with pytest.raises(ValueError):
        Enclosure(np.array([1.0]), np.array([0.0]))
    with pytest.raises(ValueError):
        Enclosure(np.array([np.nan]), np.array([0.0]))
    third = Enclosure.point(1.0) * Enclosure.point(1.0 / 3.0) * 3.0
    assert third.lo <= 1.0 <= third.hi  # fl(1/3)·3 ≠ 1 in general; the enclosure of the product of the floats


def _random_intervals(rng, n):
    a = rng.standard_normal(n) * 10.0 ** rng.integers(-5, 6, n)
    b = a + np.abs(rng.standard_normal(n)) * 10.0 ** rng.integers(-20, 3, n) * (rng.uniform(size=n) < 0.8)
    return a, b


def test_elementwise_ops_contain_exact_results(rng):
    """Exact rational results of +, −, ×, ², ³, c· over the end points lie in the enclosures."""
    n = 400
    A = Enclosure(*_random_intervals(rng, n))
    B = Enclosure(*_random_intervals(rng, n))
    ops = {"add": A + B, "sub": A - B, "mul": A * B, "sq": A.sq(), "cube": A.cube(), "scale3": A * 3.0}
    F = Fraction
    for i in range(n):
        al, ah, bl, bh = (F(float(v)) for v in (A.lo[i], A.hi[i], B.lo[i], B.hi[i]))
        members = {
            "add": [al + bl, ah + bh],
            "sub": [al - bh, ah - bl],
            "mul": [al * bl, al * bh, ah * bl, ah * bh],
            "sq": [al * al, ah * ah] + ([F(0)] if al <= 0 <= ah else []),
            "cube": [al**3, ah**3],
            "scale3": [3 * al, 3 * ah],
        }
        for name, vals in members.items():
            lo, hi = F(float(ops[name].lo[i])), F(float(ops[name].hi[i]))
            assert all(lo <= v <= hi for v in vals), (name, i)


def test_midrad_covers_interval_exactly(rng):
    lo, hi = _random_intervals(rng, 2000)
    lo = np.where(rng.uniform(size=lo.size) < 0.3, np.minimum(-np.abs(hi) * 1e-17, hi), lo)  # far-apart ends: inexact mid − lo
    mid, rad = floats.midrad(lo, hi)
    for m, r, a, b in zip(mid, rad, lo, hi):
        m, r, a, b = (Fraction(float(v)) for v in (m, r, a, b))
        assert m - r <= a and b <= m + r


def test_libm_accuracy_assumption(rng):
    """Assumption A3 of arith.floats, measured against Arb: numpy's exp/tanh err by less than half
    of LIBM_REL (relative, normal range; LIBM_ABS below it), sin/cos by less than half of
    LIBM_TRIG_ABS (|x| < LIBM_MAX_ARG) and exp by less than half of LIBM_EXP_REL.  So shrinking a
    constant to near or below what libm actually does fails here (measured: ≤ 1 ulp)."""
    ctx.prec = 160
    x = np.concatenate([rng.uniform(-745, 709, 500), rng.uniform(-30, 30, 1000), rng.standard_normal(300) * 1e-8])
    worst = {}
    for name, f, af in (("exp", np.exp, lambda a: a.exp()), ("tanh", np.tanh, lambda a: a.tanh())):
        xs = x if f is np.exp else x[500:]
        y = f(xs)
        rel = 0.0
        for xi, yi in zip(xs, y):
            e = af(arb(float(xi)))
            err = abs(e - arb(float(yi)))
            assert float(err.upper()) <= 2.0 * np.spacing(abs(yi)) + 1e-320
            if abs(yi) >= 2.0**-1022:  # normal range: relative error (LIBM_ABS covers subnormals)
                rel = max(rel, float((err / abs(e)).upper()))
            else:
                assert float(err.upper()) <= floats.LIBM_ABS
        worst[name] = rel
    assert max(worst.values()) <= floats.LIBM_REL / 2, worst
    assert max(worst.values()) > 0  # the measurement saw rounding at all
    t = np.concatenate([rng.uniform(-floats.LIBM_MAX_ARG, floats.LIBM_MAX_ARG, 300), rng.uniform(-10, 10, 300)])
    trig = 0.0
    for f, af in ((np.sin, lambda a: a.sin()), (np.cos, lambda a: a.cos())):
        for ti, yi in zip(t, f(t)):
            trig = max(trig, float(abs(af(arb(float(ti))) - arb(float(yi))).upper()))
    assert 0 < trig <= floats.LIBM_TRIG_ABS / 2, trig
    e_rel = 0.0
    for ti in rng.uniform(-700, 700, 300):
        e = arb(float(ti)).exp()
        e_rel = max(e_rel, float((abs(e - arb(float(np.exp(ti)))) / e).upper()))
    assert 0 < e_rel <= floats.LIBM_EXP_REL / 2, e_rel


# ---------------------------------------------------------------------------
# activation ranges
# ---------------------------------------------------------------------------


def _arb_sigma(act, j, z):
    """σ^{(j)} from Leibniz/sigmoid-series identities (independent of the module's forms)."""
    if act == "tanh":
        t = z.tanh()
        q = 1 - t * t
        return [t, q, -2 * t * q, -2 * q * q + 4 * t * t * q, 16 * t * q * q - 8 * t**3 * q,
                16 * q**3 - 88 * t * t * q * q + 16 * t**4 * q][j]
    s = 1 / (1 + (-z).exp())
    ds = [s, s - s * s, s - 3 * s * s + 2 * s**3, s - 7 * s * s + 12 * s**3 - 6 * s**4,
          (s - s * s) * (1 - 14 * s + 36 * s * s - 24 * s**3)]
    return z * s if j == 0 else z * ds[j] + j * ds[j - 1]


@pytest.mark.parametrize("act", ["tanh", "silu"])
def test_activation_range_contains_and_is_tight(act, rng):
    ctx.prec = 128
    crit = [c for row in activations._critical_table(act) for c in row]
    centres = np.concatenate([rng.uniform(-6, 6, 30), [c[0] for c in crit], [-50.0, 45.0, -800.0, 0.0]])
    widths = rng.choice([0.0, 1e-6, 1e-2, 0.5, 3.0], size=centres.size)
    lo, hi = centres - widths, centres + widths
    top = _max_order(act) + 1  # the affine mode's one order more
    R = activation_range(act, (lo, hi), _max_order(act))
    R = [Enclosure(*p) for p in activations.act_range(act, lo, hi, top)]
    n_s = 201
    for i in range(lo.size):
        zs = np.linspace(lo[i], hi[i], n_s)
        ctx.prec = 2500 if abs(centres[i]) > 100 else 256  # resolve tanh(z) = −1 + 2e^{2z} in the tails
        for j in range(top + 1):
            vals = [_arb_sigma(act, j, arb(float(z))) for z in zs]
            L, H = arb(float(R[j].lo[i])), arb(float(R[j].hi[i]))
            assert all((v - L) >= 0 and (H - v) >= 0 for v in vals), (act, j, lo[i], hi[i])
            vmin = min(float(v.mid()) for v in vals)
            vmax = max(float(v.mid()) for v in vals)
            # sample spacing h: the true range exceeds the sampled one by ≤ h²/8·max|σ^{(j+2)}|
            # (≤ 160 for j ≤ 4; tanh^{(7)}(0) = −272 for j = 5)
            slack = 2.0 * ((hi[i] - lo[i]) / (n_s - 1)) ** 2 * (10.0 if j <= 4 else 40.0) + 1e-12 * (1 + abs(vmax) + abs(vmin))
            assert R[j].hi[i] - vmax <= slack and vmin - R[j].lo[i] <= slack, (act, j, lo[i], hi[i])


@pytest.mark.parametrize("act", ["tanh", "silu"])
def test_arb_derivative_formulas_behind_the_critical_table(act, rng):
    """The module's arb σ^{(k)}, k ≤ order + 2 (used to isolate critical points) are the derivatives."""
    ctx.prec = 300
    h = arb(2) ** -80
    top = _max_order(act) + 2
    for z in rng.uniform(-12, 12, 25):
        z = arb(float(z))
        for k in range(top):
            assert abs(activations._arb_act(act, k, z) - _arb_sigma(act, k, z)) < 1e-60
        for k in range(top):  # central differences, error O(h²)
            fd = (activations._arb_act(act, k, z + h) - activations._arb_act(act, k, z - h)) / (2 * h)
            assert abs(activations._arb_act(act, k + 1, z) - fd) < 1e-40
    # sanity of the tail argument: σ^{(k)}, k = 1..4, keeps one certain sign on 40 ≤ |z| ≤ 150
    ctx.prec = 800
    for k in range(1, top + 1):
        for side in (-1, 1):
            vals = [activations._arb_act(act, k, arb(side * float(z))) for z in np.geomspace(40, 150, 60)]
            assert all(v > 0 for v in vals) or all(v < 0 for v in vals), (act, k, side)


def test_critical_table_matches_known_values():
    tanh = activations._critical_table("tanh")
    assert tanh[0] == ()  # tanh is monotone
    z2 = np.arctanh(1 / np.sqrt(3))  # tanh'' extrema at t = ±1/√3, values ∓4/(3√3)
    assert any(c[0] <= -z2 + 1e-9 and c[1] >= -z2 - 1e-9 and c[2] <= 4 / (3 * np.sqrt(3)) <= c[3] + 1e-15 for c in tanh[2])
    silu = activations._critical_table("silu")
    (c,) = silu[0]  # the SiLU minimum z* ≈ −1.27846, value z* + 1
    assert c[0] <= -1.2784645427610738 <= c[1] and abs(c[2] + 0.2784645427610738) < 1e-14
    assert len(silu[1]) == 2 and len(silu[2]) == 3 and len(silu[3]) == 4


def test_relu_range_is_clarke():
    lo = np.array([-2.0, -1.0, 0.0, 0.5, 0.0])
    hi = np.array([-1.0, 1.0, 0.0, 2.0, 3.0])
    v, d = activation_range("relu", (lo, hi), 1)
    np.testing.assert_array_equal(v.lo, [0, 0, 0, 0.5, 0])
    np.testing.assert_array_equal(v.hi, [0, 1, 0, 2, 3])
    np.testing.assert_array_equal(d.lo, [0, 0, 0, 1, 0])
    np.testing.assert_array_equal(d.hi, [0, 1, 1, 1, 1])


# ---------------------------------------------------------------------------
# Taylor-mode propagation through random MLPs
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("act", ACTS)
def test_random_networks_enclose_autograd_samples(act):
    bad = property_violations(act, n_nets=100, seed={"relu": 1, "tanh": 2, "silu": 3}[act])
    assert not bad, bad[:5]


def test_midpoint_derivative_bug_is_caught(monkeypatch):
    """σ^{(j)} evaluated at the midpoint only (not over the interval) must be detected."""
    orig = activations.act_range

    def at_midpoint(act, lo, hi, M, pattern=None):
        mid = 0.5 * lo + 0.5 * hi
        return orig(act, mid, mid, M, pattern)

    monkeypatch.setattr(activations, "act_range", at_midpoint)
    monkeypatch.setattr(mlp, "act_range", at_midpoint)
    for act in ACTS:
        assert property_violations(act, n_nets=10, seed=11), act


def _arb_taylor(layers, act, zjets):
    """Exact (200-bit ball) Taylor propagation at a point: list over orders of lists of arb."""
    M = len(zjets) - 1
    z = [[arb(float(v)) for v in zm] for zm in zjets]
    for li, (W, b) in enumerate(layers):
        y = []
        for m in range(M + 1):
            row = []
            for i in range(W.shape[0]):
                acc = arb(float(b[i])) if m == 0 else arb(0)
                for k in range(W.shape[1]):
                    acc += arb(float(W[i, k])) * z[m][k]
                row.append(acc)
            y.append(row)
        if li == len(layers) - 1:
            return y
        z = [[None] * len(y[0]) for _ in range(M + 1)]
        for i in range(len(y[0])):
            y0, y1 = y[0][i], y[1][i] if M >= 1 else None
            if act == "relu":
                if y0 > 0:
                    d = [y0, arb(1)]
                elif y0 < 0:
                    d = [arb(0), arb(0)]
                else:
                    raise AssertionError("point on a ReLU kink")
            else:
                d = [_arb_sigma(act, j, y0) for j in range(M + 1)]
            z[0][i] = d[0]
            if M >= 1:
                z[1][i] = d[1] * y1
            if M >= 2:
                z[2][i] = d[2] * y1 * y1 + d[1] * y[2][i]
            if M >= 3:
                z[3][i] = d[3] * y1**3 + 3 * d[2] * y1 * y[2][i] + d[1] * y[3][i]
            if M >= 4:
                y2, y3 = y[2][i], y[3][i]
                z[4][i] = d[4] * y1**4 + 6 * d[3] * y1 * y1 * y2 + d[2] * (3 * y2 * y2 + 4 * y1 * y3) + d[1] * y[4][i]
    raise AssertionError("unreachable")


@pytest.mark.parametrize("act", ACTS)
def test_point_enclosures_contain_exact_values(act):
    """At points (lo == hi) the enclosure contains the exact real value (arb ball, 200 bits).

    The first pre-activation is made to cancel, so its float value is wrong by many ulp:
    without the a-priori rounding terms the point enclosure would miss the exact value.
    (Tightness of point enclosures on ordinary inputs is checked in the property test.)
    """
    ctx.prec = 200
    rng = np.random.default_rng({"relu": 21, "tanh": 22, "silu": 23}[act])
    order = _max_order(act)
    for _ in range(30):
        mlp = random_mlp(rng, act, n_in=int(rng.integers(2, 6)))
        layers = [(lin.weight.detach().numpy().copy(), lin.bias.detach().numpy().copy()) for lin in mlp.linears]
        zjets = [rng.standard_normal(layers[0][0].shape[1]) * 10.0 ** rng.integers(0, 4) for _ in range(order + 1)]
        # make the first pre-activation cancel: exact value tiny, float rounding large in ulps
        W0 = layers[0][0]
        W0[0, -1] = -(W0[0, :-1] @ zjets[0][:-1]) / zjets[0][-1]
        layers[0][1][0] = 0.0
        jet = mlp_taylor(layers, [Enclosure.point(z[None, :]) for z in zjets], order, activation=act)
        ref = _arb_taylor(layers, act, zjets)
        for m in range(order + 1):
            for i, v in enumerate(ref[m]):
                lo, hi = jet[m].lo[0, i], jet[m].hi[0, i]
                assert (v - arb(float(lo))) >= 0 and (arb(float(hi)) - v) >= 0, (act, m, i)


@pytest.mark.parametrize("act", ACTS)
def test_width_converges_linearly(act):
    rng = np.random.default_rng(5)
    order = _max_order(act)
    sc = 0.3137
    hs = 2.0 ** -np.arange(4, 13)
    while True:  # a network whose output is not locally constant (ReLU: some unit active)
        mlp = random_mlp(rng, act, n_in=3)
        P = rng.standard_normal((4, 3))
        widths = []
        for h in hs:
            jet = mlp_taylor(mlp, poly_jet_enclosures(P, np.array([sc - h]), np.array([sc + h]))[: order + 1], order)
            widths.append([float(np.max(jet[m].width())) for m in range(order + 1)])
        widths = np.array(widths)
        if np.all(widths[-1] > 1e-9):
            break
    for m in range(order + 1):
        slope = np.log2(widths[-7, m] / widths[-1, m]) / 6.0
        assert slope >= 0.9, (act, m, widths[:, m])
        assert np.all(np.diff(widths[:, m]) < 0)


@pytest.mark.parametrize("call", ["mlp", "activation", "trunk", "points"])
def test_relu_second_order_raises(call):
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="almost everywhere"):
        if call == "mlp":
            mlp = random_mlp(rng, "relu", n_in=2)
            z = Enclosure.point(np.zeros((1, 2)))
            mlp_taylor(mlp, [z, z, z], 2)
        elif call == "activation":
            activation_range("relu", (np.zeros(1), np.ones(1)), 2)
        else:
            model = _small_model("relu", False, 0, rng)
            if call == "trunk":
                trunk_taylor(model, np.zeros(1), np.ones(1), 2)
            else:
                kernel_derivatives_points(model, [np.zeros((1, 4))] * 3, np.zeros(1), np.zeros(1))


# ---------------------------------------------------------------------------
# The DeepONet: trunk, branch, kernel derivatives
# ---------------------------------------------------------------------------

GRID = (0.1, 0.35, 0.6, 1.0)


def _small_model(act, reversed_, nu_index, rng):
    cfg = ModelConfig(
        branch=(len(GRID) + 1, 6, 5, 4),
        trunk=(1, 6, 4),
        activation=act,
        grid=GRID,
        nu_index=nu_index,
        output_reversed=reversed_,
    )
    model = OperatorModel(cfg)
    with torch.no_grad():
        for p in model.net.parameters():
            p.copy_(torch.from_numpy(np.asarray(rng.standard_normal(tuple(p.shape)) * 1.2)).float())
    model.refresh()
    return model


def _beta_enclosures(C, nu_lo, nu_hi):
    """β(s_j, ν) = Σ_k C[k, j] ν^k and its ν-derivatives, enclosed over ν-cells."""
    return poly_jet_enclosures(C, nu_lo, nu_hi)


def _torch_kernel(model, C, xs, nus, A, B):
    """∂_x^a ∂_ν^b k̂ at paired samples (x_i, ν_i) by nested autograd through the float64 net."""
    net = model.net64()
    cfg = model.config
    x = torch.tensor(xs, dtype=torch.float64, requires_grad=True)
    nu = torch.tensor(nus, dtype=torch.float64, requires_grad=True)
    Ct = torch.from_numpy(C)
    n = nu[:, None]
    beta = Ct[0] + n * Ct[1] + n**2 * Ct[2] + n**3 * Ct[3]
    idx = cfg.nu_index
    u = torch.cat([beta[:, :idx], n, beta[:, idx:]], 1)
    t = (cfg.grid[0] + cfg.grid[-1]) - x if cfg.output_reversed else x
    k = (net.branch(u) * net.trunk_features(t[:, None])).sum(1) + net.b
    D = {(0, 0): k}

    def d(f, wrt):
        (g,) = torch.autograd.grad(f.sum(), wrt, create_graph=True, allow_unused=True)
        return torch.zeros_like(wrt) if g is None else g

    for b in range(B + 1):
        if b:
            D[(0, b)] = d(D[(0, b - 1)], nu)
        for a in range(1, A + 1):
            D[(a, b)] = d(D[(a - 1, b)], x)
    return {key: v.detach().numpy() for key, v in D.items()}


@pytest.mark.parametrize("act", ACTS)
@pytest.mark.parametrize("reversed_", [False, True])
def test_kernel_enclosures_contain_autograd(act, reversed_):
    rng = np.random.default_rng(41 + ACTS.index(act) + 3 * reversed_)
    order = _max_order(act)
    for trial in range(3):
        model = _small_model(act, reversed_, int(rng.integers(0, len(GRID) + 1)), rng)
        C = rng.standard_normal((4, len(GRID)))
        nu_lo = np.array([-1.5, -0.3, 0.2, 0.7])
        nu_hi = nu_lo + np.array([0.0, 0.01, 0.2, 0.8])
        x_lo = np.array([0.0, 0.2, 0.5, 0.55, 0.9])
        x_hi = x_lo + np.array([0.0, 0.05, 0.0, 0.3, 0.1])
        idx = model.config.nu_index
        u = branch_input_derivs(_beta_enclosures(C, nu_lo, nu_hi)[: order + 1], nu_lo, nu_hi, idx)
        bj = branch_taylor(model, u, order)
        tj = trunk_taylor(model, x_lo, x_hi, order, affine=False)
        assert bj.bias == float(model.net.b.detach())
        K = kernel_enclosures(bj, tj)
        assert set(K) == {(a, b) for a in range(order + 1) for b in range(order + 1)}
        # affine mode: centre values plus one more ν-derivative over the cells
        nc, _ = mlp.cell_center(nu_lo, nu_hi)
        cells = _beta_enclosures(C, nu_lo, nu_hi) + [Enclosure.zeros((nu_lo.size, len(GRID)))]
        ba = branch_taylor(
            model,
            branch_input_derivs(cells[: order + 2], nu_lo, nu_hi, idx),
            order,
            u_center=branch_input_derivs(_beta_enclosures(C, nc, nc)[: order + 1], nc, nc, idx),
            nu_lo=nu_lo,
            nu_hi=nu_hi,
        )
        ta = trunk_taylor(model, x_lo, x_hi, order)
        assert ba.affine is not None and ta.affine is not None
        Ka = kernel_enclosures(ba, ta)
        n_s = 5
        xs_cells = [np.linspace(a, b, n_s) for a, b in zip(x_lo, x_hi)]
        nus_cells = [np.linspace(a, b, n_s) for a, b in zip(nu_lo, nu_hi)]
        X, N, IX, IN = [], [], [], []
        for i, ns in enumerate(nus_cells):
            for j, xs in enumerate(xs_cells):
                gx, gn = np.meshgrid(xs, ns)
                X.append(gx.ravel())
                N.append(gn.ravel())
                IX.append(np.full(gx.size, j))
                IN.append(np.full(gx.size, i))
        X, N, IX, IN = map(np.concatenate, (X, N, IX, IN))
        ref = _torch_kernel(model, C, X, N, order, order)
        for mode, KK in (("interval", K), ("affine", Ka)):
            for key, e in KK.items():
                lo, hi = e.lo[IN, IX], e.hi[IN, IX]
                tol = 1e-10 * (1.0 + np.maximum(np.abs(lo), np.abs(hi)))
                v = ref[key]
                assert np.all((v >= lo - tol) & (v <= hi + tol)), (mode, act, reversed_, key)
                # the (point ν, point x) cells are tight
                for j in (0, 2):
                    assert e.width()[0, j] <= 1e-10 * (1.0 + e.mag()[0, j]), (mode, key)
        for key in K:  # the affine enclosure is intersected with the interval one
            assert np.all(Ka[key].width() <= K[key].width() * 1.05 + 1e-300)
        # kernel_derivative with plain sequences and explicit bias agrees
        k00 = kernel_derivative(list(bj.derivs), list(tj.derivs), 0, 0, bias=bj.bias)
        np.testing.assert_array_equal(k00.lo, K[(0, 0)].lo)


@pytest.mark.parametrize("act", ACTS)
@pytest.mark.parametrize("reversed_", [False, True])
def test_points_path_matches_autograd(act, reversed_):
    rng = np.random.default_rng(31 + ACTS.index(act) + 3 * reversed_)
    order = min(_max_order(act), 3)  # the (non-rigorous) float path goes to order 3
    model = _small_model(act, reversed_, int(rng.integers(0, len(GRID) + 1)), rng)
    C = rng.standard_normal((4, len(GRID)))
    nus = np.array([-1.2, 0.1, 0.9])
    xs = np.array([0.0, 0.37, 0.8, 1.0])
    nn = nus[:, None]
    beta = [C[0] + nn * C[1] + nn**2 * C[2] + nn**3 * C[3], C[1] + 2 * nn * C[2] + 3 * nn**2 * C[3], 2 * C[2] + 6 * nn * C[3], np.broadcast_to(6 * C[3], (3, len(GRID)))]
    out = kernel_derivatives_points(model, beta[: order + 1], nus, xs)
    gx, gn = np.meshgrid(xs, nus)
    ref = _torch_kernel(model, C, gx.ravel(), gn.ravel(), order, order)
    assert set(out) == set(ref)
    for key in ref:
        r = ref[key].reshape(gx.shape)
        np.testing.assert_allclose(out[key], r, rtol=1e-9, atol=1e-9 * (1 + np.max(np.abs(r))), err_msg=str(key))
    project_derivs = getattr(model_module, "derivatives_from_samples", None)  # not part of the stable API
    if project_derivs is None:
        return
    d = project_derivs(model, beta[0], beta[1], nus, xs)
    for name, key in (("k", (0, 0)), ("k_nu", (0, 1)), ("k_x", (1, 0)), ("k_xnu", (1, 1))):
        np.testing.assert_allclose(out[key], d[name], rtol=1e-9, atol=1e-9 * (1 + np.max(np.abs(d[name]))))


def test_trunk_width_converges_linearly():
    rng = np.random.default_rng(8)
    model = _small_model("tanh", True, 2, rng)
    xc = 0.4321
    ws = []
    for h in 2.0 ** -np.arange(5, 12):
        tj = trunk_taylor(model, np.array([xc - h]), np.array([xc + h]), 3)
        ws.append([float(np.max(tj[a].width())) for a in range(4)])
    ws = np.array(ws)
    slopes = np.log2(ws[0] / ws[-1]) / 6.0
    assert np.all(slopes >= 0.9), slopes


def _rand_affine(rng, shape, scale=1.0):
    c = rng.standard_normal(shape) * scale
    s = rng.standard_normal(shape) * scale * rng.choice([0.0, 0.1, 3.0], size=shape)
    e = np.abs(rng.standard_normal(shape)) * rng.choice([0.0, 1e-3, 0.3], size=shape)
    return c, s, e


def _sample_affine(rng, A, delta, n):
    """n members c + s δ + ε (δ given per sample, ε ∈ [−e, e], extremes included)."""
    c, s, e = A
    eps = e * rng.choice([-1.0, 1.0, 0.0, 0.5], size=(n,) + c.shape)
    return c + s * delta + eps


def _sigma_torch(act, j, y):
    yt = torch.tensor(y, dtype=torch.float64, requires_grad=True)
    f = {"relu": torch.relu, "tanh": torch.tanh, "silu": torch.nn.functional.silu}[act](yt)
    for _ in range(j):
        (f,) = torch.autograd.grad(f.sum(), yt, create_graph=True)
    return f.detach().numpy()


def test_affine_primitives_enclose_samples(rng):
    """Each affine operation's range contains the exact operation on members of its inputs."""
    n_s = 64
    for trial in range(30):
        shape = (3, 4)
        r = np.abs(rng.standard_normal((3, 1))) * rng.choice([0.0, 0.01, 1.0])
        A, B = _rand_affine(rng, shape), _rand_affine(rng, shape)
        delta = np.concatenate([np.full((2,) + r.shape, 1.0) * np.array([-1.0, 1.0])[:, None, None], rng.uniform(-1, 1, (n_s - 2, 3, 1))]) * r
        a, b = _sample_affine(rng, A, delta, n_s), _sample_affine(rng, B, delta, n_s)
        checks = {
            "add": (mlp._a_add(A, B, r), a + b),
            "scale": (mlp._a_scale(-3.0, A, r), -3.0 * a),
            "mul": (mlp._a_mul(A, B, r), a * b),
        }
        for act in ACTS:
            M = 1 if act == "relu" else 3
            for j, D in enumerate(mlp._a_act_derivs(act, A, r, M)):
                checks[f"{act}{j}"] = (D, _sigma_torch(act, j, a) if not (act == "relu" and j == 1) else (a > 0).astype(float))
        lay = mlp.Layer(rng.standard_normal((5, 4)), rng.standard_normal(5))
        C, S, E = mlp._a_linear(*A, lay, r)
        checks["linear"] = ((C, S, E), a @ lay.Wt)
        for name, (F, vals) in checks.items():
            lo, hi = mlp.a_range(F, r)
            tol = 1e-12 * (1 + np.abs(vals))
            assert np.all((vals >= lo - tol) & (vals <= hi + tol)), (trial, name)
    # kernel product of two affine families
    for trial in range(10):
        G, P = _rand_affine(rng, (3, 6)), _rand_affine(rng, (4, 6))
        rn = np.abs(rng.standard_normal((3, 1)))
        rx = np.abs(rng.standard_normal((4, 1)))
        lo, hi = mlp.a_kernel(G, rn, P, rx)
        for _ in range(50):
            g = _sample_affine(rng, G, rng.choice([-1.0, 1.0, 0.3], size=(1, 3, 1)) * rn, 1)[0]
            p = _sample_affine(rng, P, rng.choice([-1.0, 1.0, -0.2], size=(1, 4, 1)) * rx, 1)[0]
            k = g @ p.T
            assert np.all((k >= lo - 1e-12) & (k <= hi + 1e-12)), trial


def _affine_setup(act, G, widths, seed):
    grid = tuple(np.linspace(0.05, 1.0, G).tolist())
    cfg = ModelConfig(branch=(G + 1, *widths, 32), trunk=(1, widths[0], 32), activation=act, grid=grid, nu_index=G - 1)
    torch.manual_seed(seed)
    model = OperatorModel(cfg)
    rng = np.random.default_rng(seed)
    C = rng.standard_normal((4, G)) * 0.7
    return model, C


def _branch_jets(model, C, nu_lo, nu_hi, order):
    idx = model.config.nu_index
    G = len(model.config.grid)
    nc, _ = mlp.cell_center(nu_lo, nu_hi)
    cells = poly_jet_enclosures(C, nu_lo, nu_hi) + [Enclosure.zeros((nu_lo.size, G))]
    plain = branch_taylor(model, branch_input_derivs(cells[: order + 1], nu_lo, nu_hi, idx), order)
    aff = branch_taylor(
        model,
        branch_input_derivs(cells[: order + 2], nu_lo, nu_hi, idx),
        order,
        u_center=branch_input_derivs(poly_jet_enclosures(C, nc, nc)[: order + 1], nc, nc, idx),
        nu_lo=nu_lo,
        nu_hi=nu_hi,
    )
    return plain, aff


@pytest.mark.parametrize("act", ["relu", "tanh"])
def test_affine_mode_beats_wrapping_on_wide_networks(act):
    """Plain intervals over-estimate by |W|-norm growth per layer; affine forms do not."""
    model, C = _affine_setup(act, 40, (128, 128), 3)
    e = np.linspace(-1.0, 1.0, 33)
    plain, aff = _branch_jets(model, C, e[:-1], e[1:], 1)
    xe = np.linspace(0.0, 1.0, 33)
    tp = trunk_taylor(model, xe[:-1], xe[1:], 1, affine=False)
    ta = trunk_taylor(model, xe[:-1], xe[1:], 1)
    for key in ((0, 0), (0, 1), (1, 0), (1, 1)):
        wp = np.median(kernel_derivative(plain, tp, *key).width())
        wa = np.median(kernel_derivative(aff, ta, *key).width())
        assert wa < 0.2 * wp, (act, key, wa, wp)


@pytest.mark.parametrize("act", ["relu", "tanh", "silu"])
def test_affine_width_tends_to_the_true_variation(act):
    """On a cell of radii (r_ν, r_x) the width → 2 r_ν |∂_ν k̂| + 2 r_x |∂_x k̂|: ratio → 1."""
    model, C = _affine_setup(act, 12, (48, 48), 4)
    nu_c, x_c = 0.2137, 0.4313
    ratios = []
    for k in range(6, 15, 2):
        h = 2.0**-k
        _, aff = _branch_jets(model, C, np.array([nu_c - h]), np.array([nu_c + h]), 1)
        tj = trunk_taylor(model, np.array([x_c - h]), np.array([x_c + h]), 1)
        w = float(kernel_derivative(aff, tj, 0, 0).width()[0, 0])
        beta = [C[0] + nu_c * C[1] + nu_c**2 * C[2] + nu_c**3 * C[3], C[1] + 2 * nu_c * C[2] + 3 * nu_c**2 * C[3]]
        d = kernel_derivatives_points(model, [b[None, :] for b in beta], np.array([nu_c]), np.array([x_c]), 1)
        ratios.append(w / (2 * h * (abs(d[(0, 1)][0, 0]) + abs(d[(1, 0)][0, 0]))))
    ex = np.array(ratios) - 1.0
    assert ratios[-1] < 1.1 and ex[-1] >= -1e-6, ratios
    assert np.all(ex[1:] < 0.5 * ex[:-1]), ratios  # the excess is O(h) (h shrinks 4× per step)


def test_input_validation():
    rng = np.random.default_rng(0)
    model = _small_model("tanh", False, 0, rng)
    with pytest.raises(ValueError):
        trunk_taylor(model, np.array([0.5]), np.array([0.4]), 1)
    with pytest.raises(ValueError):
        trunk_taylor(model, np.array([0.5]), np.array([0.6]), 5)
    with pytest.raises(ValueError):
        branch_taylor(model, [Enclosure.point(np.zeros((2, 3)))], 0)
    with pytest.raises(ValueError):
        kernel_derivative(branch_taylor(model, [Enclosure.point(np.zeros((2, 5)))], 0), trunk_taylor(model, np.zeros(1), np.zeros(1), 1), 1, 1)


@pytest.mark.slow
def test_timing_table(capsys):
    rows = float_path._timing_table(256)
    with capsys.disabled():
        print()
        for label, sec, w in rows:
            print(f"  {label:<72s} {sec * 1e3:9.1f} ms  {'' if w != w else f'median width (0,0) {w:.3g}'}")
    assert sum(sec for _, sec, _ in rows) < 60.0
