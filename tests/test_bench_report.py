"""``workbench bench report``: the quick look's timing harness (issue 43)."""

from __future__ import annotations

from workbench.bench import BENCHES
from workbench.bench.report import TARGET_S, run, sections


def test_the_section_times_are_read_from_the_report_lines():
    err = ("[report] kernels ...\nkernel data: 100%|███| 4/4\n[report] kernels: 5 files in 4.3 s\n"
           "[report] constants ...\n[report] constants: 4 files in 29.2 s\nsomething else: 3 files in 2 s\n")
    assert sections(err) == {"kernels": 4.3, "constants": 29.2}
    assert sections("") == {}


def test_the_bench_is_registered_with_the_issue_target():
    assert BENCHES["report"] == "workbench.bench.report" and TARGET_S == 240.0


def test_the_quick_harness_runs_one_report_in_a_fresh_interpreter():
    table = run(True)
    lines = table.splitlines()
    assert any(line.strip().startswith("kernels") for line in lines)  # its seconds, from the child's stderr
    assert "workbench report kernels --quick" in table and "load average" in table
