"""Family certification (issue 22): one ν-blind network, every γ of a range, box by box.

What is checked, each against an independent reference:

* the reduction everything rests on — a ν-blind network at (γ, ν) *is* the network at
  (γ₀, γ + ν − γ₀), bit for bit (dyadic values: every sum exact), and a ν-reading one is not
  (so certify refuses it);
* a box's B̆ contains every single plant's sup inside it, and its ε* is at most the ε* of every
  γ sampled inside it (the single plants' ε* from their *lower* bounds of B̆);
* a box [a, b] is enclosed on a ν'-range that covers {γ + ν} of the box in exact arithmetic;
* a network accurate only on part of the range FAILs the boxes outside that part;
* the spot checks are the reference solver's dense error at seeded γ values (recomputed here);
* ``--check`` reproduces a family certificate and refuses forged ones;
* the CLI: ``fit --gamma LO:HI`` and ``certify --gamma LO:HI``; ranges elsewhere are refused.
"""

from __future__ import annotations

import json
import math
from fractions import Fraction

import numpy as np
import pytest

from workbench import plants
from workbench.certify.check import check_certificate, compare
from workbench.certify.recipe import Budget, PlantBox, Recipe
from workbench.certify.family import certify_family, family_verdict, spot_gammas
from workbench.certify.search.beta_sups import FUNCTIONS, rigorous_bounds
from workbench.cli import main
from workbench.constants import constants
from workbench.errors import InputError
from workbench.operator.family import FamilyRange, nu_blind
from workbench.operator.io import load_model, save_model
from workbench.operator.model import derivatives
from workbench.operator.single_plant import dense_sup_errors, train_single_plant, zero_nu_column
from workbench.verdict import Verdict

QUICK_RECIPE = Recipe.default("tanh", plants.chebyshev(3.0), box=True, start=(8, 2), ratio=1.5)
QUICK = dict(cs=[1.0, 2.0], recipe=QUICK_RECIPE, budget=Budget(None, 150))  # cells, not seconds: as fast on any machine
B_SMALL = 0.05  # a narrower scheduling range than the network's |ν| ≤ 0.1: fewer kernel models


@pytest.fixture(scope="module")
def blind_model():
    """A small ν-blind network fitted (roughly) for γ ∈ [3, 3.5], |ν| ≤ 0.1."""
    fam = FamilyRange("chebyshev", "gamma", 3.0, 3.5)
    plant0, h = fam.box_plant(3.0, 3.5)
    m, _ = train_single_plant(plant0, 0.1 + h, widths=(8, 8), p=8, n_x=40, n_nu=12, eval_n=17, nu_input=False,
                              weights=("plain",), ridges=(1e-20,))
    m.metadata["family"] = fam.to_json() | {"B_nu": 0.1}
    m.metadata["training_ranges"] = {"nu": [-0.1, 0.1], "gamma": [3.0, 3.5]}
    return m


@pytest.fixture()
def blind_path(blind_model, tmp_path):
    return str(save_model(blind_model, tmp_path / "blind"))


def test_a_nu_blind_network_is_a_function_of_gamma_plus_nu_bit_for_bit(blind_model):
    assert nu_blind(blind_model)
    a = derivatives(blind_model, plants.chebyshev(3.25), np.array([0.0625, -0.09375]))
    b = derivatives(blind_model, plants.chebyshev(3.5), np.array([-0.1875, -0.34375]))
    for q in ("k", "k_nu", "k_x", "k_xnu"):
        assert np.array_equal(a[q], b[q]), q
    # a network that reads ν is not: the same shift changes its output
    import copy

    reads = copy.deepcopy(blind_model)
    import torch

    with torch.no_grad():
        reads.net.branch.linears[0].weight[:, reads.config.nu_index] = 0.5
    reads.refresh()
    assert not nu_blind(reads)
    a = derivatives(reads, plants.chebyshev(3.25), np.array([0.0625]))
    b = derivatives(reads, plants.chebyshev(3.5), np.array([-0.1875]))
    assert not np.array_equal(a["k"], b["k"])
    zero_nu_column(reads.net, reads.config.nu_index)
    assert nu_blind(reads)


