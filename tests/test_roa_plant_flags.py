"""roa and the plant flags: --gammas sweeps the chebyshev family only (issue 20)."""

from __future__ import annotations

import pathlib
import subprocess
import sys

import pytest


@pytest.mark.parametrize("flags", [["--beta", "3+2*x*cos(nu)"], ["--plant", "exponential"]])
def test_gammas_with_another_plant_is_refused(flags):
    r = subprocess.run([str(pathlib.Path(sys.executable).parent / "workbench"), "roa", *flags, "--gammas", "3,4", "--no-theory"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 3, r.stderr
    assert "--gammas" in r.stderr and flags[0] in r.stderr


# ---------------------------------------------------------------------------
# roa --beta / --plant sweeps the plant it was given, end to end (issue 20)
# ---------------------------------------------------------------------------

QUICK = ["--n", "30", "--horizon", "2", "--rtol", "0.3", "--B-nu-list", "0.05,0.1", "--workers", "1", "--json"]
BETA = "3+2*x*cos(nu)"


def _zero_model(path):
    """A DeepONet whose output is identically 0: gs-operator ≡ open loop on whatever plant it is given."""
    import numpy as np
    import torch

    from workbench.operator.io import save_model
    from workbench.operator.model import ModelConfig, OperatorModel

    cfg = ModelConfig(branch=(12, 8, 4), trunk=(1, 4), activation="tanh", grid=tuple(np.linspace(0.0, 1.0, 11)),
                      nu_index=10)
    model = OperatorModel(cfg)
    with torch.no_grad():
        for prm in model.net.parameters():
            prm.zero_()
    model.refresh()
    return save_model(model, path)


def _roa(capsys, tmp_path, name, flags, controllers="open,linear,gs-exact"):
    import json

    from workbench.cli import main

    extra = []
    if "gs-operator" in controllers:
        extra = ["--model", str(_zero_model(tmp_path / f"zero_{name}"))]
    results = tmp_path / f"{name}.jsonl"
    rc = main(["roa", *flags, "--controllers", controllers, *extra, *QUICK, "--results", str(results)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    stored = [json.loads(line) for line in results.read_text().splitlines() if line.strip()]
    return json.loads(cap.out), cap.err, stored


def test_roa_beta_sweeps_the_given_plant(tmp_path, capsys):
    from workbench import plants

    spec = plants.to_spec(plants.expression(BETA))
    out, err, stored = _roa(capsys, tmp_path, "beta", ["--beta", BETA], "open,linear,gs-exact,gs-operator")
    assert out["plants"] == [spec] and spec.startswith("expr")
    rows = {r["controller"]: r for r in out["points"]}
    assert set(rows) == {"open", "linear", "gs-exact", "gs-operator"}
    assert all(r["plant"] == spec and r["status"] == "ok" for r in rows.values())
    assert {s["point"]["plant"] for s in stored} == {spec}  # the results file records the plant given
    assert list(out["theory"]) == [spec]
    # the zero network sees the plant's β and returns 0: the gs-operator sweep is the open loop of THIS plant
    evals = {s["point"]["controller"]: [(e["amplitude"], e["stable"], e["omega_final"]) for e in s["evaluations"]]
             for s in stored}
    assert evals["gs-operator"] == evals["open"]
    # the Ω₀ columns say which c and B_ν they use, in JSON and in the text
    for ap in ("full-kernel", "gain-only"):
        col = out["omega0_columns"][spec][ap]
        assert col is not None and col["B_nu"] in (0.05, 0.1)
        assert all(r["theory"][ap]["c"] == col["c"] and r["theory"][ap]["B_nu"] == col["B_nu"]
                   and r["theory"][ap]["Omega0"] == col["Omega0"] for r in rows.values())
        assert set(col["Omega0"]) == {"value", "log10"}
        assert not any("-" in k or k.startswith("log10") for r in rows.values() for k in r)  # per approach: nested
        th = out["theory"][spec][ap]
        assert (th["c"], th["B_nu"]) == (col["c"], col["B_nu"])
    line = next(ln for ln in err.splitlines() if ln.startswith(f"Ω₀ columns for {spec}"))
    fk = out["omega0_columns"][spec]["full-kernel"]
    assert f"c = {fk['c']:.6g}, B_ν = {fk['B_nu']:g}" in line and "{0.05, 0.1}" in line

    # ... and the results differ from the chebyshev default's
    ref, _, ref_stored = _roa(capsys, tmp_path, "default", [])
    cheb = plants.to_spec(plants.chebyshev(3.0))
    assert ref["plants"] == [cheb] and {s["point"]["plant"] for s in ref_stored} == {cheb}
    ref_rows = {r["controller"]: r for r in ref["points"]}
    for c in ("linear", "gs-exact"):
        assert rows[c]["boundary"] != ref_rows[c]["boundary"], c
    ref_open = next(s for s in ref_stored if s["point"]["controller"] == "open")["evaluations"][0]
    assert ref_open["amplitude"] == evals["open"][0][0] and ref_open["omega_final"] != evals["open"][0][2]
    for ap in ("full-kernel", "gain-only"):
        assert out["omega0_columns"][spec][ap]["Omega0"] != ref["omega0_columns"][cheb][ap]["Omega0"]


@pytest.mark.parametrize("flags, spec", [
    (["--plant", "exponential", "--a0", "2"], "exponential:2:0.5:-1:1"),
    (["--gamma", "4"], None),
])
def test_roa_family_flags_reach_the_sweep(tmp_path, capsys, flags, spec):
    from workbench import plants

    out, _, stored = _roa(capsys, tmp_path, "fam", flags, "linear")
    want = plants.to_spec(plants.chebyshev(4.0)) if spec is None else plants.to_spec(
        plants.family("exponential").build(a0=2.0, a1=None, lam0=None, lam1=None))
    assert out["plants"] == [want] and {s["point"]["plant"] for s in stored} == {want}
    assert out["points"][0]["plant"] == want


def test_a_record_stores_a_relative_model_path_and_none_for_a_point_without_a_network(tmp_path, capsys, monkeypatch):
    """No absolute path in a record (issue 43): the gs-operator point stores its checkpoint relative
    to the results file's folder, a linear point none (nor its identity: its key does not depend on
    the --model beside it); the reader resolves the path, and a moved pair of folders still resumes."""
    import json
    import shutil

    from workbench.cli import main
    from workbench.roa.storage import load_results

    work = tmp_path / "work"
    (work / "runs").mkdir(parents=True)
    _zero_model(work / "net")
    monkeypatch.chdir(work)
    argv = ["roa", "--controllers", "linear,gs-operator", "--model", "net", *QUICK, "--no-theory",
            "--results", "runs/r.jsonl"]
    assert main(argv) == 0
    capsys.readouterr()
    stored = {d["point"]["controller"]: d for d in map(json.loads, (work / "runs/r.jsonl").read_text().splitlines())}
    assert stored["linear"]["point"]["settings"]["model"] is None
    assert stored["linear"]["point"]["settings"]["model_sha256"] is None
    assert stored["gs-operator"]["point"]["settings"]["model"] == "../net"
    got = load_results(work / "runs/r.jsonl")
    op = next(r for r in got.values() if r.point.controller == "gs-operator")
    assert op.point.settings.model == str((work / "net").resolve())
    # the linear point's key is the one a run without --model makes: reused there
    assert main(["roa", "--controllers", "linear", *QUICK, "--no-theory", "--results", "runs/r.jsonl"]) == 0
    assert json.loads(capsys.readouterr().out)["reused"] == 1
    # move the pair: the relative path resolves against the results file's new folder, every point is reused
    shutil.move(str(work), str(tmp_path / "moved"))
    monkeypatch.chdir(tmp_path / "moved")
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["reused"] == 2
