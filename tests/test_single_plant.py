"""Single-plant full-kernel DeepONet: exact output-layer solve, float32 rounding, runs, checkpoints."""

import copy
import json
import pathlib

import numpy as np
import pytest
import torch

from workbench import plants
from workbench.operator import io
from workbench.operator import single_plant as sp
from workbench.operator.model import DeepONet, ModelConfig, derivatives

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _one_thread():
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)


def _tiny_net(seed: int) -> DeepONet:
    grid = tuple(np.linspace(0.1, 1.0, 8).tolist())
    cfg = ModelConfig(branch=(9, 6, 5), trunk=(1, 6, 5), activation="tanh", grid=grid, nu_index=7)
    torch.manual_seed(seed)
    net = DeepONet(cfg).double()
    with torch.no_grad():
        for prm in net.parameters():
            prm.normal_(0.0, 1.0)
    return net


def _tiny_inputs(seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    u = torch.randn(7, 9, generator=g, dtype=torch.float64)
    du = torch.randn(7, 9, generator=g, dtype=torch.float64)
    t = torch.linspace(0.0, 1.0, 23, dtype=torch.float64).reshape(-1, 1)
    return u, du, t


def _targets(net, u, du, t) -> dict:
    with torch.no_grad():
        return {q: v.numpy().copy() for q, v in sp.outputs(net, u, du, t).items()}


def _sse(net, u, du, t, targets, weights) -> float:
    out = _targets(net, u, du, t)
    return sum(weights[q] * float(np.sum((out[q] - targets[q]) ** 2)) for q in sp.TERMS)


def test_outputs_agree_with_project_sobolev_outputs():
    from workbench.operator.model import sobolev_outputs

    net = _tiny_net(1)
    u, du, t = _tiny_inputs()
    ours = _targets(net, u, du, t)
    with torch.no_grad():
        theirs = sobolev_outputs(net, u, du, t, want_x=True)
    for q in sp.TERMS:
        np.testing.assert_allclose(ours[q], theirs[q].numpy(), rtol=0, atol=1e-12)


def test_reduced_problem_is_exact():
    """OutputLayerLS.loss(m) is the weighted sum of squares over the whole grid, for any m."""
    net = _tiny_net(2)
    u, du, t = _tiny_inputs()
    targets = _targets(_tiny_net(3), u, du, t)
    weights = {"k": 1.0, "k_nu": 0.5, "k_x": 2.0, "k_xnu": 0.25}
    ls = sp.output_layer_problem(net, u, du, t, targets, weights)
    rng = np.random.default_rng(0)
    for _ in range(3):
        m = rng.normal(size=ls.n_unknowns)
        sp._set_last_layer(net, *ls.unpack(m))
        direct = _sse(net, u, du, t, targets, weights)
        assert ls.loss(m) == pytest.approx(direct, rel=1e-10)
        np.testing.assert_array_equal(ls.pack(*ls.unpack(m)), m)


def test_least_squares_recovers_an_exactly_representable_target():
    """Target = a DeepONet with the same hidden layers: the solve must reproduce it to 1e-8."""
    teacher = _tiny_net(4)
    student = copy.deepcopy(teacher)
    sp._set_last_layer(student, np.zeros((5, 6)), np.zeros(5), 0.0)
    u, du, t = _tiny_inputs()
    targets = _targets(teacher, u, du, t)
    fit = sp.fit_output_layer(student, u, du, t, targets)
    assert fit["loss_before"] > 1.0
    assert fit["loss_after"] < 1e-16 * fit["loss_before"]
    got = _targets(student, u, du, t)
    for q in sp.TERMS:
        assert np.max(np.abs(got[q] - targets[q])) <= 1e-8, q
    last_t, last_s = teacher.branch.linears[-1], student.branch.linears[-1]
    np.testing.assert_allclose(last_s.weight.detach().numpy(), last_t.weight.detach().numpy(), atol=1e-8)
    np.testing.assert_allclose(float(student.b.detach()), float(teacher.b.detach()), atol=1e-8)


def test_least_squares_strictly_lowers_the_loss_and_is_optimal():
    net = _tiny_net(5)
    u, du, t = _tiny_inputs()
    targets = _targets(_tiny_net(6), u, du, t)  # other hidden layers: not representable
    weights = {q: 1.0 for q in sp.TERMS}
    before = _sse(net, u, du, t, targets, weights)
    fit = sp.fit_output_layer(net, u, du, t, targets, weights)
    after = _sse(net, u, du, t, targets, weights)
    assert fit["loss_before"] == pytest.approx(before, rel=1e-10)
    assert fit["loss_after"] == pytest.approx(after, rel=1e-10)
    assert after < 0.9 * before
    ls, m = fit["problem"], fit["solution"]
    rng = np.random.default_rng(1)
    for _ in range(5):  # any other output layer is worse
        assert ls.loss(m + 1e-3 * rng.normal(size=m.size)) > ls.loss(m)


def test_babai_rounding_is_float32_and_no_worse_than_naive():
    net = _tiny_net(7)
    u, du, t = _tiny_inputs()
    targets = _targets(_tiny_net(8), u, du, t)
    ls = sp.output_layer_problem(net, u, du, t, {q: v for q, v in targets.items()}, {q: 1.0 for q in sp.TERMS})
    ridge = 1e-20
    m64 = ls.solve(ridge=ridge)
    m32 = sp.babai_round(ls, m64, ridge)
    np.testing.assert_array_equal(m32, m32.astype(np.float32).astype(np.float64))
    naive = m64.astype(np.float32).astype(np.float64)
    assert ls.loss(m32) <= ls.loss(naive) * (1 + 1e-12)
    assert ls.loss(m32) <= ls.loss(m64) * (1 + 1e-6) + 1e-12
    with pytest.raises(ValueError):
        sp.babai_round(ls, m64, 0.0)


QUICK = dict(widths=(8, 8), p=8, n_x=40, n_nu=9, eval_n=33, ridges=(1e-24, 1e-20), epochs=4, ls_every=2)


@pytest.fixture(scope="module")
def quick_run():
    torch.set_num_threads(1)
    plant = plants.exponential()
    return plant, sp.train_single_plant(plant, 0.1, seed=3, **QUICK)


def test_quick_run_is_deterministic_for_a_seed(quick_run):
    plant, (model, report) = quick_run
    model2, report2 = sp.train_single_plant(plant, 0.1, seed=3, **QUICK)
    s1, s2 = model.net.state_dict(), model2.net.state_dict()
    assert s1.keys() == s2.keys()
    for k in s1:
        assert torch.equal(s1[k], s2[k]), k
    assert report["dense"] == report2["dense"]
    assert report["adam_steps"] == 4
    model3, _ = sp.train_single_plant(plant, 0.1, seed=4, **QUICK)
    assert not torch.equal(s1["trunk.linears.0.weight"], model3.net.state_dict()["trunk.linears.0.weight"])


def test_quick_run_report(quick_run):
    plant, (model, report) = quick_run
    d = report["dense"]
    assert (d["n_x"], d["n_nu"]) == (33, 33)
    for q in (*sp.TERMS, "four_term", "two_term"):
        assert np.isfinite(d[q]) and d[q] >= 0
    assert d["four_term"] >= max(d[q] for q in sp.TERMS)
    assert d["four_term"] <= d["k"] + d["k_nu"] + d["k_x"] + d["k_xnu"] + 1e-15
    zero = sp.sup_errors({q: np.zeros(1) for q in sp.TERMS}, sp.kernel_targets(plant, [0.1], 32))["four_term"]
    assert d["four_term"] < 0.05 * zero  # a tiny network (p = 8), but the fit is real
    assert d["crosscheck_max_diff"] <= 1e-10
    assert d["closed_form"]["four_term"] == pytest.approx(d["four_term"], rel=1e-3, abs=1e-12)
    assert d["reference_vs_closed_form"] < 1e-11
    assert model.net.branch.linears[0].weight.dtype == torch.float32
    assert report["final_solve"]["ridge"] in QUICK["ridges"]
    json.dumps(report, allow_nan=False)


def test_saved_model_reloads_and_predicts_identically(quick_run, tmp_path):
    plant, (model, report) = quick_run
    d = sp.save(model, report, tmp_path / "m", command=["python", "-m", "workbench.operator.single_plant"])
    loaded = io.load_model(d)
    nus = np.linspace(-0.1, 0.1, 11)
    np.testing.assert_array_equal(loaded.predict_plant(plant, nus), model.predict_plant(plant, nus))
    x = np.linspace(0.0, 1.0, 17)
    a, b = derivatives(loaded, plant, nus, x), derivatives(model, plant, nus, x)
    for q in sp.TERMS:
        np.testing.assert_array_equal(a[q], b[q])
    for name, v in model.net.state_dict().items():
        assert torch.equal(loaded.net.state_dict()[name], v), name
    side = json.loads((d / "model.json").read_text())
    assert side["single_plant_report"]["dense"]["four_term"] == report["dense"]["four_term"]
    assert side["single_plant_report"]["command"][:3] == ["python", "-m", "workbench.operator.single_plant"]
    assert side["training_ranges"]["nu"] == [-0.1, 0.1]
    again = sp.dense_sup_errors(loaded, plant, 0.1, QUICK["eval_n"])
    assert again["four_term"] == report["dense"]["four_term"]


def test_branch_scale_multiplies_the_first_branch_layer_only(quick_run):
    """branch_scale 0.5 (a power of two: exact through the float32 rounding) halves the first
    branch layer of the same draw and leaves every other hidden layer as it was (no Adam steps)."""
    plant = quick_run[0]
    kw = QUICK | {"epochs": 0}
    model, report = sp.train_single_plant(plant, 0.1, seed=3, **kw)
    half, rep = sp.train_single_plant(plant, 0.1, seed=3, branch_scale=0.5, **kw)
    assert rep["settings"]["branch_scale"] == 0.5 and report["settings"]["branch_scale"] == 1.0
    a, b = model.net.state_dict(), half.net.state_dict()
    for name in ("branch.linears.0.weight", "branch.linears.0.bias"):
        assert torch.equal(b[name], 0.5 * a[name]), name
    assert not torch.equal(b["branch.linears.0.weight"], a["branch.linears.0.weight"])
    last = f"branch.linears.{len(model.net.branch.linears) - 1}."
    for name in a:
        if not name.startswith(("branch.linears.0.", last)) and name != "b":
            assert torch.equal(a[name], b[name]), name
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="branch_scale"):
            sp.train_single_plant(plant, 0.1, branch_scale=bad, **kw)