@pytest.mark.slow  # 19 s: the family run of a network that reads ν (the route itself: the test above)
def test_a_network_that_reads_nu_certifies_enclosed_boxes(blind_model, tmp_path):
    import copy

    import torch

    reads = copy.deepcopy(blind_model)
    with torch.no_grad():
        reads.net.branch.linears[0].weight[0, reads.config.nu_index] = 1e-30
    path = save_model(reads, tmp_path / "reads")
    fc = certify_family(str(path), FamilyRange("chebyshev", "gamma", 3.0, 3.125), B_SMALL, boxes=1, spot_checks=0,
                        **QUICK)
    inp = fc.boxes[0].certificate.provenance["command_inputs"]
    assert inp["box"] == {"parameters": {"gamma": [3.0, 3.125]}, "route": "enclosed"}
    assert fc.verdict is not Verdict.PASS  # γ ∈ [3, 3.125] as an interval is far too wide to pass


def test_a_network_that_reads_nu_is_refused(blind_model, tmp_path):
    import copy

    import torch

    reads = copy.deepcopy(blind_model)
    with torch.no_grad():
        reads.net.branch.linears[0].weight[0, reads.config.nu_index] = 1e-30
    path = save_model(reads, tmp_path / "reads")
    # a γ-range of a network that reads ν does not reduce to one plant: its boxes are parameter boxes
    # (γ as an interval), never the widened-ν reduction (the whole family run: the slow test below)
    centre = plants.chebyshev(3.0625)
    assert PlantBox.of(centre, {"gamma": (3.0, 3.125)}).resolve(reads).route == "enclosed"
    assert PlantBox.of(centre, {"gamma": (3.0, 3.125)}).resolve(blind_model).route == "shift"
    from workbench.certify import certify

    plant = plants.chebyshev(3.25)
    with pytest.raises(InputError, match="route 'shift'.*ignores its ν entry"):
        certify(str(path), plant, 0.1, box=PlantBox.of(plant, {"gamma": (3.0, 3.5)}, route="shift"), **QUICK)


@pytest.mark.parametrize("lo, hi", [(3.0, 8.0), (3.0, 3.1), (0.1, 0.7), (3.3, 3.7000000000000001), (1e-3, 7.123456789),
                                    # half-widths that round to nearest *below* the exact one: h must be rounded up
                                    (1.14381, 5.87016), (0.280616, 4.63067), (1.62673, 5.98484)])
def test_a_box_is_covered_in_exact_arithmetic(lo, hi):
    fam = FamilyRange("chebyshev", "gamma", 0.0, 10.0)
    plant0, h = fam.box_plant(lo, hi)
    g0 = Fraction(dict(plant0.params)["gamma"])
    assert g0 - Fraction(h) <= Fraction(lo) and Fraction(hi) <= g0 + Fraction(h)
    # not wider than needed: the half-width plus the centre's rounding (≤ half an ulp) and h's own
    assert Fraction(h) <= (Fraction(hi) - Fraction(lo)) / 2 + Fraction(math.ulp(float(g0))) + Fraction(math.ulp(h))
    edges = fam.boxes(7)
    assert edges[0][0] == 0.0 and edges[-1][1] == 10.0
    assert all(a[1] == b[0] for a, b in zip(edges, edges[1:]))


def test_box_beta_bounds_contain_every_plant_inside_and_box_eps_is_smaller():
    """ε*(box) ≤ ε*(γ) for γ sampled in the box: ε* is computed from the box's *upper* bounds of
    B̆ and each single plant's from its *lower* bounds (so the comparison holds for the true
    values in between)."""
    fam = FamilyRange("chebyshev", "gamma", 3.0, 4.0)
    plant0, h = fam.box_plant(3.0, 4.0)
    box = rigorous_bounds("chebyshev", {"gamma": 3.5, "amplitude": 5.0}, 0.1 + h, tol_rel=1e-3, lipschitz=False)
    eps_box = constants("full-kernel", 1.6, box.upper_strings, "0.1", "printed", None).ball("eps_star")
    for g in (3.0, 3.37, 3.81, 4.0):
        one = rigorous_bounds("chebyshev", {"gamma": g, "amplitude": 5.0}, 0.1, tol_rel=1e-3, lipschitz=False)
        for n in one.sups:
            assert box.sups[n].upper >= one.sups[n].lower, (g, n)
        lower_strings = tuple(repr(one.sups[n].lower) for n in FUNCTIONS)
        eps_g = constants("full-kernel", 1.6, lower_strings, "0.1", "printed", None).ball("eps_star")
        assert eps_box.upper() <= eps_g.lower(), g


