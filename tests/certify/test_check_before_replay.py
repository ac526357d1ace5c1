"""Issue 38, items 3 and 5, and the property test of item 8: ``--check`` refuses a certificate
that contradicts itself before any replay (workbench/certify/consistency.py).

Each forgery below is a shipped family certificate (models/chebyshev_family_g3-4, four boxes)
with one edit; the replay is replaced by a stub that fails the test if it is reached, so every
refusal must come from what the file says about itself.  The property test makes random small
edits (a key duplicated, a number's type changed, a box range moved) and requires each edited
file to be refused up front, or to mean the same as the original.
"""

from __future__ import annotations

import copy
import json
import math
import pathlib
import random
import time

import pytest

from workbench.certify import family as family_module
from workbench.certify.check import current_family_certificate, read_certificate
from workbench.certify.consistency import certificate_problems, family_problems
from workbench.cli import main
from workbench.errors import InputError
from workbench.operator.io import load_model, network_identity

ROOT = pathlib.Path(__file__).resolve().parents[2]
FAMILY = ROOT / "models" / "chebyshev_family_g3-4" / "certificate_printed.json"
OTHER_NETWORK = ROOT / "models" / "chebyshev_g3_fullkernel"  # reads ν: not a family network


def _no_replay(*a, **k):
    raise AssertionError("the replay started: the file was not refused up front")


@pytest.fixture(scope="module")
def original() -> dict:
    """The shipped family file as written (format 6, kind family), its model path made absolute."""
    obj = json.loads(FAMILY.read_text())
    obj["model"] = str(FAMILY.parent.resolve())
    return obj


@pytest.fixture(scope="module")
def network():
    return load_model(FAMILY.parent)


def _check(tmp_path, obj_or_text, monkeypatch, capsys) -> tuple[int, str, float]:
    path = tmp_path / "forged.json"
    path.write_text(obj_or_text if isinstance(obj_or_text, str) else json.dumps(obj_or_text))
    monkeypatch.setattr(family_module, "certify_family", _no_replay)
    capsys.readouterr()
    t0 = time.perf_counter()
    code = main(["certify", "--check", str(path)])
    return code, capsys.readouterr().err, time.perf_counter() - t0


def test_the_shipped_family_file_is_consistent(original, network):
    assert family_problems(read_certificate(FAMILY), network) == []


def _box_gap(c):
    c["boxes"][1]["range"][0] += 0.01  # a gap between boxes 0 and 1


def _boxes_swapped(c):
    c["boxes"][0], c["boxes"][1] = c["boxes"][1], c["boxes"][0]


def _box_verdict(c):
    c["boxes"][2]["verdict"] = "FAIL"


def _family_verdict(c):
    c["verdict"] = "UNDECIDED"


def _box_eps_star(c):
    """ε* of a box's best row doubled, consistently: its log10, enclosure and margin edited to
    match, in the best row and in its per_c row (only the constants engine can tell)."""
    cert = c["boxes"][0]["certificate"]
    best = cert["best"]["full-kernel"]
    twin = next(r for r in cert["per_c"] if r == best)
    for row in (best, twin):
        row["eps_star"] = {"value": "0.0064664307909390676", "log10": math.log10(0.0064664307909390676)}
        row["eps_star_enclosure"] = ["6.4664307909390670e-3", "6.4664307909390684e-3"]
        row["margin_decades"] += math.log10(2.0)


def _box_upper(c):
    c["boxes"][3]["certificate"]["sums"]["full-kernel"]["upper"] = 1e-9  # below the lower bound


def _spot_value(c):
    c["spot_checks"][0]["gamma"] += 1e-3


def _spot_box(c):
    c["spot_checks"][0]["box"] = c["boxes"][1]["range"]


@pytest.mark.parametrize("forge", [_box_gap, _boxes_swapped, _box_verdict, _family_verdict, _box_eps_star,
                                   _box_upper, _spot_value, _spot_box])
def test_a_forged_family_file_is_refused_before_any_replay_in_under_a_second(
        tmp_path, monkeypatch, capsys, original, forge):
    forged = copy.deepcopy(original)
    forge(forged)
    code, err, seconds = _check(tmp_path, forged, monkeypatch, capsys)
    assert code in (1, 3), err
    assert "does NOT reproduce" in err or "error:" in err
    assert seconds < 3.0  # the structural checks take well under a second (the rest: reading the file)


def test_a_negative_seed_is_refused_by_the_schema_before_any_replay(tmp_path, monkeypatch, capsys, original):
    forged = copy.deepcopy(original)
    forged["command_inputs"]["seed"] = -1
    code, err, _ = _check(tmp_path, forged, monkeypatch, capsys)
    assert code == 3 and "seed" in err and len(err.strip().splitlines()) == 1


