"""Anchored kernel models (workbench.certify.enclose.kernel.use_anchors): the Taylor shift of a
lattice model is a rigorous enclosure.

Independent reference: the closed-form kernel of the exponential family, k = −a e^{(λ+a)x}
(a, λ affine in ν), differentiated by sympy and evaluated in mpmath at 40 digits, with no
slack.  A coarse lattice (spacing 1/8) makes the shift's Taylor remainder the largest part of
the radius (``tail_tol=inf``: shift every ν however far), so a dropped or under-scaled remainder
is seen; the default lattice (with its tolerance) must stay thin.
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.certify.enclose import kernel as ke
from workbench.certify.enclose import kernel_beta as kb

from .test_kernel_enclosure import EXP, EXP2, _cells_contain_exp_kernel, _exact_inside, _exp_kernel_expr


def _nus(rng, B, spacing):
    """ν values at the lattice, at ±spacing/2 from it (the largest shift), and at random."""
    lat = np.arange(-B, B + spacing, spacing)
    lat = lat[np.abs(lat) <= B]
    half = np.array([ke.anchor_of(v, spacing) + 0.5 * spacing * sgn
                     for v, sgn in zip(rng.uniform(-B, B, 3), (1, -1, 1))])
    # a tie at exactly ±spacing/2 may round to either neighbour: both are within spacing/2
    return np.concatenate([lat[:2], half[np.abs(half) <= B], rng.uniform(-B, B, 5)])


@pytest.mark.parametrize("params", [EXP, EXP2])
@pytest.mark.parametrize("spacing", [ke.DEFAULT_ANCHOR_SPACING, 0.125])
def test_anchored_points_contain_closed_form(params, spacing, rng):
    B = 0.2
    pb = kb.exponential_polynomial_beta(*params, B)
    ke.use_anchors(pb, spacing, tail_tol=ke.ANCHOR_TAIL_TOL if spacing == ke.DEFAULT_ANCHOR_SPACING else np.inf)
    xs = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 20)])
    nus = _nus(rng, B, spacing)
    out = ke.kernel_points(pb, xs, nus, orders=ke.CELL_ORDERS)
    assert any(m.diag.get("shift", 0.0) != 0.0 for ms in pb._models.values() for m in ms)
    for (a, b), (lo, hi) in out.items():
        bad = _exact_inside(_exp_kernel_expr(*params, a, b), xs, nus, lo, hi)
        assert not bad, (spacing, a, b, bad[:3])
        if spacing == ke.DEFAULT_ANCHOR_SPACING and (a, b) in ke.POINT_ORDERS:
            # the default lattice costs no accuracy a certificate sees at its points (ν-orders ≤ 2)
            assert np.max(hi - lo) <= 1e-9, (a, b, np.max(hi - lo))


@pytest.mark.parametrize("params", [EXP, EXP2])
def test_anchored_cells_contain_closed_form(params, rng):
    B = 0.2
    pb = kb.exponential_polynomial_beta(*params, B)
    ke.use_anchors(pb, 0.125, tail_tol=np.inf)  # every ν shifted, from anchors up to 1/16 away
    x_edges = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 4)]))
    nu_edges = np.sort(np.concatenate([[-B, B], rng.uniform(-B, B, 3)]))
    out = ke.kernel_cells(pb, x_edges, nu_edges)
    _cells_contain_exp_kernel(out, params, x_edges, nu_edges, rng, 30)


def test_anchored_models_next_to_direct_ones(rng):
    """On the paper's plant the anchored enclosures overlap the direct ones and are at most
    1e-10 wider; cell enclosures at most 0.5 % wider."""
    paper_pb = kb.chebyshev_polynomial_beta(3.0, 5.0, 0.1)
    pa = kb.chebyshev_polynomial_beta(3.0, 5.0, 0.1)
    ke.use_anchors(pa)
    xs = rng.uniform(0, 1, 17)
    nus = rng.uniform(-0.1, 0.1, 4)
    d, a = ke.kernel_points(paper_pb, xs, nus), ke.kernel_points(pa, xs, nus)
    for o in d:
        assert np.all(np.maximum(d[o][0], a[o][0]) <= np.minimum(d[o][1], a[o][1])), o
        assert np.max((a[o][1] - a[o][0]) - (d[o][1] - d[o][0])) <= 1e-10, o
    xe, ne = np.linspace(0, 1, 9), np.linspace(0.02, 0.03, 6)
    dc, ac = ke.kernel_cells(paper_pb, xe, ne), ke.kernel_cells(pa, xe, ne)
    for o in dc:
        wd, wa = dc[o][1] - dc[o][0], ac[o][1] - ac[o][0]
        assert np.all(wa <= 1.005 * wd + 1e-10), o


def test_anchored_enclosures_do_not_depend_on_call_order(rng):
    """Every ν's model is the same whatever was asked before (a Dask worker, or a --check
    replay, gets the client's floats): points and cells in two orders, bit for bit."""
    B = 0.1
    nus = rng.uniform(-B, B, 6)
    xs = rng.uniform(0, 1, 9)
    xe, ne = np.linspace(0, 1, 5), np.sort(rng.uniform(-B, B, 4))
    pbs = [kb.exponential_polynomial_beta(*EXP, B) for _ in range(2)]
    for pb in pbs:
        ke.use_anchors(pb)
    p1 = ke.kernel_points(pbs[0], xs, nus)
    c1 = ke.kernel_cells(pbs[0], xe, ne)
    ke.kernel_points(pbs[1], xs, [0.0123])  # another ν first,
    c2 = ke.kernel_cells(pbs[1], xe, ne)  # then cells, then the ν in another order
    perm = np.array([1, 0, 3, 2, 5, 4])
    p2 = {o: (lo[perm], hi[perm]) for o, (lo, hi) in ke.kernel_points(pbs[1], xs, nus[perm]).items()}
    for o in p1:
        np.testing.assert_array_equal(p1[o][0], p2[o][0])
        np.testing.assert_array_equal(p1[o][1], p2[o][1])
    for o in c1:
        np.testing.assert_array_equal(c1[o][0], c2[o][0])
        np.testing.assert_array_equal(c1[o][1], c2[o][1])
    for pb in pbs:  # the shift was taken (not only lattice or own models)
        assert sum(m.diag.get("shift", 0.0) != 0.0 for ms in pb._models.values() for m in ms) >= 8
    common = set(pbs[0]._models) & set(pbs[1]._models)
    assert len(common) >= 8
    for nu in common:  # the very same model at every ν both objects hold
        (m1,), (m2,) = pbs[0]._models[nu], pbs[1]._models[nu]
        assert m1.diag == m2.diag, nu
        for f in ("conv", "sup", "lip", "ker"):
            np.testing.assert_array_equal(getattr(m1, f), getattr(m2, f))


