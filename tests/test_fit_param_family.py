"""``workbench fit`` over a parameter range that is not a shift (issue 40, item 1): one network,
the branch reading β at the sensors and ν (the paper's form), trained on several plants of the
range (:mod:`workbench.operator.family_fit`).

The accuracy test checks the saved network at amplitudes that are not training nodes against
the kernel solver directly (:func:`workbench.kernels.solve_kernel`, on its own grid): a network
fitted on the centre plant alone is off there by orders of magnitude more than the bound.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from workbench.cli import main
from workbench.errors import InputError
from workbench.operator.family import FamilyRange, family_of_model, nu_blind

TERMS = ("k", "k_nu", "k_x", "k_xnu")
AMPLITUDE = FamilyRange("chebyshev", "amplitude", 4.5, 5.5, (("gamma", 3.0),))


def _four_term_error(model, plant, B_nu: float) -> float:
    """sup over x = i/100, 21 ν in [−B_ν, B_ν] of |k̃| + |k̃_ν| + |k̃_x| + |k̃_xν|, against the kernel solver."""
    from workbench.kernels import solve_kernel
    from workbench.operator.model import derivatives

    nus = np.linspace(-B_nu, B_nu, 21)
    ref = solve_kernel(plant, nus, n=100, method="reference", quantities=TERMS)
    pred = derivatives(model, plant, nus, ref.x)
    return float(sum(np.abs(pred[q] - getattr(ref, q)) for q in TERMS).max())


@pytest.fixture(scope="module")
def amplitude_fit(tmp_path_factory):
    """A small network for amplitude ∈ [4.5, 5.5] at γ = 3, |ν| ≤ 0.1 (16 × 16, p 16, 5 nodes; ~10 s)."""
    from workbench.operator.family_fit import fit_family

    out = tmp_path_factory.mktemp("amp") / "net"
    res = fit_family(AMPLITUDE, 0.1, out, widths=(16, 16), p=16, n_param=5, branch_scale=0.3, n_nu=24, n_x=100,
                     eval_n=65)
    return out, res


def test_the_network_is_accurate_between_the_training_plants(amplitude_fit):
    from workbench.operator.family_fit import parameter_nodes
    from workbench.operator.io import load_model

    out, res = amplitude_fit
    model = load_model(out)
    nodes = parameter_nodes(AMPLITUDE, 5)
    assert nodes[0] == 4.5 and nodes[-1] == 5.5 and np.all(np.diff(nodes) > 0)
    for amplitude in (4.8, 5.2):  # strictly between nodes
        assert np.min(np.abs(nodes - amplitude)) > 0.05
        err = _four_term_error(model, AMPLITUDE.plant_at(amplitude), 0.1)
        # the kernel's four terms reach ~250 here; the centre plant alone gives a network off by > 1 at 4.8
        assert err < 0.2, (amplitude, err)
    # the report's own dense numbers: the worst is over the ends, the centre and the sweep
    worst = res["dense"]["four_term"]
    assert worst == max([v["four_term"] for v in res["dense_by_parameter"].values()]
                        + res["dense_sweep"]["four_term"])
    assert res["dense"]["amplitude"] in res["dense_sweep"]["values"] + [4.5, 5.0, 5.5]
    assert len(res["dense_sweep"]["values"]) == 17 and set(res["dense_by_parameter"]) == {"4.5", "5", "5.5"}


def test_the_sidecar_records_the_range_and_reads_nu(amplitude_fit):
    from workbench.operator.io import load_model

    out, _ = amplitude_fit
    model = load_model(out)
    meta = model.metadata
    assert meta["training_ranges"] == {"nu": [-0.1, 0.1], "amplitude": [4.5, 5.5]}
    assert family_of_model(model) == AMPLITUDE
    assert meta["family"]["B_nu"] == 0.1
    assert meta["train"]["method"] == "family_fullkernel_nodes" and meta["train"]["n_param"] == 5
    assert not nu_blind(model)  # the branch reads ν: the paper's input [β(sensors, ν), ν]
    assert "plant_family" not in meta and meta["plant"]["params"] == {"gamma": 3.0, "amplitude": [4.5, 5.5]}
    side = json.loads((out / "model.json").read_text())
    report = side["single_plant_report"]
    assert report["dense_sweep"]["grid"] == 65 and report["family"]["parameter"] == "amplitude"


def test_an_expression_family_end_to_end_with_the_cli(tmp_path, capsys):
    from workbench.operator.io import load_model

    out = tmp_path / "expr"
    beta = "a*(1 + 0.5*sin(2*x + nu))"
    assert main(["fit", str(out), "--beta", beta, "--beta-param", "a=1:2", "--quick", "--widths", "8", "8",
                 "--p", "8", "--n-param", "2"]) == 0
    err = capsys.readouterr().err  # the summary: the ends, the centre and the sweep's worst
    assert "dense four-term error over the whole family" in err and "worst of 5 values across the range" in err
    assert "a = 1: " in err and "1.5: " in err and "2: " in err
    side = json.loads((out / "model.json").read_text())
    assert side["training_ranges"] == {"nu": [-0.1, 0.1], "beta_param:a": [1.0, 2.0]}
    assert side["family"] == {"plant": "expression", "parameter": "a", "range": [1.0, 2.0], "fixed": {}, "beta": beta,
                              "B_nu": 0.1}
    rep = side["single_plant_report"]
    assert set(rep["dense_by_parameter"]) == {"1", "1.5", "2"} and len(rep["dense_sweep"]["values"]) == 5
    assert rep["settings"]["branch_scale"] == 0.2 and side["train"]["n_param"] == 2
    assert all(math.isfinite(v) for v in rep["dense_sweep"]["four_term"])
    assert family_of_model(load_model(out)) == FamilyRange("expression", "a", 1.0, 2.0, (), beta=beta)


@pytest.mark.slow  # ~60 s: two certified boxes and one more (quick budget), after the fit above
def test_certify_takes_the_checkpoint_over_boxes(amplitude_fit, tmp_path, capsys):
    out, _ = amplitude_fit
    rc = main(["certify", str(out), "--amplitude", "4.5:5.5", "--boxes", "2", "--quick", "--c", "1",
               "--out", str(tmp_path / "cert")])
    assert rc in (0, 1, 2)
    obj = json.loads((tmp_path / "cert.json").read_text())
    assert obj["kind"] == "family" and len(obj["boxes"]) == 2 and obj["family"]["parameter"] == "amplitude"
    assert all(b["certificate"]["command_inputs"]["box"] for b in obj["boxes"])  # the enclosed route
    capsys.readouterr()
    assert main(["certify", str(out), "--boxes", "1", "--quick", "--c", "1", "--max-seconds", "5"]) in (0, 1, 2)
    err = capsys.readouterr().err  # the range from the sidecar; the hint names the real flag
    assert "family from the checkpoint's sidecar: chebyshev amplitude 4.5:5.5" in err and "--amplitude LO:HI" in err


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


@pytest.mark.parametrize("argv, named", [
    (["--amplitude", "5.5:4.5"], "LO < HI"),
    (["--amplitude", "5:5"], "LO < HI"),
    (["--amplitude", "nan:5"], "LO < HI"),
    (["--plant", "exponential", "--a0", "2:1"], "LO < HI"),
    (["--beta", "a*(1+0.5*sin(2*x+nu))", "--beta-param", "a=2:1"], "--beta-param a"),
    (["--beta", "a*(1+0.5*sin(2*x+nu))", "--beta-param", "a=nan:2"], "--beta-param a"),
    (["--amplitude", "4.5:5.5", "--n-param", "1"], "--n-param"),
    (["--gamma", "3:4", "--n-param", "5"], "--n-param 5"),
    (["--plant", "exponential", "--n-param", "5"], "--n-param 5"),
])
def test_bad_ranges_and_node_counts_are_refused_before_any_work(tmp_path, capsys, monkeypatch, argv, named):
    import sys

    from workbench.operator import family_fit

    monkeypatch.setattr(family_fit, "fit_family", lambda *a, **k: pytest.fail("the fit started"))
    torch_loaded = "torch" in sys.modules
    assert main(["fit", str(tmp_path / "net"), *argv, "--quick"]) == 3
    err = _one_line_error(capsys)
    assert named in err, err
    assert not (tmp_path / "net").exists()
    if not torch_loaded:  # run alone: the refusal came before torch was imported
        assert "torch" not in sys.modules


def test_a_shift_range_refuses_n_param_naming_real_flags():
    from workbench.operator.family_fit import fit_family

    with pytest.raises(InputError) as exc:
        fit_family(FamilyRange("chebyshev", "gamma", 3.0, 4.0), 0.1, "/nonexistent", n_param=5)
    msg = str(exc.value)
    assert "--gamma 3:4" in msg and "--amplitude LO:HI" in msg and "--beta-param NAME=LO:HI" in msg
    assert FamilyRange("expression", "a", 1.0, 2.0, (), beta="a*x").flag == "--beta-param a=1:2"
    assert FamilyRange("exponential", "a0", 1.0, 2.0).flag == "--a0 1:2"
    assert FamilyRange("expression", "k_2", 1.0, 2.0, (), beta="k_2*x").flag_with("LO:HI") == "--beta-param k_2=LO:HI"


def test_a_family_certificate_of_one_formula_does_not_cover_another_formula(tmp_path):
    """An expression family's PASS box covers the plants of its own formula only (the family record's
    ``beta``): the same parameter name in another formula is another plant."""
    from workbench import plants
    from workbench.operator.coverage import certified_B_nu

    beta = "a*(1 + 0.5*sin(2*x + nu))"
    fam = FamilyRange("expression", "a", 1.0, 2.0, (), beta=beta)
    cert = {"kind": "family", "B_nu": 0.1, "family": fam.to_json(), "boxes": [{"range": [1.0, 2.0], "verdict": "PASS"}]}
    (tmp_path / "certificate.json").write_text(json.dumps(cert))
    assert certified_B_nu(tmp_path, plants.expression(beta, {"a": 1.5})) == (0.1, "certificate.json")
    assert certified_B_nu(tmp_path, plants.expression("a*(1 + 0.5*cos(2*x + nu))", {"a": 1.5})) is None
    assert certified_B_nu(tmp_path, plants.expression(beta, {"a": 2.5})) is None
