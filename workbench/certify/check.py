"""``certify --check``: re-derive every number a certificate file prints, or refuse the file.

What it proves: a certificate that passes :func:`check_certificate` says nothing the
workbench cannot re-derive from the inputs it records.  The file is read with a size cap and
validated against the published schema (``workbench/schemas/certificate.schema.json``: types,
required and unknown fields, no extra rows; a file of an older format against its frozen schema,
then migrated: format 2 → 3 by :func:`migrate_certificate_v2`, 3 → 4 by
:func:`migrate_certificate_v3`, which maps the scattered settings to the recipe that made the
file, 4 → 5 by :func:`migrate_certificate_v4`, 5 → 6 by :func:`migrate_certificate_v5`, which adds
``kind: single``); the certification is re-run on the checkpoint it names (whose identity — weights and
architecture — must be the recorded one) by the same steps as :func:`.certificate.certify`, with
the recorded recipe, box and budget, the budget *replaying the recorded partition*: the uniform
phase is allowed exactly the cells it reached and the refinement exactly the recorded number
of leaves, with no time limit (:func:`replay_of`, :meth:`.recipe.Budget.replaying`).  The
refinement's choices depend only on the bounds, so the replay refines the same cells on any
machine, however fast — also for a run that its time budget cut, or whose uniform phase the
clock ended.  Then the old (format 6, migrated if it was older) and new JSON are compared field
by field (:func:`compare`): strings,
integers, booleans, verdicts and decimal strings (ε*, Ω₀, the β bounds' ``upper_decimal``: the
numbers the verdicts are decided on) exactly; floats (JSON numbers with a fraction or exponent)
to a relative tolerance of :data:`FLOAT_REL` = 1e-12: |old − new| ≤ 1e-12 · max(|old|, |new|).
Justification: on one machine the re-run is bit-identical (measured on the shipped
certificates); across machines only the BLAS summation order and libm's last ulp can differ,
and every float here is a chain of ≤ 10^3 rounded operations, so the difference is
≤ 10^3 · 2^-53 ≈ 1.1e-13 relative.  So a float is checked to about its 12th significant digit,
not to all 17 that the JSON prints: a change of less than 1e-12 relative (in the last four or
five digits) is accepted as within reproducibility — the value's claim holds to 1e-12 relative,
which no verdict depends on (each is decided on the exact decimal strings and on bounds whose
rounding is covered).  Any larger change is refused, and so is any missing, extra or re-typed
field or row.

Before any replay, the file is checked against itself (:mod:`.consistency`: each row's verdict
and ε* against its own numbers, the verdict rules, and for a family file the box geometry, the
boxes' inputs, the network the boxes were certified for, and the spot checks' draws), in well
under a second; a file that contradicts itself is refused without a replay.

A family certificate (``kind: family``, :mod:`.family`; the family files before format 6, ``kind:
family-certificate``, migrated by :func:`migrate_family_certificate_v2` and
:func:`migrate_family_certificate_v1`) is checked the same way box
by box: each box's certificate is replayed on its recorded partition, the spot checks are re-run
(their plants are drawn from the recorded seed) and the family verdict re-derived from the boxes'.

Not compared: run times (``seconds`` anywhere) and ``versions`` — measurements and
provenance of the run, not claims.
"""

from __future__ import annotations

import copy
import json
import math
import pathlib
from dataclasses import dataclass

from .. import strict_json
from ..errors import InputError
from ..schemas import validate

FLOAT_REL = 1e-12  # the relative tolerance of printed floats (module docstring): not every one of their 17 digits
MAX_BYTES = 20_000_000  # a certificate is a few hundred kB; bigger is not one of ours
NOT_CLAIMS = ("seconds", "versions")


@dataclass(frozen=True)
class CheckResult:
    """The outcome of ``--check``: whether the file reproduces, every problem found, and the
    re-run's verdict."""

    reproduces: bool
    problems: tuple[str, ...]
    verdict: str

    def to_json(self) -> dict:
        return {"reproduces": self.reproduces, "problems": list(self.problems), "verdict": self.verdict}


