"""reports/README.md opens with the findings in plain sentences (numbers read from the
summaries), then the table: no raw Python dict in a cell, each figure listed once (issue 23)."""

from __future__ import annotations

import json
import math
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
    assert d["version"] == SUMMARY_VERSION == 3
    (tmp_path / "constants_summary.json").write_text(json.dumps(d))
    assert any("ε* = 10^-2.45" in p for p in paragraphs(tmp_path))
    # version 2 glued approach and variant into one key; read through migrate_summary_v2, same numbers
    v2 = dict(d, version=2, constants={f"{ap}/{v}": row for ap, rows in d["constants"].items() for v, row in rows.items()})
    (tmp_path / "constants_summary.json").write_text(json.dumps(v2))
    assert any("ε* = 10^-2.45" in p for p in paragraphs(tmp_path))
    from workbench.report.constants import migrate_summary_v2

    assert migrate_summary_v2(v2) == d
    old = dict(d)
    old.pop("version")  # version 1 had no version field (and bare log10 floats under "log10")
    (tmp_path / "constants_summary.json").write_text(json.dumps(old))
    assert not any("ε*" in p for p in paragraphs(tmp_path))
    text = write_index(tmp_path).read_text()
    assert "(unreadable summary)" in text and "version None, not 3" in text
    (tmp_path / "constants_summary.json").write_text(json.dumps(dict(d, version=7)))  # an unknown version
    assert "version 7, not 3" in write_index(tmp_path).read_text()


def test_the_certificate_summary_has_a_version_and_the_vocabularys_keys(tmp_path):
    from workbench.report.certificate import SUMMARY_VERSION, migrate_summary_v1, read_summary
    from workbench.report.findings import paragraphs

    d = json.loads((REPORTS / "certificate_summary.json").read_text())
    assert d["version"] == SUMMARY_VERSION == 2
    for r in d["rows"]:
        assert set(r["eps_star"]) == {"value", "log10"} and "Omega0" not in r
        assert (r["Omega0_certified"] is not None) == (r["verdict"] == "PASS")  # certified only on a PASS row
    # version 1 (no version field): bare decimal strings, "Omega0" the certified region on every row
    v1 = {"rows": [{"network": "n", "approach": "full-kernel", "variant": "printed", "verdict": "PASS", "c": 1.0,
                    "eps_star": "2.5e-400", "sum_upper": 1e-401, "margin_decades": 0.3, "Omega0": "1e-72"},
                   {"network": "n", "approach": "gain-only", "variant": "printed", "verdict": "FAIL", "c": 1.0,
                    "eps_star": "3e-5", "sum_upper": 1e-3, "margin_decades": -1.5, "Omega0": "4e-700"}],
          "headline": []}
    m = migrate_summary_v1(v1)
    assert m["version"] == 2 and m["rows"][0]["eps_star"]["value"] == "2.5e-400"
    assert abs(m["rows"][0]["eps_star"]["log10"] - (-400 + math.log10(2.5))) < 1e-12
    assert m["rows"][0]["Omega0_certified"]["value"] == "1e-72" and m["rows"][1]["Omega0_certified"] is None
    assert read_summary(v1) == m and read_summary(m) is m
    (tmp_path / "certificate_summary.json").write_text(json.dumps(v1))
    assert any("1 of 2" in p for p in paragraphs(tmp_path))
    (tmp_path / "certificate_summary.json").write_text(json.dumps(dict(m, version=9)))
    assert not any("of 2" in p for p in paragraphs(tmp_path))
    try:
        read_summary(dict(m, version=9))
    except ValueError as exc:
        assert "version 9" in str(exc)
    else:
        raise AssertionError("an unknown certificate_summary.json version was read")