@pytest.mark.parametrize("gamma", [pytest.param(3.0, marks=pytest.mark.slow),
                                   pytest.param(3.125, marks=pytest.mark.slow),
                                   pytest.param(3.40625, marks=pytest.mark.slow),  # 20 s each
                                   pytest.param(3.5, marks=pytest.mark.slow)])
def test_the_family_enclosure_at_a_fixed_gamma_agrees_with_the_single_plant_enclosure(gamma):
    """The box [3, 3.5] is enclosed as the plant γ₀ = 3.25 on |ν'| ≤ B_ν + h.  At a fixed γ of the
    box, the single plant's own enclosure of k and its derivatives at (x, ν) and the family's at
    (x, ν' = γ + ν − γ₀) enclose the same true values (dyadic γ, ν: the shift is exact), so the
    two must intersect, each thin; and the family's *cells* contain the single plant's points."""
    from workbench.certify.enclose.kernel_provider import kernel_provider

    fam = FamilyRange("chebyshev", "gamma", 3.0, 3.5)
    plant0, h = fam.box_plant(3.0, 3.5)
    g0 = dict(plant0.params)["gamma"]
    assert g0 == 3.25 and h >= 0.25
    B = 0.1
    orders = [(0, 0), (1, 0), (0, 1), (1, 1), (0, 2)]
    nus = np.array([-0.09375, -0.0625, 0.0, 0.03125, 0.09375])
    xs = np.array([0.0, 0.125, 0.40625, 0.75, 1.0])
    shifted = nus + (gamma - g0)
    assert np.array_equal(shifted - (gamma - g0), nus)  # exact
    single = kernel_provider(plants.chebyshev(gamma), B).points(xs, nus, orders)
    family = kernel_provider(plant0, B + h)
    at_points = family.points(xs, shifted, orders)
    edges_nu = np.array([-(B + h), *np.sort(shifted), B + h])
    edges_nu = np.unique(edges_nu)
    cells = family.cells(np.linspace(0, 1, 9), edges_nu, orders)
    for q in orders:
        lo1, hi1 = single[q]
        lo2, hi2 = at_points[q]
        assert np.all(np.maximum(lo1, lo2) <= np.minimum(hi1, hi2)), q  # same true value: they intersect
        scale = 1.0 + np.max(np.abs(hi1))
        assert np.max(hi1 - lo1) <= 1e-9 * scale and np.max(hi2 - lo2) <= 1e-9 * scale, q
        clo, chi = cells[q]
        for i, v in enumerate(shifted):  # the cells holding ν' contain the single plant's values
            rows = [r for r in range(edges_nu.size - 1) if edges_nu[r] <= v <= edges_nu[r + 1]]
            for j, x in enumerate(xs):
                colz = [c for c in range(8) if c / 8 <= x <= (c + 1) / 8]
                for r in rows:
                    for c in colz:
                        assert clo[r, c] <= lo1[i, j] and hi1[i, j] <= chi[r, c], (q, v, x)


def test_family_verdict_rule():
    P, F, U = Verdict.PASS, Verdict.FAIL, Verdict.UNDECIDED
    assert family_verdict([P, P]) is P
    assert family_verdict([P, U]) is U
    assert family_verdict([U, F, P]) is F
    assert family_verdict([]) is U


