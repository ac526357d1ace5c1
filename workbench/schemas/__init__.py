"""Published JSON Schemas of the workbench's file formats, and the one validator that reads them.

Each ``NAME.schema.json`` here is the contract of one format; the writer's output is checked
against it in the tests and the reader validates every file it is given against it before
using a field (``validate``), so a file with a wrong type, a missing or unknown field, or an
extra row is refused with the JSON path of the first problem.  Validation uses
``jsonschema`` (Draft 2020-12).

* ``certificate`` — format 6, one schema with a ``kind``: ``single`` (``workbench certify --out
  PREFIX`` → ``PREFIX.json``: one plant, or one box of plants) or ``family`` (``workbench certify
  MODEL --gamma LO:HI --out PREFIX``: a parameter range box by box, each box a ``single``), read by
  ``--check``.  Frozen, for the migrations (the reader validates an older file against its
  schema before migrating it, ``workbench.certify.check``): ``certificate_v5``, ``certificate_v4``,
  ``certificate_v3``, ``certificate_v2`` (single-plant formats 5 … 2: ``migrate_certificate_v5`` …
  ``migrate_certificate_v2``) and ``family_certificate_v2``, ``family_certificate_v1`` (the family
  files before format 6, ``kind: family-certificate``: ``migrate_family_certificate_v2``,
  ``migrate_family_certificate_v1``).
* ``constants`` — ``workbench constants --json``: one chain (a single c), a list (``--c LO:HI:N``)
  or the ``--optimize`` object.
* ``simulate`` — ``workbench simulate --json`` (``SimResult.summary`` plus ``ic``).
* ``roa_record`` — one line of ``workbench roa --results FILE.jsonl`` (``PointResult.to_json``,
  ``version`` pinned to ``RESULT_VERSION``).
* ``sidecar`` — a checkpoint's ``model.json``; ``workbench.operator.io.validate_sidecar`` stays
  the runtime check (it also checks what a schema cannot: the schema's description lists it).

Formats with a version field pin it (``const``); the tests (``tests/test_schemas.py``)
validate real outputs against every schema and show each refuses corrupted copies.
"""

from __future__ import annotations

import functools
import json
import pathlib

from ..errors import InputError

HERE = pathlib.Path(__file__).resolve().parent


@functools.lru_cache(maxsize=None)
def load(name: str) -> dict:
    """The schema ``name`` (e.g. ``"certificate"``) as a dict."""
    path = HERE / f"{name}.schema.json"
    if not path.is_file():
        raise KeyError(f"no schema {name!r} in {HERE}")
    return json.loads(path.read_text())


@functools.lru_cache(maxsize=None)
def _strict_validator_class():
    """Draft 2020-12 with JSON's own types (issue 38): ``integer`` is an ``int`` only (the
    draft also counts ``3.0``; a file that writes ``"format_version": 3.0`` has changed the
    field's type), and a ``const``/``enum`` number matches only a number of the same type
    (``4.0`` is not the ``const`` 4)."""
    import jsonschema

    base = jsonschema.Draft202012Validator
    checker = base.TYPE_CHECKER.redefine(
        "integer", lambda _checker, v: isinstance(v, int) and not isinstance(v, bool))

    def same_type(a, b) -> bool:
        if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
            return type(a) is type(b) and a == b
        if isinstance(a, (int, float)) and isinstance(b, (int, float)):
            return type(a) is type(b) and a == b
        if isinstance(a, dict) and isinstance(b, dict):
            return a.keys() == b.keys() and all(same_type(a[k], b[k]) for k in a)
        if isinstance(a, list) and isinstance(b, list):
            return len(a) == len(b) and all(same_type(x, y) for x, y in zip(a, b))
        return type(a) is type(b) and a == b

    def const(validator, want, instance, schema):
        if not same_type(instance, want):
            yield jsonschema.ValidationError(f"{json.dumps(instance)[:80]} was expected to be {json.dumps(want)}")

    def enum(validator, choices, instance, schema):
        if not any(same_type(instance, c) for c in choices):
            yield jsonschema.ValidationError(f"{json.dumps(instance)[:80]} is not one of {json.dumps(choices)[:120]}")

    return jsonschema.validators.extend(base, validators={"const": const, "enum": enum}, type_checker=checker)


def problems(obj, name: str, limit: int = 5) -> list[str]:
    """Up to ``limit`` violations of schema ``name`` by ``obj``, each as 'PATH: message'
    (JSON's types kept apart: :func:`_strict_validator_class`)."""
    validator = _strict_validator_class()(load(name))
    out = []
    for err in sorted(validator.iter_errors(obj), key=lambda e: [str(p) for p in e.absolute_path])[:limit]:
        path = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in err.absolute_path) or "(top level)"
        msg = err.message if len(err.message) < 200 else err.message[:200] + "…"
        out.append(f"{path}: {msg}")
    return out


def validate(obj, name: str, what: str) -> None:
    """Raise :class:`InputError` naming ``what`` and the first violations if ``obj`` does not
    follow schema ``name``."""
    bad = problems(obj, name)
    if bad:
        raise InputError(f"{what}: not a valid {name} (schema workbench/schemas/{name}.schema.json): "
                         + "; ".join(bad))
