"""Fuzz of the constants engine: random (c, B̆, B_ν), log-uniform over many decades.

Every result must be either a complete set of constants — each a finite, positive decimal
string with its enclosure and a log10 that is a finite float or (beyond double range) a
decimal string — or a *named* failure (step, inequality, FAIL / UNDECIDED).  Never a silent
NaN, inf or 0, and the CLI's JSON form of it must serialise with ``allow_nan=False``.

The default run draws 1000 cases; ``-m slow`` draws 10⁴ (the issue's count).
"""

from __future__ import annotations

import collections
import json
import math
import re

import numpy as np
import pytest

from workbench.commands.constants import _constants_json
from workbench.constants import constants
from workbench.errors import InputError
from workbench.verdict import Verdict

VARIANTS = ("printed", "corrected", "tightened")


def _case(rng, i):
    approach = ("full-kernel", "gain-only")[i % 2]
    variant = VARIANTS[(i // 2) % 3]
    c = 10 ** rng.uniform(-4, 3) if approach == "full-kernel" else 10 ** rng.uniform(0, 3)
    bounds = tuple(float(10 ** rng.uniform(-8, 3.5)) for _ in range(4))
    B_nu = float(10 ** rng.uniform(-8, 3))
    return approach, variant, float(c), bounds, B_nu


_DEC = re.compile(r"^([+-]?)(\d+)(?:\.(\d*))?(?:[eE]([+-]?\d+))?$")


def _decimal(text: str) -> tuple[int, int, str]:
    """A decimal string as (sign, e, digits): value = sign · 0.digits · 10^(e+1), exact, any exponent.

    (Pure integer work: mpmath would have to build 10^(10^300) to read such a string.)"""
    m = _DEC.match(text.strip())
    assert m, f"not a finite decimal string: {text!r}"
    sign = -1 if m.group(1) == "-" else 1
    whole, frac, exp = m.group(2), m.group(3) or "", int(m.group(4) or 0)
    digits = (whole + frac).lstrip("0")
    if not digits:
        return 0, 0, "0"
    e = exp + len(whole) - 1 - (len(whole + frac) - len((whole + frac).lstrip("0")))
    return sign, e, digits.rstrip("0") or "0"


def _finite_positive_decimal(text: str) -> tuple[int, str]:
    sign, e, digits = _decimal(text)
    assert sign == 1 and digits != "0", f"not positive: {text!r}"
    return e, digits


def _le(a: tuple[int, str], b: tuple[int, str]) -> bool:
    if a[0] != b[0]:
        return a[0] < b[0]
    n = max(len(a[1]), len(b[1]))
    return a[1].ljust(n, "0") <= b[1].ljust(n, "0")


def _log10(a: tuple[int, str]) -> float:
    return a[0] + math.log10(float(a[1][0] + "." + (a[1][1:17] or "0")))


def _check(r) -> str:
    if r.failure is not None:
        f = r.failure
        assert f.status in (Verdict.FAIL, Verdict.UNDECIDED)
        assert f.step and f.inequality and f.message()
        assert f.step not in r.values  # the chain stops at the failing step
        outcome = "failed" if f.status is Verdict.FAIL else "undecided"
    else:
        assert set(r.values) == set(r.order), "an ok chain has every constant"
        outcome = "ok"
    obj = _constants_json(r)
    json.dumps(obj, allow_nan=False)  # no non-finite float anywhere
    for name, v in r.values.items():
        value = _finite_positive_decimal(v.value)
        lo, hi = (_finite_positive_decimal(s) for s in (v.lower, v.upper))
        assert _le(lo, value) and _le(value, hi), (name, v.lower, v.value, v.upper)
        lg = obj[name]["log10"]
        if isinstance(lg, str):
            _, e, _ = _decimal(lg)
            assert e >= 300, (name, lg)  # a string only where the float would overflow
            assert abs(value[0]) >= 10**300
        else:
            assert isinstance(lg, float) and math.isfinite(lg), (name, lg)
            # a float log10 agrees with the decimal string it describes
            assert abs(_log10(value) - lg) <= 1e-9 * max(1.0, abs(lg)), (name, v.value, lg)
    return outcome


def _run(n: int, seed: int):
    rng = np.random.default_rng(seed)
    tally = collections.Counter()
    for i in range(n):
        approach, variant, c, bounds, B_nu = _case(rng, i)
        try:
            r = constants(approach, c, bounds, B_nu, variant)
        except InputError as exc:  # only a named refusal of the input is allowed
            tally[f"input error: {str(exc)[:40]}"] += 1
            continue
        tally[_check(r)] += 1
    assert sum(tally.values()) == n
    return tally


def test_constants_fuzz_quick():
    tally = _run(1000, seed=1)
    assert tally["ok"] > 0


@pytest.mark.slow
def test_constants_fuzz_ten_thousand(capsys):
    tally = _run(10_000, seed=2)
    with capsys.disabled():
        print(f"\nconstants fuzz, 10000 cases: {dict(tally)}")
    assert tally["ok"] > 0
