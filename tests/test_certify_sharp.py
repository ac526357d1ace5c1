"""``certify --variant sharp``: Lemma S's ε-threshold per c as the certifier's ε*, and a PASS
row's certified region for the network (workbench/certify/sharp/chain.py, docs/sharp_roa.md).

Independent checks: the bracket ends are re-evaluated by ``certify_region`` itself; the
monotonicity in ε that the verdict rule rests on is sampled; the row rule is driven with
synthetic sums on both sides of the bracket; a real certificate validates against the schema,
replays bit for bit under ``--check``, and a forged sharp field is refused.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math
import pathlib

import pytest

from workbench import plants
from workbench.certify import certificate as C
from workbench.certify.check import check_certificate
from workbench.certify.sharp import region as sharp
from workbench.certify.sharp.chain import BRACKET_REL, threshold
from workbench.certify.sharp.scalars import kernel_cells
from workbench.errors import InputError
from workbench.schemas import problems
from workbench.verdict import Verdict

ROOT = pathlib.Path(__file__).resolve().parents[1]
MODEL = ROOT / "models" / "chebyshev_g3_fullkernel"
B_NU = 0.1
pytestmark = pytest.mark.xdist_group("certify_sharp")  # the γ = 3 kernel cells, built once (beside the sharp_roa group)


@pytest.fixture(scope="module")
def cells():
    return kernel_cells(plants.chebyshev(3.0), B_NU)


@pytest.fixture(scope="module")
def thresholds(cells):
    return {a: threshold(cells, a, 0.8) for a in ("full-kernel", "gain-only")}


@pytest.mark.parametrize("approach", ["full-kernel", "gain-only"])
def test_the_bracket_is_certified_below_and_not_above(cells, thresholds, approach):
    th = thresholds[approach]
    assert th.failure is None and 0 < th.eps_lo < th.eps_hi <= th.eps_lo * (1 + BRACKET_REL)
    assert sharp.certify_region(cells, approach, th.b, th.c, th.eps_lo).certified
    assert not sharp.certify_region(cells, approach, th.b, th.c, th.eps_hi).certified
    # b is the exact kernel's optimum at this c: the region at ε = 0 is the one Lemma S gives there
    assert th.Omega0_exact_kernel.log10 == sharp.certify_region(cells, approach, th.b, th.c, 0.0).Omega0.log10
    assert th.Omega0_exact_kernel.log10 > -4.0  # 10^-3.67 at the optimum c (bench sharp)


@pytest.mark.parametrize("approach", ["full-kernel", "gain-only"])
def test_the_region_is_non_increasing_in_eps(cells, thresholds, approach):
    """The verdict rule's premise (docs/sharp_roa.md, 'certify --variant sharp'): certified for
    every ε below ε_lo, for none above ε_hi, and Ω₀ non-increasing in ε."""
    th = thresholds[approach]
    grid = [0.0] + [th.eps_lo * f for f in (1e-6, 1e-3, 0.1, 0.5, 0.9, 0.999)] + \
        [th.eps_hi * f for f in (1.001, 1.5, 3.0, 10.0)]
    regions = [sharp.certify_region(cells, approach, th.b, th.c, e) for e in grid]
    flags = [r.certified for r in regions]
    assert flags == [True] * 7 + [False] * 4
    logs = [r.Omega0.log10 for r in regions[:7]]
    assert all(a >= b for a, b in zip(logs, logs[1:])), logs


def test_rows_follow_the_bracket(cells, thresholds):
    th = thresholds["gain-only"]
    lo, hi = th.eps_lo, th.eps_hi
    row = C._sharp_row(cells, "gain-only", 0.8, th, 1e-9, 1e-4)
    want = sharp.certify_region(cells, "gain-only", th.b, th.c, 1e-4)
    assert row.verdict is Verdict.PASS and row.Omega0_certified.log10 == want.Omega0.log10
    assert row.sharp["eps"] == 1e-4 and row.sharp["level"] == want.level.to_json()
    assert math.isclose(row.margin_decades, math.log10(lo) - math.log10(1e-4), rel_tol=1e-6)
    between = C._sharp_row(cells, "gain-only", 0.8, th, 1e-9, (lo + hi) / 2)
    assert between.verdict is Verdict.UNDECIDED and between.Omega0_certified.log10 == -math.inf
    above = C._sharp_row(cells, "gain-only", 0.8, th, hi * (1 + 1e-9), 2 * hi)  # the ball is rounded outwards
    assert above.verdict is Verdict.FAIL and above.Omega0.log10 == -math.inf
    refused = C._sharp_row(cells, "full-kernel", 0.8, thresholds["full-kernel"], 1e-9, math.inf, "ReLU")
    assert refused.verdict is Verdict.UNDECIDED and refused.reason == "ReLU" and refused.margin_decades is None
    none = dataclasses.replace(th, eps_lo=0.0, eps_hi=0.0, failure="no region at ε = 0")
    failed = C._sharp_row(cells, "gain-only", 0.8, none, 1e-9, 1e-4)
    assert failed.verdict is Verdict.FAIL and failed.reason == "no ε* at this c: no region at ε = 0"
    tiny = dataclasses.replace(th, eps_lo=0.0, eps_hi=1e-12, failure="exact kernel only")
    assert C._sharp_row(cells, "gain-only", 0.8, tiny, 1e-9, 1e-4).verdict is Verdict.FAIL
    assert C._sharp_row(cells, "gain-only", 0.8, tiny, 1e-13, 1e-4).verdict is Verdict.UNDECIDED  # could be below


def test_c_beyond_double_range_is_refused(cells):
    with pytest.raises(InputError, match="c ≤ 100"):
        C._check_cs("gain-only", [300.0], "sharp")
    with pytest.raises(InputError, match="≤ 100"):
        threshold(cells, "gain-only", 300.0)
    th = threshold(cells, "gain-only", 100.0)  # the top of the range still evaluates
    assert th.failure is None and 0 < th.eps_lo < 1e-30


def test_sharp_keeps_gain_only_below_c_1_and_refuses_a_box():
    approaches, _, cs_by = C._check_inputs(("full-kernel", "gain-only"), "sharp", 0.1, [0.5, 2.0])
    assert cs_by["gain-only"] == [0.5, 2.0]
    _, _, cs_printed = C._check_inputs(("gain-only",), "printed", 0.1, [0.5, 2.0])
    assert cs_printed["gain-only"] == [2.0]  # Lemma 9 needs c ≥ 1; Lemma S does not
    from workbench.certify.family import certify_family
    from workbench.operator.family import FamilyRange

    with pytest.raises(InputError, match="variant sharp certifies one plant"):
        certify_family(str(MODEL), FamilyRange("chebyshev", "gamma", 3.0, 3.5), 0.1, variant="sharp")


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """A gain-only sharp certificate of the shipped γ = 3 network, written by the CLI as a user runs
    it (``--quick``: decided in seconds), and what it printed on stderr."""
    from workbench.cli import main

    out = tmp_path_factory.mktemp("sharp") / "cert"
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = main(["certify", str(MODEL), "--plant", "chebyshev", "--gamma", "3", "--approach", "gain-only",
                   "--c", "0.5,0.8", "--variant", "sharp", "--quick", "--out", str(out)])
    path = out.with_name("cert.json")
    return rc, json.loads(path.read_text()), path, err.getvalue()


def test_the_cli_writes_a_passing_sharp_certificate_and_names_lemma_s(written):
    rc, obj, path, err = written
    assert rc == 0 and path.with_suffix(".md").exists()
    assert "certified region Ω(u₀) ≤" in err and "(Lemma S)" in err
    assert "Lemma S (docs/sharp_roa.md) at the best c" in path.with_suffix(".md").read_text()


def test_a_sharp_certificate_passes_with_the_networks_region(cells, written):
    rc, obj, _, _ = written
    assert problems(obj, "certificate") == [] and obj["format_version"] == 6 and obj["kind"] == "single" and obj["variant"] == "sharp"
    assert obj["command_inputs"]["sharp"] == {"eta": C.SHARP_ETA, "t_cells": C.SHARP_T_CELLS}
    assert [p["c"] for p in obj["per_c"]] == [0.5, 0.8]  # c < 1 kept for gain-only
    up = obj["sums"]["gain-only"]["upper"]
    best = obj["best"]["gain-only"]
    assert rc == 0 and obj["verdict"] == "PASS" and best["verdict"] == "PASS"
    # the region is Lemma S at the network's certified error, and at most the exact kernel's
    again = sharp.certify_region(cells, "gain-only", best["sharp"]["b"], best["c"], up)
    assert best["Omega0_certified"] == again.Omega0.to_json() and best["sharp"]["eps"] == up
    assert again.Omega0.log10 <= best["sharp"]["Omega0_exact_kernel"]["log10"]
    # best: the largest region among the PASS rows
    assert best["Omega0_certified"]["log10"] == max(p["Omega0_certified"]["log10"] for p in obj["per_c"])


def test_a_sharp_certificate_replays_and_a_forged_region_is_refused(written, tmp_path):
    _, obj, path, _ = written
    ok = check_certificate(path)
    assert ok.reproduces, ok.problems
    forged = json.loads(path.read_text())
    forged["per_c"][0]["sharp"]["b"] *= 1.5  # only the replay can tell
    bad = tmp_path / "forged.json"
    bad.write_text(json.dumps(forged))
    found = check_certificate(bad)
    assert not found.reproduces and found.verdict == "PASS"
    assert [p for p in found.problems if ".per_c[0].sharp.b" in p], found.problems
    # a best row that is not the largest certified region: refused before any replay
    forged = json.loads(path.read_text())
    other = next(i for i, p in enumerate(forged["per_c"]) if p["c"] != forged["best"]["gain-only"]["c"])
    forged["best"]["gain-only"] = forged["per_c"][other]
    bad.write_text(json.dumps(forged))
    found = check_certificate(bad)
    assert found.verdict == "not re-run" and any("largest certified Ω₀" in p for p in found.problems), found.problems
    # a FAIL-looking row that still carries a region: refused before any replay
    forged = json.loads(path.read_text())
    forged["per_c"][0]["verdict"] = "UNDECIDED"
    bad.write_text(json.dumps(forged))
    found = check_certificate(bad)
    assert found.verdict == "not re-run" and any("exactly when it is a PASS" in p for p in found.problems)


def test_best_sharp_row_is_the_largest_region_not_the_largest_margin():
    from workbench.constants.result import Quantity

    def row(c, margin, log10):
        q = Quantity.from_log10(log10)
        return C.PerC("gain-only", c, q, None, q, q, Verdict.PASS, margin)

    rows = [row(0.5, 2.0, -4.0), row(0.8, 1.0, -3.5), row(2.0, 3.0, -5.0)]
    assert C.best_rows(rows, ("gain-only",), {}, by_region=True)["gain-only"].c == 0.8
    assert C.best_rows(rows, ("gain-only",), {})["gain-only"].c == 2.0  # the other variants: the margin


def test_the_shipped_sharp_certificate_holds_in_the_networks_closed_loop(cells):
    """Break it: the gs-operator loop of the shipped network, started on the level that its sharp
    certificate's best full-kernel row certifies (compatible states, the worst direction of |Q|/V
    first), stays inside, keeps |u(0)| ≤ B_ν and decays (V with the exact kernel: the lemma's V up
    to O(ε) = 1e-3 relative)."""
    from workbench.certify.check import read_certificate
    from workbench.studies.sharp_checks import boundary_runs

    cert = read_certificate(MODEL / "certificate_sharp.json")
    best = cert["best"]["full-kernel"]
    assert best["verdict"] == "PASS" and cert["variant"] == "sharp"
    region = sharp.certify_region(cells, "full-kernel", best["sharp"]["b"], best["c"], best["sharp"]["eps"])
    assert region.Omega0.to_json() == best["Omega0_certified"]  # the file's region, re-derived
    out = boundary_runs(plants.chebyshev(3.0), region, count=2, n=100, T=3.0, model=MODEL)
    assert out["runs"] == 2
    assert out["V_over_r"] <= 1.01 and out["u0_over_B"] <= 1.0 and out["decay_ratio_after"] <= 1.01, out
    assert out["final"] < 0.5, out