@pytest.mark.parametrize("nu", [1 / 16, -1 / 16, 3 / 16])
def test_anchor_shift_remainder_dominates(nu):
    """β = B + c1 ν (k = −m e^{mx}, m = B + c1 ν), lattice 1/8, ν at the largest shift |s| = 1/16:
    the degree-11 Taylor polynomial of k in ν misses k(1, ν) by c_12(ξ) s^12 (~1e-10), and the
    a-priori bound R of |c_12| is within ~20× of the true one, so C(12, m)|s|^{12−m} R is the
    radius; one power of |s| short (16× smaller) misses the exact value."""
    from flint import arb, ctx

    from workbench.certify.arith.arb_float import exact_arb

    B, c1 = 0.01, 10.0
    pb = kb.polynomial_beta([(B, c1)], 0.5)
    ke.use_anchors(pb, 0.125, tail_tol=np.inf)
    out = ke.kernel_points(pb, [1.0], [nu], orders=[(0, 0), (1, 0), (0, 1)])
    (model,) = pb._models[float(nu)]
    assert abs(model.diag["shift"]) == 1 / 16
    old = ctx.prec
    ctx.prec = 200
    try:
        m = arb(B) + c1 * exact_arb(nu)
        exact = {(0, 0): -m * m.exp(), (1, 0): -m * m * m.exp(), (0, 1): -c1 * (1 + m) * m.exp()}
        for o, (lo, hi) in out.items():
            assert exact_arb(lo[0, 0]) < exact[o] < exact_arb(hi[0, 0]), (o, lo, hi)
            # the radius is the remainder: 16-19× the Taylor polynomial's true error here (so one
            # power of |s| = 1/16 less misses it, at (1, 0) for ν = 1/16), not a blow-up
            miss = abs(float(exact[o]) - 0.5 * (lo[0, 0] + hi[0, 0]))
            assert 0.5 * (hi[0, 0] - lo[0, 0]) <= 20 * miss, o
    finally:
        ctx.prec = old


