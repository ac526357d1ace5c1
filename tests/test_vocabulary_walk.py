"""Every JSON the workbench stores or prints follows the vocabulary's rules (docs/vocabulary.md,
issue 43 item 4): the committed files under ``reports/`` and ``models/``, the ``--json`` of a few
quick commands and the JSONL records ``roa --results`` appends are walked, and each rule is shown
to fire on an injected violation (so the walk can fail).

The rules, per key or value:

* no ``/`` in a key (``"full-kernel/printed"``: nest per approach, then variant);
* no ``log10_`` prefix or ``_log10`` suffix glued to a name (a quantity is ``{value, log10}``);
* per approach nested: an approach name (``full-kernel``, ``gain-only``) is a key of its own, never
  part of a longer key;
* a stored file (not a ``--json`` print) has a version field at its top (``version`` or
  ``format_version``), and so does every JSONL record;
* no absolute path in a value.  One exception, by name: a ``command`` list is the argv as the user
  typed it (provenance of how a checkpoint was made), not a path the workbench reads back.
"""

from __future__ import annotations

import copy
import json
import pathlib
import re

import pytest

from workbench.cli import main

ROOT = pathlib.Path(__file__).resolve().parents[1]
APPROACHES = ("full-kernel", "gain-only")
VERSION_KEYS = ("version", "format_version")
ABSOLUTE = re.compile(r"^(/[^/\s]+)+/?$|^[A-Za-z]:[\\/]")  # /a/b (not "/" alone, nor text with spaces); C:\ or C:/
STORED = sorted([*(ROOT / "reports").glob("*.json"), *(ROOT / "models").glob("*/*.json")])


def violations(obj, stored: bool) -> list[str]:
    """Every breach of the rules above in one JSON value, as 'PATH: what'."""
    out = []
    if stored and not (isinstance(obj, dict) and any(k in obj for k in VERSION_KEYS)):
        out.append("$: no version field at the top (version or format_version)")

    def walk(v, path, key=None):
        if isinstance(v, dict):
            for k, x in v.items():
                here = f"{path}.{k}"
                if "/" in k:
                    out.append(f"{here}: '/' in a key")
                if k.startswith("log10_") or k.endswith("_log10"):
                    out.append(f"{here}: log10 glued to a name")
                if k not in APPROACHES and any(a in k for a in APPROACHES):
                    out.append(f"{here}: an approach glued into a key")
                walk(x, here, k)
        elif isinstance(v, list):
            if key == "command":  # the argv as typed: provenance, exempt from the path rule (module docstring)
                return
            for i, x in enumerate(v):
                walk(x, f"{path}[{i}]", key)
        elif isinstance(v, str) and ABSOLUTE.match(v):
            out.append(f"{path}: absolute path {v[:60]!r}")

    walk(obj, "$")
    return out


@pytest.mark.parametrize("path", STORED, ids=[str(p.relative_to(ROOT)) for p in STORED])
def test_every_stored_json_follows_the_vocabulary(path):
    assert violations(json.loads(path.read_text()), stored=True) == []


def test_the_walk_covers_every_kind_of_stored_file():
    names = {p.name for p in STORED}
    assert {"constants_summary.json", "certificate_summary.json", "roa_data.json", "speedup.json",
            "model.json"} <= names
    assert any(p.name.startswith("certificate") and p.parent.parent.name == "models" for p in STORED)


@pytest.mark.parametrize("rule, inject, says", [
    ("slash", lambda d: d["constants"]["gain-only"].__setitem__("printed/tightened", {}), "'/' in a key"),
    ("log10 prefix", lambda d: d.__setitem__("log10_Omega0", -71.0), "log10 glued"),
    ("log10 suffix", lambda d: d["constants"]["full-kernel"]["printed"].__setitem__("eps_star_log10", -2.0), "log10 glued"),
    ("approach glued", lambda d: d.__setitem__("Omega0_gain-only", None), "approach glued"),
    ("no version", lambda d: d.pop("version"), "no version field"),
    ("absolute path", lambda d: d.__setitem__("plant", "/home/someone/models/net"), "absolute path"),
])
def test_each_rule_fails_on_an_injected_violation(rule, inject, says):
    good = json.loads((ROOT / "reports" / "constants_summary.json").read_text())
    assert violations(good, stored=True) == []
    bad = copy.deepcopy(good)
    inject(bad)
    found = violations(bad, stored=True)
    assert len(found) == 1 and says in found[0], (rule, found)


def test_text_with_a_slash_and_a_command_line_are_not_paths():
    assert violations({"version": 1, "note": "Ω(u0)* / Ω₀", "unit": "/", "ratio": "a/b",
                       "command": ["workbench", "fit", "/tmp/out"]}, stored=True) == []
    assert violations({"version": 1, "path": "C:\\Users\\x"}, stored=True) != []


def _json_of(capsys, argv):
    assert main(argv) == 0, argv
    return json.loads(capsys.readouterr().out)


ROA = ["--n", "30", "--horizon", "2", "--rtol", "0.3", "--B-nu-list", "0.1", "--workers", "1", "--json"]


def test_the_json_of_quick_commands_and_the_roa_records_follow_the_vocabulary(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    printed = {
        "bounds": _json_of(capsys, ["bounds", "--gamma", "3", "--B-nu", "0.1", "--json"]),
        "bounds over a range": _json_of(capsys, ["bounds", "--gamma", "3:4", "--nx", "101", "--nnu", "21", "--json"]),
        "constants over a range": _json_of(capsys, ["constants", "--gamma", "3:4", "--c", "1", "--json"]),
        "constants": _json_of(capsys, ["constants", "--approach", "full-kernel", "--c", "1", "--gamma", "3", "--B-nu",
                                       "0.1", "--json"]),
        "constants --optimize": _json_of(capsys, ["constants", "--approach", "gain-only", "--c", "1:10:10", "--optimize",
                                                  "--gamma", "3", "--B-nu", "0.1", "--json"]),
        "kernel": _json_of(capsys, ["kernel", "--gamma", "3", "--nu", "0.1", "--n", "50", "--json"]),
        "simulate": _json_of(capsys, ["simulate", "--gamma", "3", "--ic", "const:0.1", "--T", "4", "--n", "30",
                                      "--json"]),
        "roa": _json_of(capsys, ["roa", "--controllers", "linear,gs-exact", *ROA, "--results", "r.jsonl"]),
    }
    for name, obj in printed.items():
        assert violations(obj, stored=False) == [], name
    records = [json.loads(line) for line in (tmp_path / "r.jsonl").read_text().splitlines()]
    assert len(records) == 2
    for r in records:
        assert violations(r, stored=True) == []
