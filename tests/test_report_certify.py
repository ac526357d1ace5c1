"""`workbench report certify --quick` end to end: the shipped certificates, and the family section
(issue 22) with its figure and the loop closed per plant next to the certified Ω₀ of the box."""

from __future__ import annotations

import json
import pathlib

import pytest

from workbench.certify.check import read_certificate
from workbench.certify.family import family_curve
from workbench.cli import main
from workbench.report.certificate import family_figure_name
from workbench.report.markdown import short_number

ROOT = pathlib.Path(__file__).resolve().parents[1]
FAMILY = ROOT / "models" / "chebyshev_family_g3-4" / "certificate_printed.json"


@pytest.mark.skipif(not FAMILY.exists(), reason="no shipped family certificate")
def test_report_certify_quick_has_the_family_section(tmp_path):
    assert main(["report", "certify", "--quick", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "certificate.md").read_text()
    section = text[text.index("## One network for a plant family"):]
    assert (tmp_path / "certificate_family_chebyshev_family_g3-4.png").stat().st_size > 10_000
    # one figure per family certificate file, also for a network certified in several files
    shipped = sorted(f for f in (ROOT / "models").glob("*/certificate*.json") if json.loads(f.read_text())["kind"] == "family")
    names = {family_figure_name(str(f.relative_to(ROOT))) for f in shipped}
    assert len(names) == len(shipped)
    for n in names:
        assert (tmp_path / n).stat().st_size > 10_000 and f"]({n})" in section, n
    cert = read_certificate(FAMILY)
    rows = family_curve(cert)
    assert len(rows) == len(cert["boxes"]) and f"{cert['verdict']}" in section
    for r in rows:  # every box of the file, with its certified upper bound as the certificate has it
        line = next(ln for ln in section.splitlines() if ln.startswith(f"| [{r['range'][0]:g}, {r['range'][1]:g}] | full-kernel |"))
        assert f"{short_number(r['upper'])}]" in line and r["verdict"] in line
    # the loop at γ = lo (quick): both controllers, next to the first box's certified Ω₀
    first = rows[0]
    loop = section[section.index("### The loop closed per plant"):]
    box = f"[{first['range'][0]:g}, {first['range'][1]:g}]"
    for ctrl in ("gs-operator", "gs-exact"):
        line = next(ln for ln in loop.splitlines() if f"| {ctrl} |" in ln)
        assert box in line and f"10^{float(first['Omega0_certified']['log10']):.1f}" in line


def test_a_quick_reproduction_that_its_budget_cannot_start_is_said_so_not_a_crash(monkeypatch):
    """On a slow or busy machine the smoke run's 15 s may end before the first grid is bounded
    (BudgetTooSmall, issue 42): the reproduction says it was not re-certified, and why; a full (not
    quick) reproduction still raises."""
    from workbench.certify import certificate as cert_module
    from workbench.errors import BudgetTooSmall
    from workbench.studies import certify as study

    def too_small(*a, **kw):
        raise BudgetTooSmall("the time budget (15 s) ended while the true kernel's models were built")

    monkeypatch.setattr(cert_module, "recertify", too_small)
    cert = next(c for cs in study.shipped_certificates().values() for c in cs if c.get("kind") == "single")
    r = study._reproduce(cert, quick=True)
    assert "15 s" in r["unfinished"] and r["verdict"] is None and r["matches"] is True
    with pytest.raises(BudgetTooSmall):
        study._reproduce(cert, quick=False)