def test_use_anchors_refuses_bad_settings():
    pb = kb.exponential_polynomial_beta(*EXP, 0.1)
    for bad in (0.0, -0.25, 0.1, 0.25, float("nan")):
        with pytest.raises(ValueError, match="power of two"):
            ke.use_anchors(pb, bad)
    with pytest.raises(ValueError, match="tail_tol"):
        ke.use_anchors(pb, 0.125, tail_tol=0.0)
    ke.kernel_points(pb, [0.5], [0.01])
    with pytest.raises(ValueError, match="already holds models"):
        ke.use_anchors(pb)


@pytest.mark.parametrize("params", [EXP, EXP2])
def test_small_anchored_cells_contain_closed_form(params, rng):
    """Leaf-sized ν-cells (half-width ≤ 2^-11) take their anchor's cell remainder, over the
    anchor's ball widened by 2^-11: still an enclosure of the closed form on every cell."""
    B = 0.1
    pb = kb.exponential_polynomial_beta(*params, B)
    ke.use_anchors(pb)
    x_edges = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 3)]))
    lo_nu = ke.anchor_of(0.0371, ke.DEFAULT_ANCHOR_SPACING) + 0.49 * ke.DEFAULT_ANCHOR_SPACING
    nu_edges = lo_nu + np.arange(6) * 2.0**-11  # cells up to and across the half-way point between anchors
    out = ke.kernel_cells(pb, x_edges, nu_edges)
    H = 0.5 * ke.DEFAULT_ANCHOR_SPACING + ke.ANCHORED_CELL_H
    assert any(k[1] == H and k[2] == ke.ANCHORED_L for k in pb._remainders)
    _cells_contain_exp_kernel(out, params, x_edges, nu_edges, rng, 25)


def test_certify_refuses_a_bad_anchor_spacing_by_name():
    from workbench.certify import Recipe, certify
    from workbench.errors import InputError

    from .test_certify import B_NU, PLANT, _net

    with pytest.raises(InputError, match="kernel_anchor_spacing.*power of two"):
        certify(_net("tanh", 3, width=4), PLANT, B_NU, cs=[1.0],
                recipe=Recipe.for_model(_net("tanh", 3, width=4), PLANT, kernel_anchor_spacing=0.1))


@pytest.mark.parametrize("params", [EXP, EXP2])
@pytest.mark.parametrize("anchored", [False, True])
def test_x_order_four_contains_closed_form(params, anchored, rng):
    """The orders a ≤ 4, b ≤ 4, a + b ≤ 5 (the third-order Taylor form's cells) contain the closed
    form, with a model per ν and with anchors of x-order 4 on a coarse lattice (every ν shifted)."""
    B = 0.2
    pb = kb.exponential_polynomial_beta(*params, B)
    if anchored:
        ke.use_anchors(pb, 0.125, tail_tol=np.inf, x_order=4)
    new = [o for o in ke.ALL_ORDERS if o not in ke.CELL_ORDERS]
    assert (4, 1) in new and (1, 4) in new
    xs = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 12)])
    nus = _nus(rng, B, 0.125)
    out = ke.kernel_points(pb, xs, nus, orders=new)
    for (a, b), (lo, hi) in out.items():
        bad = _exact_inside(_exp_kernel_expr(*params, a, b), xs, nus, lo, hi)
        assert not bad, (anchored, a, b, bad[:3])
    x_edges = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 3)]))
    nu_edges = np.sort(np.concatenate([[-B, B], rng.uniform(-B, B, 2)]))
    cells = ke.kernel_cells(pb, x_edges, nu_edges, orders=ke.ALL_ORDERS)
    _cells_contain_exp_kernel(cells, params, x_edges, nu_edges, rng, 20)
    if anchored:
        assert all(m.a_poly == 7 and m.a_ker == 4 for ms in pb._models.values() for m in ms)


