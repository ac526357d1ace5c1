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


@pytest.mark.parametrize("argv, says", [
    (["report", "certify", "--plant", "exponential"], "--model"),  # the network to certify
    (["report", "constants", "--gamma", "3:4"], "report certify"),  # a range: certify only
    (["report", "roa", "constants", "--gamma", "3:4", "--model", "@ZERO@"], "--model applies"),
    (["report", "kernels", "--model", "@ZERO@"], "--model applies"),
    (["report", "roa", "--gamma", "3,4"], "only `roa` takes one"),
    (["report", "roa", "--model", "@MISSING@"], "--model"),
])
def test_report_model_and_ranges_refused_where_they_do_not_apply(tmp_path, argv, says, capsys):
    from tests.test_roa_plant_flags import _zero_model

    zero = str(_zero_model(tmp_path / "zero"))
    out = tmp_path / "out"
    argv = [a.replace("@ZERO@", zero).replace("@MISSING@", str(tmp_path / "missing")) for a in argv]
    assert main([*argv, "--out", str(out)]) == 3
    assert says in capsys.readouterr().err
    assert not out.exists() or not any(out.iterdir())


def test_report_roa_with_a_model_draws_its_loop_for_any_plant(tmp_path, capsys, monkeypatch):
    """``report roa --model DIR`` with plant flags: the network's gs-operator row beside the exact
    kernel's, a figure on the page, and no absolute path in the page's JSON (issue 43, item 3)."""
    from tests.test_roa_plant_flags import _zero_model

    monkeypatch.chdir(tmp_path)
    _zero_model(tmp_path / "net")
    assert main(["report", "roa", "--quick", "--beta", BETA, "--model", "net", "--out", "out", "--json"]) == 0
    written = json.loads(capsys.readouterr().out)["roa"]
    page = next(pathlib.Path(f) for f in written if f.endswith(".md")).read_text()
    fig = next(pathlib.Path(f) for f in written if f.endswith(".png"))
    assert fig.stat().st_size > 10_000 and f"![boundaries]({fig.name})" in page
    assert "gs-operator" in page and "`../net`" in page
    js = json.loads(next(pathlib.Path(f) for f in written if f.endswith(".json")).read_text())
    assert js["version"] == 1 and js["model"] == "../net"
    assert {p["controller"] for p in js["points"]} == {"linear", "gs-exact", "gs-operator"}
    rows = {p["controller"]: p for p in js["points"]}
    assert all(r["status"] == "ok" for r in rows.values()) and rows["gs-exact"]["boundary"] > 0
    # the zero network's loop is this plant's open loop, unstable (3 + 2x cos ν > 0): no stable amplitude
    assert rows["gs-operator"]["boundary"] is None and rows["gs-operator"]["bracket"] != "bracketed"
    records = [json.loads(line) for line in next(pathlib.Path(f) for f in written if f.endswith(".jsonl"))
               .read_text().splitlines()]
    assert {r["point"]["settings"]["model"] for r in records} == {None, "../net"}
    assert "PLACEHOLDER" not in page and "\n## " in page


def test_report_certify_takes_the_plant_flags_and_the_model(tmp_path, capsys, monkeypatch):
    """``report certify --plant ... --model DIR``: the network's certificate for that plant (format 6,
    its model path relative to the page), a figure, and a page with no empty section; the
    certificate it writes is one ``certify --check`` reads."""
    from tests.test_roa_plant_flags import _zero_model
    from workbench.certify.check import read_certificate

    monkeypatch.chdir(tmp_path)
    _zero_model(tmp_path / "net")
    assert main(["report", "certify", "--quick", "--plant", "exponential", "--B-nu", "0.05", "--model", "net",
                 "--out", "out", "--json"]) == 0
    written = json.loads(capsys.readouterr().out)["certify"]
    js = next(pathlib.Path(f) for f in written if f.endswith(".json"))
    cert = read_certificate(js)
    assert cert["kind"] == "single" and cert["format_version"] == 6 and cert["model"] == "../net"
    assert cert["plant"]["spec"] == plants.to_spec(plants.family("exponential").build(a0=None, a1=None, lam0=None,
                                                                                        lam1=None))
    assert cert["B_nu"] == 0.05 and cert["verdict"] == "FAIL"  # k̂ ≡ 0: its error is the kernel itself
    page = next(pathlib.Path(f) for f in written if f.endswith(".md")).read_text()
    fig = next(pathlib.Path(f) for f in written if f.endswith(".png"))
    assert fig.stat().st_size > 10_000 and f"]({fig.name})" in page and "**verdict: FAIL**" in page
    heads = [i for i, line in enumerate(page.splitlines()) if line.startswith("#")]
    lines = page.splitlines()
    assert all(any(x.strip() for x in lines[a + 1:b]) for a, b in zip(heads, heads[1:] + [len(lines)]))  # no empty section
