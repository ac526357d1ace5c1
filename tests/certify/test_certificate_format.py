"""Certificate format 6 (one format, kind ``single`` or ``family``) and the migrations of the
older formats: single-plant 5, 4, 3 and 2, family formats 2 and 1 (``kind: family-certificate``).

Format 3 wrote the vocabulary's names (docs/vocabulary.md): each row's ``eps_star``, ``Omega0`` and
``Omega0_certified`` as ``{value, log10}`` objects and ``beta_bounds`` keyed ``B_beta, B_beta_nu,
B_beta_x, B_beta_xnu``; format 4 records the recipe, budget and box as one object each
(docs/recipe.md); format 6 adds the kind and joins the family certificate.  Every shipped
``models/*/certificate_*.json`` is format 6 (migrated by ``tools/migrate_certificates.py``); the
files as they were shipped before (single-plant format 2 and 5, family format 1 with format-3
boxes) are kept in ``tests/certify/data/format_history/``: the reader validates each against its
frozen schema and migrates it step by step; any other version is refused.
"""

from __future__ import annotations

import copy
import json
import math
import pathlib
from decimal import Decimal

import pytest

from workbench.certify.check import (BETA_BOUND_NAMES_V2, migrate_certificate_v2, migrate_certificate_v3,
                                     migrate_certificate_v4, migrate_certificate_v5,
                                     migrate_family_certificate_v1, migrate_family_certificate_v2, read_certificate)
from workbench.certify.family import family_curve
from workbench.certify.recipe import Recipe, recipe_of_v3_inputs
from workbench.constants import Quantity
from workbench.errors import InputError
from workbench.report.certificate import BOUND_LABEL, certificate_markdown
from workbench.report.family import family_markdown
from workbench.schemas import load, problems

ROOT = pathlib.Path(__file__).resolve().parents[2]
FILES = sorted((ROOT / "models").glob("*/certificate_*.json"))  # all format 6
HISTORY = sorted((ROOT / "tests" / "certify" / "data" / "format_history").glob("*.json"))  # as shipped before 6
FAMILIES = [p for p in HISTORY if json.loads(p.read_text()).get("kind") == "family-certificate"]
# one network, one plant, written before format 5 (the migrations' inputs); format 5 is migrated by its kind only
SHIPPED = [p for p in HISTORY if p not in FAMILIES and json.loads(p.read_text())["format_version"] < 5]
CURRENT = [p for p in HISTORY if p not in FAMILIES and p not in SHIPPED]
BOUND_NAMES = ["B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu"]


def _v2_row(approach="full-kernel", c=1.0):
    return {"c": c, "approach": approach, "eps_star": "0.0037154494676412156", "eps_star_log10": -2.4299886409858042,
            "eps_star_enclosure": ["3.7154494676412152e-3", "3.7154494676412158e-3"],
            "Omega0": "8.7538711026835464e-715", "Omega0_certified": "8.7538711026835459e-715",
            "Omega0_log10": -714.0577998524916, "verdict": "PASS", "margin_decades": 1.5246837015408135, "reason": ""}


def _v2_failed_row(c=0.25):
    return {"c": c, "approach": "full-kernel", "eps_star": None, "eps_star_log10": None, "eps_star_enclosure": None,
            "Omega0": None, "Omega0_certified": None, "Omega0_log10": None, "verdict": "FAIL",
            "margin_decades": None, "reason": "no ε* at this c: ..."}


def _v2_small():
    """A hand-written format-2 object: the fields the migration touches, and one it must keep."""
    return {"verdict": "PASS", "per_c": [_v2_failed_row(), _v2_row()],
            "best": {"full-kernel": _v2_row(), "gain-only": None},
            "beta_bounds": {"beta": {"lower": 4.99, "upper": 5.0, "upper_decimal": "5.0000000000000001"},
                            "beta_nu": {"lower": 7.8, "upper": 7.9, "upper_decimal": "7.9"},
                            "beta_x": {"lower": 48.0, "upper": 48.1, "upper_decimal": "48.100000000000002"},
                            "beta_xnu": {"lower": 30.9, "upper": 31.0, "upper_decimal": "31"}},
            "format_version": 2, "model": "."}


