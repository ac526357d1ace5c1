"""The scripts in examples/ run, with their --quick settings (issue 23: the Python API shown
and exercised).  Each in a fresh interpreter, matplotlib on the Agg backend, with a timeout;
together they take about 40 s on one core."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def _run(name: str, *args: str, cwd) -> str:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    r = subprocess.run([sys.executable, str(EXAMPLES / name), "--quick", *args], capture_output=True, text=True,
                       timeout=240, env=env, cwd=cwd)
    assert r.returncode == 0, (name, r.stdout[-2000:], r.stderr[-2000:])
    return r.stdout


def test_there_are_three_examples_and_the_readme_links_them():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == ["certify_network.py", "constants_vs_c.py",
                                                             "roa_sweep.py"]
    readme = (EXAMPLES.parent / "README.md").read_text()
    for p in EXAMPLES.glob("*.py"):
        assert f"examples/{p.name}" in readme, p.name


def test_constants_vs_c(tmp_path):
    out = _run("constants_vs_c.py", "--plot", "c.png", cwd=tmp_path)
    rows = [ln.split() for ln in out.splitlines() if ln.startswith(("full-kernel", "gain-only"))]
    assert {r[0] for r in rows} == {"full-kernel", "gain-only"} and len(rows) >= 6
    assert all(float(r[2]) < 0 and float(r[3]) < 0 for r in rows)  # log10 ε*, log10 Ω₀
    assert (tmp_path / "c.png").stat().st_size > 0


@pytest.mark.timeout(300)
def test_certify_network(tmp_path):
    out = _run("certify_network.py", "--out", "cert.json", cwd=tmp_path)
    assert out.startswith("Certificate(PASS")
    cert = json.loads((tmp_path / "cert.json").read_text())
    assert cert["verdict"] == "PASS" and cert["format_version"] == 6


def test_roa_sweep(tmp_path):
    out = _run("roa_sweep.py", "--results", "roa.jsonl", cwd=tmp_path)
    assert out.startswith("RoaResult(points=2, failed=0")
    records = [json.loads(ln) for ln in (tmp_path / "roa.jsonl").read_text().splitlines()]
    gs = next(r for r in records if r["point"]["controller"] == "gs-exact")
    assert gs["status"] == "ok" and gs["boundary"] > 0
    again = _run("roa_sweep.py", "--results", "roa.jsonl", cwd=tmp_path)  # read back, not recomputed
    assert "computed=0, reused=2" in again
