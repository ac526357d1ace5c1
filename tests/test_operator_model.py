"""DeepONet architecture, DeepXDE layout, predict() and the exact derivatives."""

import numpy as np
import pytest
import torch

from workbench import plants
from workbench.operator import deepxde
from workbench.operator.model import (
    DeepONet,
    ModelConfig,
    OperatorModel,
    branch_input,
    count_parameters,
    derivatives,
    paper_config,
    paper_grid,
    sobolev_outputs,
)


def _layer_params(sizes):
    return sum(a * b + b for a, b in zip(sizes[:-1], sizes[1:]))


def test_paper_parameter_count():
    net = DeepONet(paper_config())
    # The paper (Section X) and its notebook print 282,625.
    assert count_parameters(net) == 282_625
    assert count_parameters(net) == _layer_params((101, 512, 256, 256)) + _layer_params((1, 128, 256)) + 1


def test_branch_input_puts_nu_before_last_entry():
    beta = np.arange(100.0).reshape(1, -1) + 1.0
    u = branch_input(beta, [-7.0], 99)
    assert u.shape == (1, 101)
    assert np.array_equal(u[0, :99], beta[0, :99]) and u[0, 99] == -7.0 and u[0, 100] == beta[0, 99]
    ut = branch_input(torch.from_numpy(beta), [-7.0], 99)
    assert np.array_equal(ut.numpy(), u)


def _random_deepxde_state(rng, branch=(101, 40, 30, 20), trunk=(1, 25, 20), bias_key="b.0"):
    state = {}
    for part, sizes in (("branch", branch), ("trunk", trunk)):
        for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
            state[f"{part}.linears.{i}.weight"] = torch.tensor(rng.normal(0, 1 / np.sqrt(a), (b, a)), dtype=torch.float32)
            state[f"{part}.linears.{i}.bias"] = torch.tensor(rng.normal(0, 0.1, b), dtype=torch.float32)
    state[bias_key] = torch.tensor(0.37, dtype=torch.float32)
    return state


def _independent_forward(state, u, t, act):
    """DeepXDE's forward written from its description, in float64 numpy."""
    W = {k: v.double().numpy() for k, v in state.items()}

    def mlp(part, x, n):
        for i in range(n):
            x = x @ W[f"{part}.linears.{i}.weight"].T + W[f"{part}.linears.{i}.bias"]
            if i < n - 1:
                x = act(x)
        return x

    nb = sum(1 for k in W if k.startswith("branch.") and k.endswith(".weight"))
    nt = sum(1 for k in W if k.startswith("trunk.") and k.endswith(".weight"))
    g = mlp("branch", u, nb)
    f = act(mlp("trunk", t, nt))
    b = W["b.0"] if "b.0" in W else W["b"]
    return np.einsum("bi,ni->bn", g, f) + b


@pytest.mark.parametrize("bias_key", ["b", "b.0"])
def test_deepxde_state_dict_matches_independent_forward(tmp_path, bias_key):
    rng = np.random.default_rng(1)
    state = _random_deepxde_state(rng, bias_key=bias_key)
    path = tmp_path / "state.pt"
    torch.save(state, path)
    model = deepxde.load_deepxde(path, layout="paper-notebook", activation="relu")
    grid = paper_grid()
    beta = rng.normal(0, 3, (7, 100))
    nu = rng.uniform(-5, 5, 7)
    u = np.concatenate([beta[:, :99], nu[:, None], beta[:, 99:]], axis=1)
    ref = _independent_forward(state, u, grid[:, None], lambda z: np.maximum(z, 0))
    got = model.predict(beta, nu)
    assert got.dtype == np.float64 and got.shape == (7, 100)
    # paper-notebook targets were np.flip(kappa): predict() returns natural order.
    np.testing.assert_allclose(got, ref[:, ::-1], rtol=1e-12, atol=1e-12)
    # the float32 network itself reproduces DeepXDE's forward at float32 accuracy
    with torch.no_grad():
        out32 = model.net(torch.tensor(u, dtype=torch.float32), torch.tensor(grid[:, None], dtype=torch.float32))
    np.testing.assert_allclose(out32.numpy(), ref, rtol=1e-4, atol=1e-4)


def test_deepxde_full_checkpoint_and_bad_state_dicts(tmp_path):
    rng = np.random.default_rng(2)
    state = _random_deepxde_state(rng)
    m = deepxde.convert_state_dict({"model_state_dict": state, "optimizer_state_dict": {"state": {}}})
    assert m.config.branch == (101, 40, 30, 20) and m.config.trunk == (1, 25, 20)
    with pytest.raises(ValueError, match="b.1|single-output"):
        deepxde.convert_state_dict({**state, "b.1": torch.tensor(0.0)})
    bad = dict(state)
    bad["branch.linears.1.weight"] = torch.zeros(30, 41)
    with pytest.raises(ValueError, match="inputs"):
        deepxde.convert_state_dict(bad)
    with pytest.raises(ValueError, match="keys"):
        deepxde.convert_state_dict({**state, "extra.weight": torch.zeros(2)})
    with pytest.raises(ValueError, match="branch input"):
        deepxde.convert_state_dict(_random_deepxde_state(rng, branch=(50, 20), trunk=(1, 20)))
    with pytest.raises(ValueError, match="layout"):
        deepxde.convert_state_dict(state, layout="nope")


def _smooth_model(activation="tanh", reversed_=False, seed=0):
    torch.manual_seed(seed)
    cfg = ModelConfig(branch=(101, 48, 32), trunk=(1, 40, 32), activation=activation,
                      output_reversed=reversed_)
    return OperatorModel(cfg)


