"""A parameter box (issue 22): certify every plant whose parameter lies in [lo, hi], for any
network and any parameter of the chebyshev and exponential families.

The parameter is carried as an interval through every enclosure (Arb balls, float intervals);
each test samples plants inside the box (its ends included) and checks, with no slack, that the
box's enclosure contains that plant's value from an independent or exact-parameter reference:

* β and its derivatives: mpmath at 60 digits (β itself) and the exact-parameter Arb functions;
* the branch input's ν-Taylor enclosure (float path and Arb path);
* the true kernel: the exponential family's closed form k = −a e^{(λ+a)x} in mpmath, and the
  chebyshev single-plant kernel enclosure at each sampled amplitude;
* the network's enclosure: the network's own enclosure at each sampled plant;
* the box's B̆ upper bounds are at least each sampled plant's lower bounds, so its ε* is at most
  theirs;
* end to end: a tiny amplitude box of the shipped γ = 3 network PASSes and is replayed by
  ``--check``; a box around amplitude 4.5 (the network was fitted at 5) FAILs.
"""

from __future__ import annotations

import json

import mpmath
import numpy as np
import pytest
from flint import arb

from workbench import plants
from workbench.balls import arb_precision
from workbench.certify.arith.arb_float import exact_arb, param_arb
from workbench.certify.enclose.beta import chebyshev_beta_arb, exponential_beta_arb
from workbench.certify.enclose.beta_taylor import beta_nu_taylor
from workbench.certify.enclose.kernel_provider import kernel_provider
from workbench.certify.enclose.network.provider import NetworkProvider
from workbench.certify.enclose.plant_forms import check_box
from workbench.certify.search.beta_sups import FUNCTIONS, rigorous_bounds
from workbench.constants import constants
from workbench.errors import InputError
from workbench.operator.family import FamilyRange

NET = "models/chebyshev_g3_fullkernel"
EXP_NET = "models/exponential_fullkernel"
KEYS = ("beta", "beta_x", "beta_nu", "beta_xnu", "beta_xx", "beta_nu2", "beta_xxnu", "beta_xnu2", "beta_nu3")


def _inside(ball: arb, inner: arb) -> bool:
    """Every point of ``inner`` lies in ``ball`` (exact comparisons of the balls' ends)."""
    return ball.lower() <= inner.lower() and inner.upper() <= ball.upper()


def _samples(lo, hi, n=4, seed=0):
    rng = np.random.default_rng(seed)
    return [lo, hi, 0.5 * (lo + hi)] + [float(v) for v in rng.uniform(lo, hi, n)]


def test_param_arb_contains_the_interval_and_a_float_exactly():
    b = param_arb((4.9, 5.1))
    assert b.lower() <= exact_arb(4.9) and exact_arb(5.1) <= b.upper()
    assert param_arb(5.0) == exact_arb(5.0) and param_arb(5.0).rad() == 0


@pytest.mark.parametrize("which, lo, hi", [("amplitude", 4.9, 5.1), ("gamma", 2.95, 3.05), ("amplitude", 5.0, 5.0)])
def test_chebyshev_box_functions_contain_every_plant_of_the_box(which, lo, hi):
    box = {"gamma": 3.0, "amplitude": 5.0} | {which: (lo, hi) if lo < hi else lo}
    fb = chebyshev_beta_arb(box["gamma"], box["amplitude"], max_nu_order=3)
    mpmath.mp.dps = 60
    with arb_precision(128):
        for x, nu in ((0.0, -0.1), (0.37, 0.05), (1.0, 0.1), (0.81, -0.03)):
            X, N = exact_arb(x), exact_arb(nu)
            for v in _samples(lo, hi):
                p = {"gamma": 3.0, "amplitude": 5.0} | {which: v}
                fp = chebyshev_beta_arb(p["gamma"], p["amplitude"], max_nu_order=3)
                for k in KEYS:
                    assert _inside(fb[k](X, N), fp[k](X, N)), (k, x, nu, v)
                # β itself against mpmath (independent of the Arb forms)
                ref = mpmath.mpf(p["amplitude"]) * mpmath.cos((mpmath.mpf(p["gamma"]) + mpmath.mpf(nu))
                                                             * mpmath.acos(mpmath.mpf(x)))
                ball = fb["beta"](X, N)
                assert ball.overlaps(arb(mpmath.nstr(ref, 50))), (x, nu, v)  # 1e-50 from the true value
    if lo == hi:  # a box of width 0 is the plant itself
        f1 = chebyshev_beta_arb(3.0, 5.0)
        with arb_precision(128):
            assert fb["beta_xnu"](exact_arb(0.3), exact_arb(0.0)).mid() == f1["beta_xnu"](exact_arb(0.3), exact_arb(0.0)).mid()