def test_spot_draws_per_box_lie_in_their_boxes_and_the_range_draws_are_the_old_ones():
    fam = FamilyRange("chebyshev", "gamma", 3.0, 7.0)
    cuts = fam.boxes(4)
    per_box = spot_gammas(fam, 3, 0, cuts)
    for lo, hi in cuts:
        assert sum(lo <= g < hi for g in per_box) == 3, (lo, hi)
    # the draws over the whole range (files made before spot_checks_per_box): the same generator,
    # one uniform sample over [lo, hi) — here recomputed by hand
    rng = np.random.default_rng([0, 22])
    assert spot_gammas(fam, 3, 0) == sorted(float(v) for v in 3.0 + 4.0 * rng.random(3))


def test_a_file_without_spot_checks_per_box_is_replayed_with_its_range_draws(monkeypatch):
    """--check of a file made before the per-box draws re-runs *its* draws (over the range)."""
    from workbench.certify import family as family_module
    from workbench.certify.check import read_certificate

    obj = read_certificate("models/chebyshev_family_g3-4/certificate_printed.json")
    obj["command_inputs"].pop("spot_checks_per_box", None)  # as in the files of 453b041 and before
    seen = {}
    monkeypatch.setattr(family_module, "certify_family", lambda *a, **kw: seen.update(kw))
    family_module.recertify_family(obj, cert_path="models/chebyshev_family_g3-4/certificate_printed.json")
    assert seen["spot_checks_per_box"] is False
    obj["command_inputs"]["spot_checks_per_box"] = True
    family_module.recertify_family(obj, cert_path="models/chebyshev_family_g3-4/certificate_printed.json")
    assert seen["spot_checks_per_box"] is True


def test_family_certificate_spot_checks_and_check(blind_path, blind_model, tmp_path, monkeypatch):
    # a narrow part of the network's range and B_ν = 0.05: few ν-anchors per box (the cost of a
    # box is its kernel models over |ν'| ≤ B_ν + h), the same paths as the whole range
    fam = FamilyRange("chebyshev", "gamma", 3.0, 3.0625)
    cert = certify_family(blind_path, fam, B_SMALL, boxes=2, spot_checks=2, seed=5, progress=None, **QUICK)
    assert [(b.lo, b.hi) for b in cert.boxes] == [(3.0, 3.03125), (3.03125, 3.0625)]
    # a family box gets the order-4 linear jet by default (recorded: the replay below uses it)
    assert cert.provenance["command_inputs"]["recipe"]["linear_jet_order"] == 4
    for b in cert.boxes:
        box = b.certificate.provenance["command_inputs"]["box"]
        assert box["route"] == "shift" and box["half_width"] >= 0.015625 and box["parameters"] == {"gamma": [b.lo, b.hi]}
        assert b.certificate.provenance["command_inputs"]["recipe"]["linear_jet_order"] == 4
        # the box's B̆ bounds β's sups over *every* plant of the box: each edge plant's rigorous lower
        # bound lies below it (B_βx grows with γ + ν: the upper edge's exceeds the centre plant's own)
        recorded = b.certificate.to_json()["beta_bounds"]
        for g in (b.lo, b.hi):
            edge = rigorous_bounds("chebyshev", {"gamma": g, "amplitude": 5.0}, B_SMALL, tol_rel=1e-4, lipschitz=False)
            for n, key in zip(FUNCTIONS, ("B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu")):
                assert edge.sups[n].lower <= recorded[key]["upper"], (g, key)
    # spot checks: the reference solver's dense error at the seeded γ, recomputed independently here
    gs = spot_gammas(fam, 2, 5, [(3.0, 3.03125), (3.03125, 3.0625)])
    assert [s["gamma"] for s in cert.spot_checks] == gs
    # two inside each box (the draws over the whole range could all land in one), each in its own box
    assert cert.provenance["command_inputs"]["spot_checks_per_box"] is True
    for b in cert.boxes:
        inside = [s for s in cert.spot_checks if b.lo <= s["gamma"] < b.hi]
        assert len(inside) == 2 and all(s["box"] == [b.lo, b.hi] for s in inside), (b.lo, b.hi)
    for s in cert.spot_checks:
        d = dense_sup_errors(blind_model, plants.chebyshev(s["gamma"]), B_SMALL, 65)
        assert s["four_term"] == d["four_term"] and s["consistent"]
        box = next(b for b in cert.boxes if b.lo <= s["gamma"] <= b.hi)
        assert box.certificate.bounds.sums["full-kernel"].lower <= box.certificate.bounds.sums["full-kernel"].upper
        assert s["four_term"] <= box.certificate.bounds.sums["full-kernel"].upper
    # --check: reproduces; a forged copy is refused end to end, and every forgery differs from the re-run
    obj = cert.to_json(model="blind")
    path = tmp_path / "fam.json"
    path.write_text(json.dumps(obj))
    from workbench.certify import check as check_module

    reruns = []  # the check's own re-run, kept for the forgeries below (one family replay, not two)
    monkeypatch.setattr(check_module, "compare", lambda old, new: reruns.append(new) or compare(old, new))
    res = check_certificate(path)
    assert res.reproduces, res.problems
    assert len(reruns) == 1
    new = reruns[0]
    assert compare(obj, new) == []
    forgeries = [lambda o: o["boxes"][1]["certificate"]["sums"]["full-kernel"].__setitem__("upper", 1e-9),
                 lambda o: o["spot_checks"][0].__setitem__("four_term", 1e-12),
                 lambda o: o["boxes"][0].__setitem__("verdict", "PASS" if o["boxes"][0]["verdict"] != "PASS" else "FAIL"),
                 lambda o: o.__setitem__("verdict", "PASS" if o["verdict"] != "PASS" else "FAIL"),
                 lambda o: o["boxes"][0].__setitem__("half_width", 0.5)]
    for forge in forgeries:
        bad = json.loads(json.dumps(obj))
        forge(bad)
        assert compare(bad, new), forge
    bad = json.loads(json.dumps(obj))
    forgeries[1](bad)
    path.write_text(json.dumps(bad))
    res = check_certificate(path)
    assert not res.reproduces and any("spot_checks[0].four_term" in p for p in res.problems)
    # a family range outside the model's training family is refused when read back
    bad = json.loads(json.dumps(obj))
    bad["family"]["range"] = [3.0, 3.6]
    path.write_text(json.dumps(bad))
    with pytest.raises(InputError, match="training family"):
        check_certificate(path)


