"""Finished family boxes kept on disk, so an interrupted family run resumes (issue 40, item 4).

``certify MODEL --gamma LO:HI --out PREFIX`` appends each box's certificate, as it finishes, to
``PREFIX.boxes.jsonl`` — one JSON object per line, ``{"version": 1, "key": ..., "certificate": ...}``,
each line written whole and flushed (:func:`append`).  A rerun with the same inputs reads the file
(:func:`load`) and reuses every box whose key matches instead of certifying it again, like
``roa --results``.  The key is the canonical JSON of everything a box's certificate depends on:
the network's identity, the box (range, centre, route, half-width), B_ν, the approaches, c, the
variant, the arithmetic, the recipe and budget asked for, and the seed.  A line that does not parse
(a run killed mid-write) is skipped; a line of another version is refused, naming it.

A reused box is a :class:`StoredBox`: its certificate JSON as written, with what the family
certificate reads of a box (verdict, the sums' bounds, the provenance).
"""

from __future__ import annotations

import json
import os
import pathlib
from dataclasses import dataclass

from ..errors import InputError
from ..verdict import Verdict

VERSION = 1


def box_key(identity: str, lo: float, hi: float, box_json: dict | None, B_nu: float, approaches, cs, variant: str,
            arithmetic: str, recipe, budget, seed) -> str:
    """The canonical JSON of a box's inputs (see the module docstring)."""
    return json.dumps({"model_identity": identity, "range": [float(lo), float(hi)], "box": box_json,
                       "B_nu": float(B_nu), "approaches": list(approaches), "cs": [float(c) for c in cs],
                       "variant": variant, "arithmetic": arithmetic,
                       "recipe": None if recipe is None else recipe.to_json(), "budget": budget.to_json(),
                       "seed": seed}, sort_keys=True)


@dataclass(frozen=True)
class _Bound:
    lower: float
    upper: float


@dataclass(frozen=True)
class _Bounds:
    sums: dict


@dataclass(frozen=True)
class StoredBox:
    """A finished box's certificate read back from the store (what the family certificate uses)."""

    obj: dict

    @property
    def verdict(self) -> Verdict:
        return Verdict(self.obj["verdict"])

    @property
    def bounds(self) -> _Bounds:
        return _Bounds({a: _Bound(float(b["lower"]), float(b["upper"])) for a, b in self.obj["sums"].items()})

    @property
    def provenance(self) -> dict:
        return {k: self.obj[k] for k in ("command_inputs", "model_sha256", "model_identity") if k in self.obj}

    def to_json(self) -> dict:
        return json.loads(json.dumps(self.obj))


def load(path) -> dict:
    """{key: StoredBox} of the store at ``path`` ({} when there is none)."""
    p = pathlib.Path(path)
    if not p.exists():
        return {}
    if not p.is_file():
        raise InputError(f"{p}: the family run's box store is not a regular file")
    out = {}
    with open(p, encoding="utf-8") as fh:
        for n, line in enumerate(fh, 1):
            try:
                rec = json.loads(line)
            except ValueError:
                continue  # a line cut by a killed run: that box is certified again
            if not isinstance(rec, dict) or rec.get("version") != VERSION:
                raise InputError(f"{p} line {n}: box store version {rec.get('version') if isinstance(rec, dict) else '?'!r}"
                                 f" is not one this workbench reads ({VERSION}); move the file away to start afresh")
            if isinstance(rec.get("key"), str) and isinstance(rec.get("certificate"), dict):
                out[rec["key"]] = StoredBox(rec["certificate"])
    return out


def append(path, key: str, certificate: dict) -> None:
    """One finished box, as one whole line, flushed and synced."""
    line = json.dumps({"version": VERSION, "key": key, "certificate": certificate}, allow_nan=False) + "\n"
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(line)
        fh.flush()
        os.fsync(fh.fileno())
