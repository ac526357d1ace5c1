"""The resumable JSONL results file of an ROA sweep (one line per finished point)."""

from __future__ import annotations

import json
import os
import pathlib
import sys

from ..errors import InputError
from .points import RESULT_VERSION, PointResult


# ---------------------------------------------------------------------------
# Results file
# ---------------------------------------------------------------------------


def load_results(path: str | os.PathLike) -> dict[str, PointResult]:
    """Latest record per point key from a JSONL results file ({} if it does not exist).

    A truncated last line (an interrupted write) is ignored; records of an older version
    (before the ‖u‖_L2 criterion and bands) are skipped with a note; any other unreadable line
    is an error naming the file and the line.
    """
    path = pathlib.Path(path)
    if not path.exists():
        return {}
    if not path.is_file():
        raise InputError(f"results path {path} exists but is not a file")
    lines = path.read_text(encoding="utf-8", errors="strict").splitlines()
    out: dict[str, PointResult] = {}
    stale = 0
    for i, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            d = json.loads(line)
            v = d.get("version") if isinstance(d, dict) else None
            if isinstance(v, int) and not isinstance(v, bool) and 0 < v < RESULT_VERSION:
                stale += 1  # an older format (other criterion): recomputed, not reused
                continue
            if not isinstance(d, dict) or v != RESULT_VERSION or "key" not in d:
                raise InputError("not a results record of this version")
            r = PointResult.from_json(d)
            if r.point.key != d["key"]:
                raise InputError("the record's key does not match its point")
        except (ValueError, TypeError, KeyError) as exc:
            if i == len(lines):
                print(f"roa: ignoring a truncated last line in {path}", file=sys.stderr)
                break
            raise InputError(f"results file {path}, line {i}: unreadable record ({exc})") from None
        out[d["key"]] = r
    if stale:
        print(f"roa: {stale} records of an older results version in {path} are not reused (they are recomputed)",
              file=sys.stderr)
    return out


def _append(path: pathlib.Path | None, result: PointResult) -> None:
    if path is None:
        return
    with path.open("a", encoding="utf-8") as fh:
        fh.write(json.dumps(result.to_json(), allow_nan=False) + "\n")
        fh.flush()
        os.fsync(fh.fileno())