def test_migrate_certificate_v2_renames_every_field_exactly():
    old = _v2_small()
    before = copy.deepcopy(old)
    new = migrate_certificate_v2(old)
    assert old == before  # pure: the input is not changed
    assert new["format_version"] == 3
    assert new["verdict"] == "PASS" and new["model"] == "."
    o, n = old["per_c"][1], new["per_c"][1]
    assert list(n) == ["c", "approach", "eps_star", "eps_star_enclosure", "Omega0", "Omega0_certified", "verdict",
                       "margin_decades", "reason"]
    assert n["eps_star"] == {"value": o["eps_star"], "log10": o["eps_star_log10"]}
    assert n["eps_star"]["value"] == "0.0037154494676412156"
    assert n["eps_star"]["log10"] == -2.4299886409858042  # the same float, no tolerance
    assert n["Omega0"] == {"value": "8.7538711026835464e-715", "log10": -714.0577998524916}
    assert n["Omega0_certified"]["value"] == o["Omega0_certified"] == "8.7538711026835459e-715"
    # the one new number: log10 of the certified Ω₀'s decimal string, as the writer computes it
    assert n["Omega0_certified"]["log10"] == Quantity.of_decimal(o["Omega0_certified"]).log10
    assert n["Omega0_certified"]["log10"] == pytest.approx(float(Decimal(o["Omega0_certified"]).log10()), abs=1e-13)
    assert n["Omega0_certified"]["log10"] <= n["Omega0"]["log10"]  # a lower end
    for k in ("c", "approach", "eps_star_enclosure", "verdict", "margin_decades", "reason"):
        assert n[k] == o[k]
    # a failed chain's row: null stays null, the log10 fields go
    assert new["per_c"][0] == {"c": 0.25, "approach": "full-kernel", "eps_star": None, "eps_star_enclosure": None,
                               "Omega0": None, "Omega0_certified": None, "verdict": "FAIL", "margin_decades": None,
                               "reason": "no ε* at this c: ..."}
    assert new["best"] == {"full-kernel": n, "gain-only": None}
    assert list(new["beta_bounds"]) == BOUND_NAMES
    for v2, v3 in BETA_BOUND_NAMES_V2.items():
        assert new["beta_bounds"][v3] == old["beta_bounds"][v2]


def test_migrate_certificate_v2_refuses_another_version():
    for v in (1, 3, 4, None, True):
        with pytest.raises(InputError, match="format_version"):
            migrate_certificate_v2(_v2_small() | {"format_version": v})


def _without_inputs_line(md: str) -> str:
    """A certificate page without its "- inputs:" line (it prints command_inputs, whose shape is
    what format 4 changed)."""
    return "\n".join(line for line in md.splitlines() if not line.startswith("- inputs: "))


@pytest.mark.parametrize("path", SHIPPED, ids=[f"{p.parent.name}/{p.name}" for p in SHIPPED])
def test_each_shipped_certificate_migrates_to_a_valid_format_4(path):
    raw = json.loads(path.read_text())
    assert raw["format_version"] == 2
    assert problems(raw, "certificate_v2") == []
    v3 = migrate_certificate_v2(raw)
    assert problems(v3, "certificate_v3") == []
    new = migrate_certificate_v3(v3)
    assert problems(new, "certificate_v4") == []
    v5 = migrate_certificate_v4(new)
    assert problems(v5, "certificate_v5") == [] and v5 == new | {"format_version": 5}  # 4 → 5: the version only
    v6 = migrate_certificate_v5(v5)
    assert problems(v6, "certificate") == [] and v6 == {"kind": "single"} | v5 | {"format_version": 6}
    assert read_certificate(path) == v6  # the reader is the migrations
    # 3 → 4 touches command_inputs only (and the version)
    assert {k: v for k, v in new.items() if k not in ("command_inputs", "format_version")} == \
        {k: v for k, v in v3.items() if k not in ("command_inputs", "format_version")}
    inp = raw["command_inputs"]
    assert new["command_inputs"]["budget"] == {"seconds": inp["max_seconds"], "cells": None}
    assert {k: new["command_inputs"][k] for k in ("B_nu", "approaches", "cs", "variant")} == \
        {k: inp[k] for k in ("B_nu", "approaches", "cs", "variant")}
    # every shipped single-plant file predates every recorded setting: the first algorithm's recipe
    assert new["command_inputs"]["recipe"] == {
        "version": 1, "search": "ratio", "stop_when_decided": inp["stop_when_decided"], "ratio": inp["ratio"],
        "start": inp["start"], "beta_tol": 1e-4, "taylor_order": 2, "linear_jet": False, "linear_jet_order": 3,
        "batch_leaves": False, "kernel_anchor_spacing": None, "precise_centres": False}
    assert Recipe.from_certificate(raw) == Recipe.from_certificate(new) == \
        Recipe.from_json(new["command_inputs"]["recipe"])
    for row in new["per_c"] + [b for b in new["best"].values() if b]:
        old = next(p for p in raw["per_c"] if (p["approach"], p["c"]) == (row["approach"], row["c"]))
        if old["eps_star"] is None:
            assert row["eps_star"] is row["Omega0"] is row["Omega0_certified"] is None
            continue
        assert row["eps_star"] == {"value": old["eps_star"], "log10": old["eps_star_log10"]}
        assert row["Omega0"] == {"value": old["Omega0"], "log10": old["Omega0_log10"]}
        assert row["Omega0_certified"]["value"] == old["Omega0_certified"]
        assert abs(row["Omega0_certified"]["log10"] - old["Omega0_log10"]) < 1e-12 * max(1.0, abs(old["Omega0_log10"]))
    assert [new["beta_bounds"][n] for n in BOUND_NAMES] == [raw["beta_bounds"][n] for n in BETA_BOUND_NAMES_V2]
    # the Markdown written with the file reads the same from the migrated object (β rows by their vocabulary labels)
    md = path.with_suffix(".md").read_text()
    for v2, v3_name in BETA_BOUND_NAMES_V2.items():
        md = md.replace(f"\n| {v2} | ", f"\n| {BOUND_LABEL[v3_name]} | ")
    assert _without_inputs_line(certificate_markdown(new)) == _without_inputs_line(md)


