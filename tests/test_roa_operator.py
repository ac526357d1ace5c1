"""gs-operator in ROA sweeps: a checkpoint path travels to the workers and is loaded there."""

import numpy as np
import pytest
import torch

from workbench import roa
from workbench.cli import main
from workbench.operator.io import save_model
from workbench.operator.model import ModelConfig, OperatorModel


def _zero_model(path):
    """A DeepONet whose output is identically 0 (all weights and b zero): gs-operator ≡ open loop."""
    grid = np.linspace(0.0, 1.0, 11)
    cfg = ModelConfig(branch=(12, 8, 4), trunk=(1, 4), activation="tanh", grid=tuple(grid), nu_index=10)
    model = OperatorModel(cfg)
    with torch.no_grad():
        for prm in model.net.parameters():
            prm.zero_()
    model.refresh()
    return save_model(model, path)


def test_zero_operator_matches_open_loop_boundary(tmp_path):
    d = _zero_model(tmp_path / "zero")
    settings = roa.SimSettings("accurate", 60, model=str(d))
    crit = roa.Criterion(horizon=4.0, fraction=0.5)
    kw = dict(settings=settings, criterion=crit, amp_min=0.05, amp_max=1.5, rtol=0.05)
    op = roa.find_boundary(roa.RoaPoint("chebyshev:6.0:5.0", "const", "gs-operator", **kw))
    ol = roa.find_boundary(roa.RoaPoint("chebyshev:6.0:5.0", "const", "open", **kw))
    assert op.status == "ok" and ol.status == "ok"
    assert op.bracket == ol.bracket
    assert [e.stable for e in op.evaluations] == [e.stable for e in ol.evaluations]
    assert op.boundary == ol.boundary


def test_gs_operator_needs_a_model():
    with pytest.raises(ValueError, match="gs-operator needs settings.model"):
        roa.RoaPoint("chebyshev:3.0:5.0", "const", "gs-operator")


def test_cli_roa_gs_operator(tmp_path, capsys):
    d = _zero_model(tmp_path / "zero")
    argv = ["roa", "--gamma", "6", "--controllers", "gs-operator", "--model", str(d), "--n", "40",
            "--horizon", "2", "--amp-min", "0.1", "--amp-max", "1", "--rtol", "0.2", "--workers", "1",
            "--no-theory", "--results", str(tmp_path / "r.jsonl"), "--json"]
    assert main(argv) == 0
    assert '"gs-operator"' in capsys.readouterr().out
    assert main(["roa", "--controllers", "gs-operator", "--no-theory", "--results", str(tmp_path / "s.jsonl")]) == 3
    assert main(["roa", "--controllers", "gs-operator", "--model", str(tmp_path / "missing"), "--no-theory",
                 "--results", str(tmp_path / "t.jsonl")]) == 3
