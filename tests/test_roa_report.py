"""``workbench report roa --quick`` end to end (about 25 s)."""

import json
import math

from workbench.cli import main


def test_roa_report_quick(tmp_path):
    assert main(["report", "roa", "--quick", "--out", str(tmp_path)]) == 0
    md = (tmp_path / "roa.md").read_text()
    for section in ("## Findings", "## Open loop", "paper's cases", "against the horizon", "Empirical against theoretical",
                    "compatibility jump", "Convergence of the accurate scheme"):
        assert section in md
    for png in ("roa_openloop.png", "roa_gs_paper_cases.png", "roa_cases_omega.png", "roa_boundary_vs_gamma.png",
                "roa_theory.png", "roa_convergence.png"):
        assert (tmp_path / png).stat().st_size > 5_000
    data = json.loads((tmp_path / "roa_data.json").read_text())
    assert all(r["status"] == "ok" for r in data["rows"])
    # the open loop never stabilizes in the paper's cases; the GS boundary lies in (0, 2)
    assert all(0 < r["boundary"] < 2 for r in data["rows"] if r["controller"] == "gs-exact")
    # the sharp Ω₀ (Lemma S, certified) sits beside printed and tightened, below every simulated boundary
    assert "sharp (both)" in md and "gap sharp" in md
    for spec, th in data["theory_sharp"].items():
        fk, go = th["full-kernel"]["Omega0"]["log10"], th["gain-only"]["Omega0"]["log10"]
        assert fk == go and go > data["theory_tightened"][spec]["gain-only"]["Omega0"]["log10"]
        sims = [r["Omega0_boundary"] for r in data["rows"] if r["plant"] == spec and r["controller"] != "open"
                and r.get("Omega0_boundary")]
        assert sims and go < math.log10(min(sims)), spec