@pytest.mark.parametrize("path", CURRENT, ids=[f"{p.parent.name}/{p.name}" for p in CURRENT])
def test_each_format_5_certificate_gets_its_kind(path):
    raw = json.loads(path.read_text())
    assert raw["format_version"] == 5 and problems(raw, "certificate_v5") == []
    assert read_certificate(path) == migrate_certificate_v5(raw) == {"kind": "single"} | raw | {"format_version": 6}
    assert problems(raw, "certificate") != []  # format 6 refuses a file without its kind
    assert problems(raw, "certificate_v4") != []  # format 4's frozen schema refuses it (its version, its fields)
    with pytest.raises(InputError, match="format_version 6 is not 5"):
        migrate_certificate_v5(migrate_certificate_v5(raw))


@pytest.mark.parametrize("path", FAMILIES, ids=[f"{p.parent.name}/{p.name}" for p in FAMILIES])
def test_each_family_certificate_of_family_format_1_migrates_to_format_6(path):
    raw = json.loads(path.read_text())
    assert raw["format_version"] == 1 and problems(raw, "family_certificate_v1") == []
    got = read_certificate(path)
    assert got["format_version"] == 6 and got["kind"] == "family" and len(got["boxes"]) == len(raw["boxes"])
    assert problems(got, "certificate") == []
    v2 = migrate_family_certificate_v1(raw)
    assert v2["format_version"] == 2 and problems(v2, "family_certificate_v2") == []
    assert migrate_family_certificate_v2(v2) == got  # the reader is the migrations
    assert {k: v for k, v in got.items() if k != "boxes"} == \
        {k: v for k, v in v2.items() if k != "boxes"} | {"kind": "family", "format_version": 6}
    inp = raw["command_inputs"]
    assert got["command_inputs"]["recipe"] == recipe_of_v3_inputs(inp).to_json()
    assert Recipe.from_certificate(raw) == Recipe.from_certificate(got)
    for old, new in zip(raw["boxes"], got["boxes"]):
        box = old["certificate"]
        assert box["format_version"] == 3
        want = migrate_certificate_v5(migrate_certificate_v4(migrate_certificate_v3(box, tuple(old["range"]))))
        assert new == old | {"certificate": want} and problems(want, "certificate") == [] and want["kind"] == "single"
        # the box: the family file's range, the recorded half-width, the shift route; the boxes share the recipe
        h = box["command_inputs"]["family_half_width"]
        assert want["command_inputs"]["box"] == {"parameters": {"gamma": old["range"]}, "route": "shift", "half_width": h}
        assert want["command_inputs"]["recipe"] == got["command_inputs"]["recipe"]
        # without the family's range, [γ₀ − h, γ₀ + h] rounded inwards: here exact (dyadic)
        alone = migrate_certificate_v3(box)["command_inputs"]["box"]["parameters"]["gamma"]
        g0 = box["plant"]["params"]["gamma"]
        assert alone == [g0 - h, g0 + h] == old["range"]