def read_certificate(path) -> dict:
    """A certificate file's JSON in the current format (6, kind ``single`` or ``family``), parsed by
    :func:`..strict_json.loads` (duplicate keys and NaN refused) and validated against the schema, or
    refused with the reason: :func:`current_certificate` goes by the ``format_version`` field (and,
    for a family file of the formats before 6, by its ``kind: family-certificate``): older formats
    migrated, any other version refused naming it."""
    path = pathlib.Path(path)
    try:
        if not path.is_file():
            raise InputError(f"--check {str(path)!r}: not a regular file")
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise InputError(f"--check {str(path)!r}: {size} bytes, more than any certificate ({MAX_BYTES})")
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"--check {str(path)!r}: cannot read a certificate ({exc})") from None
    obj = strict_json.loads(text, f"--check {str(path)!r}")  # duplicate keys, NaN, deep nesting refused
    if not isinstance(obj, dict):
        raise InputError(f"--check {str(path)!r}: not a workbench certificate (not a JSON object)")
    return current_certificate(obj, f"--check {str(path)!r}")


KINDS = ("single", "family")  # format 6's kinds
OLD_FAMILY_KIND = "family-certificate"  # the kind of a family file before format 6 (family formats 1, 2)


def is_family(obj: dict) -> bool:
    """Whether a certificate object (format 6, or a family file of the formats before 6) is a family's."""
    return isinstance(obj, dict) and obj.get("kind") in ("family", OLD_FAMILY_KIND)


def current_family_certificate(obj: dict, what: str) -> dict:
    """A family certificate's JSON object in format 6 (kind ``family``), validated, going by its
    version: format 6 as it is; before 6 (``kind: family-certificate``, its own ``format_version``)
    family format 2 through :func:`migrate_family_certificate_v2`, 1 through
    :func:`migrate_family_certificate_v1` and then 2 (each validated against its frozen schema
    first); any other refused naming it.  Each box's certificate is read by :func:`current_certificate`
    (a format-3 box gets its box's recorded range)."""
    version = obj.get("format_version")
    if obj.get("kind") == OLD_FAMILY_KIND:
        if type(version) is not int or version not in (1, 2):  # 2.0 and true are not 2
            raise InputError(f"{what}: family certificate format_version {_short(version)} (kind "
                             f"{OLD_FAMILY_KIND!r}) is not supported: this workbench reads certificate format "
                             f"{CURRENT} and family formats 2 and 1, migrated; re-make it with this workbench")
        if version == 1:
            validate(obj, "family_certificate_v1", what)
            obj = migrate_family_certificate_v1(obj)
        validate(obj, "family_certificate_v2", what)
        obj = migrate_family_certificate_v2(obj, what)
    elif type(version) is not int or version != CURRENT:
        raise InputError(f"{what}: certificate format_version {_short(version)} with kind 'family' is not supported: "
                         f"this workbench reads {CURRENT}; re-make it with this workbench")
    validate(obj, "certificate", what)
    return obj


CURRENT = 6  # = certificate.FORMAT_VERSION (not imported: this module stays light)


def current_certificate(obj, what: str, box_range: tuple | None = None) -> dict:
    """A certificate's JSON object in format 6, validated, going by its ``format_version``: 6 as it
    is (kind ``single`` or ``family``); a family file before 6 by :func:`current_family_certificate`;
    a single-plant one: 5 through :func:`migrate_certificate_v5`, 4 through
    :func:`migrate_certificate_v4` and then 5, 3 through :func:`migrate_certificate_v3` and then 4,
    2 through :func:`migrate_certificate_v2` and then 3 (each validated against its frozen schema
    first); any other refused with an :class:`InputError` naming the version; ``what`` names the
    object in the errors, ``box_range`` is the range a family file records for this box
    (:func:`migrate_certificate_v3`)."""
    if is_family(obj):
        return current_family_certificate(obj, what)
    version = obj.get("format_version") if isinstance(obj, dict) else None
    if type(version) is not int or version not in (2, 3, 4, 5, CURRENT):  # 3.0 and true are not 3
        raise InputError(f"{what}: certificate format_version {_short(version)} is not supported: this workbench "
                         f"reads {CURRENT} (and 5, 4, 3 and 2, migrated); re-make the certificate with this workbench")
    if version == CURRENT:
        kind = obj.get("kind")
        if kind not in KINDS:
            raise InputError(f"{what}: certificate kind {_short(kind)} is not one of {', '.join(KINDS)}")
        validate(obj, "certificate", what)
        return obj
    if "kind" in obj:
        raise InputError(f"{what}: a format-{version} certificate has no kind (got {_short(obj['kind'])}); "
                         "kind is a field of format 6")
    if version == 2:
        validate(obj, "certificate_v2", what)
        obj = migrate_certificate_v2(obj)
    if obj["format_version"] == 3:
        validate(obj, "certificate_v3", what)
        obj = migrate_certificate_v3(obj, box_range)
    if obj["format_version"] == 4:
        validate(obj, "certificate_v4", what)
        obj = migrate_certificate_v4(obj)
    validate(obj, "certificate_v5", what)
    obj = migrate_certificate_v5(obj)
    validate(obj, "certificate", what)
    return obj