@pytest.mark.parametrize("which", ["a0", "a1", "lam0", "lam1"])
def test_exponential_box_functions_contain_every_plant_of_the_box(which):
    base = {"a0": 1.0, "a1": 0.5, "lam0": -1.0, "lam1": 1.0}
    lo, hi = base[which] - 0.05, base[which] + 0.05
    fb = exponential_beta_arb(**(base | {which: (lo, hi)}))
    with arb_precision(128):
        for x, nu in ((0.0, -0.1), (0.37, 0.05), (1.0, 0.1)):
            X, N = exact_arb(x), exact_arb(nu)
            for v in _samples(lo, hi):
                fp = exponential_beta_arb(**(base | {which: v}))
                for k in KEYS:
                    assert _inside(fb[k](X, N), fp[k](X, N)), (k, x, nu, v)


@pytest.mark.parametrize("family, params, which, lo, hi", [
    ("chebyshev", {"gamma": 3.0, "amplitude": 5.0}, "amplitude", 4.9, 5.1),
    ("chebyshev", {"gamma": 3.0, "amplitude": 5.0}, "gamma", 2.9, 3.1),
    ("exponential", {"a0": 1.0, "a1": 0.5, "lam0": -1.0, "lam1": 1.0}, "lam0", -1.1, -0.9),
])
@pytest.mark.parametrize("method", ["auto", "arb"])
def test_branch_input_box_enclosure_contains_every_plant(family, params, which, lo, hi, method):
    s = np.linspace(0.0, 1.0, 11)
    nlo, nhi = np.array([-0.1, 0.0, 0.05]), np.array([-0.05, 0.0, 0.1])
    box = beta_nu_taylor(family, params | {which: (lo, hi)}, s, nlo, nhi, order=3, method=method)
    fn = chebyshev_beta_arb if family == "chebyshev" else exponential_beta_arb
    with arb_precision(128):
        for v in _samples(lo, hi, n=2):
            f = fn(**(params | {which: v}), max_nu_order=3)
            for i in range(len(nlo)):
                for nu in {nlo[i], nhi[i], 0.5 * (nlo[i] + nhi[i])}:
                    for j, x in enumerate(s):
                        for k in range(4):  # the plant's exact-parameter value at a point: a ~1e-38 ball
                            val = f[f"beta_nu{k}"](exact_arb(float(x)), exact_arb(float(nu)))
                            assert exact_arb(box.lo[k, i, j]) <= val.lower() and val.upper() <= exact_arb(box.hi[k, i, j]), \
                                (v, k, i, j)


def _exp_kernel_derivative(p, a, b, x, nu):
    """∂_x^a ∂_ν^b of k = −a(ν) e^{(λ(ν)+a(ν)) x} (the exponential family's closed form), mpmath."""
    mpmath.mp.dps = 50
    A0, A1, L0, L1 = (mpmath.mpf(p[k]) for k in ("a0", "a1", "lam0", "lam1"))

    def k(xx, nn):
        av = A0 + A1 * nn
        return -av * mpmath.exp((L0 + L1 * nn + av) * xx)

    return mpmath.diff(k, (mpmath.mpf(x), mpmath.mpf(nu)), (a, b))


