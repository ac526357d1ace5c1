"""The rounding allowance of the network as it is run (workbench.certify.float_error, issue 41).

Independent checks: torch's own float32/float64 evaluations (the allowance must contain every
difference from the float64 evaluation, with no slack), a single layer against an exact
rational evaluation, torch's tanh against float64, and the deployed lower bound against the
reference kernel solver.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import torch

from workbench import plants
from workbench.certify import float_error as fe
from workbench.certify.arith.intervals import Enclosure
from workbench.certify.enclose.plant_forms import beta_family
from workbench.errors import InputError
from workbench.operator.io import load_model
from workbench.operator.model import DeepONet, ModelConfig, OperatorModel, derivatives_from_samples

G3 = "models/chebyshev_g3_fullkernel"
TERMS = ("k", "k_nu", "k_x", "k_xnu")


@pytest.fixture(scope="module")
def g3():
    return load_model(G3)


def _sampled_difference(model, plant, W, dtype, seed=0, n_nu=23, n_x=97):
    """max |q(dtype) − q(float64)| over random (x, ν) with |ν| ≤ W, per quantity."""
    rng = np.random.default_rng(seed)
    nus = np.r_[-W, W, rng.uniform(-W, W, n_nu - 2)]
    xs = np.r_[0.0, 1.0, rng.uniform(0, 1, n_x - 2)]
    s = plant.samples(model.grid, nus)
    lo = derivatives_from_samples(model, s["beta"], s["beta_nu"], nus, xs, dtype=dtype)
    hi = derivatives_from_samples(model, s["beta"], s["beta_nu"], nus, xs)
    return {q: float(np.max(np.abs(lo[q] - hi[q]))) for q in TERMS}


def test_torch_tanh_float32_within_the_assumed_ulps():
    """The one accuracy assumption: torch's float32 tanh within TANH_ULPS ulp of tanh (float64 as the
    reference, itself accurate to ~1e-16), on 2·10^6 arguments across the range, tiny ones included."""
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(-12, 12, 10**6), rng.standard_normal(5 * 10**5) * 1e-2,
                        10.0 ** rng.uniform(-38, 1, 5 * 10**5)]).astype(np.float32)
    y = torch.tanh(torch.from_numpy(x)).numpy().astype(np.float64)
    ref = np.tanh(x.astype(np.float64))
    ulp = np.maximum(np.spacing(np.abs(ref).astype(np.float32)).astype(np.float64), 2.0**-149)
    assert float(np.max(np.abs(y - ref) / ulp)) <= fe.TANH_ULPS
    assert float(np.max(np.abs(y))) <= 1.0


@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_allowance_contains_the_evaluation_of_the_shipped_network(g3, dtype):
    """|fl(q̂) − q̂| ≤ E_q at random points: the float64 evaluation stands for q̂ (its own error is
    bounded by the float64 allowance, added)."""
    plant = plants.from_spec("chebyshev:3")
    fam, params = beta_family(plant)
    a = fe.allowance(g3, fam, params, 0.1, dtype)
    a64 = fe.allowance(g3, fam, params, 0.1, "float64")
    diff = _sampled_difference(g3, plant, 0.1, dtype)
    for q in TERMS:
        assert diff[q] <= a.allowance[q] + (a64.allowance[q] if dtype == "float32" else 0.0), q
    if dtype == "float32":  # the float32 evaluation really is off (the network cancels ~1e3 coefficients)
        assert diff["k"] > 1e-5


def _small_net(activation: str, reversed_: bool, seed: int = 3) -> OperatorModel:
    grid = tuple(np.linspace(0.05, 1.0, 12).tolist())
    cfg = ModelConfig(branch=(13, 9, 7), trunk=(1, 8, 7), activation=activation, grid=grid, nu_index=6,
                      output_reversed=reversed_)
    torch.manual_seed(seed)
    net = DeepONet(cfg)
    with torch.no_grad():
        for p in net.parameters():
            p.mul_(3.0)  # large pre-activations: switching ReLUs, saturating tanh
        net.b.fill_(0.7)
    return OperatorModel(cfg, net)


@pytest.mark.parametrize("activation,reversed_", [("relu", False), ("tanh", True), ("relu", True)])
def test_allowance_contains_small_networks(activation, reversed_):
    """ReLU (exact activation, slopes that may switch) and a reversed-output trunk (t = c − x)."""
    model = _small_net(activation, reversed_)
    plant = plants.from_spec("chebyshev:3")
    fam, params = beta_family(plant)
    a = fe.allowance(model, fam, params, 0.3, "float32", n_nu=8, n_x=16)
    a64 = fe.allowance(model, fam, params, 0.3, "float64", n_nu=8, n_x=16)
    diff = _sampled_difference(model, plant, 0.3, "float32", seed=5)
    for q in TERMS:
        assert diff[q] <= a.allowance[q] + a64.allowance[q], q


def test_one_layer_against_exact_rationals():
    """z = x Wᵀ + b in float32 (torch) against the exact rational value: inside the bound, for a long
    dot product of same-sign terms whose rounding errors do not cancel (breaks if γ_{n+1} is dropped)."""
    fmt = fe.float_format("float32")
    rng = np.random.default_rng(7)
    n = 4000
    W = rng.uniform(0.1, 1.0, (3, n)).astype(np.float32).astype(np.float64)
    b = rng.uniform(0, 1, 3).astype(np.float32).astype(np.float64)
    x = rng.uniform(0.1, 1.0, (2, n)).astype(np.float32).astype(np.float64)
    track = fe._Track(Enclosure.point(x), np.zeros_like(x), Enclosure.point(np.zeros_like(x)), np.zeros_like(x))
    out = fe._linear(track, W, b, fmt, True)
    lin = torch.nn.Linear(n, 3)
    with torch.no_grad():
        lin.weight.copy_(torch.from_numpy(W))
        lin.bias.copy_(torch.from_numpy(b))
        z32 = lin(torch.from_numpy(x).float()).double().numpy()
    worst = 0.0
    for i in range(2):
        for j in range(3):
            exact = sum(Fraction(float(W[j, k])) * Fraction(float(x[i, k])) for k in range(n)) + Fraction(float(b[j]))
            err = abs(Fraction(float(z32[i, j])) - exact)
            assert err <= Fraction(float(out.ex[i, j]))
            worst = max(worst, float(err) / float(out.ex[i, j]))
    assert worst > 1e-4  # the bound is not vacuous by orders of magnitude here


def test_deployed_lower_is_a_real_float32_error(g3):
    """The shipped γ = 3 network run in float32: the four-term error at the deployed lower's point,
    measured against the reference solver (Romberg, ~1e-11), is at least the lower bound — and above
    the network's best ε* (3.7e-3): exact PASS (the shipped certificate), float32 FAIL."""
    from workbench.certify.enclose.kernel_provider import kernel_provider
    from workbench.kernels import solve_kernel

    plant = plants.from_spec("chebyshev:3")
    kern = kernel_provider(plant, 0.1)
    sums = {"full-kernel": TERMS}
    low = fe.deployed_lower(g3, plant, kern, 0.1, "float32", sums=sums)
    value, (x, nu) = low["full-kernel"]
    assert value > 3.8e-3
    ref = solve_kernel(plant, [nu], n=2048, method="reference")
    i = int(round(x * 2048))
    assert abs(ref.x[i] - x) < 1e-15
    xs, nus = fe.lower_grid(0.1)  # the same batched call (float results depend on the batch's shape)
    s = plant.samples(g3.grid, nus)
    ev = derivatives_from_samples(g3, s["beta"], s["beta_nu"], nus, xs, dtype="float32")
    j, ix = int(np.argmin(np.abs(nus - nu))), int(np.argmin(np.abs(xs - x)))
    measured = sum(abs(float(ev[q][j, ix]) - float(getattr(ref, q)[0, i])) for q in TERMS)
    assert measured >= value - 1e-8
    assert measured <= value * 1.001 + 1e-8  # and it is that error, not a loose bound