def test_an_inexact_half_width_box_is_recorded_inwards():
    """[γ₀ − h, γ₀ + h] of a format-3 shift box whose ends are not floats: the migrated interval is
    the nearest floats inside it (exact rational arithmetic), on 40 seeded (γ₀, h), so that each
    end is rounded the wrong way by nearest-float at least once."""
    from fractions import Fraction

    import numpy as np

    raw = json.loads(FAMILIES[0].read_text())["boxes"][0]["certificate"]
    rounded = {"lo": 0, "hi": 0}
    for g0, h in np.random.default_rng(7).uniform([3.0, 0.01], [8.0, 0.5], size=(40, 2)):
        g0, h = float(g0), float(h)
        box = copy.deepcopy(raw)
        box["command_inputs"]["family_half_width"] = h
        box["plant"]["spec"], box["plant"]["params"]["gamma"] = f"chebyshev:{g0!r}:5.0", g0
        lo, hi = migrate_certificate_v3(box)["command_inputs"]["box"]["parameters"]["gamma"]
        G, H = Fraction(g0), Fraction(h)
        assert G - H <= Fraction(lo) and Fraction(hi) <= G + H, (g0, h)
        # the nearest floats inside: one step outwards leaves the box
        assert Fraction(math.nextafter(lo, -math.inf)) < G - H and Fraction(math.nextafter(hi, math.inf)) > G + H
        rounded["lo"] += Fraction(float(G - H)) < G - H
        rounded["hi"] += Fraction(float(G + H)) > G + H
    assert rounded["lo"] and rounded["hi"], rounded


def test_other_versions_are_refused_with_the_version_named(tmp_path):
    raw = json.loads(SHIPPED[0].read_text())
    for v, shown in ((1, "1"), (7, "7"), ("3", "'3'")):
        p = tmp_path / f"v{v}.json"
        p.write_text(json.dumps(raw | {"format_version": v}))
        with pytest.raises(InputError, match=f"format_version {shown} is not supported"):
            read_certificate(p)
    p = tmp_path / "none.json"
    p.write_text(json.dumps({k: v for k, v in raw.items() if k != "format_version"}))
    with pytest.raises(InputError, match="format_version null is not supported"):
        read_certificate(p)
    # a file with the fields of another format than its version's is refused by its version's schema
    v3 = migrate_certificate_v2(raw)
    p.write_text(json.dumps(v3 | {"format_version": 2}))
    with pytest.raises(InputError, match="certificate_v2"):
        read_certificate(p)
    p.write_text(json.dumps(raw | {"format_version": 3}))
    with pytest.raises(InputError, match="certificate_v3"):
        read_certificate(p)
    p.write_text(json.dumps(migrate_certificate_v3(v3) | {"format_version": 3}))
    with pytest.raises(InputError, match="certificate_v3"):
        read_certificate(p)
    p.write_text(json.dumps(v3 | {"format_version": 4}))
    with pytest.raises(InputError, match="certificate_v4"):
        read_certificate(p)
    p.write_text(json.dumps(v3 | {"format_version": 5}))
    with pytest.raises(InputError, match="certificate_v5"):
        read_certificate(p)
    # format 6 goes by its kind: none, or one it does not have, is refused naming it
    v6 = read_certificate(SHIPPED[0])
    p.write_text(json.dumps({k: v for k, v in v6.items() if k != "kind"}))
    with pytest.raises(InputError, match="certificate kind null is not one of single, family"):
        read_certificate(p)
    p.write_text(json.dumps(v6 | {"kind": "box"}))
    with pytest.raises(InputError, match="certificate kind 'box'"):
        read_certificate(p)
    p.write_text(json.dumps(v6 | {"kind": "family"}))  # a single's fields under the family kind
    with pytest.raises(InputError, match="certificate.schema"):
        read_certificate(p)
    p.write_text(json.dumps(v3 | {"format_version": 6, "kind": "single"}))  # format 3's fields, version 6
    with pytest.raises(InputError, match="certificate.schema"):
        read_certificate(p)
    p.write_text(json.dumps(raw | {"kind": "single"}))  # a kind on a format before 6
    with pytest.raises(InputError, match="kind is a field of format 6"):
        read_certificate(p)
    for v in (2, 4, None, True):
        with pytest.raises(InputError, match="format_version"):
            migrate_certificate_v3(v3 | {"format_version": v})


