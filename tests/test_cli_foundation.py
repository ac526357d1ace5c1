import json

import numpy as np
import pytest

from workbench import plants
from workbench.cli import main


def _json(capsys):
    out = capsys.readouterr().out
    return json.loads(out)


def test_bounds_json(capsys):
    assert main(["bounds", "--plant", "chebyshev", "--gamma", "3", "--B-nu", "0.1", "--json"]) == 0
    d = _json(capsys)
    assert d["B_beta_x"] == pytest.approx(5 * 3.1**2, rel=1e-12)
    assert d["B_beta_xnu"] == pytest.approx(31.0, rel=1e-12)
    assert d["K"] > 0


def test_kernel_npz_chebyshev(tmp_path, capsys):
    out = tmp_path / "k.npz"
    png = tmp_path / "k.png"
    assert main(["kernel", "--plant", "chebyshev", "--gamma", "3", "--nu", "0.4", "--n", "200",
                 "--out", str(out), "--plot", str(png), "--json"]) == 0
    d = _json(capsys)
    z = np.load(out)
    assert set(["x", "k", "k_nu", "k_x", "k_xnu", "l", "l_nu"]) <= set(z.files)
    assert z["k"].shape == (201,)
    assert np.allclose(z["l"], -plants.chebyshev(3.0).beta(z["x"], 0.4), atol=1e-12)
    assert d["sup"]["k"] == pytest.approx(np.max(np.abs(z["k"])))
    assert png.stat().st_size > 1000


def test_kernel_expression_matches_closed_form(tmp_path):
    out = tmp_path / "k.npz"
    assert main(["kernel", "--beta", "(1+0.5*nu)*exp((-1+nu)*x)", "--nu", "0.3", "--n", "1000",
                 "--out", str(out)]) == 0
    z = np.load(out)
    exact = plants.exponential().closed_form_kernel(z["x"], 0.3)[0]
    assert np.max(np.abs(z["k"] - exact)) < 1e-5


@pytest.mark.parametrize("argv, word", [
    (["kernel", "--n", "1"], "n must be"),
    (["kernel", "--beta", "x*y"], "unknown symbols"),
    (["bounds", "--B-nu", "0"], "--B-nu"),
    (["bounds", "--B-nu", "nan"], "--B-nu"),
    (["kernel", "--nu", "nan"], "--nu"),
])
def test_bad_arguments_exit_3(argv, word, capsys):
    assert main(argv) == 3
    err = capsys.readouterr().err
    assert word in err and len(err.strip().splitlines()) == 1


def test_report_kernels_quick(tmp_path):
    assert main(["report", "kernels", "--quick", "--out", str(tmp_path)]) == 0
    md = (tmp_path / "kernels.md").read_text()
    assert "Bounds" in md and (tmp_path / "kernels_g3.png").exists()


def test_bench_kernels_quick(capsys):
    assert main(["bench", "kernels", "--quick"]) == 0
    out = capsys.readouterr().out
    assert "notebook" in out and "fft" in out


def test_kernel_out_names_the_file_written(tmp_path, capsys):
    assert main(["kernel", "--n", "20", "--out", str(tmp_path / "k")]) == 0
    err = capsys.readouterr().err
    assert (tmp_path / "k.npz").exists() and f"wrote {tmp_path / 'k.npz'}" in err


@pytest.mark.parametrize("argv, word", [
    (["kernel", "--n", "20", "--tol", "1e-6"], "--tol is used only with --method reference"),
    (["kernel", "--n", "20", "--nu-range", "0:1"], "--nu-range is used only with --plot"),
    (["kernel", "--n", "100000000"], "memory"),
    (["bounds", "--nx", "100000000"], "memory"),
    (["kernel", "--n", "20", "--out", "/proc/nonexistent-dir/k.npz"], "does not exist"),
    (["kernel", "--n", "20", "--plot", "k.txt"], ".png"),
    (["train", "--out", "/etc/passwd", "--quick"], "not a folder"),
    (["kernel", "--beta", "sign(x-0.5)*nu"], "not smooth"),
    (["kernel", "--beta", "1/(x-x)"], "divides by zero"),
])
def test_bad_input_is_one_line_exit_3(argv, word, capsys):
    assert main(argv) == 3
    cap = capsys.readouterr()
    assert word in cap.err and len(cap.err.strip().splitlines()) == 1 and cap.out == ""


def test_warnings_are_one_line(capsys):
    assert main(["kernel", "--nu", "1000", "--n", "200", "--json"]) == 0
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("workbench kernel: warning:")
    assert json.loads(cap.out)["warnings"]


def test_oserror_is_exit_3_naming_the_path(tmp_path, capsys, monkeypatch):
    import workbench.commands.kernel as cmd

    def denied(*a, **k):
        raise PermissionError(13, "Permission denied", str(tmp_path / "k.npz"))

    monkeypatch.setattr(cmd.np, "savez", denied)
    assert main(["kernel", "--n", "20", "--out", str(tmp_path / "k.npz")]) == 3
    err = capsys.readouterr().err
    assert "Permission denied" in err and "k.npz" in err and len(err.strip().splitlines()) == 1


def test_proofs_numeric_bad_argument_is_exit_3():
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "proofs_numeric", "--bogus"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 3 and len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr


def test_certify_out_that_names_the_json_file_is_its_prefix(tmp_path):
    """``--out cert.json`` (or ``cert.md``) writes cert.json and cert.md, not cert.json.json;
    a plain prefix is kept, and a hidden file named ``.json`` is a prefix of its own."""
    from workbench.commands.certify import _out_prefix

    assert _out_prefix(str(tmp_path / "cert.json")) == tmp_path / "cert"
    assert _out_prefix(str(tmp_path / "cert.md")) == tmp_path / "cert"
    assert _out_prefix(str(tmp_path / "cert")) == tmp_path / "cert"
    assert _out_prefix(str(tmp_path / "cert.v2")) == tmp_path / "cert.v2"
    assert _out_prefix(str(tmp_path / ".json")) == tmp_path / ".json"