def test_deployed_bounds_widen_the_upper_and_keep_sound_lowers():
    from workbench.certify.search.branch_bound import Bound, SupBounds

    sb = SupBounds({"k": Bound(1.0, 2.0, (0.5, 0.0)), "k_nu": Bound(0.5, 0.6, (0.1, 0.0))},
                   {"gain-only": Bound(1.6, 2.5, (0.5, 0.0))}, 10, (), 2, False, 1.0)
    allow = fe.RoundingAllowance("float32", 2.0**-24, {"k": 0.25, "k_nu": 1.0}, (1, 1), True)
    got = fe.deployed_bounds(sb, allow, {"k": (0.2, (0.3, 0.0)), "k_nu": (0.9, (0.2, 0.05)),
                                         "gain-only": (0.1, (0.0, 0.0))}, {"gain-only": ("k", "k_nu")})
    assert got.terms["k"].upper >= 2.25 and got.terms["k"].lower == 0.75  # 1.0 − 0.25 beats the real 0.2
    assert got.terms["k_nu"].lower == 0.9 and got.terms["k_nu"].argmax == (0.2, 0.05)  # the real one wins
    assert got.sums["gain-only"].upper >= 3.75 and got.sums["gain-only"].lower == pytest.approx(0.35)


def test_bad_arithmetic_and_activation_are_refused():
    model = _small_net("tanh", False)
    fam, params = beta_family(plants.from_spec("chebyshev:3"))
    with pytest.raises(InputError, match="arithmetic must be one of"):
        fe.allowance(model, fam, params, 0.1, "float16")
    with pytest.raises(InputError, match="W"):
        fe.allowance(model, fam, params, float("nan"), "float32")
    silu = OperatorModel(ModelConfig(branch=(13, 4, 3), trunk=(1, 4, 3), activation="silu",
                                     grid=tuple(np.linspace(0.05, 1, 12).tolist()), nu_index=6))
    with pytest.raises(InputError, match="tanh and ReLU"):
        fe.allowance(silu, fam, params, 0.1, "float32")