def test_cli_writes_a_loadable_checkpoint(tmp_path):
    out = tmp_path / "cli"
    rc = sp.main(["--plant", "exponential", "--B-nu", "0.1", "--out", str(out), "--seed", "1",
                  "--widths", "6", "6", "--p", "6", "--n-x", "30", "--n-nu", "7", "--quiet"])
    assert rc == 0
    m = io.load_model(out)
    assert m.config.branch == (101, 6, 6, 6) and m.config.trunk == (1, 6, 6, 6)
    rep = m.metadata["single_plant_report"]
    assert rep["seed"] == 1 and "--B-nu" in rep["command"]
    assert m.metadata["result"]["dense_four_term"] == rep["dense"]["four_term"]


def test_bad_arguments():
    with pytest.raises(ValueError):
        sp.train_single_plant(plants.exponential(), 0.0)
    with pytest.raises(ValueError):
        sp.train_single_plant(plants.exponential(), 0.1, weights=("bogus",))
    with pytest.raises(ValueError):
        sp.train_single_plant(plants.exponential(), 0.1, ridges=(0.0,))


@pytest.mark.parametrize(
    "name, plant, bound",
    [("chebyshev_g3_fullkernel", plants.chebyshev(3.0), 1e-4), ("exponential_fullkernel", plants.exponential(), 1e-5)],
)
def test_trained_artefacts_meet_their_targets(name, plant, bound):
    path = ROOT / "models" / name
    if not (path / "model.json").is_file():
        pytest.skip(f"artefact {path} not built")
    model = io.load_model(path)
    assert (path / "weights.safetensors").stat().st_size < 1_000_000
    B = model.metadata["training_ranges"]["nu"][1]
    d = sp.dense_sup_errors(model, plant, B, 129)  # another grid than the one in the report
    assert d["four_term"] < bound
    assert model.metadata["single_plant_report"]["dense"]["four_term"] < bound


