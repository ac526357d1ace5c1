"""A certificate's page says "certified" only of a PASS (issue 43, item 6: an UNDECIDED or FAIL
best row printed a "certified Ω₀")."""

from __future__ import annotations

import pathlib

from workbench.certify.check import read_certificate
from workbench.report.certificate import certificate_markdown

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_only_a_pass_row_prints_a_certified_region():
    cert = read_certificate(ROOT / "models" / "chebyshev_g3_fullkernel" / "certificate_printed.json")
    md = certificate_markdown(cert)
    fk, go = md.split("## full-kernel: verdict against c")[1].split("## gain-only: verdict against c")
    assert cert["best"]["full-kernel"]["verdict"] == "PASS" and "certified Ω₀ = " in fk
    assert cert["best"]["gain-only"]["verdict"] == "FAIL" and "certified Ω₀" not in go.split("## Provenance")[0]
    assert "no region certified (only a PASS certifies one)" in go
    rows = [line.split(" | ") for line in md.splitlines() if line.startswith("| ") and " | PASS | " in line
            or line.startswith("| ") and (" | FAIL | " in line or " | UNDECIDED | " in line)]
    assert rows
    for r in rows:
        assert (r[-1].strip(" |") == "— (not a PASS)") == (r[4] != "PASS"), r


def test_the_shipped_pages_are_the_renderings_of_their_files():
    """Every shipped single-plant certificate page is the current rendering of its JSON (re-rendered
    with this change: the β labels of the vocabulary and no region on a row that is not a PASS)."""
    for path in sorted((ROOT / "models").glob("*/certificate_*.json")):
        cert = read_certificate(path)
        if cert["kind"] == "family":
            continue
        assert path.with_suffix(".md").read_text() == certificate_markdown(cert), path