def test_activation_step_against_torch():
    """One tanh step on exact float32 inputs (E_z = 0): torch's float32 a = tanh(z), slope 1 − a·a and
    tangent slope·dz against float64 (exact to ~1e-16 here) — inside the bounds, which are not 0
    (breaks if the tanh rounding or the slope/product rounding terms are dropped)."""
    fmt = fe.float_format("float32")
    rng = np.random.default_rng(11)
    z = rng.uniform(-4, 4, (64, 50)).astype(np.float32).astype(np.float64)
    dz = rng.uniform(-3, 3, z.shape).astype(np.float32).astype(np.float64)
    t = fe._Track(Enclosure.point(z), np.zeros_like(z), Enclosure.point(dz), np.zeros_like(z))
    out = fe._activation(t, "tanh", fmt)
    a32 = torch.tanh(torch.from_numpy(z).float())
    d32 = ((1.0 - a32 * a32) * torch.from_numpy(dz).float()).double().numpy()
    a64 = np.tanh(z)
    d64 = (1.0 - a64 * a64) * dz
    assert np.all(np.abs(a32.double().numpy() - a64) <= out.ex)
    assert np.all(np.abs(d32 - d64) <= out.edx)
    assert float(np.max(np.abs(a32.double().numpy() - a64))) > 0 and float(np.max(np.abs(d32 - d64))) > 0


def test_certify_cli_float32_fails_the_shipped_network_and_check_reproduces(tmp_path, capsys):
    """End to end: `certify --arithmetic float32` on the shipped γ = 3 network (exact PASS, shipped
    certificate) is a FAIL from real float32 evaluations, its certificate records the allowance,
    its page says so, and `--check` re-derives every number."""
    import json

    from workbench.cli import main

    out = tmp_path / "c32"
    code = main(["certify", G3, "--plant", "chebyshev", "--gamma", "3", "--B-nu", "0.1", "--approach", "full-kernel",
                 "--c", "1.718", "--arithmetic", "float32", "--quick", "--out", str(out)])
    assert code == 1
    obj = json.loads((tmp_path / "c32.json").read_text())
    assert obj["command_inputs"]["arithmetic"] == "float32" and obj["rounding"]["arithmetic"] == "float32"
    s = obj["sums"]["full-kernel"]
    assert float(obj["per_c"][0]["eps_star"]["value"]) < 3.8e-3 < s["lower"]  # FAIL from the lower bound
    assert obj["per_c"][0]["verdict"] == "FAIL" and s["upper"] > sum(obj["rounding"]["allowance"].values())
    assert "arithmetic: **float32**" in (tmp_path / "c32.md").read_text()
    assert main(["certify", "--check", str(tmp_path / "c32.json")]) == 0


