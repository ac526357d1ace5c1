"""The values a certification is made of (workbench/certify/recipe.py, docs/recipe.md).

* a Recipe, a Budget and a PlantBox round-trip through JSON; a field of the wrong type, an
  unknown or a missing field, another version is refused with the field named;
* a recipe is checked when it is made (ranges, fields that need one another) and against the
  network and plant it is used on (refused with the reason, never dropped);
* the defaults are the documented ones (each spelled out here, not read back from the code);
* every shipped certificate's recipe is the one its migration gives, and a shipped certificate
  replays bit for bit through ``Recipe.from_certificate`` (the exponential one here; all of them
  in the slow ``test_integrity::test_shipped_certificates_reproduce_and_every_forgery_is_refused``);
* a plant box's shift route covers the box in exact arithmetic, and a recorded half-width that
  does not is refused (a forged file could otherwise replay an unsound certificate);
* no function in ``workbench/certify/`` is longer than 80 lines of code.
"""

from __future__ import annotations

import ast
import copy
import dataclasses
import json
import pathlib
from fractions import Fraction

import numpy as np
import pytest

from workbench import plants
from workbench.certify import certificate as certificate_module
from workbench.certify.check import check_certificate, read_certificate
from workbench.certify.recipe import RECIPE_VERSION, Budget, PlantBox, Recipe, recipe_of_v3_inputs
from workbench.errors import InputError

from .test_certify import _net

ROOT = pathlib.Path(__file__).resolve().parents[2]
FILES = sorted((ROOT / "models").glob("*/certificate_*.json"))
CHEB = plants.chebyshev(3.0)
EXP = plants.exponential()


def _recipes():
    out = []
    for activation in ("tanh", "silu", "relu"):
        for plant in (CHEB, EXP, plants.expression("3+2*x*cos(nu)")):
            for tight in (False, True):
                for box in (False, True):
                    out.append(Recipe.default(activation, plant, tight=tight, box=box))
    out.append(Recipe(search="ratio", batch_leaves=False, kernel_anchor_spacing=None))  # the first certifier's
    return out


def test_recipes_budgets_and_boxes_round_trip_through_json():
    for r in _recipes():
        text = json.dumps(r.to_json(), allow_nan=False)
        back = Recipe.from_json(json.loads(text))
        assert back == r and back.to_json() == r.to_json() and isinstance(back.start, tuple)
    for b in (Budget(), Budget(12.5), Budget(None, 4096), Budget(30, 100)):
        assert Budget.from_json(json.loads(json.dumps(b.to_json()))) == b
    box = PlantBox.of(CHEB, {"gamma": (2.875, 3.125)})
    for resolved in (box.resolve(_nu_blind()), dataclasses.replace(box, route="enclosed").resolve(_net("tanh", 1))):
        back = PlantBox.from_json(CHEB, json.loads(json.dumps(resolved.to_json()))).resolve(_nu_blind())
        assert back == resolved
    assert PlantBox(CHEB).to_json() is None and PlantBox.from_json(CHEB, None) == PlantBox(CHEB)