def test_the_one_network_family_artefact_is_accurate_over_the_whole_range():
    """models/chebyshev_family_g3-8 (one network for every γ ∈ [3, 8], branch 128 × 128, branch
    scale 0.5): blind to ν, and at seeded γ over the range and at its ends its dense error against
    the reference solver, on another grid than its fit's, is below 3e-4 — half the smallest box ε*
    of the printed full-kernel constants over the range (6.0e-4 at γ ∈ [7.5, 8], c = 1.72)."""
    from workbench.operator.family import family_of_model, nu_blind

    path = ROOT / "models" / "chebyshev_family_g3-8"
    if not (path / "model.json").is_file():
        pytest.skip(f"artefact {path} not built")
    model = io.load_model(path)
    assert (path / "weights.safetensors").stat().st_size < 1_000_000
    assert nu_blind(model)
    fam = family_of_model(model)
    assert (fam.plant, fam.parameter, fam.lo, fam.hi) == ("chebyshev", "gamma", 3.0, 8.0)
    assert model.config.branch == (101, 128, 128, 40) and model.config.trunk == (1, 64, 64, 40)
    assert model.metadata["single_plant_report"]["settings"]["branch_scale"] == 0.5
    gammas = [3.0, 8.0, *np.random.default_rng(2208).uniform(3.0, 8.0, 3)]
    for g in gammas:
        d = sp.dense_sup_errors(model, plants.chebyshev(float(g)), 0.1, 65)
        assert d["four_term"] < 3e-4, (g, d["four_term"])