def migrate_certificate_v5(obj: dict) -> dict:
    """A format-5 certificate object as format 6 (a new dict; ``obj`` is not changed): ``kind:
    "single"`` first, ``format_version`` 5 → 6, every other field (and their order) as it is."""
    if not isinstance(obj, dict) or obj.get("format_version") != 5 or isinstance(obj.get("format_version"), bool):
        raise InputError(f"migrate_certificate_v5: format_version "
                         f"{_short(obj.get('format_version') if isinstance(obj, dict) else None)} is not 5")
    out = {"kind": "single"} | copy.deepcopy(obj)
    out["format_version"] = CURRENT
    return out


def migrate_family_certificate_v2(obj: dict, what: str = "family certificate") -> dict:
    """A family-format-2 certificate object (``kind: family-certificate``) as format 6 (a new dict):
    ``kind`` → ``"family"``, ``format_version`` 2 → 6, each box's certificate migrated to format 6
    by :func:`current_certificate` (with its box's recorded range); every other field as it is."""
    if (not isinstance(obj, dict) or obj.get("kind") != OLD_FAMILY_KIND or obj.get("format_version") != 2
            or isinstance(obj.get("format_version"), bool)):
        raise InputError("migrate_family_certificate_v2: not a family format 2 certificate (kind "
                         f"{_short(obj.get('kind') if isinstance(obj, dict) else None)}, format_version "
                         f"{_short(obj.get('format_version') if isinstance(obj, dict) else None)})")
    out = copy.deepcopy(obj)
    out["kind"] = "family"
    out["format_version"] = CURRENT
    out["boxes"] = [b | {"certificate": current_certificate(b["certificate"], f"{what}: boxes[{i}].certificate",
                                                            box_range=tuple(b["range"]))}
                    for i, b in enumerate(out["boxes"])]
    return out


def migrate_certificate_v4(obj: dict) -> dict:
    """A format-4 certificate object as format 5 (a new dict; ``obj`` is not changed): only
    ``format_version`` changes (4 → 5).  Format 5 adds the variant ``sharp`` and its optional
    fields (``command_inputs.sharp``, a row's ``sharp``), which no format-4 file has."""
    if not isinstance(obj, dict) or obj.get("format_version") != 4 or isinstance(obj.get("format_version"), bool):
        raise InputError(f"migrate_certificate_v4: format_version "
                         f"{_short(obj.get('format_version') if isinstance(obj, dict) else None)} is not 4")
    out = copy.deepcopy(obj)
    out["format_version"] = 5
    return out


# format 3 → 4: the scattered settings of command_inputs become one recipe, one budget and one box
V3_RECIPE_FIELDS = ("ratio", "max_seconds", "start", "stop_when_decided", "linear_jet", "search",
                    "kernel_anchor_spacing", "taylor_order", "precise_centres", "linear_jet_order",
                    "family_half_width", "parameter_box")


