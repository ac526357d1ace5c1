"""Which inference arithmetic the certificates next to a checkpoint cover (issue 41).

A certificate (``MODEL/certificate*.json``) records the arithmetic it was made in:
``command_inputs.arithmetic`` (``float32`` or ``float64``; absent: ``exact``, the
real-arithmetic network — every certificate made before issue 41), for a family certificate in
each box's certificate.  What each covers (docs/float_arithmetic.md):

* ``float32`` inference: a ``float32`` certificate only;
* ``float64`` inference: a ``float64`` certificate, or an ``exact`` one (the float64 rounding
  of the shipped networks is ≤ 1e-6 in the four-term sum; ``certify --arithmetic float64``
  bounds it rigorously).

:func:`uncovered_warning` is the text a run in an uncovered arithmetic prints (None: covered,
or no certificate next to the checkpoint, which then claims nothing).
"""

from __future__ import annotations

import json
import pathlib

COVERS = {"float32": ("float32",), "float64": ("float64", "exact")}
_MAX_BYTES = 64 * 2**20


def _arithmetics(obj) -> set:
    """Every arithmetic a certificate JSON records (a family certificate: its boxes')."""
    out = set()
    if not isinstance(obj, dict):
        return out
    inp = obj.get("command_inputs")
    if isinstance(inp, dict) and "boxes" not in obj:
        out.add(inp.get("arithmetic", "exact"))
    for box in obj.get("boxes") or []:
        if isinstance(box, dict):
            out |= _arithmetics(box.get("certificate"))
    return out


def _certificate_files(model_dir):
    """(file name, parsed JSON) of every ``MODEL/certificate*.json`` that reads as a JSON object (a file
    that cannot be read or parsed is skipped: it covers and certifies nothing)."""
    d = pathlib.Path(model_dir)
    for f in sorted(d.glob("certificate*.json")) if d.is_dir() else []:
        try:
            if not f.is_file() or f.stat().st_size > _MAX_BYTES:
                continue
            obj = json.loads(f.read_text(encoding="utf-8"))
        except (OSError, ValueError, UnicodeDecodeError):
            continue
        if isinstance(obj, dict):
            yield f.name, obj


def certificates_near(model_dir) -> dict:
    """{certificate file name: the set of arithmetics it records} for ``MODEL/certificate*.json``."""
    out = {}
    for name, obj in _certificate_files(model_dir):
        arith = _arithmetics(obj)
        if arith:
            out[name] = arith
    return out


def uncovered_warning(model_dir, dtype: str) -> str | None:
    """A warning naming the certificates next to ``model_dir`` if none covers ``dtype`` inference."""
    if model_dir is None:
        return None
    certs = certificates_near(model_dir)
    if not certs or any(a in COVERS[dtype] for arith in certs.values() for a in arith):
        return None
    named = ", ".join(f"{name} (arithmetic {'/'.join(sorted(a))})" for name, a in certs.items())
    return (f"running {pathlib.Path(model_dir).name} in {dtype}: no certificate next to it covers {dtype} inference "
            f"({named}); its certified bounds do not hold for this evaluation (docs/float_arithmetic.md) — "
            f"certify it with `workbench certify ... --arithmetic {dtype}`")


def certified_B_nu(model_dir, plant) -> tuple[float, str] | None:
    """(the largest B_ν a PASS certificate next to ``model_dir`` certifies for ``plant``, its file name),
    or None: a single certificate of that plant's spec, or a family certificate with a PASS box whose
    range holds the plant's parameter (its other parameters the family's fixed ones)."""
    from ..plants import to_spec

    if model_dir is None:
        return None
    spec = to_spec(plant)
    params = dict(plant.params)
    best = None
    for fname, obj in _certificate_files(model_dir):
        if not isinstance(obj.get("B_nu"), (int, float)):
            continue
        ok = False
        if obj.get("kind") == "family" and isinstance(obj.get("family"), dict):
            fam = obj["family"]
            name, fixed = fam.get("parameter"), fam.get("fixed") or {}
            if fam.get("plant") == plant.name and name in params and fam.get("beta") == params.get("beta") and all(
                    params.get(k) == v for k, v in fixed.items()):  # an expression's formula is its own
                v = float(params[name])
                ok = any(isinstance(b, dict) and b.get("verdict") == "PASS"
                         and b["range"][0] <= v <= b["range"][1] for b in obj.get("boxes") or [])
        elif obj.get("verdict") == "PASS" and isinstance(obj.get("plant"), dict):
            ok = obj["plant"].get("spec") == spec and not (obj.get("command_inputs") or {}).get("box")
        if ok and (best is None or float(obj["B_nu"]) > best[0]):
            best = (float(obj["B_nu"]), fname)
    return best


def range_warning(nu_max: float, certified, training) -> str | None:
    """The once-per-run warning when the loop scheduled the network at |ν| = ``nu_max`` beyond its
    certified B_ν (``certified``: (B_ν, file) or None) or its training range ``training`` ((lo, hi) or
    None); None when it stayed inside both (or neither is known)."""
    parts = []
    if certified is not None and nu_max > certified[0]:
        parts.append(f"{nu_max / certified[0]:.3g}× the certified B_ν = {certified[0]:g} ({certified[1]})")
    if training is not None and not (training[0] <= -nu_max and nu_max <= training[1]):
        parts.append(f"outside the training range ν ∈ [{training[0]:g}, {training[1]:g}]")
    if not parts:
        return None
    return (f"the loop scheduled the network at |ν| = |u(0, t)| up to {nu_max:.4g}: " + " and ".join(parts)
            + "; its certified bounds do not hold there (--strict-range stops a run at the first such step)")
