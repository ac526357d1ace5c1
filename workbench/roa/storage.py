"""The resumable JSONL results file of an ROA sweep (one line per finished point)."""

from __future__ import annotations

import json
import os
import pathlib
import sys

from .. import strict_json
from ..errors import InputError
from .points import READ_VERSIONS, RESULT_VERSION, PointResult


class RecordVersionError(InputError):
    """A results record whose ``version`` this workbench does not read (never guessed)."""


def migrate_record(d: dict) -> dict:
    """A results record of any version in :data:`READ_VERSIONS` as a record of ``RESULT_VERSION``.

    Keyed on the record's ``version`` field, never on which keys it happens to have:

    * version 2 → 3: ``omega0_boundary`` is renamed ``Omega0_boundary`` (nothing else changed);
    * version 3 → 4: ``nu_max_visited``, ``certified_B_nu`` and ``left_certified_range`` are added,
      null (not recorded then).

    A record of version ``RESULT_VERSION`` is returned as it is (a copy).  Any other version
    raises :class:`RecordVersionError`; version 1 (before the ‖u‖_L2 criterion) is not
    migrated but recomputed by :func:`load_results`.
    """
    v = d.get("version")
    if v not in READ_VERSIONS or isinstance(v, bool):
        raise RecordVersionError(f"results record version {v!r} is not one this workbench reads "
                                 f"(it reads {', '.join(map(str, READ_VERSIONS))}; a newer workbench may have written it)")
    d = dict(d)
    if v == 2:
        if "omega0_boundary" not in d or "Omega0_boundary" in d:
            raise InputError("a version 2 results record has omega0_boundary (and no Omega0_boundary)")
        d["Omega0_boundary"] = d.pop("omega0_boundary")
        d["version"] = v = 3
    if v == 3:
        d.update(nu_max_visited=None, certified_B_nu=None, left_certified_range=None, version=4)
        v = 4
    assert v == RESULT_VERSION
    return d


# ---------------------------------------------------------------------------
# Results file
# ---------------------------------------------------------------------------


def stored_model_path(model: str | None, path: pathlib.Path) -> str | None:
    """The checkpoint path a record in the results file ``path`` stores: relative to the file's
    folder (the pair can be moved together; no absolute path in a record, docs/vocabulary.md),
    None where no model is involved.  :func:`resolved_model_path` is its inverse."""
    if model is None:
        return None
    return os.path.relpath(pathlib.Path(model).resolve(), pathlib.Path(path).resolve().parent)


def resolved_model_path(model: str | None, path: pathlib.Path) -> str | None:
    """A record's checkpoint path resolved against the results file's folder (an absolute path,
    as an older record stores it, is kept)."""
    if model is None:
        return None
    p = pathlib.Path(model)
    return str(p if p.is_absolute() else (pathlib.Path(path).resolve().parent / p).resolve())


def _with_model(d: dict, model: str | None) -> dict:
    point = dict(d["point"])
    point["settings"] = dict(point["settings"], model=model)
    return d | {"point": point}


def _parse(line: str, base: pathlib.Path | None = None) -> tuple[str, PointResult | None]:
    """("ok", result) | ("stale", None) for version 1 | ("invalid", None) for a record whose
    point is no longer accepted; a record of version 2 is migrated (:func:`migrate_record`);
    :class:`RecordVersionError` for a record of a version this workbench does not read;
    ValueError / KeyError / TypeError when the line is not a results record.  ``base``: the
    results file, against whose folder a relative model path is resolved."""
    d = strict_json.loads(line, "results record")  # duplicate keys and NaN refused
    if not isinstance(d, dict) or "key" not in d or "point" not in d:
        raise InputError("not a results record")
    v = d.get("version")
    if v == 1 and not isinstance(v, bool):
        return "stale", None  # the first format (other criterion): recomputed, not reused
    d = migrate_record(d)  # RecordVersionError for a version not read here
    settings = d["point"].get("settings") if isinstance(d["point"], dict) else None
    if base is not None and isinstance(settings, dict) and isinstance(settings.get("model"), str):
        d = _with_model(d, resolved_model_path(settings["model"], base))
    try:
        r = PointResult.from_json(d)
    except InputError:
        # a point of settings refused since it was written (e.g. the FAILED row of dt = 0,
        # from before settings were checked up front): nothing to reuse
        return "invalid", None
    if r.point.key != d["key"]:
        raise InputError("the record's key does not match its point")
    return "ok", r


_RECORD_START = b'{"point": '  # every record starts so (PointResult.to_json: asdict, point first)


