"""``constants --c LO:HI:N``: one summary row per c (the chain under --steps or in JSON), for any plant (issue 20)."""

from __future__ import annotations

import json
import math

import pytest

from workbench.cli import main

BETA = "3+2*x*cos(nu)"
MAIN = ("eps_star", "R0", "Psi0", "Omega0", "M", "delta", "rho")


def _run(capsys, argv):
    rc = main(argv)
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def _rows(err: str) -> list[list[str]]:
    lines = err.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.split()[:2] == ["c", "ε*"])
    return [ln.split() for ln in lines[i + 2:] if ln.strip()]


def _same(cell: str, value: dict) -> bool:
    if cell.startswith("10^"):  # outside double range: log10 with 2 decimals
        return abs(float(cell[3:]) - value["log10"]) <= 0.006
    return math.isclose(float(cell), float(value["value"]), rel_tol=6e-4)


@pytest.mark.parametrize("approach, c", [("full-kernel", "0.5:20:5"), ("gain-only", "1:300:3")])
def test_sweep_prints_one_row_per_c(capsys, approach, c):
    argv = ["constants", "--approach", approach, "--beta", BETA, "--c", c]
    rc, out, err = _run(capsys, argv)
    assert rc == 0 and out == ""
    assert "plant expression (beta = 3+2*x*cos(nu))" in err
    assert "k_nu_bar" not in err  # no per-step chain without --steps
    rows = _rows(err)
    rc, out, _ = _run(capsys, argv + ["--json"])
    ref = json.loads(out)
    assert rc == 0 and len(rows) == len(ref) == int(c.split(":")[2])
    for row, obj in zip(rows, ref):
        assert math.isclose(float(row[0]), obj["c"], rel_tol=1e-4)
        assert all(_same(cell, obj[name]) for cell, name in zip(row[1:1 + len(MAIN)], MAIN)), (row, obj)
        assert row[1 + len(MAIN)] == "ok"
    if approach == "gain-only":  # Ω₀ leaves the double range: written as a power of ten
        assert rows[0][MAIN.index("Omega0") + 1].startswith("10^-669.")


def test_steps_prints_the_chain(capsys):
    rc, _, err = _run(capsys, ["constants", "--beta", BETA, "--c", "1:2:2", "--steps"])
    assert rc == 0
    assert err.count("k_nu_bar") == 2 and err.count("full-kernel (printed) c = ") == 2
    assert "ε*" not in err.splitlines()[1]


def test_single_c_still_prints_the_chain(capsys):
    rc, _, err = _run(capsys, ["constants", "--beta", BETA, "--c", "1"])
    assert rc == 0 and "k_nu_bar" in err and "eps_star" in err
