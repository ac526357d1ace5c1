"""ROA sweeps: bisection, executors (serial = processes = Dask), resume, failures as data, CLI."""

import json
import math

import numpy as np
import pytest

from workbench import plants, roa
from workbench.cli import main
from workbench.errors import InputError
from workbench.simulate import grid, initial_condition, simulate

FAST = roa.SimSettings(scheme="accurate", n=50)
CRIT = roa.Criterion(horizon=5.0, fraction=1e-2)


def _points(controllers=("linear", "gs-exact"), shapes=("const",), gammas=(3.0,)):
    return roa.sweep_points([f"chebyshev:{g!r}:5.0" for g in gammas], list(shapes), list(controllers),
                            settings=FAST, criterion=CRIT, rtol=2e-2)


def test_bisection_brackets_the_boundary_by_direct_simulation():
    (pt,) = _points(controllers=("gs-exact",))
    r = roa.find_boundary(pt)
    assert r.status == "ok" and r.bracket == "bracketed"
    assert r.unstable_at / r.boundary <= 1 + pt.rtol
    plant = plants.chebyshev(3.0)
    x = grid("accurate", 50)
    for a, want in ((r.boundary, True), (r.unstable_at, False)):
        s = simulate(plant, "gs-exact", initial_condition(f"const:{a!r}", x), scheme="accurate", n=50,
                     T=CRIT.horizon, converge_fraction=CRIT.fraction)
        assert bool(s.converged[0]) is want
    assert math.isclose(r.Omega0_boundary, 2 * r.boundary**2, rel_tol=1e-12)  # Ω(const A) = A² + A²


def test_brackets_at_the_ends():
    open_pt = roa.RoaPoint("chebyshev:3.0:5.0", "const", "open", settings=FAST, criterion=CRIT)
    r = roa.find_boundary(open_pt)
    assert r.bracket == "unstable_at_min" and r.boundary is None and len(r.evaluations) == 1
    # β independent of ν: the linear feedback is exact and the closed loop is w_t = w_x, w(1) = 0,
    # which reaches zero at t = 1 from any amplitude
    lin_pt = roa.RoaPoint("exponential:2.0,0.0,-1.0,0.0", "sin:1", "linear", settings=FAST, criterion=CRIT)
    r = roa.find_boundary(lin_pt)
    assert r.bracket == "stable_at_max" and r.boundary == lin_pt.amp_max


def test_serial_equals_process_pool_equals_dask(tmp_path):
    from distributed import LocalCluster

    pts = _points(shapes=("const", "sin:1"))
    serial = roa.roa_sweep(pts, workers=1, progress=False)
    pool = roa.roa_sweep(pts, workers=2, progress=False)
    with LocalCluster(n_workers=2, processes=False, threads_per_worker=1, dashboard_address=None) as cluster:
        dask = roa.roa_sweep(pts, scheduler=cluster.scheduler_address, progress=False,
                             results_path=tmp_path / "dask.jsonl")
    for a, b, c in zip(serial.results, pool.results, dask.results):
        assert a.status == b.status == c.status == "ok"
        assert a.boundary == b.boundary == c.boundary
        assert [e.amplitude for e in a.evaluations] == [e.amplitude for e in c.evaluations]
    assert len((tmp_path / "dask.jsonl").read_text().splitlines()) == len(pts)