def migrate_certificate_v3(obj: dict, box_range: tuple | None = None) -> dict:
    """A format-3 certificate object rebuilt as format 4 (a new dict; ``obj`` is not changed).

    Only ``command_inputs`` changes (and ``format_version``: 3 → 4): ``B_nu``, ``approaches``,
    ``cs``, ``variant`` kept; ``budget`` = {seconds: max_seconds, cells: null}; ``recipe`` =
    :func:`.recipe.recipe_of_v3_inputs` (each absent field mapped to the algorithm that made the
    file, so its replay has the same bounds); ``box``:

    * ``family_half_width`` h (a shift box around the plant's γ₀): route "shift", half_width h,
      the interval ``box_range`` when a family file records it, else [γ₀ − h, γ₀ + h] rounded
      inwards (a subset of the box certified: the record never claims more than was proved);
    * ``parameter_box``: route "enclosed", those intervals;
    * neither: no box (one plant).
    """
    from ..operator.family import SHIFT_FAMILIES
    from .recipe import recipe_of_v3_inputs

    if not isinstance(obj, dict) or obj.get("format_version") != 3 or isinstance(obj.get("format_version"), bool):
        raise InputError(f"migrate_certificate_v3: format_version "
                         f"{_short(obj.get('format_version') if isinstance(obj, dict) else None)} is not 3")
    inp = obj["command_inputs"]
    new = {k: copy.deepcopy(inp[k]) for k in inp if k not in V3_RECIPE_FIELDS}
    new["budget"] = {"seconds": inp["max_seconds"], "cells": None}
    new["recipe"] = recipe_of_v3_inputs(inp).to_json()
    if "family_half_width" in inp:
        h = inp["family_half_width"]
        if obj["plant"].get("name") not in SHIFT_FAMILIES:
            raise InputError(f"migrate_certificate_v3: a family_half_width on plant {_short(obj['plant'].get('name'))}, "
                             f"which is not a shift family ({', '.join(SHIFT_FAMILIES)})")
        name = SHIFT_FAMILIES[obj["plant"]["name"]][0]
        g0 = _spec_parameter(obj["plant"]["spec"], name)
        lo, hi = box_range if box_range is not None else _inward(g0, h)
        new["box"] = {"parameters": {name: [lo, hi]}, "route": "shift", "half_width": h}
    elif "parameter_box" in inp:
        new["box"] = {"parameters": copy.deepcopy(inp["parameter_box"]), "route": "enclosed"}
    out = copy.deepcopy(obj)
    out["format_version"] = 4
    out["command_inputs"] = new
    return out


def _spec_parameter(spec: str, name: str) -> float:
    from ..plants import from_spec

    return float(dict(from_spec(spec).params)[name])


def _inward(g0: float, h: float) -> tuple[float, float]:
    """[g0 − h, g0 + h] rounded inwards to floats (exact rational arithmetic)."""
    from fractions import Fraction

    lo_x, hi_x = Fraction(g0) - Fraction(h), Fraction(g0) + Fraction(h)
    lo, hi = float(lo_x), float(hi_x)
    if Fraction(lo) < lo_x:
        lo = math.nextafter(lo, math.inf)
    if Fraction(hi) > hi_x:
        hi = math.nextafter(hi, -math.inf)
    return lo, hi


# family format 1 → 2: the boxes' scattered settings become one recipe and one budget
def migrate_family_certificate_v1(obj: dict) -> dict:
    """A family-format-1 certificate object rebuilt as family format 2 (a new dict): only
    ``command_inputs`` changes (and ``format_version``: 1 → 2) — ``budget`` = {seconds:
    max_seconds, cells: null} and ``recipe`` (:func:`.recipe.recipe_of_v3_inputs`) in place of
    the scattered settings; the boxes' certificates are migrated by :func:`current_certificate`."""
    from .recipe import recipe_of_v3_inputs

    if not isinstance(obj, dict) or obj.get("format_version") != 1 or isinstance(obj.get("format_version"), bool):
        raise InputError("migrate_family_certificate_v1: format_version is not 1")
    inp = obj["command_inputs"]
    new = {k: copy.deepcopy(inp[k]) for k in inp if k not in V3_RECIPE_FIELDS}
    new["budget"] = {"seconds": inp["max_seconds"], "cells": None}
    new["recipe"] = recipe_of_v3_inputs(inp).to_json()
    out = copy.deepcopy(obj)
    out["format_version"] = 2
    out["command_inputs"] = new
    return out