def repair_results(path: str | os.PathLike) -> int:
    """Make the results file end in a whole, readable record; returns the bytes dropped.

    A run killed in the middle of an append leaves a final line without its newline (or, from
    a version before whole-line writes, an unreadable final line).  A final line without a
    newline that is a complete record only lacks the newline, which is added; a final line
    that is not a readable record is cut off (it is the interrupted point, recomputed) with a
    note on stderr.  Every complete record is kept.  A missing file is left alone; a final line
    that is not even the start of a record is an error (the file is not a results file), and
    so is any unreadable line before it (:func:`load_results`, called first).
    """
    path = pathlib.Path(path)
    if not path.exists():
        return 0
    load_results(path, quiet=True)  # every line but the last must be a record
    data = path.read_bytes()
    if not data:
        return 0
    body = data[:-1] if data.endswith(b"\n") else data
    cut = body.rfind(b"\n") + 1  # start of the final line
    last = body[cut:]
    try:
        if last.strip():
            _parse(last.decode("utf-8"), path)
        readable = True
    except (UnicodeDecodeError, ValueError, TypeError, KeyError, AttributeError):
        readable = False
    if readable and data.endswith(b"\n"):
        return 0
    head = last.lstrip()[: len(_RECORD_START)]
    if not readable and not _RECORD_START.startswith(head):
        raise InputError(f"results file {path}: its last line is not a results record (nor the start of one); "
                         "is --results the right file?")
    with path.open("rb+") as fh:
        if readable:  # a whole record that only lacks its newline
            fh.seek(0, os.SEEK_END)
            fh.write(b"\n")
        else:
            fh.truncate(cut)
        fh.flush()
        os.fsync(fh.fileno())
    if readable:
        return 0
    dropped = len(data) - cut
    print(f"roa: {path}: dropped an unreadable last record of {dropped} bytes (an interrupted write); "
          "that point is recomputed", file=sys.stderr)
    return dropped


def load_results(path: str | os.PathLike, quiet: bool = False) -> dict[str, PointResult]:
    """Latest record per point key from a JSONL results file ({} if it does not exist).

    A truncated last line (an interrupted write) is ignored (:func:`repair_results` cuts it
    off before a sweep appends); a record is read through its ``version`` field: version 3
    as it is, version 2 by :func:`migrate_record`, version 1 (before the ‖u‖_L2 criterion and
    bands) is skipped with a note (recomputed), any other version is refused
    (:class:`RecordVersionError`, naming the file and the line); records of settings no
    longer accepted are skipped with a note; any other unreadable line is an error naming
    the file and the line.
    """
    path = pathlib.Path(path)
    if not path.exists():
        return {}
    if not path.is_file():
        raise InputError(f"results path {path} exists but is not a file")
    try:
        lines = path.read_text(encoding="utf-8", errors="strict").splitlines()
    except UnicodeDecodeError as exc:
        raise InputError(f"results file {path} is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    out: dict[str, PointResult] = {}
    skipped = {"stale": 0, "invalid": 0}
    for i, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            kind, r = _parse(line, path)
        except RecordVersionError as exc:  # a whole record of another version: never guessed, never skipped
            raise RecordVersionError(f"results file {path}, line {i}: {exc}") from None
        except (ValueError, TypeError, KeyError, AttributeError) as exc:
            if i == len(lines):
                if not quiet:
                    print(f"roa: ignoring a truncated last line in {path}", file=sys.stderr)
                break
            raise InputError(f"results file {path}, line {i}: unreadable record ({exc})") from None
        if r is None:
            skipped[kind] += 1
            continue
        out[r.point.key] = r
    if skipped["stale"] and not quiet:
        print(f"roa: {skipped['stale']} records of results version 1 in {path} are not reused "
              "(they are recomputed)", file=sys.stderr)
    if skipped["invalid"] and not quiet:
        print(f"roa: {skipped['invalid']} records in {path} have settings that are refused now; not reused",
              file=sys.stderr)
    return out


def _append(path: pathlib.Path | None, result: PointResult) -> None:
    """Append one record as one whole line: a single ``write`` of the encoded line on an
    O_APPEND descriptor (repeated only for what a short write left), then ``fsync``.  A kill
    can still cut the line short; :func:`repair_results` mends that on the next resume."""
    if path is None:
        return
    d = result.to_json()
    d = _with_model(d, stored_model_path(result.point.settings.model, path))
    data = (json.dumps(d, allow_nan=False) + "\n").encode("utf-8")
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
    finally:
        os.close(fd)
