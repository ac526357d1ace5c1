"""`workbench constants` end to end, the `constants` report and bench in quick mode."""

from __future__ import annotations

import json

import mpmath
import pytest

from workbench.cli import main

ISSUE = "5,7.85398,48.0155,30.9529"


def _run(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_issue_example_json(capsys):
    rc, out, _ = _run(capsys, ["constants", "--approach", "full-kernel", "--c", "1", "--bounds", ISSUE,
                               "--B-nu", "0.1", "--variant", "printed", "--json"])
    assert rc == 0
    d = json.loads(out)
    for key in ("approach", "variant", "c", "B_nu", "bounds"):
        assert key in d
    assert d["bounds"] == [5.0, 7.85398, 48.0155, 30.9529]
    for name in ("eps_star", "R0", "Psi0", "Omega0", "M", "delta", "rho", "R1", "eps1", "R2", "eps2", "R3",
                 "alpha", "k_nu_bar", "k_xnu_bar", "l_bar", "Omega_bar", "l_x_bar"):
        v = d[name]
        assert set(v) == {"value", "log10", "enclosure", "eq"}
        lo, hi = (float(x) for x in v["enclosure"])
        assert lo <= float(v["value"]) <= hi
        assert len(v["value"].split("e")[0].replace(".", "").lstrip("0")) >= 15
    assert d["eps_star"]["eq"] == "eq:eps_star" and d["R0"]["eq"] == "eq:R0_def"


def test_gain_only_value_below_double_range_is_a_string(capsys):
    rc, out, _ = _run(capsys, ["constants", "--approach", "gain-only", "--c", "1", "--bounds", ISSUE, "--json"])
    assert rc == 0
    d = json.loads(out)
    assert d["eps_star"]["eq"] == "eq:epsilon_start_pbc"
    # below double range: the decimal string carries it (float() of it would give 0.0)
    value = mpmath.mpf(d["eps_star"]["value"])
    assert value > 0 and float(mpmath.log10(value)) == pytest.approx(d["eps_star"]["log10"], abs=1e-12)
    lo, hi = (mpmath.mpf(v) for v in d["eps_star"]["enclosure"])
    assert 0 < lo <= value <= hi
    assert -326.5 < d["eps_star"]["log10"] < -325.5


def test_plant_sweep_tightened(capsys):
    rc, out, _ = _run(capsys, ["constants", "--plant", "chebyshev", "--gamma", "3", "--variant", "tightened",
                               "--c", "1:3:3", "--approach", "gain-only", "--json"])
    assert rc == 0
    d = json.loads(out)
    assert isinstance(d, list) and [x["c"] for x in d] == [1.0, 2.0, 3.0]
    assert set(d[0]["sups"]) == {"k", "k_nu", "k_x", "k_xnu", "l", "l_nu"}
    assert d[0]["bounds"][2] >= 48.05  # measured, not the issue's sampled 48.0155


def test_optimize_json(capsys):
    rc, out, _ = _run(capsys, ["constants", "--bounds", ISSUE, "--optimize", "--json"])
    assert rc == 0
    d = json.loads(out)
    assert 0.4 < d["optimum"]["c"] < 0.6
    assert d["constants_at_optimum"]["Omega0"]["log10"] == pytest.approx(d["optimum"]["log10_Omega0"])


def test_elasticities_flag_and_table(capsys):
    rc, out, _ = _run(capsys, ["constants", "--bounds", ISSUE, "--elasticities", "--json"])
    assert rc == 0 and "B_beta_x" in json.loads(out)["elasticities"]["Omega0"]
    rc, out, err = _run(capsys, ["constants", "--bounds", ISSUE])
    assert rc == 0 and "eps_star" in err and out == ""


@pytest.mark.parametrize("argv,match", [
    (["--c", "0"], "--c"),
    (["--c", "-1"], "--c"),
    (["--c", "nan"], "--c"),
    (["--c", "1:2"], "--c"),
    (["--approach", "gain-only", "--c", "0.5"], "c must be ≥ 1"),
    (["--bounds", "1,2,3"], "--bounds"),
    (["--bounds", "1,2,-3,4"], "--bounds"),
    (["--bounds", "1,2,x,4"], "--bounds"),
    (["--B-nu", "0"], "--B-nu"),
    (["--bounds", ISSUE, "--plant", "chebyshev"], "not both"),
])
def test_bad_arguments_exit_3_with_message(capsys, argv, match):
    if "--bounds" not in argv:
        argv = argv + ["--bounds", ISSUE]
    rc, out, err = _run(capsys, ["constants", *argv])
    assert rc == 3
    assert match in err and out == ""


def test_unknown_variant_exit_3(capsys):
    rc, _, _ = _run(capsys, ["constants", "--bounds", ISSUE, "--variant", "sloppy"])
    assert rc == 3


def test_report_quick(tmp_path, capsys):
    rc = main(["report", "constants", "--quick", "--out", str(tmp_path)])
    assert rc == 0
    md = (tmp_path / "constants.md").read_text()
    for section in ("## Errata", "## Claimed large-c orders", "## Optimal c", "## Elasticities", "## Findings",
                    "## Monotonicity", "eq:epsilon_start_pbc"):
        assert section in md
    assert len(list(tmp_path.glob("*.png"))) >= 2


def test_bench_quick():
    from workbench.bench.constants import run

    table = run(quick=True)
    assert "optimal c" in table and "Arb sweep" in table