# format 2 → 3: β's sups by the vocabulary's names of their bounds
BETA_BOUND_NAMES_V2 = {"beta": "B_beta", "beta_nu": "B_beta_nu", "beta_x": "B_beta_x", "beta_xnu": "B_beta_xnu"}


def migrate_certificate_v2(obj: dict) -> dict:
    """A format-2 certificate object rebuilt as format 3 (a new dict; ``obj`` is not changed).

    Exactly, field by field (every other field, and the key order, kept as it is):

    * ``format_version``: 2 → 3;
    * in each ``per_c`` row and each non-null ``best`` row: ``eps_star`` (decimal string) and
      ``eps_star_log10`` → ``eps_star: {"value": eps_star, "log10": eps_star_log10}``;
      ``Omega0`` and ``Omega0_log10`` → ``Omega0: {"value": Omega0, "log10": Omega0_log10}``;
      ``Omega0_certified`` (decimal string) → ``Omega0_certified: {"value": it, "log10": ...}``,
      its log10 computed from the string by :meth:`workbench.constants.Quantity.of_decimal`
      (what the format-3 writer records; ``null`` for a string that is not positive); ``null``
      stays ``null``;
    * ``beta_bounds``: the keys ``beta, beta_nu, beta_x, beta_xnu`` → ``B_beta, B_beta_nu,
      B_beta_x, B_beta_xnu`` (each ``{lower, upper, upper_decimal}`` as it is).

    ``obj`` should follow the format-2 schema (``certificate_v2``; :func:`current_certificate`
    validates it first); a ``format_version`` other than 2 raises :class:`InputError`.
    """
    if not isinstance(obj, dict) or obj.get("format_version") != 2 or isinstance(obj.get("format_version"), bool):
        raise InputError(f"migrate_certificate_v2: format_version "
                         f"{_short(obj.get('format_version') if isinstance(obj, dict) else None)} is not 2")
    out = copy.deepcopy(obj)
    out["format_version"] = 3
    out["per_c"] = [_migrate_row_v2(p) for p in obj["per_c"]]
    out["best"] = {a: (None if p is None else _migrate_row_v2(p)) for a, p in obj["best"].items()}
    out["beta_bounds"] = {BETA_BOUND_NAMES_V2.get(n, n): copy.deepcopy(v) for n, v in obj["beta_bounds"].items()}
    return out


def _migrate_row_v2(p: dict) -> dict:
    from ..constants import Quantity

    def quantity(value, log10):
        return None if value is None else {"value": value, "log10": log10}

    row = {}
    for k, v in p.items():
        if k == "eps_star":
            row[k] = quantity(v, p.get("eps_star_log10"))
        elif k == "Omega0":
            row[k] = quantity(v, p.get("Omega0_log10"))
        elif k == "Omega0_certified":
            row[k] = None if v is None else Quantity.of_decimal(v).to_json()
        elif k not in ("eps_star_log10", "Omega0_log10"):
            row[k] = copy.deepcopy(v)
    return row


def check_certificate(path, *, progress=None, scheduler=None) -> CheckResult:
    """Re-run the certificate at ``path``, replaying its partition, and compare (see the module
    docstring)."""
    from .certificate import recertify

    old = read_certificate(path)
    problem = _identity_problem(old, path)
    if problem is not None:  # another network: its replay would not even run the recorded settings
        return CheckResult(False, (problem,), "not re-run")
    found = _self_contradictions(old, path)  # well under a second, before minutes of replay
    if found:
        return CheckResult(False, tuple(found), "not re-run")
    if old["kind"] == "family":
        from .family import recertify_family

        parts = [replay_of(b["certificate"]) for b in old["boxes"]]
        fam = recertify_family(old, cert_path=path, progress=progress, scheduler=scheduler,
                               partitions=[(p["uniform_cells"], p["cells"]) for p in parts])
        new = fam.to_json(model=old["model"])  # an input, as recorded
        found = compare(old, new)
        return CheckResult(not found, tuple(found), new["verdict"])
    new = recertify(old, cert_path=path, progress=progress, scheduler=scheduler, replay=replay_of(old)).to_json()
    new["model"] = old["model"]  # an input, as recorded
    found = compare(old, new)
    return CheckResult(not found, tuple(found), new["verdict"])


