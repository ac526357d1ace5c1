"""The loop knows its range (issue 41, item 4): a gs-operator run records the largest |ν| it
scheduled the network at, warns when that leaves the certified B_ν or the training range, and
``strict_range`` stops it at the first step outside."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench import plants
from workbench import roa
from workbench.simulate import controllers as ctl
from workbench.simulate import initial, schemes
from workbench.simulate.run import simulate

G3 = "models/chebyshev_g3_fullkernel"  # certified PASS on |ν| ≤ 0.1 (certificate_printed.json)


def _run(amplitude, strict=None, T=3.0):
    x = schemes.grid("accurate", 100)
    u0 = amplitude * initial.shape_values("sin:1", x)
    return simulate(plants.chebyshev(3.0), ctl.make("gs-operator", model=G3), u0, scheme="accurate", T=T,
                    record_every=1, strict_range=strict)


def test_nu_max_is_the_largest_scheduling_value_and_strict_range_stops_at_the_first_step_outside():
    free = _run(0.2)
    nu = np.abs(free.u_boundary[0])
    # every ν the controller used: the recorded u(0, t) up to the accurate scheme's own evaluation of it
    assert free.nu_max_visited[0] == pytest.approx(float(np.max(nu)), rel=1e-6)
    assert 0.1 < free.nu_max_visited[0] and free.outcome(0) == "converged"
    first = int(np.argmax(nu > 0.1))  # the first recorded time with |u(0, t)| > 0.1
    strict = _run(0.2, strict=0.1)
    assert strict.outcome(0) == "left_range" and not strict.converged[0]
    assert strict.left_range_at[0] in (pytest.approx(free.t[first]), pytest.approx(free.t[first + 1]))
    k = strict.steps_done[0]
    assert np.array_equal(strict.u_boundary[0, :k], free.u_boundary[0, :k])  # the same run until then
    inside = _run(0.05, strict=0.1)
    assert inside.outcome(0) == "converged" and inside.nu_max_visited[0] <= 0.1
    with pytest.raises(Exception, match="gs-operator"):
        simulate(plants.chebyshev(3.0), "linear", np.zeros(101), scheme="accurate", T=0.1, strict_range=0.1)


def test_simulate_cli_warns_with_numbers_and_records_the_flags(capsys):
    from workbench.cli import main

    args = ["simulate", "--plant", "chebyshev", "--gamma", "3", "--controller", "gs-operator", "--model", G3,
            "--T", "2", "--json"]
    main(args + ["--ic", "sin:1:0.2"])
    cap = capsys.readouterr()
    got = json.loads(cap.out)
    assert got["left_certified_range"] is True and got["certified_B_nu"] == 0.1 and got["nu_max_visited"] > 0.1
    assert "× the certified B_ν = 0.1 (certificate_printed.json)" in cap.err and cap.err.count("warning:") == 1
    main(args + ["--ic", "sin:1:0.05"])
    cap = capsys.readouterr()
    got = json.loads(cap.out)
    assert got["left_certified_range"] is False and "warning" not in cap.err
    main(args + ["--ic", "sin:1:0.2", "--strict-range"])
    cap = capsys.readouterr()
    got = json.loads(cap.out)
    assert got["outcome"] == "left_range" and got["left_range_at"] is not None and "--strict-range" in cap.err


def test_roa_with_strict_range_finds_where_the_certified_loop_holds(tmp_path):
    """The boundary with strict_range is where the loop stays in |ν| ≤ B_ν, below the free boundary,
    whose run is flagged as leaving the certified range (the record carries it, version 4)."""
    from workbench.roa.storage import migrate_record

    kw = dict(settings=roa.SimSettings("accurate", 40, model=G3), criterion=roa.Criterion(4.0, 1e-2), rtol=5e-2)
    (free,) = roa.sweep_points(["chebyshev:3"], ["sin:1"], ["gs-operator"], **kw)
    kw["settings"] = roa.SimSettings("accurate", 40, model=G3, strict_range=0.1)
    (strict,) = roa.sweep_points(["chebyshev:3"], ["sin:1"], ["gs-operator"], **kw)
    a, b = roa.find_boundary(free), roa.find_boundary(strict)
    assert a.status == b.status == "ok"
    assert a.certified_B_nu == 0.1 and a.left_certified_range is True
    assert b.boundary < a.boundary and b.nu_max_visited <= 0.1 and b.left_certified_range is False
    rec = a.to_json()
    assert rec["version"] == 4 and rec["left_certified_range"] is True
    assert roa.PointResult.from_json(rec) == a
    v3 = {k: v for k, v in rec.items() if k not in ("nu_max_visited", "certified_B_nu", "left_certified_range")}
    v3["version"] = 3
    assert migrate_record(v3)["nu_max_visited"] is None
    assert "†" in roa.format_table(roa.summary_rows(roa.RoaResult((a, b), None, 0, 2)))
