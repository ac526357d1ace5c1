"""The published JSON Schemas (workbench/schemas/) against REAL outputs, and against corrupted copies.

For each format: the command (small settings) or the shipped files are validated with
``jsonschema`` (Draft 2020-12); then a few corrupted copies are shown to be refused, so a
schema that accepts anything would fail here.  The enums and pinned versions in the schemas
are checked against the code's own constants, so the two cannot drift apart silently.  The
model sidecar's schema documents ``validate_sidecar`` (which stays the runtime check): both
accept the shipped sidecars and both refuse each corruption below.
"""

from __future__ import annotations

import copy
import glob
import json
import pathlib

import jsonschema
import pytest

from workbench.cli import main
from workbench.schemas import load, problems

ROOT = pathlib.Path(__file__).resolve().parents[1]
SIDECARS = sorted(glob.glob(str(ROOT / "models" / "*" / "model.json")))


def _cli_json(capsys, argv, rc=0):
    """The JSON a command prints; ``rc=None``: any verdict exit code (simulate exits 1 when not converged)."""
    got = main(argv)
    assert got == rc if rc is not None else got in (0, 1, 2), (argv, got)
    return json.loads(capsys.readouterr().out)


def _refused(obj, name):
    assert problems(obj, name), f"schema {name} accepted a corrupted copy"


@pytest.mark.parametrize("name", ["certificate", "certificate_v2", "certificate_v3", "certificate_v4", "certificate_v5",
                                  "family_certificate_v1", "family_certificate_v2", "constants", "roa_record",
                                  "simulate", "sidecar"])
