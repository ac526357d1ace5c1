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


# ---------------------------------------------------------------------------
# Malicious or malformed sidecars: refused by the schema before any field is used
# ---------------------------------------------------------------------------


def _saved_with_config(tmp_path):
    m = _model()
    m.metadata["data"] = {"hash": "abc", "config": {"family": "chebyshev", "gamma_range": [3.0, 8.0], "n_gamma": 4,
                                                    "amplitude": 5.0, "nu_range": [-5.0, 5.0], "n_nu": 10,
                                                    "targets": "solver", "seed": 0}}
    return io.save_model(m, tmp_path / "m")


def _edit(d, fn):
    side = json.loads((d / io.SIDECAR).read_text())
    fn(side)
    (d / io.SIDECAR).write_text(json.dumps(side))


def _set(path, value):
    def fn(side):
        obj = side
        for k in path[:-1]:
            obj = obj[k]
        obj[path[-1]] = value
    return fn


_MARK = "__MARKER__"
MALICIOUS = [
    (("data", "config", "family"), f"expr:__import__('os').system('touch {_MARK}')+x", "plant spec"),
    (("plant_family",), f"expr:__import__('os').system('touch {_MARK}')+x", "plant spec"),
    (("plant_family",), f"expr:open('{_MARK}','w') and x", "plant spec"),
    (("data", "config", "family"), "expr:9**9**9", "plant spec"),
    (("data", "config", "family"), "expr:sign(x)", "not smooth"),
    (("data", "config", "family"), 7, "string"),
    (("data", "config", "n_gamma"), True, "integer"),
    (("data", "config", "n_nu"), 10**40, "integer"),
    (("data", "config", "gamma_range"), [8.0, 3.0], "low <= high"),
    (("data", "config", "gamma_range"), "3:8", "list"),
    (("data", "config", "targets"), "rm -rf", "one of"),
    (("data", "config", "extra"), 1, "keys among"),
    (("architecture", "branch"), [101, 65536, 65536, 65536, 8], "parameters"),
    (("architecture", "branch"), "101,16,8", "list"),
    (("architecture", "trunk"), [1, 12.5, 8], "integer"),
    (("architecture", "activation"), "__import__", "one of"),
    (("architecture", "nu_index"), False, "integer"),
    (("architecture", "grid"), ["0.1", 0.2], "finite number"),
    (("architecture", "evil"), 1, "keys among"),
    (("weights", "sha256"), "../../etc/passwd", "hexadecimal"),
    (("weights", "file"), ["weights.safetensors"], "string"),
    (("weights",), "weights.safetensors", "JSON object"),
    (("format_version",), "1", "format_version"),
    (("training_ranges",), {"gamma": [1, "x"]}, "finite number"),
    (("result",), {"test_mse_k": "0"}, "finite number"),
    (("seed",), 1.5, "integer"),
]


@pytest.mark.parametrize("path, value, match", MALICIOUS)
def test_malicious_sidecar_refused(path, value, match, tmp_path):
    d = _saved_with_config(tmp_path)
    marker = tmp_path / "PWNED"
    if isinstance(value, str):
        value = value.replace(_MARK, str(marker))
    _edit(d, _set(path, value))
    with pytest.raises(ValueError, match=match):
        io.load_model(d)
    assert not marker.exists()


def test_malicious_sidecar_through_evaluate_cli(tmp_path, capsys):
    from workbench.cli import main

    d = _saved_with_config(tmp_path)
    marker = tmp_path / "X"
    _edit(d, _set(("data", "config", "family"), f"expr:__import__('os').system('touch {marker}')+x"))
    assert main(["evaluate", str(d), "--quick"]) == 3
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "data.config.family" in err
    assert not marker.exists()


@pytest.mark.parametrize("text, match", [
    ('{"format": NaN}', "not valid JSON"),
    ("[" * 100_000 + "]" * 100_000, "not valid JSON"),
    ('{"format": ' + "9" * 5000 + "}", "not valid JSON"),
    ("\xff\xfe", "not valid JSON"),
    ('["a list"]', "JSON object"),
])
def test_malformed_sidecar_json(text, match, tmp_path):
    d = io.save_model(_model(), tmp_path / "m")
    (d / io.SIDECAR).write_text(text, encoding="latin-1" if text.startswith("\xff") else "utf-8")
    with pytest.raises(ValueError, match=match):
        io.load_model(d)


def test_valid_sidecar_with_expression_family(tmp_path):
    d = _saved_with_config(tmp_path)
    _edit(d, _set(("plant_family",), "expr:(1+0.5*nu)*exp((-1+nu)*x)"))
    assert io.load_model(d).metadata["plant_family"].startswith("expr:")


