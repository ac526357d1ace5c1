"""``workbench bench certify``: its table says MISSED when a row's goal was not reached, and it
reads the shipped (format-2) certificates in the current format."""

from __future__ import annotations

from workbench.bench import certify as bench


def test_a_row_whose_goal_was_missed_is_missed_in_time_too(monkeypatch):
    rows = [{"task": "in time, goal missed", "seconds": 1.0, "target_s": 600.0, "detail": {"met": False}},
            {"task": "in time, goal met", "seconds": 1.0, "target_s": 600.0, "detail": {"met": True}},
            {"task": "too slow", "seconds": 700.0, "target_s": 600.0, "detail": {}},
            {"task": "no goal", "seconds": 1.0, "target_s": 600.0, "detail": {}}]
    monkeypatch.setattr(bench, "run_json", lambda quick: {"rows": rows, "quick": quick})
    verdicts = [line.split(" | ")[2] for line in bench.run(True).splitlines()[2:]]
    assert verdicts == ["≤ 600 s MISSED", "≤ 600 s met", "≤ 600 s MISSED", "≤ 600 s met"]


def test_the_shipped_pass_certificate_is_read_in_the_current_format():
    path, cert = bench._pass_certificate()
    assert path is not None and cert["format_version"] == 6 and cert["verdict"] == "PASS"
    assert set(cert["beta_bounds"]) == {"B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu"}