def _self_contradictions(old: dict, path) -> list[str]:
    """What the file contradicts in itself (and, for a family file, in the network it names):
    :mod:`.consistency`, checked before any replay."""
    from .consistency import certificate_problems, family_problems

    if old["kind"] != "family":
        return certificate_problems(old)
    from ..operator.family import FamilyRange
    from .certificate import model_path_of
    from .family import _family_model

    model = model_path_of(old, path)
    if not (model / "model.json").exists():
        return family_problems(old, None)  # the replay reports the missing checkpoint
    # the range inside the network's training family (InputError otherwise), then the file itself
    _, loaded = _family_model(model, FamilyRange.from_json(old["family"], f"--check {str(path)!r}: .family"))
    return family_problems(old, loaded)


def _identity_problem(old: dict, path) -> str | None:
    """The checkpoint the file names, when it is another network (weights or architecture) than
    the recorded ``model_identity``: checked before any re-run (a recorded setting such as
    ``taylor_order`` 3 may not apply to it); None when it is the same, or missing (the re-run
    reports that)."""
    from ..operator.io import network_identity
    from .certificate import model_path_of

    model = model_path_of(old, path)
    if not (model / "model.json").exists():
        return None
    ident = network_identity(model)
    if ident == old.get("model_identity"):
        return None
    return f".model_identity: recorded {_short(old.get('model_identity'))}, re-derived {_short(ident)} (another network; not re-run)"


def compare(old: dict, new: dict) -> list[str]:
    """Every difference between a recorded certificate and its re-run (see the module docstring)."""
    return list(_diff(old, new, ""))


def replay_of(cert: dict) -> dict:
    """The partition a certificate's run reached: ``uniform_cells``, the cells of its last
    uniform round (the rounds that doubled the grid), and ``cells``, its final leaf count."""
    rounds = cert["branch_and_bound"]["rounds"]
    uniform = rounds[0]["cells"] if rounds else cert["branch_and_bound"]["cells"]
    for prev, row in zip(rounds, rounds[1:]):
        if row["cells"] != 2 * prev["cells"]:
            break
        uniform = row["cells"]
    return {"uniform_cells": int(uniform), "cells": int(cert["branch_and_bound"]["cells"])}


_MISSING = object()


def _floats_agree(a: float, b: float) -> bool:
    if a == b:
        return True
    return math.isfinite(a) and math.isfinite(b) and abs(a - b) <= FLOAT_REL * max(abs(a), abs(b))


def _diff(a, b, path: str):
    if a is _MISSING or b is _MISSING:
        yield f"{path}: {'missing from the certificate' if a is _MISSING else 'not produced by the re-run'}"
        return
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None or isinstance(a, str) or isinstance(b, str):
        if type(a) is not type(b) or a != b:
            yield f"{path}: recorded {_short(a)}, re-derived {_short(b)}"
        return
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if isinstance(a, int) and isinstance(b, int):
            if a != b:
                yield f"{path}: recorded {a}, re-derived {b}"
        elif not _floats_agree(float(a), float(b)):
            yield f"{path}: recorded {a!r}, re-derived {b!r} (more than {FLOAT_REL:g} relative apart)"
        return
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in NOT_CLAIMS:
                continue
            yield from _diff(a.get(k, _MISSING), b.get(k, _MISSING), f"{path}.{k}")
        return
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield f"{path}: {len(a)} entries recorded, {len(b)} re-derived"
        for i, (x, y) in enumerate(zip(a, b)):
            yield from _diff(x, y, f"{path}[{i}]")
        return
    yield f"{path}: recorded {_short(a)}, re-derived {_short(b)}"


def _short(v) -> str:
    s = json.dumps(v) if not isinstance(v, str) else repr(v)
    return s if len(s) <= 60 else s[:57] + "…"