def test_exponential_box_kernel_contains_the_closed_form_of_every_plant():
    base = {"a0": 1.0, "a1": 0.5, "lam0": -1.0, "lam1": 1.0}
    plant = plants.exponential(**base)
    xs, nus = np.array([0.0, 0.3, 1.0]), np.array([-0.1, 0.02, 0.1])
    orders = [(0, 0), (1, 0), (0, 1), (1, 1)]
    for which in ("a0", "lam1"):
        lo, hi = base[which] - 1e-3, base[which] + 1e-3
        kp = kernel_provider(plant, 0.1, anchor_spacing=2.0**-8, box={which: (lo, hi)})
        pts = kp.points(xs, nus, orders)
        for v in _samples(lo, hi, n=2):
            p = base | {which: v}
            for o in orders:
                for j, nu in enumerate(nus):
                    for i, x in enumerate(xs):
                        ref = float(_exp_kernel_derivative(p, o[0], o[1], x, nu))
                        assert pts[o][0][j, i] <= ref <= pts[o][1][j, i], (which, v, o, x, nu)


def test_chebyshev_box_kernel_and_network_contain_every_plant_of_the_box():
    from workbench.operator.io import load_model

    model = load_model(NET)
    centre = plants.chebyshev(3.0, 5.0)
    lo, hi = 5.0 - 1e-6, 5.0 + 1e-6
    xe, ne = np.linspace(0.0, 1.0, 5), np.linspace(-0.1, 0.1, 3)
    orders = [(0, 0), (1, 0), (0, 1), (1, 1)]
    kb = kernel_provider(centre, 0.1, box={"amplitude": (lo, hi)})
    nb = NetworkProvider(model, centre, linear_jet=True, box={"amplitude": (lo, hi)})
    kbp, nbp = kb.points(xe, ne, orders), nb.points(xe, ne, orders)
    kbc, nbc = kb.cells(xe, ne, orders), nb.cells(xe, ne, orders)
    for v in (lo, hi, 5.0 + 3.1e-7):
        one = plants.chebyshev(3.0, v)
        k1 = kernel_provider(one, 0.1)
        n1 = NetworkProvider(model, one, linear_jet=True)
        for box, ref in ((kbp, k1.points(xe, ne, orders)), (nbp, n1.points(xe, ne, orders)),
                         (kbc, k1.cells(xe, ne, orders)), (nbc, n1.cells(xe, ne, orders))):
            for o in orders:
                # every value of the plant lies in its own (tight) enclosure, which must meet the box's;
                # at points the plant's enclosure is ~1e-9 wide, so it must lie inside the box's
                assert np.all(box[o][0] <= ref[o][1]) and np.all(ref[o][0] <= box[o][1]), (v, o)
        for box, ref in ((kbp, k1.points(xe, ne, orders)), (nbp, n1.points(xe, ne, orders))):
            for o in orders:
                mid = 0.5 * (ref[o][0] + ref[o][1])
                assert np.all(box[o][0] <= mid) and np.all(mid <= box[o][1]), (v, o)


def test_box_beta_bounds_hold_for_every_plant_and_the_box_eps_is_smaller():
    # certify's tolerance over a box: 4 × its relative width (the gap of a box's lower bounds)
    box = rigorous_bounds("chebyshev", {"gamma": 3.0, "amplitude": (4.9, 5.1)}, 0.1, tol_rel=4 * 0.2 / 5.1,
                          lipschitz=False)
    eps_box = constants("full-kernel", 1.6, box.upper_strings, "0.1", "printed", None).ball("eps_star")
    for a in (4.9, 4.97, 5.1):
        one = rigorous_bounds("chebyshev", {"gamma": 3.0, "amplitude": a}, 0.1, tol_rel=1e-3, lipschitz=False)
        for n in one.sups:
            assert box.sups[n].upper >= one.sups[n].lower, (a, n)
        lower_strings = tuple(repr(one.sups[n].lower) for n in FUNCTIONS)
        eps_a = constants("full-kernel", 1.6, lower_strings, "0.1", "printed", None).ball("eps_star")
        assert eps_box.upper() <= eps_a.lower(), a


