"""Issue 38, item 1: one strict JSON reader for every file the workbench reads.

Duplicate keys, NaN/Infinity literals and re-typed numbers (``3.0`` where an integer is
required) are refused with the key named: in certificates (``certify --check``, before any
work), in ``model.json`` sidecars, in ROA results records and by the schema validator.
"""

from __future__ import annotations

import json
import pathlib

import pytest

from workbench import strict_json
from workbench.certify import certificate as certificate_module
from workbench.cli import main
from workbench.errors import InputError
from workbench.schemas import problems

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "models" / "exponential_fullkernel" / "certificate_printed.json"


def _no_work(*a, **k):
    raise AssertionError("the replay started: the file was not refused up front")


def _shipped_text() -> str:
    """The shipped certificate with its model path made absolute (so a copy elsewhere names it)."""
    obj = json.loads(SHIPPED.read_text())
    obj["model"] = str(SHIPPED.parent.resolve())
    return json.dumps(obj, indent=1)


def _check_exit(tmp_path, text, monkeypatch, capsys) -> tuple[int, str]:
    path = tmp_path / "forged.json"
    path.write_text(text)
    monkeypatch.setattr(certificate_module, "sup_bounds", _no_work)
    capsys.readouterr()
    code = main(["certify", "--check", str(path)])
    return code, capsys.readouterr().err


def test_loads_refuses_duplicate_keys_and_constants_with_the_key_named():
    with pytest.raises(InputError, match="duplicate key 'a'"):
        strict_json.loads('{"b": {"a": 1, "a": 2}}', "f.json")
    for text in ('{"a": NaN}', '{"a": -Infinity}', "[" * 100_000 + "]" * 100_000, b"\xff"):
        with pytest.raises(InputError, match="f.json: not valid JSON"):
            strict_json.loads(text, "f.json")
    assert strict_json.loads('{"a": 3, "b": 3.0}', "f.json") == {"a": 3, "b": 3.0}
    assert type(strict_json.loads('{"b": 3.0}', "f.json")["b"]) is float


@pytest.mark.parametrize("first", ['"terms": {}', '"model": "/elsewhere/another_network"'])
def test_check_refuses_a_certificate_with_a_duplicated_key_before_any_work(tmp_path, monkeypatch, capsys, first):
    """A forged key placed first (what jq, JavaScript and Go read) is refused, not silently shadowed."""
    text = _shipped_text()
    assert text.startswith("{\n")
    code, err = _check_exit(tmp_path, "{" + first + "," + text[1:], monkeypatch, capsys)
    assert code == 3
    assert "duplicate key" in err and len(err.strip().splitlines()) == 1


def test_check_refuses_a_float_format_version_before_any_work(tmp_path, monkeypatch, capsys):
    text = _shipped_text()
    assert '"format_version": 6,' in text
    code, err = _check_exit(tmp_path, text.replace('"format_version": 6,', '"format_version": 6.0,', 1),
                            monkeypatch, capsys)
    assert code == 3 and "format_version" in err


def test_the_schema_validator_keeps_json_types_apart():
    """``integer`` is an int only; a ``const`` 4 is not matched by 4.0."""
    from workbench.certify.check import read_certificate

    cert = read_certificate(SHIPPED)  # migrated to format 4
    assert problems(cert, "certificate") == []
    retyped = json.loads(json.dumps(cert))
    retyped["branch_and_bound"]["cells"] = float(retyped["branch_and_bound"]["cells"])
    assert any("branch_and_bound.cells" in p for p in problems(retyped, "certificate"))
    retyped = json.loads(json.dumps(cert))
    retyped["format_version"] = 4.0
    assert any("format_version" in p for p in problems(retyped, "certificate"))


def test_a_sidecar_with_a_duplicated_key_is_refused(tmp_path):
    from workbench.operator.io import load_model, network_identity, save_model

    from .test_certify import _net

    save_model(_net("tanh", 3), tmp_path / "net")
    side = tmp_path / "net" / "model.json"
    text = side.read_text()
    assert text.startswith("{\n")
    side.write_text('{"architecture": {"activation": "silu"},' + text[1:])
    with pytest.raises(InputError, match="duplicate key 'architecture'"):
        network_identity(tmp_path / "net")
    with pytest.raises(InputError, match="duplicate key 'architecture'"):
        load_model(tmp_path / "net")


def test_a_results_record_with_a_duplicated_key_is_refused(tmp_path):
    from workbench.roa.storage import load_results

    good = '{"point": {}, "key": "k", "version": 9}'
    path = tmp_path / "r.jsonl"
    path.write_text('{"point": {}, "key": "k", "key": "j", "version": 3}\n' + good + "\n")
    with pytest.raises(InputError, match="line 1: .*duplicate key 'key'"):
        load_results(path)
