"""``workbench simulate`` end to end (quick sizes)."""

import json

import numpy as np

from workbench.cli import main


def test_simulate_json_and_plot(tmp_path, capsys):
    png = tmp_path / "u.png"
    argv = ["simulate", "--plant", "chebyshev", "--gamma", "3", "--ic", "const:0.37", "--controller", "gs-exact",
            "--scheme", "paper", "--dt", "1e-4", "--T", "3", "--json", "--plot", str(png)]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("converged", "Omega_initial", "Omega_final", "Omega_max", "L2_final", "blew_up_at"):
        assert key in out
    assert out["converged"] is True and out["blew_up_at"] is None
    assert abs(out["Omega_initial"] - 2 * 0.37**2) < 1e-12
    assert png.stat().st_size > 10_000


def test_simulate_blow_up_and_file_ic(tmp_path, capsys):
    f = tmp_path / "u0.npy"
    np.save(f, np.full(101, 0.05))
    argv = ["simulate", "--gamma", "5", "--ic", f"file:{f}", "--controller", "linear", "--scheme", "accurate",
            "--n", "100", "--T", "12", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["converged"] is False and 0 < out["blew_up_at"] < 12


def test_simulate_bad_arguments(tmp_path, capsys):
    base = ["simulate", "--gamma", "3", "--T", "0.1"]
    assert main(base + ["--ic", "const:0.1", "--dt", "0"]) == 3
    assert main(base + ["--ic", "const:0.1", "--dt", "0.05"]) == 3  # CFL > 1
    assert main(base + ["--ic", "wave:1"]) == 3
    assert main(base + ["--ic", "const:0.1", "--controller", "pid"]) == 3
    assert main(base + ["--ic", "const:0.1", "--controller", "gs-operator"]) == 3  # no --model
    f = tmp_path / "short.npy"
    np.save(f, np.zeros(10))
    assert main(base + ["--ic", f"file:{f}"]) == 3
    err = capsys.readouterr().err
    assert "CFL" in err and "10 values but the grid has 100" in err
