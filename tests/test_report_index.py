"""reports/README.md opens with the findings in plain sentences (numbers read from the
summaries), then the table: no raw Python dict in a cell, each figure listed once (issue 23)."""

from __future__ import annotations

import json
import shutil
import pathlib

from workbench.commands.report import write_index
from workbench.report.proofs import _clip

REPORTS = pathlib.Path(__file__).resolve().parents[1] / "reports"


def test_the_index_of_the_committed_summaries_opens_with_the_findings(tmp_path):
    for f in REPORTS.glob("*.json"):
        shutil.copy(f, tmp_path / f.name)
    for name in ("certificate_a_bnb.png", "certificate_a_errors.png", "kernels_x.png"):
        (tmp_path / name).write_bytes(b"")
    (tmp_path / "x_summary.json").write_text("")
    (tmp_path / "roa_summary.json").write_text(json.dumps({"headline": [["q", {"A": 1, "B": [2, 3]}, "note"]]}))
    text = write_index(tmp_path).read_text()
    found, table = text.index("## What the workbench found"), text.index("## Headline numbers")
    prose = text[found:table]
    assert found < table and prose.count("**") >= 8  # at least four bold-led paragraphs
    assert "ε* = 10^-2.45" in prose and "6 of 10" in prose and "0.00208" in prose  # the committed summaries
    assert "decades above the full-kernel" not in prose  # the roa summary above is not of that format: left out
    assert "A = 1, B = 2, 3" in text and "{'" not in text
    for name in ("certificate_a_bnb.png", "kernels_x.png"):
        assert text.count(f"[{name}]") == 1


def test_clip_cuts_at_a_word_boundary():
    s = "bracket of eq:wx0 has the needed sign at the printed constants and more words"
    assert _clip(s, 200) == s
    cut = _clip(s, 40)
    assert cut.endswith(" …") and len(cut) <= 41 and s.startswith(cut[:-2]) and not cut[:-2].endswith("consta")


def test_a_constants_summary_is_read_through_its_version_never_guessed(tmp_path):
    from workbench.report.constants import SUMMARY_VERSION
    from workbench.report.findings import paragraphs

    d = json.loads((REPORTS / "constants_summary.json").read_text())
    assert d["version"] == SUMMARY_VERSION == 2
    (tmp_path / "constants_summary.json").write_text(json.dumps(d))
    assert any("ε* = 10^-2.45" in p for p in paragraphs(tmp_path))
    old = dict(d)
    old.pop("version")  # version 1 had no version field (and bare log10 floats under "log10")
    (tmp_path / "constants_summary.json").write_text(json.dumps(old))
    assert not any("ε*" in p for p in paragraphs(tmp_path))
    text = write_index(tmp_path).read_text()
    assert "(unreadable summary)" in text and "version None, not 2" in text
