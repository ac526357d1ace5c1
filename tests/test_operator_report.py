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
    assert len(files) >= 3 and (tmp_path / "speedup.md").exists() and (tmp_path / "speedup.json").exists()
    assert "Table I" in (tmp_path / "speedup.md").read_text()


def test_report_index_headline_and_no_holes(tmp_path):
    """reports/README.md: rows from the summaries that exist, the others named once (no placeholder rows)."""
    import json

    from workbench.commands.report import write_index

    (tmp_path / "operator.md").write_text("# x\n")
    (tmp_path / "operator_kernels.png").write_bytes(b"png")
    (tmp_path / "operator_summary.json").write_text(json.dumps({
        "committed": {"notebook": {"path": "models/paper_notebook", "test_mse_k": 2.1e-3, "fresh_mse_true_k": 40.0}},
        "paper_test_mse": 2.04e-3, "target_gap_mse": 39.2}))
    (tmp_path / "roa_summary.json").write_text(json.dumps({"headline": [["γ = 3 boundary", "0.37", "vs Ω₀"]]}))
    text = write_index(tmp_path).read_text()
    assert "2.100e-03" in text and "39.2" in text
    assert "| roa | γ = 3 boundary | 0.37 | vs Ω₀ |" in text
    # no holes (issue 43): no placeholder rows; the reports not written here are named once
    assert "PLACEHOLDER" not in text and "not written yet" not in text
    assert "Not written in this folder: constants, operator (speedup), certificate, proofs, sharp" in text
    assert "[operator](operator.md)" in text and "[operator_kernels.png](operator_kernels.png)" in text
    assert "## What the workbench found" in text  # the operator summary makes a finding
    (tmp_path / "operator_summary.json").unlink()
    text = write_index(tmp_path).read_text()
    assert "## What the workbench found" not in text  # a section with nothing to say is left out
    assert "| roa | γ = 3 boundary | 0.37 | vs Ω₀ |" in text