def _beta_at(plant, grid, nu):
    return plant.samples(grid, [nu])["beta"]


@pytest.mark.parametrize("activation,reversed_", [("tanh", False), ("silu", False), ("tanh", True)])
def test_derivatives_match_finite_differences(activation, reversed_):
    model = _smooth_model(activation, reversed_)
    plant = plants.chebyshev(4.2)
    grid = model.grid
    nus = np.array([-1.3, 0.4, 2.2])
    x = np.array([0.05, 0.31, 0.5, 0.77, 0.95])
    d = derivatives(model, plant, nus, x)
    h = 1e-5

    def K(nu, xx):
        return model.predict_at(_beta_at(plant, grid, nu), [nu], xx)[0]

    for i, nu in enumerate(nus):
        np.testing.assert_allclose(d["k"][i], K(nu, x), rtol=1e-13, atol=1e-13)
        fd_nu = (K(nu + h, x) - K(nu - h, x)) / (2 * h)
        fd_x = (K(nu, x + h) - K(nu, x - h)) / (2 * h)
        fd_xnu = (K(nu + h, x + h) - K(nu + h, x - h) - K(nu - h, x + h) + K(nu - h, x - h)) / (4 * h * h)
        scale = lambda a: 1e-7 * max(1.0, np.max(np.abs(a)))  # noqa: E731
        assert np.max(np.abs(d["k_nu"][i] - fd_nu)) < scale(fd_nu)
        assert np.max(np.abs(d["k_x"][i] - fd_x)) < scale(fd_x)
        assert np.max(np.abs(d["k_xnu"][i] - fd_xnu)) < 1e3 * scale(fd_xnu)  # h² in the denominator


def test_forward_tangents_agree_with_torch_autograd():
    """The explicit tangents equal torch.func.jvp (an independent AD implementation)."""
    model = _smooth_model("silu")
    net = model.net64()
    rng = np.random.default_rng(3)
    u = torch.tensor(rng.normal(size=(5, 101)))
    du = torch.tensor(rng.normal(size=(5, 101)))
    y, dy = net.branch.forward_tangent(u, du)
    y2, dy2 = torch.func.jvp(net.branch, (u,), (du,))
    torch.testing.assert_close(y, y2, rtol=1e-13, atol=1e-13)
    torch.testing.assert_close(dy, dy2, rtol=1e-12, atol=1e-12)
    t = torch.linspace(0, 1, 9, dtype=torch.float64).reshape(-1, 1)
    f, ft = net.trunk_features_tangent(t)
    f2, ft2 = torch.func.jvp(net.trunk_features, (t,), (torch.ones_like(t),))
    torch.testing.assert_close(ft, ft2, rtol=1e-12, atol=1e-12)


def test_training_outputs_equal_certification_derivatives():
    """What the Sobolev loss fits (sobolev_outputs) is what derivatives() reports."""
    model = _smooth_model("tanh")
    plant = plants.chebyshev(6.0)
    nus = np.array([-2.0, 1.0])
    s = plant.samples(model.grid, nus)
    u = torch.from_numpy(branch_input(s["beta"], nus, 99))
    du = torch.from_numpy(branch_input(s["beta_nu"], np.ones(2), 99))
    t = torch.from_numpy(model.grid).reshape(-1, 1)
    with torch.no_grad():
        out = sobolev_outputs(model.net64(), u, du, t, want_x=True)
    d = derivatives(model, plant, nus)
    for q in ("k", "k_nu", "k_x", "k_xnu"):
        np.testing.assert_allclose(out[q].numpy(), d[q], rtol=1e-12, atol=1e-12)


def test_predict_is_batched_and_consistent():
    model = _smooth_model("relu")
    plant = plants.chebyshev(3.0)
    nus = np.linspace(-2, 2, 6)
    beta = plant.samples(model.grid, nus)["beta"]
    many = model.predict(beta, nus)
    one = np.vstack([model.predict(beta[i : i + 1], nus[i : i + 1]) for i in range(6)])
    np.testing.assert_allclose(many, one, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(model.predict_at(beta, nus, model.grid), many, rtol=1e-13, atol=1e-13)


def test_predict_rejects_bad_input():
    model = _smooth_model()
    beta = np.zeros((2, 100))
    with pytest.raises(ValueError, match=r"beta must have shape \(m, 100\)"):
        model.predict(np.zeros((2, 99)), [0.0, 0.0])
    with pytest.raises(ValueError, match="nu must have shape"):
        model.predict(beta, [0.0])
    with pytest.raises(ValueError, match="beta contains NaN"):
        model.predict(np.full((2, 100), np.nan), [0.0, 0.0])
    with pytest.raises(ValueError, match="nu contains NaN"):
        model.predict(beta, [0.0, np.inf])
    with pytest.raises(ValueError, match="x must be"):
        model.predict_at(beta, [0.0, 0.0], [0.5, 1.5])


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"branch": (100, 256)}, "branch input size"),
        ({"trunk": (2, 8), "branch": (101, 8)}, "trunk input size"),
        ({"trunk": (1, 7), "branch": (101, 8)}, "output sizes"),
        ({"activation": "sigmoid"}, "activation"),
        ({"nu_index": 101}, "nu_index"),
        ({"grid": (0.5, 0.2), "branch": (3, 256, 256)}, "grid"),
    ],
)
def test_model_config_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ModelConfig(**kwargs)
