"""End-to-end --quick runs of train / predict / evaluate / import-deepxde through the CLI."""

import json

import numpy as np
import torch

from workbench import plants
from workbench.cli import main
from workbench.kernels import solve_kernel
from workbench.operator import io


def _json(capsys):
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1, out
    return json.loads(out[0])


def test_train_predict_evaluate(tmp_path, capsys):
    model = tmp_path / "m"
    assert main(["train", "--quick", "--out", str(model), "--no-cache", "--json"]) == 0
    s = _json(capsys)
    assert s["epochs"] == 3 and np.isfinite(s["final"]["test_mse_k"])
    assert main(["train", "--quick", "--out", str(model), "--no-cache", "--epochs", "4", "--resume", "--json"]) == 0
    assert _json(capsys)["resumed_from"] == 3

    assert main(["predict", str(model), "--plant", "chebyshev", "--gamma", "3", "--nu", "0.4", "--json"]) == 0
    p = _json(capsys)
    m = io.load_model(model)
    np.testing.assert_allclose(p["x"], m.grid)
    np.testing.assert_allclose(p["k"], m.predict_plant(plants.chebyshev(3.0), [0.4])[0], rtol=1e-15)

    assert main(["evaluate", str(model), "--quick", "--json"]) == 0
    e = _json(capsys)
    assert set(e["terms"]) == {"k", "k_nu", "k_x", "k_xnu"} and e["n_samples"] == 10
    # the reported MSE of k equals an independent computation against the solver
    cfg = e["data"]
    rng = np.random.default_rng(cfg["seed"])
    gammas = rng.uniform(*cfg["gamma_range"], size=cfg["n_gamma"])
    nus = rng.uniform(*cfg["nu_range"], size=(cfg["n_gamma"], cfg["n_nu"]))
    sq = []
    for g, row in zip(gammas, nus):
        plant = plants.chebyshev(g)
        ref = solve_kernel(plant, row, n=1600, method="reference", quantities=("k",)).k[:, 16::16]
        sq.append((m.predict_plant(plant, row) - ref) ** 2)
    assert e["terms"]["k"]["mse"] == __import__("pytest").approx(np.mean(sq), rel=1e-8)


def test_import_deepxde_cli(tmp_path, capsys):
    torch.manual_seed(0)
    state = {
        "branch.linears.0.weight": torch.randn(16, 101) * 0.1, "branch.linears.0.bias": torch.zeros(16),
        "branch.linears.1.weight": torch.randn(8, 16) * 0.1, "branch.linears.1.bias": torch.zeros(8),
        "trunk.linears.0.weight": torch.randn(12, 1), "trunk.linears.0.bias": torch.zeros(12),
        "trunk.linears.1.weight": torch.randn(8, 12) * 0.1, "trunk.linears.1.bias": torch.zeros(8),
        "b.0": torch.tensor(0.5),
    }
    torch.save(state, tmp_path / "state.pt")
    out = tmp_path / "imported"
    assert main(["import-deepxde", str(tmp_path / "state.pt"), "--layout", "paper-notebook", "--out", str(out), "--json"]) == 0
    info = _json(capsys)
    assert info["parameters"] == sum(v.numel() for v in state.values())
    m = io.load_model(out)
    assert m.config.output_reversed and m.config.nu_index == 99
    assert main(["predict", str(out), "--gamma", "5", "--nu", "-1", "--json"]) == 0
    assert len(_json(capsys)["k"]) == 100


def test_cli_errors(tmp_path, capsys):
    assert main(["predict", str(tmp_path / "none"), "--nu", "0"]) == 3
    assert main(["import-deepxde", str(tmp_path / "none.pt"), "--out", str(tmp_path / "x")]) == 3
    (tmp_path / "junk.pt").write_bytes(b"not a torch file")
    assert main(["import-deepxde", str(tmp_path / "junk.pt"), "--out", str(tmp_path / "x")]) == 3
    assert main(["train", "--quick", "--out", str(tmp_path / "t"), "--no-cache", "--gamma-range", "8:3"]) == 3
    assert main(["train", "--quick", "--out", str(tmp_path / "t"), "--no-cache", "--branch", "a,b"]) == 3
    assert main(["train", "--quick", "--out", str(tmp_path / "t2"), "--no-cache", "--resume"]) == 3
    err = capsys.readouterr().err
    assert "--gamma-range" in err and "--branch" in err and "resume" in err