# one bad value per field: (field, value, what the message says)
BAD = [("search", "best", "recipe.search must be one of"), ("search", 3, "recipe.search must be a string"),
       ("stop_when_decided", 1, "recipe.stop_when_decided must be true or false"),
       ("ratio", "1.05", "recipe.ratio must be a number"), ("ratio", 0.5, "recipe.ratio must be a number in"),
       ("ratio", True, "recipe.ratio must be a number"), ("ratio", float("inf"), "recipe.ratio"),
       ("start", [64, 8, 1], "recipe.start must be two integers"), ("start", [64.0, 8], "recipe.start must be two"),
       ("start", [4096, 4096], "NX·NNU"), ("start", "64:8", "recipe.start must be a list"),
       ("beta_tol", 0.0, "recipe.beta_tol"), ("beta_tol", "1e-4", "recipe.beta_tol"),
       ("taylor_order", 4, "recipe.taylor_order must be 2 or 3"), ("taylor_order", True, "recipe.taylor_order"),
       ("taylor_order", 3.0, "recipe.taylor_order"),
       ("linear_jet", "yes", "recipe.linear_jet must be true or false"),
       ("linear_jet_order", 5, "recipe.linear_jet_order must be 3 or 4"),
       ("batch_leaves", None, "recipe.batch_leaves must be true or false"),
       ("kernel_anchor_spacing", 0.1, "power of two"), ("kernel_anchor_spacing", 1.0, "power of two"),
       ("kernel_anchor_spacing", "0.00390625", "must be null or a number"),
       ("precise_centres", 0, "recipe.precise_centres must be true or false"),
       ("version", 2, "recipe.version 2 is not 1"), ("version", "1", "recipe.version")]


@pytest.mark.parametrize("field, value, message", BAD, ids=[f"{f}={v!r}" for f, v, _ in BAD])
def test_a_field_of_the_wrong_type_or_range_is_refused_by_name(field, value, message):
    good = Recipe.default("tanh", CHEB).to_json()
    with pytest.raises(InputError, match=message):
        Recipe.from_json(good | {field: value})


def test_unknown_missing_and_inconsistent_fields_are_refused():
    good = Recipe.default("tanh", CHEB, tight=True).to_json()
    with pytest.raises(InputError, match=r"unknown field\(s\) \['anchors'\]"):
        Recipe.from_json(good | {"anchors": True})
    for name in set(good) - {"cross_slopes"}:  # the one field added after version 1: absent is false
        with pytest.raises(InputError, match=rf"missing field\(s\) \['{name}'\]"):
            Recipe.from_json({k: v for k, v in good.items() if k != name})
    with pytest.raises(InputError, match="expected a JSON object"):
        Recipe.from_json([good])
    # each value valid, together not
    with pytest.raises(InputError, match="linear_jet_order = 4 needs recipe.linear_jet"):
        Recipe.from_json(good | {"linear_jet": False})
    verdict = Recipe.default("tanh", CHEB).to_json()  # the verdict search: cross_slopes on
    with pytest.raises(InputError, match="cross_slopes needs recipe.linear_jet"):
        Recipe.from_json(verdict | {"linear_jet": False})
    with pytest.raises(InputError, match="cross_slopes must be true or false"):
        Recipe.from_json(verdict | {"cross_slopes": 1})
    # a recipe written before cross_slopes (no such field) reads false and writes back without it
    old = {k: v for k, v in verdict.items() if k != "cross_slopes"}
    assert verdict["cross_slopes"] is True and Recipe.from_json(old).cross_slopes is False
    assert Recipe.from_json(old).to_json() == old and "cross_slopes" not in good
    with pytest.raises(InputError, match="batch_leaves = false replays"):
        Recipe.from_json(good | {"batch_leaves": False, "search": "verdict"})
    with pytest.raises(InputError, match="unknown recipe field"):
        Recipe.default("tanh", CHEB, anchors=True)


def test_a_setting_that_cannot_apply_is_refused_with_its_reason(monkeypatch):
    with pytest.raises(InputError, match="linear jet bounds are proved for tanh and ReLU networks, this one is silu"):
        Recipe.default("silu", CHEB, linear_jet=True)
    with pytest.raises(InputError, match="linear_jet_order 4 is for tanh networks"):
        Recipe.default("relu", CHEB, linear_jet_order=4)
    with pytest.raises(InputError, match="cross_slopes is for tanh networks"):
        Recipe.default("relu", CHEB, cross_slopes=True)
    with pytest.raises(InputError, match="taylor_order 3 needs a tanh network"):
        Recipe.default("relu", CHEB, taylor_order=3)
    # a general-path kernel (a --beta expression) is enclosed to x-order 4 too (issue 40, item 6), but a
    # plant whose kernel stopped at x-order 3 is refused the third-order form, with the reason
    assert Recipe.default("tanh", plants.expression("3+2*x*cos(nu)")).taylor_order == 3
    from workbench.certify.enclose import kernel_general

    monkeypatch.setattr(kernel_general, "A_MAX", 3)
    with pytest.raises(InputError, match="kernel to x-order 3"):
        Recipe.default("tanh", plants.expression("3+2*x*cos(nu)"), taylor_order=3)
    tanh = Recipe.default("tanh", CHEB)
    with pytest.raises(InputError, match="this one is silu"):
        tanh.check_applies("silu", CHEB)
    tanh.check_applies("tanh", CHEB)  # and it applies where it was made for


