"""``report constants`` / ``report roa`` with plant flags write the pages of that plant (issue 20)."""

from __future__ import annotations

import json
import pathlib

import pytest

from workbench import plants
from workbench.bounds import estimate_bounds
from workbench.cli import main

BETA = "3+2*x*cos(nu)"


def test_report_constants_and_roa_for_a_beta(tmp_path, capsys):
    rc = main(["report", "constants", "roa", "--quick", "--beta", BETA, "--out", str(tmp_path), "--json"])
    written = json.loads(capsys.readouterr().out)
    assert rc == 0
    spec = plants.to_spec(plants.expression(BETA))
    files = [pathlib.Path(f) for f in written["constants"] + written["roa"]]
    assert all(f.exists() for f in files)
    cmd = next(f for f in files if f.name.startswith("constants_plant_") and f.suffix == ".md").read_text()
    assert f"`{spec}`" in cmd and f"β(x, ν) = `{BETA}`" in cmd and "Optimal c" in cmd
    cj = json.loads(next(f for f in files if f.name.startswith("constants_plant_") and f.suffix == ".json").read_text())
    assert cj["plant"] == spec and cj["B_nu"] == 0.1
    from workbench.report.constants import PLANT_SUMMARY_VERSION

    assert cj["version"] == PLANT_SUMMARY_VERSION == 2  # nested per approach, then variant: no "/" in a key
    assert set(cj["optimal"]) <= {"full-kernel", "gain-only"} and cj["optimal"]
    assert all(set(v) <= {"printed", "corrected", "tightened"} for v in cj["optimal"].values())
    assert cj["beta_bounds"] == pytest.approx(estimate_bounds(plants.expression(BETA), 0.1).upper.to_json())
    # the chebyshev default's B̆ is another: the page is not the paper's plant under a new name
    assert cj["beta_bounds"] != pytest.approx(estimate_bounds(plants.chebyshev(3.0), 0.1).upper.to_json())
    rj = json.loads(next(f for f in files if f.name.startswith("roa_plant_") and f.suffix == ".json").read_text())
    assert rj["plant"] == spec and {p["plant"] for p in rj["points"]} == {spec}
    assert rj["omega0_columns"][spec]["full-kernel"]["B_nu"] == 0.1
    rmd = next(f for f in files if f.name.startswith("roa_plant_") and f.suffix == ".md").read_text()
    assert f"Ω₀ columns for {spec}" in rmd and "B_ν = 0.1" in rmd


def test_report_family_flags_name_the_plant(tmp_path, capsys):
    assert main(["report", "constants", "--quick", "--gamma", "4", "--B-nu", "0.2", "--out", str(tmp_path), "--json"]) == 0
    written = json.loads(capsys.readouterr().out)
    cj = json.loads(pathlib.Path(next(f for f in written["constants"] if f.endswith(".json"))).read_text())
    assert cj["plant"] == plants.to_spec(plants.chebyshev(4.0)) and cj["B_nu"] == 0.2


@pytest.mark.parametrize("argv", [
    ["report", "--beta", BETA],                 # all reports: only constants and roa take a plant
    ["report", "kernels", "--beta", BETA],
    ["report", "constants", "--B-nu", "0.2"],   # --B-nu without a plant
    ["report", "constants", "--beta", "x +"],   # the parser refuses it
])
def test_report_plant_flags_refused_where_they_do_not_apply(tmp_path, argv):
    assert main([*argv, "--out", str(tmp_path)]) == 3
    assert not any(tmp_path.iterdir())
