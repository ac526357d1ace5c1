"""``workbench fit`` over a parameter range that is not a shift (issue 40, item 1), and what reads
such a network's family record.
"""

from __future__ import annotations

import json

from workbench.operator.family import FamilyRange


def test_a_family_certificate_of_one_formula_does_not_cover_another_formula(tmp_path):
    """An expression family's PASS box covers the plants of its own formula only (the family record's
    ``beta``): the same parameter name in another formula is another plant."""
    from workbench import plants
    from workbench.operator.coverage import certified_B_nu

    beta = "a*(1 + 0.5*sin(2*x + nu))"
    fam = FamilyRange("expression", "a", 1.0, 2.0, (), beta=beta)
    cert = {"kind": "family", "B_nu": 0.1, "family": fam.to_json(), "boxes": [{"range": [1.0, 2.0], "verdict": "PASS"}]}
    (tmp_path / "certificate.json").write_text(json.dumps(cert))
    assert certified_B_nu(tmp_path, plants.expression(beta, {"a": 1.5})) == (0.1, "certificate.json")
    assert certified_B_nu(tmp_path, plants.expression("a*(1 + 0.5*cos(2*x + nu))", {"a": 1.5})) is None
    assert certified_B_nu(tmp_path, plants.expression(beta, {"a": 2.5})) is None