def test_outside_the_accurate_part_the_boxes_fail(blind_path, tmp_path):
    """The network was fitted for γ ∈ [3, 3.5]; declared for [3, 5] (its sidecar edited), the box
    [4.9375, 5] (γ + ν far outside its training) must FAIL, soundly, with the quick settings."""
    side = json.loads((tmp_path / "blind" / "model.json").read_text())
    side["family"]["range"] = [3.0, 5.0]
    (tmp_path / "blind" / "model.json").write_text(json.dumps(side))
    cert = certify_family(blind_path, FamilyRange("chebyshev", "gamma", 4.9375, 5.0), B_SMALL, boxes=1,
                          spot_checks=1, progress=None, **QUICK)
    assert cert.boxes[0].verdict is Verdict.FAIL and cert.verdict is Verdict.FAIL
    # its lower bound is a real error: above the box's best ε*, and at most the dense error seen
    s = cert.spot_checks[0]
    lower = cert.boxes[0].certificate.bounds.sums["full-kernel"].lower
    assert lower > 10 ** cert.boxes[0].certificate.best["full-kernel"].eps_star.log10
    assert s["four_term"] <= cert.boxes[0].certificate.bounds.sums["full-kernel"].upper


def test_a_range_outside_the_training_family_is_refused(blind_path):
    with pytest.raises(InputError, match="training family"):
        certify_family(blind_path, FamilyRange("chebyshev", "gamma", 3.0, 4.0), 0.1, boxes=1, **QUICK)