def test_the_defaults_are_the_documented_ones():
    """docs/recipe.md's table, field by field (values written here, not read from the code)."""
    base = dict(version=RECIPE_VERSION, ratio=1.05, start=(64, 8), beta_tol=1e-4, batch_leaves=True,
                kernel_anchor_spacing=2.0**-8)
    verdict = base | dict(search="verdict", stop_when_decided=True, precise_centres=False)
    tight = base | dict(search="ratio", stop_when_decided=False, precise_centres=True)
    want = {("tanh", CHEB, False, False): verdict | dict(taylor_order=3, linear_jet=True, linear_jet_order=3),
            ("tanh", CHEB, True, False): tight | dict(taylor_order=3, linear_jet=True, linear_jet_order=4),
            ("tanh", CHEB, False, True): verdict | dict(taylor_order=3, linear_jet=True, linear_jet_order=4),
            ("tanh", EXP, False, False): verdict | dict(taylor_order=3, linear_jet=True, linear_jet_order=3),
            ("tanh", plants.expression("3+2*x*cos(nu)"), True, False):
                tight | dict(taylor_order=3, linear_jet=True, linear_jet_order=4),
            ("silu", CHEB, False, False): verdict | dict(taylor_order=2, linear_jet=False, linear_jet_order=3),
            ("relu", CHEB, True, True): tight | dict(taylor_order=2, linear_jet=True, linear_jet_order=3),
            ("relu", CHEB, False, False): verdict | dict(taylor_order=2, linear_jet=True, linear_jet_order=3)}
    for (activation, plant, t, b), fields in want.items():
        # with a tanh linear jet of order 3 (the single-plant verdict search)
        fields = fields | {"cross_slopes": fields["linear_jet"] and activation == "tanh" and fields["linear_jet_order"] == 3}
        assert dataclasses.asdict(Recipe.default(activation, plant, tight=t, box=b)) == fields, (activation, t, b)
    assert Recipe.default("relu", CHEB).cell_orders("relu") == {"k": 1, "k_nu": 0}
    assert Recipe.default("tanh", CHEB).kernel_x_order == 4 and Recipe.default("silu", CHEB).kernel_x_order == 3
    q = Recipe.default("tanh", CHEB, ratio=2.0).quick()
    assert (q.ratio, q.start) == (2.0, (16, 4)) and Recipe.default("tanh", CHEB).quick().ratio == 1.5
    assert Budget(600).quick() == Budget(60.0) and Budget(30).quick() == Budget(30.0)