def _family(box_certificate: dict) -> dict:
    return {"kind": "family-certificate", "format_version": 1, "verdict": box_certificate["verdict"],
            "family": {"plant": "chebyshev", "parameter": "gamma", "range": [3.0, 3.2], "fixed": {}},
            "B_nu": 0.1, "boxes": [{"range": [3.0, 3.2], "centre": 3.1, "half_width": 0.1,
                                    "verdict": box_certificate["verdict"], "certificate": box_certificate}],
            "spot_checks": [], "notes": [], "seconds": 1.0, "model_identity": box_certificate["model_identity"],
            "model_sha256": box_certificate["model_sha256"], "model_activation": "tanh", "versions": {},
            "command_inputs": {"B_nu": 0.1, "boxes": 1, "approaches": ["full-kernel"], "cs": [1.0],
                               "variant": "printed", "ratio": 1.05, "max_seconds": 60.0, "start": [64, 8],
                               "stop_when_decided": True, "seed": 0, "spot_checks": 0, "linear_jet": False},
            "model": "."}


def test_a_family_certificate_with_format_2_boxes_is_read_through_the_migration(tmp_path):
    raw = json.loads(SHIPPED[0].read_text())
    assert raw["format_version"] == 2 and "full-kernel" in raw["best"]
    fam = _family(raw)
    p = tmp_path / "fam.json"
    p.write_text(json.dumps(fam))
    got = read_certificate(p)
    assert got["format_version"] == 6 and got["kind"] == "family"
    assert got["boxes"][0]["certificate"] == migrate_certificate_v5(
        migrate_certificate_v4(migrate_certificate_v3(migrate_certificate_v2(raw), (3.0, 3.2))))
    assert {k: v for k, v in got.items() if k != "boxes"} == \
        {k: v for k, v in migrate_family_certificate_v1(fam).items() if k != "boxes"} | {"kind": "family",
                                                                                         "format_version": 6}
    assert got["command_inputs"]["budget"] == {"seconds": 60.0, "cells": None}
    (row,) = [r for r in family_curve(got) if r["approach"] == "full-kernel"]
    assert row["eps_star"] == {"value": raw["best"]["full-kernel"]["eps_star"],
                               "log10": raw["best"]["full-kernel"]["eps_star_log10"]}
    assert "| [3, 3.2] | full-kernel |" in family_markdown(got)
    fam["boxes"][0]["certificate"] = raw | {"format_version": 7}
    p.write_text(json.dumps(fam))
    with pytest.raises(InputError, match=r"boxes\[0\]\.certificate: certificate format_version 7 is not supported"):
        read_certificate(p)
    fam["boxes"][0]["certificate"] = raw | {"format_version": 6}  # a format-2 body under 6, without a kind
    p.write_text(json.dumps(fam))
    with pytest.raises(InputError, match=r"boxes\[0\]\.certificate: certificate kind null"):
        read_certificate(p)
    fam["boxes"][0]["certificate"] = raw
    for v in (0, 3, "2"):
        p.write_text(json.dumps(fam | {"format_version": v}))
        with pytest.raises(InputError, match="family certificate format_version .* is not supported"):
            read_certificate(p)


def test_the_schemas_pin_the_versions_the_code_reads_and_writes():
    from workbench.certify.certificate import FORMAT_VERSION
    from workbench.certify.check import CURRENT, KINDS
    from workbench.certify.recipe import RECIPE_VERSION

    assert FORMAT_VERSION == CURRENT == 6 and RECIPE_VERSION == 1 and KINDS == ("single", "family")
    one = load("certificate")
    assert one["properties"]["format_version"] == {"const": 6} and one["properties"]["kind"] == {"enum": list(KINDS)}
    for kind in KINDS:  # each kind's fields pin the same version, and its own kind
        assert one["$defs"][kind]["properties"]["format_version"] == {"const": 6}
        assert one["$defs"][kind]["properties"]["kind"] == {"const": kind} and "kind" in one["$defs"][kind]["required"]
    assert one["$defs"]["family"]["properties"]["boxes"]["items"]["properties"]["certificate"] == {"$ref": "#/$defs/single"}
    assert load("certificate_v5")["properties"]["format_version"] == {"const": 5}
    assert load("certificate_v4")["properties"]["format_version"] == {"const": 4}
    assert load("certificate_v3")["properties"]["format_version"] == {"const": 3}
    assert load("certificate_v2")["properties"]["format_version"] == {"const": 2}
    assert load("family_certificate_v2")["properties"]["format_version"] == {"const": 2}
    assert load("family_certificate_v1")["properties"]["format_version"] == {"const": 1}
    assert load("certificate")["$defs"]["recipe"]["properties"]["version"] == {"const": RECIPE_VERSION}
    assert load("certificate")["$defs"]["single"]["properties"]["beta_bounds"]["required"] == BOUND_NAMES
    # the schema's recipe has exactly the dataclass's fields, all required
    import dataclasses

    fields = {f.name for f in dataclasses.fields(Recipe)}
    assert set(load("certificate")["$defs"]["recipe"]["properties"]) == fields
    # all required but the field added after recipe version 1 was frozen (absent: false)
    assert set(load("certificate")["$defs"]["recipe"]["required"]) == fields - {"cross_slopes"}


