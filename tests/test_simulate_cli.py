"""``workbench simulate`` end to end (quick sizes)."""

import json

import numpy as np
import pytest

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
    # the kernel is reported, and the same in both places
    assert out["kernel"] == out["controller"]["kernel"] == "notebook"
    assert 0 < out["settle_time"] < 3 and out["wall_s"] > 0 and out["outcome"] == "converged"
    assert png.stat().st_size > 10_000


def test_simulate_blow_up_and_file_ic(tmp_path, capsys):
    f = tmp_path / "u0.npy"
    np.save(f, np.full(101, 0.05))
    argv = ["simulate", "--gamma", "5", "--ic", f"file:{f}", "--controller", "linear", "--scheme", "accurate",
            "--n", "100", "--T", "12", "--json"]
    assert main(argv) == 1  # not converged: exit 1 (the contract's FAIL)
    out = json.loads(capsys.readouterr().out)
    assert out["converged"] is False and 0 < out["blew_up_at"] < 12 and out["outcome"] == "blew_up"


def test_simulate_bad_arguments(tmp_path, capsys):
    base = ["simulate", "--gamma", "3", "--T", "0.1", "--scheme", "paper"]  # the paper scheme's dt and grid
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


def test_simulate_save_round_trip_and_kernel_option(tmp_path, capsys):
    f = tmp_path / "run.npz"
    argv = ["simulate", "--gamma", "3", "--ic", "const:0.3", "--scheme", "paper", "--kernel", "trapezoid",
            "--T", "1", "--json", "--save", str(f), "--save-u", "10"]
    assert main(argv) == 1  # T = 1 is too short to converge
    out = json.loads(capsys.readouterr().out)
    assert out["kernel"] == out["controller"]["kernel"] == "trapezoid"
    d = np.load(f, allow_pickle=False)
    for key in ("t", "u0", "U", "L2", "Omega", "u", "x", "t_u"):
        assert key in d.files
    assert d["t"][0] == 0 and abs(d["t"][-1] - out["T"]) < 1e-12
    assert d["u0"][0] == 0.3 and abs(d["L2"][-1] - out["L2_final"]) < 1e-12
    assert d["u"].shape == (len(d["t_u"]), 100) and np.array_equal(d["t_u"], d["t"][::10])
    assert json.loads(str(d["summary"]))["Omega_final"] == out["Omega_final"]


def test_simulate_step_cap(capsys):
    assert main(["simulate", "--ic", "const:0.1", "--T", "1e9", "--json"]) == 3
    err = capsys.readouterr().err
    assert "max-steps" in err and len(err.strip().splitlines()) == 1
    paper = ["--scheme", "paper"]  # dt = 1e-4: T = 0.2 is 2000 steps, T = 0.05 is 500
    assert main(["simulate", "--ic", "const:0.1", "--T", "0.2", "--max-steps", "1000", "--json", *paper]) == 3
    assert main(["simulate", "--ic", "const:0.1", "--T", "0.05", "--max-steps", "1000", "--json", *paper]) == 1


def test_simulate_defaults_to_the_accurate_scheme_as_roa_does(capsys):
    """One default scheme (issue 43): the paper scheme (dt = 1e-4 on the numpy loop with a
    network) made ``simulate`` unusable by default; ``roa`` already defaulted to accurate."""
    import argparse

    from workbench.commands.roa import register as register_roa

    assert main(["simulate", "--ic", "const:0.1", "--T", "0.5", "--json"]) in (0, 1)
    out = json.loads(capsys.readouterr().out)
    assert out["scheme"] == "accurate" and out["steps"] == 50 and out["dt"] == pytest.approx(0.01)  # n = 100
    sub = argparse.ArgumentParser().add_subparsers()
    register_roa(sub)
    roa_parser = sub.choices["roa"]
    assert roa_parser.get_default("scheme") == "accurate"


def test_simulate_ctrl_c_exits_130_and_keeps_the_run(tmp_path):
    """A long compiled run stops on SIGINT between chunks: exit 130, partial JSON and --save."""
    import os
    import signal
    import subprocess
    import sys
    import threading
    import time

    f = tmp_path / "part.npz"
    cmd = [sys.executable, "-m", "workbench.cli", "simulate", "--ic", "const:0.1", "--controller", "gs-exact",
           "--scheme", "paper", "--dt", "1e-5", "--T", "5000", "--max-steps", "1000000000", "--json",
           "--save", str(f)]
    # SIGINT back to its default in the child: a test run started in the background by a
    # non-interactive shell (``cmd &``) inherits SIGINT ignored, and Python then installs no
    # KeyboardInterrupt handler, so the signal this test sends would be dropped
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # wait until the chunked loop runs (its progress bar shows after 2 s of stepping): in a fresh
    # clone the numba JIT may compile for longer than any fixed sleep, and a signal sent then is
    # not the one this test is about
    seen, err_parts = threading.Event(), []

    def pump():
        while True:
            ch = proc.stderr.read(1)
            if not ch:
                return
            err_parts.append(ch)
            if "%" in ch or "it/s" in "".join(err_parts[-8:]):
                seen.set()

    reader = threading.Thread(target=pump, daemon=True)
    reader.start()
    assert seen.wait(timeout=240), "the compiled loop never showed progress: " + "".join(err_parts)[-400:]
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise AssertionError("SIGINT during the compiled loop did not stop the run within 60 s")
    out = proc.stdout.read()
    reader.join(timeout=10)
    err = "".join(err_parts)
    assert proc.returncode == 130, err
    res = json.loads(out)
    assert res["interrupted"] is True and 0 < res["T"] < 5000 and res["steps_done"] > 0
    d = np.load(f, allow_pickle=False)
    assert abs(d["t"][-1] - res["T"]) <= 5000 / 2000 + 1e-9


def test_a_gs_table_too_large_for_memory_is_refused_up_front(capsys):
    rc = main(["simulate", "--ic", "const:0.1", "--controller", "gs-table", "--table-points", "20000000", "--T", "0.1",
               "--scheme", "paper"])
    err = capsys.readouterr().err
    assert rc == 3 and "--table-points 20000000 on 100 grid points needs about" in err and "memory" in err
