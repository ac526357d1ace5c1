"""One vocabulary (issue 23, docs/vocabulary.md): the same name for the same quantity in Python,
JSON, JSONL and tables.  Real outputs are walked for the spellings the vocabulary retired
(a ``log10_`` prefix or ``_log10`` suffix glued to a quantity, an approach glued into a key,
``omega0_boundary``), and the verdict mapping is checked against the code's own words."""

from __future__ import annotations

import json
import math
import pathlib
import re
from decimal import Decimal

import pytest

from workbench.cli import main

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "vocabulary.md"
APPROACHES = ("full-kernel", "gain-only")
RETIRED = re.compile(r"^log10_|_log10$|^omega0_boundary$|^bounds$")


def _keys(obj, path="$"):
    """(path, key) of every key in a JSON object, recursively."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield path, k
            yield from _keys(v, f"{path}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _keys(v, f"{path}[{i}]")


def _bad_keys(obj):
    return [(p, k) for p, k in _keys(obj)
            if RETIRED.search(k) or ("-" in k and k not in APPROACHES and "/" not in k)]


def _cli_json(capsys, argv, rc=0):
    assert main(argv) == rc, argv
    return json.loads(capsys.readouterr().out)


def test_the_vocabulary_is_linked_from_the_readme():
    assert DOC.is_file()
    assert "docs/vocabulary.md" in (ROOT / "README.md").read_text()


def test_the_verdict_table_maps_every_verdict_and_every_claim_word():
    import proofs_numeric
    from workbench.verdict import Verdict

    text = DOC.read_text()
    table = text[text.index("## Verdicts"):text.index("## Versions")]
    lines = table.splitlines()
    head = next(i for i, r in enumerate(lines) if r.startswith("|---"))
    rows = {r.split("|")[1].strip(" `"): r for r in lines[head + 1:] if r.startswith("| `")}
    assert set(rows) == {v.value for v in Verdict}
    for v in Verdict:
        assert f"`{v.claim_word}`" in rows[v.value] and f"| {v.exit_code} |" in rows[v.value]
    for word in proofs_numeric.WORDS:
        assert f"`{word}`" in table, word


def test_constants_outputs_use_the_vocabulary(capsys):
    outs = [_cli_json(capsys, ["constants", "--json"]),
            _cli_json(capsys, ["constants", "--json", "--variant", "tightened", "--plant", "chebyshev"]),
            _cli_json(capsys, ["constants", "--json", "--approach", "gain-only", "--c", "1:3:2"]),
            _cli_json(capsys, ["constants", "--json", "--optimize", "--c", "0.2:5:20"])]
    for out in outs:
        assert _bad_keys(out) == []
    one, _, _, opt = outs
    assert list(one["beta_bounds"]) == ["B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu"]
    assert opt["beta_bounds"] == opt["constants_at_optimum"]["beta_bounds"]
    assert set(opt["optimum"]["Omega0"]) == {"value", "log10"} == set(opt["optimum"]["eps_star"])


def test_roa_json_rows_nest_per_approach_and_agree_with_the_jsonl(tmp_path, capsys):
    results = tmp_path / "r.jsonl"
    out = _cli_json(capsys, ["roa", "--controllers", "linear", "--n", "30", "--horizon", "2", "--rtol", "0.3",
                             "--B-nu-list", "0.1", "--workers", "1", "--json", "--results", str(results)])
    assert _bad_keys(out) == []
    (rec,) = [json.loads(line) for line in results.read_text().splitlines()]
    assert _bad_keys(rec) == []
    (row,) = out["points"]
    assert row["Omega0_boundary"] == rec["Omega0_boundary"] > 0  # one name, --json and JSONL
    for ap in APPROACHES:
        th = row["theory"][ap]
        assert th["Omega0"] == out["omega0_columns"][row["plant"]][ap]["Omega0"]
        want = math.log10(row["Omega0_boundary"]) - th["Omega0"]["log10"]
        assert th["ratio"]["log10"] == pytest.approx(want, abs=1e-12)
        assert float(Decimal(th["ratio"]["value"]).log10()) == pytest.approx(want, abs=1e-9)  # may be 10^700


def test_certificates_use_the_vocabulary():
    """Certificate format 4: the shipped (format 2) files read through the migrations, and the schema
    every written certificate follows, use no retired spelling; β bounds by their four names."""
    from workbench.certify.check import read_certificate
    from workbench.schemas import load

    shipped = sorted((ROOT / "models").glob("*/certificate_*.json"))
    assert shipped
    for path in shipped:
        cert = read_certificate(path)
        if cert["kind"] == "family":  # its boxes are certificates
            for box in cert["boxes"]:
                assert _bad_keys({k: v for k, v in box["certificate"].items() if k != "versions"}) == []
            continue
        assert cert["format_version"] == 6  # the shipped files, migrated (tools/migrate_certificates.py)
        assert _bad_keys({k: v for k, v in cert.items() if k != "versions"}) == []  # package names are not quantities
        assert list(cert["beta_bounds"]) == ["B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu"]
        for row in cert["per_c"] + [b for b in cert["best"].values() if b]:
            for q in ("eps_star", "Omega0", "Omega0_certified"):
                assert row[q] is None or set(row[q]) == {"value", "log10"}, (path, q)
    schema = load("certificate")
    assert _bad_keys({k: v for k, v in schema.items() if k != "$defs"} | schema["$defs"]) == []


def test_the_doc_lists_the_certificate_and_its_migration():
    text = DOC.read_text()
    assert "Not yet in this vocabulary" not in text
    versions = text[text.index("## Versions"):]
    assert "migrate_certificate_v2" in versions and "read_certificate" in versions
    table = text[text.index("## Quantities"):text.index("## Verdicts")]
    assert "Omega0_certified" in table and "PerC" in table
