"""Training: the loss goes down, runs are deterministic and resumable, Sobolev weights."""

import numpy as np
import pytest
import torch

from workbench.operator import data as D
from workbench.operator import io
from workbench.operator.model import DeepONet, ModelConfig, branch_input
from workbench.operator.train import TrainConfig, term_weights, train


@pytest.fixture(scope="module")
def tiny_data():
    # A narrow range keeps |k| moderate: near γ+ν = 0 the paper's range has k(1) ≈ -5e⁵ ≈ -742.
    cfg = D.DataConfig(n_gamma=4, n_nu=25, seed=2, gamma_range=(3.0, 5.0), nu_range=(-1.0, 1.0))
    return D.generate(cfg, cache_dir=None, progress=False)


CFG = ModelConfig(branch=(101, 64, 32), trunk=(1, 32, 32), activation="tanh")


def _test_mse_of(net, data, idx):
    u = torch.from_numpy(branch_input(data.beta[idx], data.nu[idx], 99).astype(np.float32))
    t = torch.from_numpy(data.grid.astype(np.float32)).reshape(-1, 1)
    with torch.no_grad():
        return float(torch.mean((net(u, t) - torch.from_numpy(data.k[idx].astype(np.float32))) ** 2))


def test_training_lowers_the_test_loss(tiny_data):
    tc = TrainConfig(epochs=40, batch_size=10, lr=3e-3, step_size=20, seed=0)
    _, te = tiny_data.split(tc.test_fraction, tc.seed)
    torch.manual_seed(0)
    initial = _test_mse_of(DeepONet(CFG), tiny_data, te)  # the same initialisation train() uses
    res = train(CFG, tiny_data, tc, progress=False)
    assert len(res.history["test_mse_k"]) == 40
    assert res.history["test_mse_k"][-1] < 0.2 * initial
    assert res.history["train_loss"][-1] < 0.3 * res.history["train_loss"][0]
    # the recorded test MSE is the MSE of the returned model
    assert _test_mse_of(res.model.net, tiny_data, te) == pytest.approx(res.history["test_mse_k"][-1], rel=1e-5)


def test_deterministic_and_resumable(tiny_data, tmp_path):
    tc = TrainConfig(epochs=4, batch_size=10, save_every=2)
    a = train(CFG, tiny_data, tc, progress=False)
    b = train(CFG, tiny_data, tc, out_dir=tmp_path / "full", progress=False)
    train(CFG, tiny_data, TrainConfig(epochs=2, batch_size=10, save_every=2), out_dir=tmp_path / "r", progress=False)
    c = train(CFG, tiny_data, tc, out_dir=tmp_path / "r", resume=True, progress=False)
    assert c.resumed_from == 2
    assert a.history == b.history == c.history
    for pa, pc in zip(a.model.net.state_dict().values(), io.load_model(tmp_path / "r").net.state_dict().values()):
        assert torch.equal(pa, pc)
    with pytest.raises(ValueError, match="another"):
        train(CFG, tiny_data, TrainConfig(epochs=6, batch_size=10, lr=2e-3), out_dir=tmp_path / "r", resume=True,
              progress=False)
    with pytest.raises(FileNotFoundError):
        train(CFG, tiny_data, tc, out_dir=tmp_path / "none", resume=True, progress=False)


def test_sobolev_weights_and_training(tiny_data):
    tc = TrainConfig(epochs=6, batch_size=10, loss="sobolev", sobolev_terms="full", normalise=True)
    tr, _ = tiny_data.split(tc.test_fraction, tc.seed)
    w = term_weights(tiny_data, tr, tc)
    mk = np.mean(tiny_data.k[tr] ** 2)
    for q in ("k_nu", "k_x", "k_xnu"):
        assert w[q] == pytest.approx(mk / np.mean(getattr(tiny_data, q)[tr] ** 2))
    assert w["k"] == 1.0 and w["k_xnu"] < w["k_x"] < 1.0  # derivative magnitudes grow
    naive = term_weights(tiny_data, tr, TrainConfig(loss="sobolev", normalise=False))
    assert set(naive.values()) == {1.0}
    res = train(CFG, tiny_data, tc, progress=False)
    assert res.history["train_loss"][-1] < res.history["train_loss"][0]
    assert set(res.weights) == {"k", "k_nu", "k_x", "k_xnu"}


def test_bad_training_input(tiny_data):
    with pytest.raises(ValueError, match="grid"):
        train(ModelConfig(branch=(51, 8), trunk=(1, 8), grid=tuple(np.linspace(0.02, 1, 50)), nu_index=49), tiny_data,
              TrainConfig(epochs=1), progress=False)
    with pytest.raises(ValueError, match="batch_size"):
        train(CFG, tiny_data, TrainConfig(epochs=1, batch_size=1000), progress=False)
    with pytest.raises(ValueError, match="loss"):
        TrainConfig(loss="l1")
    with pytest.raises(ValueError, match="epochs"):
        TrainConfig(epochs=0)


def test_cheap_evaluation_and_optimizers(tiny_data):
    """Derivative test MSEs only every full_eval_every epochs; evaluation and the Adam variant
    do not change what is learned beyond rounding."""
    a = train(CFG, tiny_data, TrainConfig(epochs=6, batch_size=10, full_eval_every=3, save_every=6), progress=False)
    h = a.history
    assert len(h["test_mse_k"]) == 6 and h["full_eval_epoch"] == [3, 6]
    assert len(h["test_mse_k_nu"]) == len(h["test_mse_k_x"]) == 2
    b = train(CFG, tiny_data, TrainConfig(epochs=6, batch_size=10, full_eval_every=1, save_every=6), progress=False)
    assert b.history["full_eval_epoch"] == list(range(1, 7))
    assert a.history["test_mse_k"] == b.history["test_mse_k"]  # evaluation never changes the training
    assert a.history["test_mse_k_nu"][-1] == b.history["test_mse_k_nu"][-1]
    c = train(CFG, tiny_data, TrainConfig(epochs=6, batch_size=10, optimizer="loop", save_every=6), progress=False)
    assert c.history["test_mse_k"][-1] == pytest.approx(a.history["test_mse_k"][-1], rel=1e-3)
    assert "history" in a.model.metadata and len(a.model.metadata["history"]["test_mse_k"]) == 6
    with pytest.raises(ValueError):
        TrainConfig(optimizer="sgd")


def test_reversed_output_training(tiny_data):
    """output_reversed=True (the notebook's flipped targets): predict() still returns natural order."""
    import dataclasses

    rev = dataclasses.replace(CFG, output_reversed=True)
    res = train(rev, tiny_data, TrainConfig(epochs=30, batch_size=10, lr=3e-3, step_size=15), progress=False)
    _, te = tiny_data.split(0.1, 0)
    k = res.model.predict(tiny_data.beta[te], tiny_data.nu[te])
    nat = train(CFG, tiny_data, TrainConfig(epochs=30, batch_size=10, lr=3e-3, step_size=15), progress=False)
    k_nat = nat.model.predict(tiny_data.beta[te], tiny_data.nu[te])
    err_rev = np.mean((k - tiny_data.k[te]) ** 2)
    err_nat = np.mean((k_nat - tiny_data.k[te]) ** 2)
    assert err_rev == pytest.approx(res.history["test_mse_k"][-1], rel=1e-3)  # history is in natural units
    assert err_rev < 3 * err_nat + 1e-9 and res.model.metadata["input_layout"]["name"] == "paper-notebook"