def test_quantity_of_decimal_keeps_the_string_and_is_none_for_no_positive_number():
    q = Quantity.of_decimal("1.2e-100000000000000000000000")
    assert q.value == "1.2e-100000000000000000000000" and q.log10 == pytest.approx(-1e23)
    assert Quantity.of_decimal("5.9014390304554000e-72").log10 == pytest.approx(math.log10(5.9014390304554e-72), abs=1e-14)
    for s in ("0", "-1e-5", "nan", "inf"):
        assert Quantity.of_decimal(s).to_json() is None, s


def test_a_row_writes_quantities_and_the_format_2_names_are_deprecated_aliases():
    from workbench.certify.certificate import PerC
    from workbench.verdict import Verdict

    eps, om = Quantity("0.0037154494676412156", -2.4299886409858042), Quantity("1.7746033666745895e-72", -71.75089869889798)
    cert = Quantity.of_decimal("1.7746033666745893e-72")
    row = PerC("full-kernel", 1.5, eps, ("3.7e-3", "3.8e-3"), om, cert, Verdict.PASS, 1.2)
    js = row.to_json()
    assert js["eps_star"] == {"value": eps.value, "log10": eps.log10} and js["Omega0"] == {"value": om.value, "log10": om.log10}
    assert js["Omega0_certified"] == {"value": "1.7746033666745893e-72", "log10": cert.log10}
    import jsonschema

    jsonschema.Draft202012Validator({"$ref": "#/$defs/row", "$defs": load("certificate")["$defs"]}).validate(js)
    with pytest.warns(DeprecationWarning, match="eps_star.log10"):
        assert row.eps_star_log10 == eps.log10
    with pytest.warns(DeprecationWarning, match="Omega0.log10"):
        assert row.Omega0_log10 == om.log10
    with pytest.warns(DeprecationWarning, match="Omega0_certified.value"):
        assert row.Omega0_lower == "1.7746033666745893e-72"
    none = Quantity.none()
    failed = PerC("full-kernel", 0.25, none, None, none, none, Verdict.FAIL, None, "no ε*")
    assert {k: failed.to_json()[k] for k in ("eps_star", "Omega0", "Omega0_certified")} == dict.fromkeys(
        ("eps_star", "Omega0", "Omega0_certified"))
    with pytest.warns(DeprecationWarning):
        assert failed.eps_star_log10 is None


def test_family_curve_refuses_boxes_not_read_through_the_migration():
    raw = json.loads(SHIPPED[0].read_text())
    with pytest.raises(InputError, match="read_certificate"):
        family_curve(_family(raw))
    with pytest.raises(InputError, match="read_certificate"):
        family_curve(_family(migrate_certificate_v2(raw)))
    v4 = migrate_certificate_v3(migrate_certificate_v2(raw))
    with pytest.raises(InputError, match="read_certificate"):
        family_curve(_family(v4))
    with pytest.raises(InputError, match="read_certificate"):
        family_curve(_family(migrate_certificate_v4(v4)))
    assert family_curve(_family(migrate_certificate_v5(migrate_certificate_v4(v4))))


@pytest.mark.parametrize("path", FILES, ids=[f"{p.parent.name}/{p.name}" for p in FILES])
def test_each_shipped_certificate_is_format_6_and_its_page_a_fresh_render(path):
    """The shipped files were migrated (tools/migrate_certificates.py) and their pages re-rendered:
    the reader takes them as they are, and the page is what the renderer writes from the file now."""
    raw = json.loads(path.read_text())
    assert raw["format_version"] == 6 and raw["kind"] in ("single", "family")
    assert problems(raw, "certificate") == [] and read_certificate(path) == raw
    page = family_markdown(raw) if raw["kind"] == "family" else certificate_markdown(raw)
    assert path.with_suffix(".md").read_text() == page