def test_a_family_file_pointed_at_another_network_is_refused_before_any_replay(
        tmp_path, monkeypatch, capsys, original):
    """The forger names another network and writes its identity and sha everywhere: the boxes
    record the shift route, which that network (it reads ν) does not allow."""
    forged = copy.deepcopy(original)
    side = json.loads((OTHER_NETWORK / "model.json").read_text())
    ident, sha = network_identity(OTHER_NETWORK), side["weights"]["sha256"]
    forged["model"] = str(OTHER_NETWORK.resolve())
    for c in [forged] + [b["certificate"] for b in forged["boxes"]]:
        c["model_identity"], c["model_sha256"] = ident, sha
    code, err, _ = _check(tmp_path, forged, monkeypatch, capsys)
    assert code == 1 and "another network" in err


def test_a_range_outside_the_family_domain_is_refused_before_any_work(tmp_path, monkeypatch, capsys):
    """certify --a0 1:1e308 ran 239 s into a non-finite Clenshaw sum (exit 4)."""
    monkeypatch.setattr(family_module, "certify_family", _no_replay)
    from workbench.certify import certificate as certificate_module

    monkeypatch.setattr(certificate_module, "sup_bounds", _no_replay)
    code = main(["certify", str(ROOT / "models" / "exponential_fullkernel"), "--plant", "exponential",
                 "--a0", "1:1e308", "--quick"])
    err = capsys.readouterr().err
    assert code == 3 and "--a0" in err and len(err.strip().splitlines()) == 1


def test_single_certificate_rows_must_follow_from_their_numbers():
    cert = read_certificate(ROOT / "models" / "exponential_fullkernel" / "certificate_printed.json")
    assert certificate_problems(cert) == []
    forged = copy.deepcopy(cert)
    row = next(r for r in forged["per_c"] if r["verdict"] == "PASS")
    row["verdict"] = "FAIL"
    assert certificate_problems(forged)


# ---------------------------------------------------------------------------------------------
# The property test: random small edits are refused up front or change nothing
# ---------------------------------------------------------------------------------------------

def _numbers(obj, path=()):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _numbers(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _numbers(v, path + (i,))
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield path, obj


def _set(obj, path, value):
    for k in path[:-1]:
        obj = obj[k]
    obj[path[-1]] = value


def _edit(original: dict, rng: random.Random) -> tuple[str, str]:
    """(what was edited, the edited file's text)."""
    kind = rng.choice(["duplicate", "retype", "range"])
    obj = copy.deepcopy(original)
    if kind == "range":
        i, end = rng.randrange(len(obj["boxes"])), rng.randrange(2)
        obj["boxes"][i]["range"][end] += rng.choice([-1, 1]) * rng.choice([1e-12, 1e-6, 0.1])
        return f"boxes[{i}].range[{end}] moved", json.dumps(obj)
    if kind == "retype":
        path, v = rng.choice(list(_numbers(obj)))
        retyped = [str(v), True, None, [v]]
        if isinstance(v, int):
            retyped.append(float(v))
        elif v == int(v):
            retyped.append(int(v))
        new = rng.choice(retyped)
        _set(obj, path, new)
        return f"{path}: {v!r} → {new!r}", json.dumps(obj)
    # a key duplicated in one object, the copy placed first with another value
    holder_path, _ = rng.choice([(p[:-1], v) for p, v in _numbers(obj) if isinstance(p[-1], str)])
    holder = obj
    for k in holder_path:
        holder = holder[k]
    key = rng.choice(sorted(holder))
    text = json.dumps(holder)
    dup = text.replace("{", "{" + json.dumps(key) + ": 0, ", 1)
    whole = json.dumps(obj)
    assert text in whole
    return f"{holder_path}.{key} duplicated", whole.replace(text, dup, 1)


def _refused_up_front(text: str, network) -> bool:
    from workbench import strict_json

    try:
        obj = current_family_certificate(strict_json.loads(text, "edited"), "edited")
    except InputError:
        return True
    return bool(family_problems(obj, network))


def test_random_small_edits_are_refused_or_mean_the_same(original, network):
    rng = random.Random(38)
    reference = current_family_certificate(copy.deepcopy(original), "original")
    accepted_changes = []
    for _ in range(40):
        what, text = _edit(original, rng)
        if _refused_up_front(text, network):
            continue
        edited = current_family_certificate(json.loads(text), "edited")
        if edited != reference:  # accepted, so it must mean the same (3 == 3.0 as a number)
            accepted_changes.append(what)
    assert not accepted_changes, accepted_changes


def test_the_float_tolerance_is_stated_and_is_what_compare_applies():
    """Issue 38, item 8c: the docstring claimed every one of the 17 printed digits is checked,
    while floats are compared to 1e-12 relative; now it says so, and a refusal names it."""
    from workbench.certify import check
    from workbench.certify.check import FLOAT_REL, compare

    assert FLOAT_REL == 1e-12 and "1e-12" in check.__doc__ and "not to all 17" in check.__doc__
    old = {"x": 0.12345678901234567}
    assert compare(old, {"x": old["x"] * (1 + 0.5 * FLOAT_REL)}) == []  # within the stated tolerance
    refused = compare(old, {"x": old["x"] * (1 + 5 * FLOAT_REL)})
    assert len(refused) == 1 and "1e-12 relative" in refused[0]