def test_resume_reuses_finished_points_and_survives_a_truncated_line(tmp_path):
    path = tmp_path / "r.jsonl"
    first = roa.roa_sweep(_points(controllers=("linear",)), results_path=path, workers=1, progress=False)
    assert first.computed == 1
    both = roa.roa_sweep(_points(), results_path=path, workers=1, progress=False)
    assert both.reused == 1 and both.computed == 1
    assert both.results[0] == first.results[0] or both.results[0].boundary == first.results[0].boundary
    assert len(path.read_text().splitlines()) == 2
    # an interrupted write leaves half a line: cut off on resume, that point is recomputed;
    # again and again, the file stays parseable and the complete record is reused
    for _ in range(2):
        text = path.read_text().splitlines()
        path.write_text(text[0] + "\n" + text[1][: len(text[1]) // 2])
        again = roa.roa_sweep(_points(), results_path=path, workers=1, progress=False)
        assert again.reused == 1 and again.computed == 1
        lines = path.read_text().splitlines()
        assert len(lines) == 2 and all(json.loads(line)["status"] == "ok" for line in lines)
        assert path.read_text().endswith("\n")
    assert roa.roa_sweep(_points(), results_path=path, workers=1, progress=False).computed == 0
    # a whole last record that only lacks its newline is kept (the newline is added)
    path.write_text(path.read_text().rstrip("\n"))
    kept = roa.roa_sweep(_points(), results_path=path, workers=1, progress=False)
    assert kept.reused == 2 and kept.computed == 0 and len(path.read_text().splitlines()) == 2
    # a file whose last line is not even the start of a record is not a results file: refused, untouched
    other = tmp_path / "notes.txt"
    other.write_text("my notes")
    with pytest.raises(ValueError, match="not a results record"):
        roa.roa_sweep(_points(), results_path=other, workers=1, progress=False)
    assert other.read_text() == "my notes"
    # a corrupt line in the middle is an error naming the file and line
    lines = path.read_text().splitlines()
    path.write_text(lines[0] + "\n{not json\n" + lines[-1] + "\n")
    with pytest.raises(ValueError, match="line 2"):
        roa.load_results(path)


def test_a_failed_point_is_recorded_and_retried(tmp_path):
    path = tmp_path / "r.jsonl"
    pts = _points(controllers=("linear",)) + [
        roa.RoaPoint("chebyshev:3.0:5.0", f"file:{tmp_path / 'missing.npy'}", "linear", settings=FAST, criterion=CRIT,
                     rtol=2e-2)]
    res = roa.roa_sweep(pts, results_path=path, workers=1, progress=False)
    assert [r.status for r in res.results] == ["ok", "failed"]
    assert "not found" in res.results[1].error
    recs = [json.loads(line) for line in path.read_text().splitlines()]
    assert sorted(r["status"] for r in recs) == ["failed", "ok"]
    np.save(tmp_path / "missing.npy", np.ones(51))  # the file appears: the failed point is retried
    res2 = roa.roa_sweep(pts, results_path=path, workers=1, progress=False)
    assert res2.reused == 1 and res2.computed == 1
    assert [r.status for r in res2.results] == ["ok", "ok"]
    # a constant file shape is the const shape
    assert res2.results[1].boundary == res2.results[0].boundary


def test_horizon_verdicts_agree_with_direct_runs():
    (pt,) = _points(controllers=("gs-exact",))
    hv = roa.horizon_verdicts(pt, 0.36, horizons=(1.0, 2.0, 4.0))
    plant = plants.chebyshev(3.0)
    x = grid("accurate", 50)
    for T, st in zip(hv.horizons, hv.stable):
        s = simulate(plant, "gs-exact", initial_condition("const:0.36", x), scheme="accurate", n=50, T=T)
        assert bool(s.converged[0]) is st
    assert hv.stable[-1] and hv.settle_time is not None and hv.settle_time < 4.0


def test_decay_constant():
    t = np.linspace(0, 5, 51)
    om = 3.0 * np.exp(-t)
    assert math.isclose(roa.decay_constant(t, om, 3.0, 1.0), 1.0)  # max of e^{-t/2}
    assert math.isclose(roa.decay_constant(t, om, 3.0, 4.0), math.exp(5.0))  # max of e^{t}
    assert roa.decay_constant(t, [None] + list(om[1:]), 3.0, 1.0) is None


def test_theory_omega0_is_tiny_and_decreases_with_gamma():
    th3 = roa.theory_omega0(plants.chebyshev(3.0), B_nu_values=(0.1,))
    th5 = roa.theory_omega0(plants.chebyshev(5.0), B_nu_values=(0.1,))
    if th3["status"] != "ok":
        pytest.skip(f"constants engine unavailable: {th3['error']}")
    for approach in ("full-kernel", "gain-only"):
        om3, om5 = th3[approach]["Omega0"], th5[approach]["Omega0"]  # {"value", "log10"}
        assert om3["log10"] < math.log10(0.1**2)  # Ω₀ ≤ B_ν²
        assert om5["log10"] < om3["log10"]
        assert float(om3["value"]) == pytest.approx(10 ** om3["log10"], rel=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="controller"):
        roa.RoaPoint("chebyshev:3.0:5.0", "const", "pid")
    with pytest.raises(ValueError, match="amp_min"):
        roa.RoaPoint("chebyshev:3.0:5.0", "const", "linear", amp_min=1.0, amp_max=0.5)
    with pytest.raises(ValueError, match="horizon"):
        roa.Criterion(horizon=0.0)
    with pytest.raises(ValueError, match="scheme"):
        roa.SimSettings(scheme="rk4")
    with pytest.raises(ValueError, match="non-empty"):
        roa.roa_sweep([], workers=1)
    r = roa.find_boundary(roa.RoaPoint("chebyshev:3.0:5.0", "tri:2", "linear", settings=FAST, criterion=CRIT))
    assert r.status == "failed" and "unknown shape" in r.error


def test_plant_spec_round_trip():
    for p in (plants.chebyshev(3.3, 4.0), plants.exponential(1.0, 0.5, -1.0, 1.0), plants.expression("x*nu + 1")):
        q = plants.from_spec(plants.to_spec(p))
        x = np.linspace(0, 1, 7)
        np.testing.assert_array_equal(p.beta(x, 0.3), q.beta(x, 0.3))


def test_cli_roa_quick(tmp_path, capsys):
    path = tmp_path / "cli.jsonl"
    argv = ["roa", "--gammas", "3", "--shapes", "const", "--controllers", "linear,gs-exact", "--n", "50",
            "--horizon", "5", "--rtol", "0.05", "--workers", "1", "--results", str(path), "--B-nu-list", "0.1", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["criterion"]["horizon"] == 5.0 and len(out["points"]) == 2
    assert all(p["status"] == "ok" and p["boundary"] > 0 for p in out["points"])
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["reused"] == 2
    assert main(["roa", "--controllers", "pid", "--results", str(path)]) == 3
    assert main(["roa", "--gammas", "x", "--results", str(path)]) == 3


def test_a_band_is_found_on_an_interleaving_stability_map():
    """Synthetic map modelled on γ = 3 GS at n = 400: stable below 0.3756, unstable in
    [0.3757, 0.37575), stable in [0.37575, 0.37585), unstable above."""
    from workbench.roa.bisect import bisect_and_scan

    def stable(a, phase="bisect"):
        return a < 0.37565 or 0.37575 <= a < 0.37585

    bracket, lo, hi, band, calls = bisect_and_scan(stable, 1e-3, 2.0, 2e-3, scan=41, width=0.002)
    assert bracket == "bracketed" and hi / lo <= 1 + 2e-3
    assert band.interleaved and band.first_failure < band.last_success
    assert 0.37565 <= band.first_failure < 0.37565 + 2 * band.resolution * 0.3757
    assert 0.37585 - 2 * band.resolution * 0.3758 < band.last_success < 0.37585
    assert band.tolerance == 2e-3 and sum(1 for c in calls if c[2] == "scan") == 41
    # a monotone map gives no band: [last success, first failure] within the bisection tolerance
    _, lo, hi, band, _ = bisect_and_scan(lambda a, phase="bisect": a < 0.5, 1e-3, 2.0, 1e-3, scan=11, width=0.01)
    assert not band.interleaved and band.last_success < 0.5 <= band.first_failure
    assert band.first_failure / band.last_success <= 1 + 1e-3


def test_scan_on_a_real_point_and_outcomes_recorded():
    (pt,) = roa.sweep_points(["chebyshev:3.0:5.0"], ["const"], ["linear"], settings=FAST, criterion=CRIT,
                             rtol=2e-2, scan=5, scan_width=0.02)
    r = roa.find_boundary(pt)
    assert r.status == "ok" and r.band is not None and r.band.resolution is not None
    assert sum(1 for e in r.evaluations if e.phase == "scan") == 5
    assert all(e.outcome in ("converged", "blew_up", "settled_elsewhere", "not_settled") for e in r.evaluations)
    back = roa.PointResult.from_json(json.loads(json.dumps(r.to_json())))
    assert back.band == r.band and back.point.key == r.point.key


def _checkpoint(path, activation="tanh"):
    import torch

    from workbench.operator import io
    from workbench.operator.model import ModelConfig, OperatorModel

    torch.manual_seed(0)
    model = OperatorModel(ModelConfig(branch=(101, 8, 4), trunk=(1, 6, 4), activation=activation),
                          metadata={"plant_family": "chebyshev", "seed": 0, "data": {"hash": "abc"}})
    return io.save_model(model, path)


def _edit_sidecar(d, edit):
    side = json.loads((d / "model.json").read_text())
    edit(side)
    (d / "model.json").write_text(json.dumps(side))


def test_model_points_are_keyed_by_the_network_identity(tmp_path):
    import shutil

    a = _checkpoint(tmp_path / "a")
    b = tmp_path / "b"
    shutil.copytree(a, b)

    def key(d):
        return roa.RoaPoint("chebyshev:3.0:5.0", "const", "gs-operator", settings=roa.SimSettings(model=str(d))).key

    assert key(a) == key(b)  # same network, other path: the same point
    _edit_sidecar(b, lambda s: s.update(seed=7, data={"hash": "other"}, training_ranges={"nu": [-2, 2]}))
    assert key(a) == key(b)  # training metadata is not the function
    for edit in (lambda s: s["architecture"].update(activation="relu"),
                 lambda s: s["architecture"].update(output_reversed=True),
                 lambda s: s["architecture"].update(nu_index=3)):
        shutil.rmtree(b)
        shutil.copytree(a, b)
        _edit_sidecar(b, edit)
        assert key(b) != key(a)
    (a / "weights.safetensors").write_bytes(b"retrained")  # the weights no longer match the sidecar
    with pytest.raises(ValueError, match="corrupt"):
        key(a)


def test_a_resumed_sweep_recomputes_when_the_sidecar_changes_the_network(tmp_path):
    """Editing architecture.activation (or output_reversed) in a copied model.json makes another
    network: a resumed roa must recompute, not reuse; editing training metadata reuses."""
    import shutil

    a = _checkpoint(tmp_path / "a")
    path = tmp_path / "r.jsonl"

    def sweep(model):
        pt = roa.RoaPoint("chebyshev:3.0:5.0", "const", "gs-operator", settings=roa.SimSettings(n=20, model=str(model)),
                          criterion=roa.Criterion(horizon=1.0), amp_min=0.01, amp_max=0.02, rtol=0.5)
        return roa.roa_sweep([pt], results_path=path, workers=1, progress=False)

    first = sweep(a)
    assert first.computed == 1
    b = tmp_path / "b"
    shutil.copytree(a, b)
    _edit_sidecar(b, lambda s: s.update(seed=99))
    assert sweep(b).reused == 1  # metadata only: the same network
    for field, value in (("activation", "relu"), ("output_reversed", True)):
        shutil.rmtree(b)
        shutil.copytree(a, b)
        _edit_sidecar(b, lambda s: s["architecture"].update({field: value}))
        again = sweep(b)
        assert again.computed == 1 and again.reused == 0, field


def test_cli_roa_rejects_a_bad_shape_before_running(tmp_path, capsys):
    res = tmp_path / "r.jsonl"
    assert main(["roa", "--shapes", "const,bogus", "--no-theory", "--results", str(res)]) == 3
    assert "--shapes" in capsys.readouterr().err and not res.exists()


def test_records_of_an_older_version_are_recomputed_not_reused(tmp_path):
    (pt,) = _points(controllers=("linear",))
    f = tmp_path / "r.jsonl"
    old = roa.find_boundary(pt).to_json()
    old["version"] = 1
    f.write_text(json.dumps(old) + "\n")
    res = roa.roa_sweep([pt], results_path=f, workers=1, progress=False)
    assert res.reused == 0 and res.computed == 1 and res.results[0].status == "ok"


def _as_version_2(rec: dict) -> dict:
    """A record as results version 2 wrote it: ``omega0_boundary``, ``version: 2`` (the only change in 3)."""
    old = {("omega0_boundary" if k == "Omega0_boundary" else k): v for k, v in rec.items()}
    old["version"] = 2
    assert "Omega0_boundary" not in old and list(old)[0] == "point"
    return old


def test_a_version_2_record_is_read_through_its_migration(tmp_path):
    from workbench.roa.storage import migrate_record

    (pt,) = _points(controllers=("linear",))
    new = roa.find_boundary(pt)
    assert new.status == "ok" and new.Omega0_boundary > 0
    old = _as_version_2(new.to_json())
    assert migrate_record(old) == new.to_json()
    f = tmp_path / "r.jsonl"
    f.write_text(json.dumps(old) + "\n")
    got = roa.load_results(f)[pt.key]
    assert got == new and got.Omega0_boundary == new.Omega0_boundary
    res = roa.roa_sweep([pt], results_path=f, workers=1, progress=False)  # a sweep resumes from the old file
    assert res.reused == 1 and res.computed == 0 and res.results[0].Omega0_boundary == new.Omega0_boundary
    # a version 2 record is never read by its keys alone: one with the new key is refused
    bad = dict(old, Omega0_boundary=1.0)
    with pytest.raises(InputError, match="version 2"):
        migrate_record(bad)
    with pytest.warns(DeprecationWarning, match="Omega0_boundary"):
        assert new.omega0_boundary == new.Omega0_boundary


@pytest.mark.parametrize("version", [5, 99, 0, "3", None, True])
def test_a_record_of_an_unknown_version_is_refused_with_a_clear_error(tmp_path, version):
    from workbench.roa.storage import RecordVersionError

    (pt,) = _points(controllers=("linear",))
    rec = roa.find_boundary(pt).to_json()
    rec["version"] = version
    for lines in ([rec], [roa.find_boundary(pt).to_json(), rec]):  # also as the last line (not a "truncated" one)
        f = tmp_path / "r.jsonl"
        f.write_text("".join(json.dumps(r) + "\n" for r in lines))
        with pytest.raises(RecordVersionError, match=rf"line {len(lines)}: results record version {version!r} is not one"):
            roa.load_results(f)
        with pytest.raises(RecordVersionError):
            roa.roa_sweep([pt], results_path=f, workers=1, progress=False)


def test_a_point_refuses_a_checkpoint_that_became_another_network(tmp_path):
    """The point is keyed by the network identity when it is made; the run (in this process,
    in a pool or on a Dask worker) loads the checkpoint again and must find that same network."""
    a = _checkpoint(tmp_path / "a")
    pt = roa.RoaPoint("chebyshev:3.0:5.0", "const", "gs-operator", settings=roa.SimSettings(n=20, model=str(a)),
                      criterion=roa.Criterion(horizon=1.0), amp_min=0.01, amp_max=0.02, rtol=0.5)
    _edit_sidecar(a, lambda s: s["architecture"].update(activation="relu"))
    r = roa.find_boundary(pt)
    assert r.status == "failed" and "another network now" in r.error
