"""Safe checkpoints: round trip, corruption, mismatches, and refusal of pickled code."""

import json
import pickle

import numpy as np
import pytest
import torch

from workbench import plants
from workbench.operator import deepxde, io
from workbench.operator.model import ModelConfig, OperatorModel


class _Payload:
    """Unpickling this would create ``marker`` (a stand-in for arbitrary code execution)."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _model(seed=0):
    torch.manual_seed(seed)
    cfg = ModelConfig(branch=(101, 16, 8), trunk=(1, 12, 8), activation="tanh")
    return OperatorModel(cfg, metadata={"seed": seed, "data": {"hash": "abc"}, "plant_family": "chebyshev"})


def test_round_trip(tmp_path):
    m = _model()
    d = io.save_model(m, tmp_path / "model")
    assert (d / io.SIDECAR).is_file() and (d / io.WEIGHTS).is_file()
    side = json.loads((d / io.SIDECAR).read_text())
    for key in ("architecture", "weights", "versions", "seed", "data", "plant_family", "parameters"):
        assert key in side
    assert side["architecture"]["grid"] == list(m.config.grid)
    m2 = io.load_model(d)
    m3 = io.load_model(d / io.SIDECAR)
    beta = plants.chebyshev(5.0).samples(m.grid, [0.3, -1.0])["beta"]
    nu = np.array([0.3, -1.0])
    np.testing.assert_array_equal(m2.predict(beta, nu), m.predict(beta, nu))
    np.testing.assert_array_equal(m3.predict(beta, nu), m.predict(beta, nu))
    assert m2.config == m.config and m2.metadata["seed"] == 0


def test_corrupt_truncated_and_mismatched_checkpoints(tmp_path):
    d = io.save_model(_model(), tmp_path / "m")
    w = d / io.WEIGHTS
    raw = w.read_bytes()
    w.write_bytes(raw[:-7])  # truncated
    with pytest.raises(ValueError, match="corrupt"):
        io.load_model(d)
    flipped = bytearray(raw)
    flipped[-3] ^= 0xFF
    w.write_bytes(bytes(flipped))
    with pytest.raises(ValueError, match="corrupt"):
        io.load_model(d)
    # a truncated file whose sha256 was (maliciously) updated still fails in the parser
    w.write_bytes(raw[:40])
    side = json.loads((d / io.SIDECAR).read_text())
    side["weights"]["sha256"] = io.sha256_file(w)
    (d / io.SIDECAR).write_text(json.dumps(side))
    with pytest.raises(ValueError, match="safetensors"):
        io.load_model(d)
    # architecture that does not match the stored tensors
    w.write_bytes(raw)
    side["weights"]["sha256"] = io.sha256_file(w)
    side["architecture"]["branch"] = [101, 17, 8]
    (d / io.SIDECAR).write_text(json.dumps(side))
    with pytest.raises(ValueError, match="shape"):
        io.load_model(d)
    # weights file outside the checkpoint
    side["architecture"]["branch"] = [101, 16, 8]
    side["weights"]["file"] = "../elsewhere.safetensors"
    (d / io.SIDECAR).write_text(json.dumps(side))
    with pytest.raises(ValueError, match="plain file name"):
        io.load_model(d)
    (d / io.SIDECAR).write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        io.load_model(d)
    (d / io.SIDECAR).write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(ValueError, match="format"):
        io.load_model(d)
    with pytest.raises(FileNotFoundError):
        io.load_model(tmp_path / "missing")


def test_nan_weights_refused(tmp_path):
    m = _model()
    with torch.no_grad():
        m.net.b.fill_(float("nan"))
    d = io.save_model(m, tmp_path / "m")
    with pytest.raises(ValueError, match="NaN"):
        io.load_model(d)


def test_malicious_pickle_is_refused(tmp_path):
    # The payload is live: plain unpickling does create the marker file.
    live = tmp_path / "live-marker"
    pickle.loads(pickle.dumps(_Payload(live)))
    assert live.exists()

    marker = tmp_path / "pwned"
    evil = tmp_path / "evil.pt"
    torch.save({"b": torch.tensor(0.0), "x": _Payload(marker)}, evil)
    assert not marker.exists()
    with pytest.raises(ValueError, match="refused"):
        deepxde.load_deepxde(evil)
    assert not marker.exists()

    # the same pickle disguised as our weights file: never unpickled either
    d = io.save_model(_model(), tmp_path / "m")
    (d / io.WEIGHTS).write_bytes(evil.read_bytes())
    side = json.loads((d / io.SIDECAR).read_text())
    side["weights"]["sha256"] = io.sha256_file(d / io.WEIGHTS)
    (d / io.SIDECAR).write_text(json.dumps(side))
    with pytest.raises(ValueError):
        io.load_model(d)
    assert not marker.exists()


def test_train_state_round_trip(tmp_path):
    m = _model()
    opt = torch.optim.Adam(m.net.parameters(), lr=1e-3, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.StepLR(opt, step_size=2, gamma=0.5)
    x = torch.randn(4, 101)
    t = torch.rand(5, 1)
    for _ in range(3):
        opt.zero_grad()
        m.net(x, t).pow(2).mean().backward()
        opt.step()
        sched.step()
    io.save_train_state(tmp_path, m.net, opt, sched, {"epoch": 3})
    m2 = _model(seed=1)
    opt2 = torch.optim.Adam(m2.net.parameters(), lr=1e-3, weight_decay=1e-4)
    sched2 = torch.optim.lr_scheduler.StepLR(opt2, step_size=2, gamma=0.5)
    info = io.load_train_state(tmp_path, m2.net, opt2, sched2)
    assert info["epoch"] == 3 and sched2.last_epoch == sched.last_epoch
    assert opt2.param_groups[0]["lr"] == opt.param_groups[0]["lr"]
    for a, b in zip(m.net.parameters(), m2.net.parameters()):
        assert torch.equal(a, b)
    s1, s2 = opt.state_dict()["state"], opt2.state_dict()["state"]
    for pid in s1:
        for k in s1[pid]:
            assert torch.equal(torch.as_tensor(s1[pid][k]), torch.as_tensor(s2[pid][k]))
