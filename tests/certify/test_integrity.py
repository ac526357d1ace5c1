"""Integrity of certificates (issue 18): --check re-derives every printed number or refuses the file.

The forgery generator takes a real certificate (made here with ``certify --out``; the shipped
ones in the slow test), perturbs each field in turn — every number, string, flag and list of
it — and requires the file to be refused, by the schema or by the field-by-field comparison
with the re-run.  The re-run is made once per certificate and every forgery is compared with
it (:func:`workbench.certify.check.compare`, which is what ``--check`` does after its re-run).
"""

from __future__ import annotations

import copy
import json
import pathlib
import shutil

import pytest

from workbench.certify import certificate as certificate_module
from workbench.certify.check import NOT_CLAIMS, compare, read_certificate, replay_of
from workbench.certify.certificate import MAX_CS, model_path_of, recertify
from workbench.cli import main
from workbench.commands import certify as certify_command
from workbench.errors import InputError
from workbench.operator.io import save_model
from workbench.schemas import problems

from .test_certify import _net

ROOT = pathlib.Path(__file__).resolve().parents[2]
FILES = sorted((ROOT / "models").glob("*/certificate_*.json"))  # family certificates among them
SHIPPED = [p for p in FILES if json.loads(p.read_text())["kind"] != "family"]  # one plant each


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A certificate written by the CLI (a small tanh network, quick settings, both approaches
    and a PASS-able plant), and the JSON of its replayed re-run."""
    d = tmp_path_factory.mktemp("integrity")
    save_model(_net("tanh", 6, width=6, scale=2.0), d / "net")
    assert main(["certify", str(d / "net"), "--plant", "exponential", "--B-nu", "0.1", "--c", "1,2,5",
                 "--quick", "--out", str(d / "cert")]) in (0, 1, 2)
    path = d / "cert.json"
    old = read_certificate(path)
    new = recertify(old, cert_path=path, replay=replay_of(old)).to_json() | {"model": old["model"]}
    return d, path, old, new


def _leaves(obj, path=()):
    if isinstance(obj, dict):
        for k, v in obj.items():
            if k in NOT_CLAIMS:
                continue
            yield from _leaves(v, path + (k,))
    elif isinstance(obj, list):
        if not obj:
            yield path, obj
        for i, v in enumerate(obj):
            yield from _leaves(v, path + (i,))
    else:
        yield path, obj


def _perturbations(value):
    """Ways to forge one field: change a number in its 7th digit, flip a flag, change a verdict
    or a string, append to or empty a list."""
    if isinstance(value, bool):
        yield not value
    elif isinstance(value, int):
        yield value + 1
    elif isinstance(value, float):
        yield value * (1 + 1e-6) if value != 0 else 1e-300
    elif isinstance(value, str):
        if value in ("PASS", "FAIL", "UNDECIDED"):
            yield {"PASS": "FAIL", "FAIL": "PASS", "UNDECIDED": "PASS"}[value]
        elif value and value[-1].isdigit():
            yield value[:-1] + str((int(value[-1]) + 1) % 10)
        else:
            yield value + "x"
    elif value is None:
        yield 0.0
    elif isinstance(value, list):
        yield [0.0]


def _set(obj, path, value):
    for k in path[:-1]:
        obj = obj[k]
    obj[path[-1]] = value


def _refused(forged: dict, new: dict) -> bool:
    return bool(problems(forged, "certificate")) or bool(compare(forged, new))


def test_the_written_certificate_follows_the_published_schema_and_replays_exactly(made):
    _, _, old, new = made
    assert problems(old, "certificate") == []
    assert compare(old, new) == []


def test_every_single_field_forgery_is_refused(made):
    _, _, old, new = made
    count = 0
    accepted = []
    for path, value in _leaves(old):
        for forged_value in _perturbations(value):
            forged = copy.deepcopy(old)
            _set(forged, path, forged_value)
            count += 1
            if not _refused(forged, new):
                accepted.append((path, value, forged_value))
    assert count > 150  # the generator reached every field (199 on this certificate)
    assert not accepted, accepted[:10]


def test_structural_forgeries_are_refused(made):
    _, _, old, new = made
    forgeries = {}
    f = copy.deepcopy(old)  # an extra PASS row appended (zip() once dropped it)
    row = copy.deepcopy(f["per_c"][-1]) | {"c": 9.5, "verdict": "PASS", "margin_decades": 3.0}
    f["per_c"].append(row)
    forgeries["extra per_c row"] = f
    f = copy.deepcopy(old)  # the same forgery in every row
    for r in f["per_c"]:
        r["verdict"], r["margin_decades"] = "PASS", 2.0
    f["verdict"] = "PASS"
    forgeries["every row forged alike"] = f
    f = copy.deepcopy(old)  # lower bounds raised to the uppers
    for kind in ("terms", "sums"):
        for b in f[kind].values():
            b["lower"], b["ratio"] = b["upper"], 1.0
    forgeries["lowers raised to the uppers"] = f
    f = copy.deepcopy(old)
    for b in f["beta_bounds"].values():
        b["upper"] *= 0.5
    forgeries["beta bounds halved"] = f
    f = copy.deepcopy(old)
    f["model_activation"] = "relu"
    forgeries["activation"] = f
    f = copy.deepcopy(old)
    f["best"] = {a: (None if p is None else p | {"Omega0": "1e10", "eps_star": "0.5"}) for a, p in f["best"].items()}
    forgeries["best row"] = f
    f = copy.deepcopy(old)
    f["surprise"] = 1
    forgeries["unknown field"] = f
    f = copy.deepcopy(old)
    del f["sums"]
    forgeries["missing field"] = f
    f = copy.deepcopy(old)
    f["B_nu"] = "0.1"
    forgeries["string-typed number"] = f
    accepted = [name for name, forged in forgeries.items() if not _refused(forged, new)]
    assert not accepted, accepted


def test_check_refuses_a_forged_file_and_accepts_the_true_one_from_another_folder(made, tmp_path, monkeypatch):
    """End to end through the CLI; the model path is relative to the certificate's folder, so
    the pair checks from any working directory."""
    d, path, old, _ = made
    assert not pathlib.Path(old["model"]).is_absolute()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert main(["certify", "--check", str(path)]) == 0
    forged = copy.deepcopy(old)
    forged["per_c"][0]["eps_star"]["log10"] += 0.5
    fpath = d / "forged.json"
    fpath.write_text(json.dumps(forged))
    assert main(["certify", "--check", str(fpath)]) == 1


def test_an_edited_architecture_is_another_network(made, tmp_path, capsys):
    """Editing model.json (activation tanh → silu) keeps the weights but changes the function:
    the identity differs and --check refuses."""
    d, path, old, _ = made
    shutil.copytree(d / "net", tmp_path / "net")
    side = json.loads((tmp_path / "net" / "model.json").read_text())
    side["architecture"]["activation"] = "silu"
    (tmp_path / "net" / "model.json").write_text(json.dumps(side))
    moved = copy.deepcopy(old) | {"model": "net"}
    (tmp_path / "cert.json").write_text(json.dumps(moved))
    capsys.readouterr()
    assert main(["certify", "--check", str(tmp_path / "cert.json")]) == 1
    assert ".model_identity" in capsys.readouterr().err


@pytest.mark.parametrize("edit", [
    lambda c: c["command_inputs"]["recipe"].__setitem__("start", [60000, 60000]),
    lambda c: c["command_inputs"]["recipe"].__setitem__("start", [0, 0]),
    lambda c: c["command_inputs"]["recipe"].__setitem__("start", [-5, 8]),
    lambda c: c["command_inputs"]["recipe"].__setitem__("start", [4096, 4096]),  # each in range, the product is not
    lambda c: c["command_inputs"]["budget"].__setitem__("seconds", 1e9),
    lambda c: c["command_inputs"]["budget"].__setitem__("seconds", None),  # with no cells: a budget that never ends
    lambda c: c["command_inputs"]["recipe"].__setitem__("ratio", 0.5),
    lambda c: c["command_inputs"].__setitem__("cs", [1.0] * (MAX_CS + 1)),
    lambda c: c["command_inputs"].__setitem__("cs", ["1"]),
    lambda c: c["command_inputs"]["recipe"].__setitem__("kernel_anchor_spacing", 0.1),  # not a power of two
    lambda c: c["command_inputs"]["recipe"].__setitem__("taylor_order", 4),
    lambda c: c["command_inputs"]["recipe"].__setitem__("version", 2),
    lambda c: c["command_inputs"]["recipe"].__setitem__("linear_jet_order", 4) or
    c["command_inputs"]["recipe"].__setitem__("linear_jet", False),  # each valid, together not
    lambda c: c["command_inputs"]["recipe"].__setitem__("beta_tol", 0.0),
    lambda c: c["command_inputs"]["recipe"].pop("search"),
    lambda c: c["command_inputs"]["recipe"].__setitem__("anchors", True),  # an unknown field
    lambda c: c["command_inputs"].__setitem__("box", {"parameters": {"a0": [0.9, 1.1]}, "route": "sideways"}),
    lambda c: c.__setitem__("format_version", 1),
])
def test_check_validates_the_recorded_inputs_before_any_work(made, tmp_path, monkeypatch, capsys, edit):
    _, path, old, _ = made
    forged = copy.deepcopy(old)
    edit(forged)
    forged["model"] = str(model_path_of(old, path))
    (tmp_path / "c.json").write_text(json.dumps(forged))
    monkeypatch.setattr(certificate_module, "sup_bounds", _no_work)
    assert main(["certify", "--check", str(tmp_path / "c.json")]) == 3
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def _no_work(*a, **k):
    raise AssertionError("work started before the inputs were checked")


def test_unreadable_certificates_are_refused_with_exit_3(tmp_path, capsys):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 200_000 + "]" * 200_000)
    text = tmp_path / "text.json"
    text.write_text("NaN")
    for p in (deep, text, tmp_path, tmp_path / "missing.json"):
        assert main(["certify", "--check", str(p)]) == 3, p
        err = capsys.readouterr().err
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("argv", [
    ["--c", "0.5:10:10000000"],
    ["--c", ",".join(["1"] * (MAX_CS + 1))],
    ["--start", "4096:4096", "--max-seconds", "1"],
    ["--out", "FOLDER"],
    ["--out", "FOLDER/"],
    ["--out", "MISSING/cert"],
])
def test_certify_settings_are_refused_before_any_work(tmp_path, monkeypatch, capsys, argv):
    save_model(_net("tanh", 8), tmp_path / "net")
    (tmp_path / "folder").mkdir()
    argv = [a.replace("FOLDER", str(tmp_path / "folder")).replace("MISSING", str(tmp_path / "missing")) for a in argv]
    monkeypatch.setattr(certificate_module, "sup_bounds", _no_work)
    assert main(["certify", str(tmp_path / "net"), "--plant", "exponential", *argv]) == 3
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not list((tmp_path / "folder").iterdir())


def test_the_cli_and_the_library_share_the_cap_on_c_values():
    assert certify_command.MAX_CS == MAX_CS
    with pytest.raises(InputError, match="at most"):
        certificate_module._check_cs("full-kernel", [1.0] * (MAX_CS + 1))


def test_shipped_certificates_follow_the_schema_and_name_their_own_folder():
    assert SHIPPED
    for path in FILES:
        cert = read_certificate(path)
        assert model_path_of(cert, path).resolve() == path.parent.resolve()


@pytest.mark.slow
@pytest.mark.parametrize("path", SHIPPED, ids=[f"{p.parent.name}/{p.name}" for p in SHIPPED])
def test_shipped_certificates_reproduce_and_every_forgery_is_refused(path):
    """Each shipped certificate replays exactly, and each single-field forgery of it is refused."""
    old = read_certificate(path)
    new = recertify(old, cert_path=path, replay=replay_of(old)).to_json() | {"model": old["model"]}
    assert compare(old, new) == []
    accepted = []
    for p, value in _leaves(old):
        for forged_value in _perturbations(value):
            forged = copy.deepcopy(old)
            _set(forged, p, forged_value)
            if not _refused(forged, new):
                accepted.append((p, value, forged_value))
    assert not accepted, accepted[:10]


def test_a_tight_certificate_records_its_centres_and_jet_order_and_replays(tmp_path):
    """``--tight`` (the ratio search) bounds its split leaves with Arb centre values and, with
    the third-order form, the network's jet orders ≤ 4 by linear bounds: the file records
    ``precise_centres`` and ``linear_jet_order`` 4, ``--check`` replays it exactly (also when
    its budget cut the run; the re-run's command_inputs are compared too, so it ran with them);
    the verdict search (certify's default) uses neither."""
    save_model(_net("tanh", 6, width=6, scale=2.0), tmp_path / "net")
    assert main(["certify", str(tmp_path / "net"), "--plant", "exponential", "--B-nu", "0.1", "--c", "1",
                 "--approach", "gain-only", "--tight", "--ratio", "1", "--start", "8:2", "--max-cells", "200",
                 "--out", str(tmp_path / "cert")]) in (0, 1, 2)
    path = tmp_path / "cert.json"
    old = read_certificate(path)
    inp = old["command_inputs"]["recipe"]
    assert inp["search"] == "ratio" and inp["precise_centres"] is True and inp["linear_jet_order"] == 4
    assert old["branch_and_bound"]["stopped"] == "budget" and problems(old, "certificate") == []
    new = recertify(old, cert_path=path, replay=replay_of(old)).to_json() | {"model": old["model"]}
    assert compare(old, new) == []
    assert main(["certify", str(tmp_path / "net"), "--plant", "exponential", "--B-nu", "0.1", "--c", "1",
                 "--approach", "gain-only", "--quick", "--out", str(tmp_path / "plain")]) in (0, 1, 2)
    plain = read_certificate(tmp_path / "plain.json")["command_inputs"]["recipe"]
    assert plain["precise_centres"] is False and plain["linear_jet_order"] == 3
