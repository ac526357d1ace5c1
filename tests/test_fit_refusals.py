"""Issue 38, items 3 and 4 for ``fit``: sizes judged against memory before any allocation, a
non-empty OUT refused without ``--force``, ``--quick`` not silently overriding ``--n-x``.

The training itself is replaced by a stub: each refusal must come before it is reached.
"""

from __future__ import annotations

import json

import pytest

from workbench.cli import main
from workbench.commands import fit as fit_command


def _no_work(*a, **k):
    raise AssertionError("the training started before the arguments were checked")


@pytest.fixture
def no_training(monkeypatch):
    monkeypatch.setattr(fit_command, "fit_single_plant", _no_work)


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


@pytest.mark.parametrize("sizes, named", [
    (["--widths", "100000", "100000"], "--widths 100000 100000"),
    (["--p", "1000000000"], "--p 1000000000"),
    (["--n-x", "2000000000"], "--n-x 2000000000"),
])
def test_sizes_beyond_memory_are_refused_before_any_allocation(tmp_path, no_training, capsys, sizes, named):
    assert main(["fit", str(tmp_path / "net"), "--plant", "exponential", *sizes]) == 3
    err = _one_line_error(capsys)
    assert named in err and "memory" in err
    assert not (tmp_path / "net").exists()


def test_the_default_sizes_fit_in_memory_by_the_estimate():
    """The estimate does not refuse what the shipped networks were fitted with on a machine with
    16 GiB available (the largest: models/chebyshev_family_g3-8, widths 128 128, trunk 64 64, p 40,
    n_nu 192; estimate 5.6 GiB), nor the default fit over a parameter range (9 plants: 3.8 GiB, the
    measured peak 3.9 GiB)."""
    for widths, trunk, p, n_nu in (([31, 31], [31, 31], 32, 96), ([128, 128], [64, 64], 40, 192)):
        assert fit_command.fit_memory(widths, trunk, p, 300, n_nu) < 8 * 2**30
    one, nine = (fit_command.fit_memory([64, 64], [64, 64], 64, 300, 96, 257, n) for n in (1, 9))
    assert one < nine < 8 * 2**30
    assert fit_command.fit_memory([100000, 100000], [100000, 100000], 32, 300, 96) > 2**40


def test_a_non_empty_out_is_refused_without_force(tmp_path, monkeypatch, capsys):
    out = tmp_path / "net"
    out.mkdir()
    (out / "model.json").write_text("{}\n")  # e.g. an earlier checkpoint
    monkeypatch.setattr(fit_command, "fit_single_plant", _no_work)
    assert main(["fit", str(out), "--plant", "exponential", "--quick"]) == 3
    err = _one_line_error(capsys)
    assert "not empty" in err and "--force" in err
    assert (out / "model.json").read_text() == "{}\n"
    calls = []
    monkeypatch.setattr(fit_command, "fit_single_plant", lambda *a, **k: calls.append(a) or {"stub": True})
    assert main(["fit", str(out), "--plant", "exponential", "--quick", "--force", "--json"]) == 0
    assert calls and json.loads(capsys.readouterr().out) == {"stub": True}


def test_an_empty_out_folder_is_accepted(tmp_path, monkeypatch, capsys):
    (tmp_path / "net").mkdir()
    monkeypatch.setattr(fit_command, "fit_single_plant", lambda *a, **k: {"stub": True})
    assert main(["fit", str(tmp_path / "net"), "--plant", "exponential", "--quick", "--json"]) == 0


@pytest.mark.parametrize("grid", [["--n-x", "200"], ["--n-nu", "50"]])
def test_quick_with_an_explicit_grid_is_refused(tmp_path, no_training, capsys, grid):
    assert main(["fit", str(tmp_path / "net"), "--plant", "exponential", "--quick", *grid]) == 3
    err = _one_line_error(capsys)
    assert "--quick" in err and grid[0] in err