def test_predict_float32_warns_naming_the_certificates(capsys):
    import json

    from workbench.cli import main

    assert main(["predict", G3, "--plant", "chebyshev", "--gamma", "3", "--nu", "0.05", "--dtype", "float32",
                 "--json"]) == 0
    cap = capsys.readouterr()
    got = json.loads(cap.out)
    assert "no certificate next to it covers float32 inference (certificate_printed.json (arithmetic exact)" in cap.err
    assert got["dtype"] == "float32" and got["in_training_box"] is True and len(got["warnings"]) == 1
    assert main(["predict", G3, "--plant", "chebyshev", "--gamma", "3", "--nu", "0.05"]) == 0
    assert "covers" not in capsys.readouterr().err  # float64: covered by the exact certificates


def test_python_model_warns_once_for_an_uncovered_dtype(g3):
    from workbench.operator.io import load_model

    m = load_model(G3)
    s = plants.from_spec("chebyshev:3").samples(m.grid, np.array([0.0]))
    with pytest.warns(UserWarning, match="covers float32"):
        k32 = m(s["beta"], np.array([0.0]), dtype="float32")
    import warnings as w

    with w.catch_warnings():
        w.simplefilter("error")
        m(s["beta"], np.array([0.0]), dtype="float32")  # once per model and dtype
        k64 = m(s["beta"], np.array([0.0]))
    assert 0 < float(np.max(np.abs(k32 - k64))) < 1e-2


def test_fit_selection_for_float32_deployment():
    """fit --deploy float32: among candidates near the best float32-evaluated error, the most accurate
    in float64; --deploy float64 (the default): the most accurate as stored."""
    from workbench.operator.single_plant import select_candidate

    cands = [{"validation_four_term_float32": 4e-7, "validation_four_term_float32_eval": 2e-2},   # shipped-like
             {"validation_four_term_float32": 3e-4, "validation_four_term_float32_eval": 4.6e-3},
             {"validation_four_term_float32": 2.3e-3, "validation_four_term_float32_eval": 4.4e-3},
             {"validation_four_term_float32": 5e-1, "validation_four_term_float32_eval": 5e-1}]
    assert select_candidate(cands, "float64") == 0
    assert select_candidate(cands, "float32") == 1  # 4.6e-3 ≤ 1.1 × 4.4e-3, and 3e-4 beats 2.3e-3 in float64
    with pytest.raises(ValueError, match="deploy"):
        select_candidate(cands, "float16")


@pytest.mark.slow
def test_family_certify_float32_records_the_arithmetic_and_check_reproduces(tmp_path):
    """A family range in float32 (about 1 min): every box's certificate and the family's
    command_inputs record the arithmetic, and --check replays it."""
    import json

    from workbench.cli import main

    out = tmp_path / "fam"
    code = main(["certify", "models/chebyshev_family_g3-4", "--plant", "chebyshev", "--gamma", "3:3.25", "--boxes", "1",
                 "--approach", "full-kernel", "--c", "1.5", "--arithmetic", "float32", "--quick", "--out", str(out)])
    obj = json.loads((tmp_path / "fam.json").read_text())
    assert code == 1 and obj["command_inputs"]["arithmetic"] == "float32"
    box = obj["boxes"][0]["certificate"]
    assert box["rounding"]["arithmetic"] == "float32" and box["sums"]["full-kernel"]["lower"] > 0.1
    assert main(["certify", "--check", str(tmp_path / "fam.json")]) == 0