# ---------------------------------------------------------------------------
# One network identity; no read of a non-regular file
# ---------------------------------------------------------------------------


def _edited(src, dst, edit):
    import shutil

    shutil.copytree(src, dst)
    side = json.loads((dst / io.SIDECAR).read_text())
    edit(side)
    (dst / io.SIDECAR).write_text(json.dumps(side))
    return dst


def test_network_identity_covers_the_architecture_not_the_metadata(tmp_path):
    m = _model()
    d = io.save_model(m, tmp_path / "m")
    ident = io.network_identity(d)
    assert len(ident) == 64 and ident == io.network_identity(d / io.SIDECAR) == io.network_identity(m)
    assert ident != io.weights_sha256(d)  # more than the weights
    function_edits = {
        "activation": lambda s: s["architecture"].update(activation="relu"),
        "output_reversed": lambda s: s["architecture"].update(output_reversed=True),
        "nu_index": lambda s: s["architecture"].update(nu_index=5),
        "grid": lambda s: s["architecture"].update(grid=[v / 2 for v in s["architecture"]["grid"]]),
    }
    for name, edit in function_edits.items():
        e = _edited(d, tmp_path / name, edit)
        io.load_model(e)  # still a valid checkpoint ...
        assert io.weights_sha256(e) == io.weights_sha256(d)  # ... with the same weights ...
        assert io.network_identity(e) != ident, name  # ... but another function
    metadata_edits = {
        "seed": lambda s: s.update(seed=123),
        "data": lambda s: s.update(data={"hash": "other", "n_train": 5}),
        "ranges": lambda s: s.update(training_ranges={"nu": [-3, 3], "gamma": [1, 2]}),
        "versions": lambda s: s.update(versions={"torch": "0"}),
        "layout_note": lambda s: s.update(input_layout={"name": "renamed"}),
        "grid_as_ints": lambda s: s["architecture"].update(grid=[int(v) if v == int(v) else v
                                                                 for v in s["architecture"]["grid"]]),
    }
    for name, edit in metadata_edits.items():
        assert io.network_identity(_edited(d, tmp_path / name, edit)) == ident, name


def test_network_identity_refuses_a_checkpoint_the_loader_refuses(tmp_path):
    d = io.save_model(_model(), tmp_path / "m")
    (d / io.WEIGHTS).write_bytes((d / io.WEIGHTS).read_bytes()[:-1])
    with pytest.raises(ValueError, match="corrupt"):
        io.network_identity(d)
    with pytest.raises(ValueError, match="checkpoint path or an OperatorModel"):
        io.network_identity(42)


@pytest.mark.timeout(60)
@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_device_files_are_refused_before_any_read(tmp_path, device):
    """A checkpoint (or a part of it) that is a symlink to an endless device is refused at once,
    never read (the sha256 read of /dev/zero never ended)."""
    import os
    import time

    d = io.save_model(_model(), tmp_path / "m")
    weights = tmp_path / "w"
    weights.mkdir()
    (weights / io.SIDECAR).write_text((d / io.SIDECAR).read_text())
    os.symlink(device, weights / io.WEIGHTS)
    sidecar = tmp_path / "s"
    sidecar.mkdir()
    os.symlink(device, sidecar / io.SIDECAR)
    fifo = tmp_path / "f"
    fifo.mkdir()
    (fifo / io.SIDECAR).write_text((d / io.SIDECAR).read_text())
    os.mkfifo(fifo / io.WEIGHTS)
    t0 = time.monotonic()
    for bad in (weights, sidecar, fifo):
        for f in (io.load_model, io.network_identity):
            with pytest.raises(ValueError, match="not a regular file"):
                f(bad)
    with pytest.raises(ValueError, match="not a regular file"):
        io.sha256_file(weights / io.WEIGHTS)
    with pytest.raises(ValueError, match="not a regular file"):
        deepxde.load_deepxde(weights / io.WEIGHTS, activation="relu")
    assert time.monotonic() - t0 < 10


def test_a_file_over_the_size_cap_is_refused_unread(tmp_path, monkeypatch):
    d = io.save_model(_model(), tmp_path / "m")
    monkeypatch.setattr(io, "_MAX_WEIGHT_BYTES", 100)
    with pytest.raises(ValueError, match="more than the 100"):
        io.load_model(d)
    with pytest.raises(ValueError, match="more than the 100"):
        io.network_identity(d)
