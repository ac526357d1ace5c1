"""The README's "Your own plant" walk-through, end to end with --quick settings (issue 20):
bounds → constants (summary per c) → report constants → fit → certify → roa, for
β = 3 + 2x·cos ν on B_ν = 0.1.  Each step must exit as documented and name that plant."""

from __future__ import annotations

import contextlib
import io
import json

from workbench import plants
from workbench.cli import main

BETA = "3+2*x*cos(nu)"
SPEC = plants.to_spec(plants.expression(BETA))  # expr:3+2*x*cos(nu)


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def test_own_plant_walkthrough(tmp_path):
    plant = ["--beta", BETA, "--B-nu", "0.1"]

    rc, _, err = _run(["bounds", *plant])
    assert rc == 0 and BETA in err and "bounds vector" in err and "B_beta      = 5" in err

    rc, _, err = _run(["constants", *plant, "--c", "0.5:10:4"])
    assert rc == 0 and f"plant expression (beta = {BETA})" in err
    assert len([ln for ln in err.splitlines() if ln.rstrip().endswith(" ok")]) == 4

    rc, out, _ = _run(["report", "constants", "--quick", *plant, "--out", str(tmp_path / "reports"), "--json"])
    page = next(f for f in json.loads(out)["constants"] if f.endswith(".md"))
    assert rc == 0 and f"`{SPEC}`" in open(page, encoding="utf-8").read()

    net = tmp_path / "net"
    rc, out, err = _run(["fit", str(net), *plant, "--quick"])
    assert rc == 0 and f"for the plant {SPEC}, B_ν = 0.1" in err and "dense four-term error" in out

    # the plant comes from the checkpoint's sidecar; a tiny budget may leave it UNDECIDED (exit 2)
    rc, out, err = _run(["certify", str(net), "--quick", "--approach", "full-kernel", "--c", "1",
                         "--max-cells", "600", "--json"])
    cert = json.loads(out)
    assert rc in (0, 2), err
    assert SPEC in err and cert["verdict"] in ("PASS", "UNDECIDED") and SPEC in json.dumps(cert["plant"])

    rc, out, err = _run(["roa", "--beta", BETA, "--controllers", "linear,gs-exact,gs-operator", "--model", str(net),
                         "--n", "40", "--horizon", "4", "--rtol", "0.1", "--B-nu-list", "0.1", "--workers", "1",
                         "--results", str(tmp_path / "roa.jsonl"), "--json"])
    res = json.loads(out)
    assert rc == 0 and res["plants"] == [SPEC] and {p["plant"] for p in res["points"]} == {SPEC}
    assert all(p["status"] == "ok" and p["boundary"] for p in res["points"])
    assert f"Ω₀ columns for {SPEC}" in err and "B_ν = 0.1" in err
