"""The licence (issue 43, item 7): BSD-3-Clause in LICENSE, in the package metadata, and a
CITATION.cff that cites the paper the workbench checks."""

from __future__ import annotations

import pathlib
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_the_licence_is_bsd_3_clause_everywhere():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License") and "Neither the name of the copyright holder" in text
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "BSD-3-Clause" and project["license-files"] == ["LICENSE"]
    assert not any(c.startswith("License ::") for c in project["classifiers"])  # PEP 639: the expression alone
    assert project["urls"]
    assert "BSD-3-Clause" in (ROOT / "README.md").read_text()


def test_the_citation_file_cites_the_paper():
    cff = (ROOT / "CITATION.cff").read_text()
    assert cff.startswith("cff-version: 1.2.0") and "license: BSD-3-Clause" in cff
    assert "Gain Scheduling with a Neural Operator for a Transport PDE with Nonlinear Recirculation" in cff
    for name in ("Lamarque", "Bhan", "Vazquez", "Krstic"):
        assert f"family-names: {name}" in cff
