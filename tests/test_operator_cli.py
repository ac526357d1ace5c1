"""End-to-end --quick runs of train / predict / evaluate / import-deepxde through the CLI."""

import json

import numpy as np
import pytest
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
    assert main(["import-deepxde", str(tmp_path / "state.pt"), "--layout", "paper-notebook", "--activation", "relu",
                 "--out", str(out), "--json"]) == 0
    info = _json(capsys)
    assert info["parameters"] == sum(v.numel() for v in state.values())
    m = io.load_model(out)
    assert m.config.output_reversed and m.config.nu_index == 99
    assert main(["predict", str(out), "--gamma", "5", "--nu", "-1", "--json"]) == 0
    assert len(_json(capsys)["k"]) == 100


def test_cli_errors(tmp_path, capsys):
    assert main(["predict", str(tmp_path / "none"), "--nu", "0"]) == 3
    assert main(["import-deepxde", str(tmp_path / "none.pt"), "--activation", "relu", "--out", str(tmp_path / "x")]) == 3
    (tmp_path / "junk.pt").write_bytes(b"not a torch file")
    assert main(["import-deepxde", str(tmp_path / "junk.pt"), "--activation", "relu", "--out", str(tmp_path / "x")]) == 3
    assert main(["train", "--quick", "--out", str(tmp_path / "t"), "--no-cache", "--gamma-range", "8:3"]) == 3
    assert main(["train", "--quick", "--out", str(tmp_path / "t"), "--no-cache", "--branch", "a,b"]) == 3
    assert main(["train", "--quick", "--out", str(tmp_path / "t2"), "--no-cache", "--resume"]) == 3
    err = capsys.readouterr().err
    assert "--gamma-range" in err and "--branch" in err and "resume" in err


def _deepxde_state(dtype=torch.float32):
    torch.manual_seed(0)
    return {
        "branch.linears.0.weight": torch.randn(16, 101, dtype=dtype) * 0.1, "branch.linears.0.bias": torch.zeros(16, dtype=dtype),
        "branch.linears.1.weight": torch.randn(8, 16, dtype=dtype) * 0.1, "branch.linears.1.bias": torch.zeros(8, dtype=dtype),
        "trunk.linears.0.weight": torch.randn(12, 1, dtype=dtype), "trunk.linears.0.bias": torch.zeros(12, dtype=dtype),
        "trunk.linears.1.weight": torch.randn(8, 12, dtype=dtype) * 0.1, "trunk.linears.1.bias": torch.zeros(8, dtype=dtype),
        "b.0": torch.tensor(0.5, dtype=dtype),
    }


def _import(tmp_path, capsys, state, *extra, name="s.pt"):
    torch.save(state, tmp_path / name)
    rc = main(["import-deepxde", str(tmp_path / name), "--out", str(tmp_path / "m"), *extra])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_import_deepxde_activation_is_required(tmp_path, capsys):
    rc, _, err = _import(tmp_path, capsys, _deepxde_state())
    assert rc == 3 and "--activation" in err and len(err.strip().splitlines()) == 1
    rc, out, _ = _import(tmp_path, capsys, _deepxde_state(), "--activation", "tanh", "--json")
    assert rc == 0 and io.load_model(tmp_path / "m").config.activation == "tanh"


def test_import_deepxde_refusals_keep_torch_reason(tmp_path, capsys):
    import os

    class Evil:
        def __reduce__(self):
            return (os.system, ("true",))

    rc, _, err = _import(tmp_path, capsys, {"b": torch.tensor(0.0), "x": Evil()}, "--activation", "relu")
    assert rc == 3 and len(err.strip().splitlines()) == 1
    assert "GLOBAL" in err and "posix.system" in err
    assert "weights_only=False" not in err and "set to `False`" not in err and "\x1b" not in err


@pytest.mark.parametrize("bad, match", [
    ({"b.0": torch.tensor(1)}, "floating point"),
    ({"b.0": torch.tensor(1 + 2j)}, "floating point"),
    ({"branch.linears.0.weight": torch.zeros(16, 101, dtype=torch.int64)}, "floating point"),
])
def test_import_deepxde_refuses_integer_and_complex(tmp_path, capsys, bad, match):
    rc, _, err = _import(tmp_path, capsys, {**_deepxde_state(), **bad}, "--activation", "relu")
    assert rc == 3 and match in err


def test_import_deepxde_directory_prefix_and_float64(tmp_path, capsys):
    rc = main(["import-deepxde", str(tmp_path), "--activation", "relu", "--out", str(tmp_path / "m")])
    assert rc == 3 and "is a folder" in capsys.readouterr().err
    state = {f"module.{k}": v for k, v in _deepxde_state().items()}
    rc, _, _ = _import(tmp_path, capsys, state, "--activation", "relu")
    assert rc == 0 and io.load_model(tmp_path / "m").metadata["source"]["stripped_prefix"] == "module."
    rc, _, err = _import(tmp_path, capsys, _deepxde_state(torch.float64), "--activation", "relu", name="d.pt")
    assert rc == 0 and "float64 -> float32" in err
    assert io.load_model(tmp_path / "m").metadata["source"]["cast"].startswith("float64 -> float32")


def test_predict_outside_training_box_warns_and_says_so_in_json(tmp_path, capsys):
    from workbench.operator.model import ModelConfig, OperatorModel

    torch.manual_seed(0)
    m = OperatorModel(ModelConfig(branch=(101, 8, 4), trunk=(1, 6, 4), activation="tanh"),
                      metadata={"plant_family": "chebyshev", "training_ranges": {"gamma": [3.0, 8.0], "nu": [-5.0, 5.0]}})
    d = io.save_model(m, tmp_path / "m")
    assert main(["predict", str(d), "--gamma", "4", "--nu", "0", "--json"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["in_training_box"] is True and cap.err == ""
    assert main(["predict", str(d), "--gamma", "2", "--nu", "9", "--json"]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert out["in_training_box"] is False and len(out["warnings"]) == 2
    assert len(cap.err.strip().splitlines()) == 2 and "warning" in cap.err