def test_family_range_validation():
    with pytest.raises(InputError, match="not a parameter"):
        FamilyRange("chebyshev", "A", 1.0, 2.0)
    with pytest.raises(InputError, match="not one"):
        FamilyRange("polynomial", "coeffs", 1.0, 2.0)
    with pytest.raises(InputError, match="LO < HI"):
        FamilyRange("chebyshev", "gamma", 4.0, 3.0)
    with pytest.raises(InputError, match="finite"):
        FamilyRange("chebyshev", "gamma", float("nan"), 3.0)
    with pytest.raises(InputError, match="boxes"):
        FamilyRange("chebyshev", "gamma", 3.0, 4.0).boxes(0)


def test_cli_ranges_are_taken_by_fit_and_certify_only(tmp_path, capsys):
    assert main(["simulate", "--plant", "chebyshev", "--gamma", "3:4", "--ic", "const:0.1"]) == 3
    assert "is a range" in capsys.readouterr().err
    # fit takes any parameter's range (tests/test_fit_param_family.py); its node count is checked first
    assert main(["fit", str(tmp_path / "e"), "--plant", "exponential", "--a0", "1:2", "--quick", "--n-param", "1"]) == 3
    assert "--n-param must be" in capsys.readouterr().err
    assert main(["fit", str(tmp_path / "b"), "--beta", "cos(x)", "--gamma", "3:4", "--quick"]) == 3
    assert main(["fit", str(tmp_path / "g"), "--plant", "chebyshev", "--gamma", "4:3", "--quick"]) == 3
    assert "LO < HI" in capsys.readouterr().err


def test_cli_fit_and_certify_a_family(tmp_path, capsys):
    out = tmp_path / "fam"
    # a narrow range and B_ν = 0.05: the same paths as a wide one, few kernel models to certify
    assert main(["fit", str(out), "--plant", "chebyshev", "--gamma", "3:3.0625", "--B-nu", "0.05", "--quick",
                 "--widths", "8", "8", "--p", "8", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert set(res["dense_by_parameter"]) == {"3", "3.03125", "3.0625"}
    m = load_model(out)
    assert nu_blind(m) and m.metadata["family"]["range"] == [3.0, 3.0625]
    # certify takes the family from the sidecar when no plant flag is given
    rc = main(["certify", str(out), "--quick", "--boxes", "1", "--c", "1", "--B-nu", "0.05",
               "--out", str(tmp_path / "cert")])
    assert rc in (0, 1, 2)
    err = capsys.readouterr().err
    assert "family from the checkpoint's sidecar" in err and "family verdict" in err
    obj = json.loads((tmp_path / "cert.json").read_text())
    assert obj["kind"] == "family" and obj["model"] == "fam"
    assert "# Family certificate" in (tmp_path / "cert.md").read_text()
    assert main(["certify", str(out), "--plant", "chebyshev", "--gamma", "3", "--boxes", "2"]) == 3
    assert "--boxes needs a parameter range" in capsys.readouterr().err


@pytest.mark.slow  # 46 s; Dask = local: tests/certify/test_cluster.py
@pytest.mark.xdist_group("dask")
def test_boxes_run_as_dask_tasks_give_the_local_boxes_and_bounds(blind_path, dask_cluster):
    """With a scheduler each box is one task, certified in a worker process (the certificate
    pickled back): the boxes, bounds and verdicts are the in-process run's, field by field."""
    distributed = pytest.importorskip("distributed")
    fam = FamilyRange("chebyshev", "gamma", 3.0, 3.0625)  # narrow, B_ν = 0.05: few kernel models per box
    kw = dict(boxes=2, spot_checks=1, seed=2, progress=None) | QUICK | {"budget": Budget(600),
                                                                         "recipe": QUICK_RECIPE.replace(ratio=3.0)}
    local = certify_family(blind_path, fam, B_SMALL, **kw)
    seen = []
    with distributed.Client(dask_cluster) as client:
        remote = certify_family(blind_path, fam, B_SMALL, scheduler=client, on_box=lambda *a: seen.append(a), **kw)
    assert [a[:2] for a in seen] == [(0, 2), (1, 2)]
    assert compare(local.to_json(model="m"), remote.to_json(model="m")) == []
    assert [b.certificate.bounds.cells for b in remote.boxes] == [b.certificate.bounds.cells for b in local.boxes]