def test_budgets_are_checked_and_a_replay_reaches_the_partition():
    for bad in (dict(seconds=0), dict(seconds=-1), dict(seconds=1e9), dict(seconds="60"), dict(seconds=None),
                dict(seconds=None, cells=0), dict(cells=1.5), dict(cells=True), dict(seconds=float("nan"))):
        with pytest.raises(InputError, match="budget"):
            Budget(**bad)
    assert Budget(60).search_limits() == {"max_seconds": 60.0}
    assert Budget(60, 5000).search_limits() == {"max_seconds": 60.0, "max_cells": 5000, "max_uniform_cells": 5000}
    assert Budget(60).search_limits(123.0) == {"max_seconds": 60.0, "deadline": 123.0}
    assert Budget(60).deadline(100.0) == 160.0 and Budget(None, 10).deadline(100.0) is None
    assert Budget(60).replaying(1, 2).deadline(100.0) is None
    rep = Budget(60).replaying(1024, 4321)
    assert rep.to_json() == {"seconds": 60.0, "cells": None}  # what the certificate records: the run's budget
    assert rep.search_limits() == {"max_seconds": 7 * 86400.0, "max_uniform_cells": 1024, "max_cells": 4321}
    assert Budget(60).kernel_sup_seconds() == 15.0 and rep.kernel_sup_seconds() == 7 * 86400.0
    with pytest.raises(InputError, match="budget: expected"):
        Budget.from_json({"seconds": 60})
    with pytest.raises(InputError, match="budget.seconds"):
        Budget.from_json({"seconds": "60", "cells": None})


def test_every_shipped_certificate_has_the_recipe_of_its_migration():
    history = sorted((ROOT / "tests" / "certify" / "data" / "format_history").glob("*.json"))  # as shipped before 6
    assert FILES and history
    for path in FILES + history:
        raw = json.loads(path.read_text())
        cur = read_certificate(path)
        r = Recipe.from_certificate(raw)
        assert r == Recipe.from_certificate(cur) == Recipe.from_json(cur["command_inputs"]["recipe"])
        if raw.get("kind") == "family-certificate" or raw["format_version"] < 4:  # 4 and later record it as it is
            assert r == recipe_of_v3_inputs(raw["command_inputs"])  # single files: formats 2/3 alike
        for b in cur.get("boxes", []):
            assert Recipe.from_certificate(b["certificate"]) == r  # the family's boxes share it
    with pytest.raises(InputError, match="format_version 7"):
        Recipe.from_certificate({"format_version": 7, "command_inputs": {}})
    with pytest.raises(InputError, match="lacks a setting"):
        Recipe.from_certificate({"format_version": 3, "command_inputs": {"B_nu": 0.1}})


def test_a_shipped_certificate_replays_bit_for_bit_through_its_recorded_recipe(monkeypatch):
    """The exponential network's shipped certificate (format 2, the first certifier: the ratio
    search one leaf at a time, no anchors, the second-order form) replays exactly — with the
    recipe ``Recipe.from_certificate`` gives, handed to the same ``certify`` as a new run."""
    path = ROOT / "models" / "exponential_fullkernel" / "certificate_printed.json"
    want = Recipe.from_certificate(json.loads(path.read_text()))
    assert (want.search, want.batch_leaves, want.kernel_anchor_spacing, want.taylor_order) == ("ratio", False, None, 2)
    seen = []
    real = certificate_module.certify

    def spy(*a, **kw):
        seen.append((kw["recipe"], kw["budget"]))
        return real(*a, **kw)

    monkeypatch.setattr(certificate_module, "certify", spy)
    res = check_certificate(path)
    assert res.reproduces, res.problems
    ((recipe, budget),) = seen
    assert recipe == want and budget.partition is not None


def _nu_blind():
    m = _net("tanh", 3, width=4)
    import torch

    with torch.no_grad():
        m.net.branch.linears[0].weight[:, m.config.nu_index] = 0.0
    m.refresh()
    return m