def test_box_validation_names_the_argument():
    plant = plants.chebyshev(3.0)
    assert check_box(plant, None) == {}
    with pytest.raises(InputError, match="not enclosed"):
        check_box(plant, {"a0": (1, 2)})
    with pytest.raises(InputError, match="lo <= hi"):
        check_box(plant, {"amplitude": (5.1, 4.9)})
    with pytest.raises(InputError, match="lo <= hi"):
        check_box(plant, {"amplitude": (float("nan"), 5.0)})
    from workbench.certify import PlantBox, certify

    with pytest.raises(InputError, match="not in it"):
        PlantBox.of(plant, {"amplitude": (4.0, 4.5)})
    with pytest.raises(InputError, match="route 'shift'.*one interval, on 'gamma'"):
        certify(NET, plant, 0.1, ("full-kernel",), [1.0], progress=None,
                box=PlantBox.of(plant, {"amplitude": (4.9, 5.1)}, route="shift"))
    with pytest.raises(InputError, match="centre plant .* is not the plant certified"):
        certify(NET, plants.chebyshev(3.0, 4.95), 0.1, ("full-kernel",), [1.0], progress=None,
                box=PlantBox.of(plant, {"amplitude": (4.9, 5.1)}))
    with pytest.raises(InputError, match="box must be a PlantBox"):
        certify(NET, plant, 0.1, ("full-kernel",), [1.0], progress=None, box={"amplitude": (4.9, 5.1)})


def test_family_ranges_of_every_parameter(tmp_path):
    assert FamilyRange("chebyshev", "amplitude", 4.0, 5.0).is_shift is False
    assert FamilyRange("chebyshev", "gamma", 3.0, 4.0).is_shift is True
    assert dict(FamilyRange("exponential", "lam1", 0.9, 1.1).plant_at(1.0).params)["lam1"] == 1.0
    with pytest.raises(InputError, match="not a parameter"):
        FamilyRange("chebyshev", "a0", 1.0, 2.0)
    with pytest.raises(InputError, match="not one"):
        FamilyRange("polynomial", "coeffs", 1.0, 2.0)
    from workbench.operator.family_fit import fit_family

    # fit takes a non-shift range (tests/test_fit_param_family.py), on at least two of its plants
    with pytest.raises(InputError, match="--n-param must be"):
        fit_family(FamilyRange("chebyshev", "amplitude", 4.0, 5.0), 0.1, tmp_path / "m", n_param=1)
    assert not (tmp_path / "m").exists()