def test_every_schema_is_a_valid_draft_2020_12_schema(name):
    sch = load(name)
    assert sch["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(sch)


def test_the_schemas_enums_and_versions_are_the_codes():
    from workbench.operator.io import FORMAT, FORMAT_VERSION
    from workbench.operator.model import ACTIVATIONS
    from workbench.roa.points import RESULT_VERSION
    from workbench.simulate import controllers as ctl
    from workbench.simulate import schemes
    from workbench.simulate.run import ENGINES

    roa, sim, side = load("roa_record"), load("simulate"), load("sidecar")
    assert roa["properties"]["version"] == {"const": RESULT_VERSION}
    assert side["properties"]["format"] == {"const": FORMAT}
    assert side["properties"]["format_version"] == {"const": FORMAT_VERSION}
    assert side["properties"]["architecture"]["properties"]["activation"]["enum"] == list(ACTIVATIONS)
    assert roa["$defs"]["point"]["properties"]["controller"]["enum"] == list(ctl.CONTROLLERS)
    assert sim["$defs"]["controller"]["properties"]["kind"]["enum"] == list(ctl.CONTROLLERS)
    for sch, where in ((roa["$defs"]["settings"], "scheme"), (sim, "scheme")):
        assert sch["properties"][where]["enum"] == list(schemes.SCHEMES)
    assert set(sim["properties"]["engine"]["enum"]) == set(ENGINES) - {"auto"}  # a run reports the engine it used
    kernels = set(roa["$defs"]["settings"]["properties"]["kernel"]["enum"]) - {None}
    assert kernels == set(ctl.KERNELS) | set(ctl.KERNEL_ALIASES)


# ----------------------------------------------------------------------------- constants --json
def test_constants_json_outputs_validate(capsys):
    outs = {
        "one c": _cli_json(capsys, ["constants", "--json"]),
        "sweep": _cli_json(capsys, ["constants", "--json", "--approach", "gain-only", "--c", "1:3:3"]),
        "tightened, a plant": _cli_json(capsys, ["constants", "--json", "--variant", "tightened", "--plant", "chebyshev"]),
        "beyond double range": _cli_json(capsys, ["constants", "--approach", "gain-only", "--bounds", "704,1,1,1",
                                                  "--json"]),
        "optimize": _cli_json(capsys, ["constants", "--json", "--optimize", "--c", "0.2:5:20"]),
        "optimize, infeasible": _cli_json(capsys, ["constants", "--bounds", "5,7.853981633974483,48.05,31",
                                                   "--optimize", "--epsilon", "1", "--json"], rc=1),
    }
    assert isinstance(outs["sweep"], list) and len(outs["sweep"]) == 3
    assert isinstance(outs["beyond double range"]["M"]["log10"], str)
    for what, obj in outs.items():
        assert problems(obj, "constants") == [], what


def test_a_failed_chain_validates_and_the_schema_ties_status_to_failure():
    from workbench.commands.constants import _constants_json
    from workbench.constants import constants

    sups = {"k": 0.01, "k_nu": 1.0, "k_x": 0.01, "k_xnu": 1e-9, "l": 0.01, "l_nu": 0.01}
    obj = _constants_json(constants("gain-only", 1.0, ("0.1", "0.1", "0.1", "0.1"), 1.0, "tightened", sups=sups))
    assert obj["status"] == "undecided" and "eps_star" not in obj
    assert problems(obj, "constants") == []
    bad = copy.deepcopy(obj)
    bad["status"] = "ok"  # an ok chain has no failure and every headline constant
    _refused(bad, "constants")


def test_the_constants_schema_refuses_corrupted_copies(capsys):
    good = _cli_json(capsys, ["constants", "--json"])
    assert problems(good, "constants") == []
    corruptions = [
        lambda d: d.update(status="passed"),
        lambda d: d.update(approach="full_kernel"),
        lambda d: d["beta_bounds"].pop("B_beta_xnu"),
        lambda d: d.update(bounds=list(d["beta_bounds"].values())),  # the positional form is retired
        lambda d: d["beta_bounds"].update(B_beta="5"),
        lambda d: d["eps_star"].pop("enclosure"),
        lambda d: d["eps_star"].update(value=1e-3),  # a decimal string, never a float
        lambda d: d["Omega0"].update(extra=1),
        lambda d: d.pop("eps_star"),
        lambda d: d.update(Omega0_log10=-71.3),  # an unknown key must be a constant object
        lambda d: d.update(failure="none"),
    ]
    for corrupt in corruptions:
        bad = copy.deepcopy(good)
        corrupt(bad)
        _refused(bad, "constants")
    opt = _cli_json(capsys, ["constants", "--json", "--optimize", "--c", "0.2:5:20"])
    for corrupt in (lambda d: d["optimum"].update(at_edge="middle"), lambda d: d["optimum"].pop("feasible"),
                    lambda d: d.update(log10_Omega0=-71.2), lambda d: d["optimum"].update(log10_Omega0=-71.2),
                    lambda d: d["optimum"]["Omega0"].pop("value"), lambda d: d["optimum"].update(Omega0=-71.2),
                    lambda d: d["optimum"]["grid_check"].update(log10_Omega0=-71.2)):
        bad = copy.deepcopy(opt)
        corrupt(bad)
        _refused(bad, "constants")


# ----------------------------------------------------------------------------- simulate --json
def test_simulate_json_outputs_validate_and_corruptions_are_refused(capsys):
    base = ["simulate", "--json", "--scheme", "accurate", "--n", "30", "--T", "0.2", "--ic", "const:0.1"]
    outs = [_cli_json(capsys, base + ["--controller", c], rc=None) for c in ("open", "gs-exact")]
    outs.append(_cli_json(capsys, base + ["--controller", "gs-table", "--table-points", "5"], rc=None))
    outs.append(_cli_json(capsys, ["simulate", "--json", "--T", "0.05", "--ic", "sin:1:0.2", "--beta",
                                   "3+2*x*cos(nu)", "--controller", "linear"], rc=None))
    for out in outs:
        assert problems(out, "simulate") == [], out
    assert outs[2]["controller"]["table_points"] == 5
    corruptions = [
        lambda d: d.update(outcome="exploded"),
        lambda d: d.update(converged=True, outcome="not_settled"),
        lambda d: d.pop("dt"),
        lambda d: d.update(steps=1.5),
        lambda d: d.update(Omega_final="nan"),
        lambda d: d["controller"].update(kind="pid"),
        lambda d: d["plant"].pop("params"),
        lambda d: d.update(omega_final=0.1),
    ]
    for corrupt in corruptions:
        bad = copy.deepcopy(outs[1])
        corrupt(bad)
        _refused(bad, "simulate")


# ----------------------------------------------------------------------------- roa results record
def test_roa_records_validate_and_corruptions_are_refused(tmp_path):
    from workbench import roa

    fast = roa.SimSettings(scheme="accurate", n=30)
    crit = roa.Criterion(horizon=2.0, fraction=1e-2)
    pts = roa.sweep_points(["chebyshev:3.0:5.0"], ["const"], ["linear", "open"], settings=fast, criterion=crit,
                           rtol=5e-2, scan=2)
    pts.append(roa.RoaPoint("chebyshev:3.0:5.0", f"file:{tmp_path / 'missing.npy'}", "linear", settings=fast,
                            criterion=crit, rtol=5e-2))
    path = tmp_path / "r.jsonl"
    res = roa.roa_sweep(pts, results_path=path, workers=1, progress=False)
    assert sorted(r.status for r in res.results) == ["failed", "ok", "ok"]
    records = [json.loads(line) for line in path.read_text().splitlines()]
    assert len(records) == 3
    for rec in records:
        assert problems(rec, "roa_record") == [], rec
    ok = next(r for r in records if r["status"] == "ok" and r["evaluations"])
    failed = next(r for r in records if r["status"] == "failed")
    corruptions = [
        lambda d: d.update(version=1),  # the version is pinned: an older record is never read as this one
        lambda d: d.pop("version"),
        lambda d: d.update(version=2),  # a version 2 record is read only through roa.storage.migrate_record
        lambda d: d.update(omega0_boundary=d.pop("Omega0_boundary")),  # the version 2 name
        lambda d: d["point"]["settings"].update(scheme="fast"),
        lambda d: d["point"]["criterion"].update(horizon=-1.0),
        lambda d: d["evaluations"][0].update(phase="guess"),
        lambda d: d.update(bracket="somewhere"),
        lambda d: d["point"]["settings"].update(model_sha256="abc"),
    ]
    for corrupt in corruptions:
        bad = copy.deepcopy(ok)
        corrupt(bad)
        _refused(bad, "roa_record")
    bad = copy.deepcopy(failed)
    bad["error"] = None  # a failed point says why
    _refused(bad, "roa_record")
    # the reader agrees: the record with the corrupted scheme is not reused by load_results (only the good one)
    broken = tmp_path / "broken.jsonl"
    rec = copy.deepcopy(ok)
    rec["point"]["settings"]["scheme"] = "fast"
    broken.write_text(json.dumps(rec) + "\n" + json.dumps(ok) + "\n")
    assert list(roa.load_results(broken, quiet=True)) == [ok["key"]]


# ----------------------------------------------------------------------------- model sidecar
def _side_verdicts(side):
    """(schema accepts, validate_sidecar accepts) for one sidecar object."""
    from workbench.errors import InputError
    from workbench.operator.io import validate_sidecar

    try:
        validate_sidecar(copy.deepcopy(side), "test")
        runtime = True
    except InputError:
        runtime = False
    return problems(side, "sidecar") == [], runtime


SIDECAR_CORRUPTIONS = {
    "format": lambda d: d.update(format="deeponet"),
    "format_version": lambda d: d.update(format_version=2),
    "no architecture": lambda d: d.pop("architecture"),
    "no grid": lambda d: d["architecture"].pop("grid"),
    "activation": lambda d: d["architecture"].update(activation="gelu"),
    "one layer": lambda d: d["architecture"].update(branch=[101]),
    "zero width": lambda d: d["architecture"].update(trunk=[1, 0, 32]),
    "width not an integer": lambda d: d["architecture"].update(trunk=[1, 31.5, 32]),
    "architecture extra key": lambda d: d["architecture"].update(depth=3),
    "grid of one point": lambda d: d["architecture"].update(grid=[0.5]),
    "sha256": lambda d: d["weights"].update(sha256="abc"),
    "sha256 upper case": lambda d: d["weights"].update(sha256=d["weights"]["sha256"].upper()),
    "weights extra key": lambda d: d["weights"].update(url="http://x"),
    "dtype": lambda d: d["weights"].update(dtype="float16"),
    "versions": lambda d: d.update(versions={"torch": 2}),
    "input_layout extra key": lambda d: d.update(input_layout={"name": "x", "flip": True}),
    "training range": lambda d: d.update(training_ranges={"nu": [0.1]}),
    "training ranges extra key": lambda d: d.update(training_ranges={"mu": [0, 1]}),
    "training ranges bad parameter name": lambda d: d.update(training_ranges={"beta_param:1a": [0, 1]}),
    "training ranges parameter range": lambda d: d.update(training_ranges={"beta_param:a": [0, 1, 2]}),
    "data targets": lambda d: d.update(data={"config": {"targets": "exact"}}),
    "seed": lambda d: d.update(seed="0"),
    "result": lambda d: d.update(result={"dense_k": "small"}),
    "parameters": lambda d: d.update(parameters=-1),
}


def test_a_family_parameter_range_and_an_expression_parameter_range_pass_both():
    """fit over any parameter range records it in training_ranges (issue 40, item 1): a family's
    parameter by its name, a --beta formula's as beta_param:NAME."""
    from workbench.operator.family import RANGE_FAMILIES

    side = json.loads(pathlib.Path(SIDECARS[0]).read_text())
    for name in {k for params in RANGE_FAMILIES.values() for k in params} | {"beta_param:a", "beta_param:k_2"}:
        side["training_ranges"] = {"nu": [-0.1, 0.1], name: [1.0, 2.0]}
        assert _side_verdicts(side) == (True, True), name


@pytest.mark.parametrize("path", SIDECARS, ids=lambda p: pathlib.Path(p).parent.name)
def test_shipped_sidecars_pass_the_schema_and_validate_sidecar(path):
    side = json.loads(pathlib.Path(path).read_text())
    assert _side_verdicts(side) == (True, True)


@pytest.mark.parametrize("what", sorted(SIDECAR_CORRUPTIONS))
def test_the_schema_and_validate_sidecar_refuse_the_same_corrupted_sidecars(what):
    assert SIDECARS, "no shipped sidecar under models/"
    for path in SIDECARS:
        side = json.loads(pathlib.Path(path).read_text())
        SIDECAR_CORRUPTIONS[what](side)
        assert _side_verdicts(side) == (False, False), (what, path)


def test_what_only_validate_sidecar_checks_is_what_the_schema_says_it_cannot():
    # the schema's description names these: a schema cannot compare two fields or parse a spec
    side = json.loads(pathlib.Path(SIDECARS[0]).read_text())
    desc = load("sidecar")["description"]
    for corrupt, named in (
        (lambda d: d["architecture"].update(nu_index=len(d["architecture"]["grid"]) + 1), "nu_index <= len(grid)"),
        (lambda d: d.update(training_ranges={"nu": [0.1, -0.1]}), "low <= high"),
        (lambda d: d.update(plant_family="tan(2*x"), "plant specs parse"),
    ):
        bad = copy.deepcopy(side)
        corrupt(bad)
        assert _side_verdicts(bad) == (True, False)
        assert named in desc