def test_a_shift_box_covers_itself_in_exact_arithmetic():
    blind = _nu_blind()
    for lo, hi in np.random.default_rng(3).uniform(0.5, 8.0, size=(60, 2)):
        lo, hi = sorted((float(lo), float(hi)))
        centre = 0.5 * (lo + hi)
        box = PlantBox.of(plants.chebyshev(centre), {"gamma": (lo, hi)}).resolve(blind)
        assert box.route == "shift"
        h = Fraction(box.half_width)
        assert Fraction(centre) - h <= Fraction(lo) and Fraction(hi) <= Fraction(centre) + h
        assert box.enclosure_half_range(0.1) > 0.1 + box.half_width  # widened, rounded up
    # a ν-reading network, another parameter, a non-shift family: the enclosed route (or refused if asked)
    reads = _net("tanh", 4, width=4)
    assert PlantBox.of(CHEB, {"gamma": (2.9, 3.1)}).resolve(reads).route == "enclosed"
    assert PlantBox.of(CHEB, {"amplitude": (4.9, 5.1)}).resolve(blind).route == "enclosed"
    assert PlantBox.of(EXP, {"a0": (0.9, 1.1)}).resolve(blind).route == "enclosed"
    for box, why in ((PlantBox.of(CHEB, {"gamma": (2.9, 3.1)}, "shift"), "ignores its ν entry"),
                     (PlantBox.of(CHEB, {"amplitude": (4.9, 5.1)}, "shift"), "one interval, on 'gamma'"),
                     (PlantBox.of(EXP, {"a0": (0.9, 1.1)}, "shift"), "'exponential' is not one"),
                     (PlantBox.of(CHEB, {"gamma": (2.9, 3.1)}, "sideways"), "route must be one of")):
        with pytest.raises(InputError, match=why):
            box.resolve(reads)
    assert PlantBox.of(CHEB, {"gamma": (2.9, 3.1)}).resolve(reads).enclosed_parameters() == {"gamma": (2.9, 3.1)}
    assert PlantBox.of(CHEB, {"gamma": (2.9, 3.1)}).resolve(blind).enclosed_parameters() == {}


def test_a_half_width_that_does_not_cover_the_box_is_refused():
    """A certificate's recorded half-width is what the replay widens ν by: a forged smaller one
    must be refused, not replayed (it would enclose fewer plants than the file claims)."""
    blind = _nu_blind()
    plant = plants.chebyshev(3.125)
    good = PlantBox.of(plant, {"gamma": (3.0, 3.25)}).resolve(blind)
    assert good.half_width == 0.125
    rec = good.to_json()
    assert PlantBox.from_json(plant, rec).resolve(blind) == good
    assert PlantBox.from_json(plant, rec | {"half_width": 0.25}).resolve(blind).half_width == 0.25  # more: sound
    for forged in (0.125 - 2**-50, 0.0625, 0.0, float("nan"), -0.125):
        with pytest.raises(InputError, match="does not cover"):
            PlantBox.from_json(plant, rec | {"half_width": forged}).resolve(blind)


def test_a_forged_half_width_in_a_certificate_is_refused_by_check(tmp_path):
    """End to end: a family box's certificate with its half-width halved is refused by
    ``--check`` before any work (exit 3), not replayed on the narrower range."""
    from workbench.cli import main

    path = ROOT / "models" / "chebyshev_family_g3-4" / "certificate_printed.json"
    cur = read_certificate(path)
    box = copy.deepcopy(cur["boxes"][0]["certificate"])
    box["command_inputs"]["box"]["half_width"] /= 2
    box["model"] = str((path.parent).resolve())
    (tmp_path / "forged.json").write_text(json.dumps(box))
    assert main(["certify", "--check", str(tmp_path / "forged.json")]) == 3


def _code_lines(fn: ast.FunctionDef) -> int:
    n = fn.end_lineno - fn.lineno + 1
    body = fn.body
    if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant) \
            and isinstance(body[0].value.value, str):
        n -= body[0].end_lineno - body[0].lineno + 1
    return n


MAX_FUNCTION_LINES = 80


def test_no_function_in_certify_is_longer_than_80_lines_of_code():
    """Docstrings not counted (they carry the math); the certifier's steps stay readable."""
    long = []
    for path in sorted((ROOT / "workbench" / "certify").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _code_lines(node) > MAX_FUNCTION_LINES:
                long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({_code_lines(node)} lines)")
    assert not long, long