@pytest.mark.slow  # 84 s; an enclosed box PASS + replay: test_an_expression_range_from_the_cli_passes_and_is_replayed, a FAIL: test_box_lower
def test_a_tiny_amplitude_box_passes_and_is_replayed_a_wrong_one_fails(tmp_path, capsys):
    from workbench.cli import main

    out = tmp_path / "amp"
    rc = main(["certify", NET, "--plant", "chebyshev", "--gamma", "3", "--amplitude", "4.9999999995:5.0000000005",
               "--boxes", "1", "--approach", "full-kernel", "--c", "1", "--max-seconds", "120", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 0, err
    d = json.loads(out.with_suffix(".json").read_text())
    assert d["verdict"] == "PASS" and d["family"]["parameter"] == "amplitude"
    inp = d["boxes"][0]["certificate"]["command_inputs"]
    assert inp["box"] == {"parameters": {"amplitude": [4.9999999995, 5.0000000005]}, "route": "enclosed"}
    assert all(s["consistent"] and 4.9999999995 <= s["amplitude"] <= 5.0000000005 for s in d["spot_checks"])
    assert main(["certify", "--check", str(out.with_suffix(".json"))]) == 0
    # the network was fitted at amplitude 5: around 4.5 its error is ~19, far above ε*
    from workbench.certify import Budget, PlantBox, certify

    plant = plants.chebyshev(3.0, 4.5)
    c = certify(NET, plant, 0.1, ("full-kernel",), [1.0], "printed", budget=Budget(60), progress=None,
                box=PlantBox.of(plant, {"amplitude": (4.5 - 5e-10, 4.5 + 5e-10)}))
    assert c.verdict.name == "FAIL" and c.bounds.sums["full-kernel"].lower > 1.0


# --- an expression's free parameter (--beta-param NAME=VALUE or NAME=LO:HI) ---------------------

EXPR = "a*(1+0.5*nu)*exp((-1+nu)*x)"  # the exponential family's plant at a0 = a, a1 = a/2


def test_an_expression_parameter_is_declared_substituted_exactly_and_round_trips_its_spec():
    p = plants.expression(EXPR, {"a": 1.25})
    assert dict(p.params) == {"beta": EXPR, "a": 1.25}
    assert plants.from_spec(plants.to_spec(p)).params == p.params
    x, nu = np.array([0.3]), np.array([0.05])
    assert p.beta(x, nu)[0] == pytest.approx(1.25 * 1.025 * np.exp(-0.95 * 0.3), rel=1e-15)
    with pytest.raises(InputError, match="--beta-param"):
        plants.expression(EXPR)  # `a` undeclared: the message says how to declare it
    for bad in ("x", "pi", "exp", "lambda", "1a", "a" * 40):
        with pytest.raises(InputError, match="parameter name"):
            plants.expression("cos(x)", {bad: 1.0})
    with pytest.raises(InputError, match="finite"):
        plants.expression(EXPR, {"a": float("nan")})
    # a value is checked like a literal, before sympy sees the number (which would hang evalf)
    with pytest.raises(InputError, match="double range"):
        plants.expression("exp(exp(exp(a)))*x", {"a": 100.0})
    with pytest.raises(InputError, match="divides by zero"):
        plants.expression("x/(a-1)", {"a": 1.0})
    with pytest.raises(InputError, match="not a number"):
        plants.from_spec("expr:a*cos(x);a=__import__")


def test_an_expression_box_kernel_contains_the_closed_form_of_every_plant():
    centre = plants.expression(EXPR, {"a": 1.0})
    lo, hi = 1.0 - 1e-4, 1.0 + 1e-4
    kp = kernel_provider(centre, 0.1, box={"a": (lo, hi)})
    xs, nus = np.array([0.0, 0.3, 1.0]), np.array([-0.1, 0.02, 0.1])
    orders = [(0, 0), (1, 0), (0, 1), (1, 1)]
    pts = kp.points(xs, nus, orders)
    cells = kp.cells(np.linspace(0, 1, 4), np.linspace(-0.1, 0.1, 3), orders)
    for v in _samples(lo, hi, n=2):
        p = {"a0": v, "a1": 0.5 * v, "lam0": -1.0, "lam1": 1.0}
        for o in orders:
            for j, nu in enumerate(nus):
                for i, x in enumerate(xs):
                    ref = float(_exp_kernel_derivative(p, o[0], o[1], x, nu))
                    assert pts[o][0][j, i] <= ref <= pts[o][1][j, i], (v, o, x, nu)
            for j, nu in enumerate((-0.1, -0.05, 0.0, 0.1)):  # cell corners and a centre
                for i, x in enumerate((0.0, 1 / 3, 0.5, 1.0)):
                    jj, ii = min(int((nu + 0.1) / 0.1), 1), min(int(x * 3), 2)
                    ref = float(_exp_kernel_derivative(p, o[0], o[1], x, nu))
                    assert cells[o][0][jj, ii] <= ref <= cells[o][1][jj, ii], (v, o, x, nu)


def test_an_expression_box_beta_contains_every_plant():
    from workbench.certify.enclose.plant_forms import beta_family
    from workbench.certify.enclose.beta import family_functions

    centre = plants.expression(EXPR, {"a": 1.0})
    fam, params = beta_family(centre, {"a": (0.95, 1.05)})
    fb = family_functions(fam, params, max_nu_order=3)
    with arb_precision(128):
        for v in _samples(0.95, 1.05, n=2):
            fp = exponential_beta_arb(v, 0.5 * v, -1.0, 1.0, max_nu_order=3)
            for x, nu in ((0.0, -0.1), (0.6, 0.04), (1.0, 0.1)):
                for k in KEYS:
                    assert _inside(fb[k](exact_arb(x), exact_arb(nu)), fp[k](exact_arb(x), exact_arb(nu))), (v, k)


def test_an_expression_range_from_the_cli_passes_and_is_replayed(tmp_path, capsys):
    from workbench.cli import main

    out = tmp_path / "expr"
    rc = main(["certify", EXP_NET, "--beta", EXPR, "--beta-param", "a=0.99999:1.00001", "--boxes", "1",
               "--approach", "full-kernel", "--c", "0.5:2:4", "--max-seconds", "120", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 0, err
    d = json.loads(out.with_suffix(".json").read_text())
    assert d["verdict"] == "PASS" and d["family"] == {"plant": "expression", "parameter": "a",
                                                      "range": [0.99999, 1.00001], "fixed": {}, "beta": EXPR}
    assert d["boxes"][0]["certificate"]["command_inputs"]["box"]["parameters"] == {"a": [0.99999, 1.00001]}
    assert all(s["consistent"] and 0.99999 <= s["a"] <= 1.00001 for s in d["spot_checks"])
    assert main(["certify", "--check", str(out.with_suffix(".json"))]) == 0
    # a parameter range is for fit and certify only; --beta-param needs --beta
    assert main(["simulate", "--beta", EXPR, "--beta-param", "a=1:2", "--ic", "const:0.1"]) == 3
    assert "is a range" in capsys.readouterr().err
    assert main(["simulate", "--plant", "chebyshev", "--beta-param", "a=1", "--ic", "const:0.1"]) == 3
    assert "needs --beta" in capsys.readouterr().err
    assert main(["certify", EXP_NET, "--beta", EXPR, "--beta-param", "a=1:2", "--beta-param", "b=1:2"]) == 3
    assert "one parameter may be a range" in capsys.readouterr().err
    with pytest.raises(InputError, match="LO < HI"):
        FamilyRange("expression", "a", 2.0, 1.0, beta=EXPR)
    with pytest.raises(InputError, match="unknown symbols"):
        FamilyRange("expression", "b", 1.0, 2.0, beta=EXPR)  # the formula uses `a`, the range names `b`


@pytest.mark.xdist_group("dask")
def test_parameter_boxes_on_dask_give_the_local_boxes_and_bounds(dask_cluster):
    """Each parameter box as a Dask task (certified in a worker process): the same boxes, bounds
    and verdicts as in-process, field by field (the verdict search stops once decided, well
    inside its budget, so both runs refine the same cells)."""
    distributed = pytest.importorskip("distributed")
    from workbench.certify.check import compare
    from workbench.certify.family import certify_family

    fam = FamilyRange("exponential", "a0", 1.0 - 1e-6, 1.0 + 1e-6)
    from workbench.certify import Budget

    kw = dict(boxes=1, approaches=("full-kernel",), cs=[1.0], budget=Budget(300), spot_checks=1, progress=None)
    local = certify_family(EXP_NET, fam, 0.1, **kw)
    with distributed.Client(dask_cluster) as client:
        remote = certify_family(EXP_NET, fam, 0.1, scheduler=client, **kw)
    assert local.verdict.name == "PASS"
    assert compare(local.to_json(model="m"), remote.to_json(model="m")) == []
    assert [b.certificate.provenance["command_inputs"]["box"]["parameters"] for b in remote.boxes] == \
        [{"a0": [1.0 - 1e-6, 1.0 + 1e-6]}]
