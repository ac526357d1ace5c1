"""Issue 38, item 2: every output is checked up front and written whole (workbench/atomic_write.py).

A path that exists and is not a regular file (here a FIFO, which would block ``open()`` after
all the work) is refused with exit 3 before the work starts; a disk that fills during a write
(simulated: every write to the chosen files raises ``ENOSPC``) leaves no partial file, the
``certify --out`` pair appears together or not at all, and the error names the path.
"""

from __future__ import annotations

import errno
import io
import os
import pathlib

import numpy as np
import pytest

from workbench import atomic_write
from workbench.certify import certificate as certificate_module
from workbench.cli import main
from workbench.commands import certify as certify_command
from workbench.commands import simulate as simulate_command
from workbench.errors import InputError



def _small_network(path: pathlib.Path) -> None:
    """A tiny tanh DeepONet checkpoint (weights drawn from a seeded generator)."""
    import torch

    from workbench.operator.io import save_model
    from workbench.operator.model import DeepONet, ModelConfig, OperatorModel

    cfg = ModelConfig(branch=(101, 4, 4), trunk=(1, 4, 4), activation="tanh")
    net = DeepONet(cfg)
    rng = np.random.default_rng(8)
    with torch.no_grad():
        for p in net.parameters():
            p.copy_(torch.as_tensor(rng.normal(0.0, 0.5, size=tuple(p.shape))))
    save_model(OperatorModel(cfg, net, {}), path)


def _no_work(*a, **k):
    raise AssertionError("the work started before the output path was checked")


class _FullDisk:
    """A proxy of a real file object whose writes raise ENOSPC (a disk that is full)."""

    def __init__(self, real):
        self._real = real

    def write(self, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._real.close()
        return False

    def __getattr__(self, name):
        return getattr(self._real, name)


def _fill_disk_for(monkeypatch, full):
    """Every file opened for writing whose real path satisfies ``full(path)`` gets a full disk
    (``io.open`` is what ``open``, ``os.fdopen`` and ``pathlib.Path.open`` call)."""
    real_open = io.open

    def fake_open(file, mode="r", *a, **k):
        f = real_open(file, mode, *a, **k)
        if any(c in mode for c in "wax+"):
            name = os.readlink(f"/proc/self/fd/{f.fileno()}")
            if full(pathlib.Path(name)):
                return _FullDisk(f)
        return f

    monkeypatch.setattr(io, "open", fake_open)


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe"
    os.mkfifo(path)
    return path


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


def test_certify_out_onto_a_fifo_is_refused_before_any_work(tmp_path, monkeypatch, capsys):
    _small_network(tmp_path / "net")
    os.mkfifo(tmp_path / "cert.json")
    monkeypatch.setattr(certificate_module, "sup_bounds", _no_work)
    assert main(["certify", str(tmp_path / "net"), "--plant", "exponential", "--quick",
                 "--out", str(tmp_path / "cert")]) == 3
    err = _one_line_error(capsys)
    assert "cert.json" in err and "FIFO" in err


def test_simulate_save_onto_a_fifo_is_refused_before_the_run(tmp_path, monkeypatch, capsys):
    os.mkfifo(tmp_path / "run.npz")
    monkeypatch.setattr(simulate_command, "simulate", _no_work)
    assert main(["simulate", "--ic", "const:0.1", "--T", "0.01", "--save", str(tmp_path / "run.npz")]) == 3
    assert "run.npz" in _one_line_error(capsys)


def test_simulate_plot_and_kernel_out_onto_a_fifo_are_refused(tmp_path, monkeypatch, capsys):
    os.mkfifo(tmp_path / "u.png")
    os.mkfifo(tmp_path / "k.npz")
    monkeypatch.setattr(simulate_command, "simulate", _no_work)
    assert main(["simulate", "--ic", "const:0.1", "--T", "0.01", "--plot", str(tmp_path / "u.png")]) == 3
    assert "u.png" in _one_line_error(capsys)
    assert main(["kernel", "--plant", "exponential", "--n", "8", "--out", str(tmp_path / "k.npz")]) == 3
    assert "k.npz" in _one_line_error(capsys)


def test_the_writer_refuses_every_kind_of_non_regular_file(tmp_path, fifo):
    (tmp_path / "folder").mkdir()
    for path in (fifo, tmp_path / "folder", pathlib.Path("/dev/null")):
        with pytest.raises(InputError, match="exists and is"):
            atomic_write.refuse_non_regular("--out", path)
        with pytest.raises(InputError, match="--out"):
            atomic_write.write_text(path, "x", "--out")
    assert fifo.exists() and not any(p.name.startswith(".") for p in tmp_path.iterdir())


def test_a_full_disk_leaves_neither_file_of_the_certificate_pair(tmp_path, monkeypatch):
    """The .md fills the disk: no .json beside an empty .md, and the error names the file."""
    out = tmp_path / "cert"
    (tmp_path / "cert.md").write_text("the old page\n")
    _fill_disk_for(monkeypatch, lambda p: p.name.startswith(".cert.md") or p.name == "cert.md")
    with pytest.raises(InputError) as info:
        certify_command._write_json_and_markdown(out, {"verdict": "PASS"}, "# a certificate\n")
    assert "cert.md" in str(info.value) and "No space left" in str(info.value)
    assert not (tmp_path / "cert.json").exists()
    assert (tmp_path / "cert.md").read_text() == "the old page\n"  # left as it was
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cert.md"]  # no temporary files left


def test_a_failed_rename_removes_the_first_file_of_a_pair(tmp_path, monkeypatch):
    real_replace = os.replace

    def replace(src, dst):
        if str(dst).endswith(".md"):
            raise OSError(errno.EACCES, "Permission denied")
        return real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(InputError, match="cert.md"):
        certify_command._write_json_and_markdown(tmp_path / "cert", {"verdict": "PASS"}, "# page\n")
    assert list(tmp_path.iterdir()) == []


def test_simulate_save_onto_a_full_disk_leaves_no_partial_file(tmp_path, monkeypatch, capsys):
    _fill_disk_for(monkeypatch, lambda p: "run.npz" in p.name)
    assert main(["simulate", "--ic", "const:0.1", "--T", "0.01", "--save", str(tmp_path / "run.npz")]) == 3
    assert "run.npz" in _one_line_error(capsys)
    assert list(tmp_path.iterdir()) == []


def test_fit_onto_a_full_disk_is_exit_3_naming_the_file(tmp_path, monkeypatch, capsys):
    _fill_disk_for(monkeypatch, lambda p: "weights" in p.name)
    assert main(["fit", str(tmp_path / "net"), "--plant", "exponential", "--widths", "2", "2", "--p", "2",
                 "--n-x", "8", "--n-nu", "3", "--json"]) == 3
    assert "weights.safetensors" in _one_line_error(capsys)
    assert not (tmp_path / "net" / "weights.safetensors").exists()


def test_a_written_file_replaces_the_old_one_whole_with_plain_permissions(tmp_path):
    path = tmp_path / "a.npz"
    path.write_bytes(b"old")
    atomic_write.write_with(path, lambda fh: np.savez(fh, x=np.arange(3)), "--save")
    assert list(np.load(path)["x"]) == [0, 1, 2]
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask
