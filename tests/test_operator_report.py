"""The operator report runs end to end in quick mode and writes its files."""

from workbench.report import REPORTS
from workbench.report import operator as report


def test_operator_report_quick(tmp_path, monkeypatch):
    monkeypatch.delenv("WORKBENCH_OPERATOR_MODEL", raising=False)
    assert REPORTS["operator"] == "workbench.report.operator"
    files = report.write(tmp_path, quick=True)
    md = (tmp_path / "operator.md").read_text()
    assert "notebook" in md and "sobolev-normalised" in md and "| k_xnu |" in md
    assert (tmp_path / "operator_kernels.png").stat().st_size > 1000
    assert (tmp_path / "operator_sobolev.png").stat().st_size > 1000
    assert len(files) == 3