def test_x_order_settings_are_refused():
    pb = kb.exponential_polynomial_beta(*EXP, 0.1)
    with pytest.raises(ValueError, match="x_order"):
        ke.use_anchors(pb, x_order=5)
    pb.max_x_order = 3  # as a general β's (η bounded for a ≤ 3 only)
    with pytest.raises(ValueError, match="enclosed to order 3"):
        ke.kernel_cells(pb, np.array([0.0, 1.0]), np.array([-0.1, 0.1]), orders=((4, 0),))
    with pytest.raises(ValueError, match="enclosed to order 3"):
        ke.kernel_points(pb, np.array([0.5]), np.array([0.0]), orders=((4, 1),))


def test_equal_anchored_providers_share_their_anchor_models_and_give_the_same_enclosures():
    """kernel_provider shares the anchor models and remainders of an equal provider built earlier
    in the process (a --check replay, a family's boxes): the second provider's enclosures are the
    bit-for-bit enclosures of a provider built alone, whatever the first one was asked before,
    and a provider of another plant, B_ν or lattice shares nothing."""
    from workbench import plants
    from workbench.certify.enclose import kernel_provider as pv

    pv.clear_shared_kernel_models()
    plant, B = plants.exponential(), 0.02  # a few anchors only
    xe, ne = np.linspace(0, 1, 5), np.linspace(-B, B, 7)
    orders = [(0, 0), (0, 1), (1, 0), (1, 1)]
    alone = pv.kernel_provider(plant, B, anchor_spacing=ke.DEFAULT_ANCHOR_SPACING)
    ref_cells = alone.cells(xe, ne, orders)
    ref_points = alone.points(np.array([0.0, 0.3, 1.0]), np.array([-0.013, 0.002]), orders)
    pv.clear_shared_kernel_models()
    first = pv.kernel_provider(plant, B, anchor_spacing=ke.DEFAULT_ANCHOR_SPACING)
    first.points(np.array([0.5]), np.linspace(-B, B, 13), orders)  # other ν first: other models cached
    second = pv.kernel_provider(plant, B, anchor_spacing=ke.DEFAULT_ANCHOR_SPACING)
    assert second.pb._anchor_models is first.pb._anchor_models and second.pb._remainders is first.pb._remainders
    assert second.pb is not first.pb and not second.pb._models  # the per-ν models are not shared
    got_cells = second.cells(xe, ne, orders)
    got_points = second.points(np.array([0.0, 0.3, 1.0]), np.array([-0.013, 0.002]), orders)
    for o in orders:
        for ref, got in ((ref_cells, got_cells), (ref_points, got_points)):
            assert np.array_equal(ref[o][0], got[o][0]) and np.array_equal(ref[o][1], got[o][1]), o
    for other in (pv.kernel_provider(plants.exponential(a0=1.5), B, anchor_spacing=ke.DEFAULT_ANCHOR_SPACING),
                  pv.kernel_provider(plant, 0.03, anchor_spacing=ke.DEFAULT_ANCHOR_SPACING),
                  pv.kernel_provider(plant, B, anchor_spacing=ke.DEFAULT_ANCHOR_SPACING / 2),
                  pv.kernel_provider(plant, B, anchor_spacing=ke.DEFAULT_ANCHOR_SPACING, x_order=4)):
        assert other.pb._anchor_models is not first.pb._anchor_models
    assert len(pv._ANCHOR_CACHES) <= pv._ANCHOR_CACHES_MAX
    pv.clear_shared_kernel_models()  # what a benchmark does before each timed run: a cold start
    assert pv.kernel_provider(plant, B, anchor_spacing=ke.DEFAULT_ANCHOR_SPACING).pb._anchor_models is not \
        first.pb._anchor_models
