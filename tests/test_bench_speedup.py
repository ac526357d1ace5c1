"""``workbench bench speedup``: the JSON shape and the consistency of its error columns (no timing asserts)."""

import json

import numpy as np
import pytest

from workbench.bench import BENCHES, speedup
from workbench.cli import main

ROW_KEYS = {"dx", "paper_analytical_s", "paper_operator_s", "notebook_s", "fft_s", "operator_s", "table_s",
            "notebook_err", "fft_err", "operator_err", "table_err"}


@pytest.fixture(scope="module")
def quick():
    return speedup.compute(quick=True, loop_T=0.004)


def test_registered():
    assert BENCHES["speedup"] == "workbench.bench.speedup"


def test_json_shape(quick):
    json.dumps(quick, allow_nan=False)  # one plain JSON object
    rows = quick["rows"]
    assert [r["dx"] for r in rows] == [0.01, 0.001, 0.0005]
    for r in rows:
        assert ROW_KEYS <= set(r)
        assert (r["paper_analytical_s"], r["paper_operator_s"]) == speedup.PAPER_TABLE[r["dx"]][:2]
        for m in ("notebook", "fft", "operator", "table"):
            assert r[f"{m}_s"] > 0 and np.isfinite(r[f"{m}_err"]) and r[f"{m}_err"] >= 0
    assert set(quick["closed_loop"]["runs"]) == {"gs-exact", "gs-table", "gs-operator"}
    assert quick["closed_loop"]["runs"]["gs-exact"]["paper_kernel_s"] == 177.0
    assert quick["machine"]["loadavg_start"]
    assert "Who wins" in speedup.render(quick)


def test_error_columns_are_consistent(quick):
    r = {row["dx"]: row for row in quick["rows"]}
    # the FFT solver is second order: error ∝ dx²; the notebook recursion first order: ∝ dx
    assert r[0.001]["fft_err"] / r[0.0005]["fft_err"] == pytest.approx(4.0, rel=0.05)
    assert r[0.01]["fft_err"] / r[0.001]["fft_err"] == pytest.approx(100.0, rel=0.1)
    assert r[0.001]["notebook_err"] / r[0.0005]["notebook_err"] == pytest.approx(2.0, rel=0.1)
    # the table interpolates FFT rows: not much better than the FFT at the same dx
    for row in quick["rows"]:
        assert row["table_err"] >= 0.5 * row["fft_err"]
    eq = quick["equal_accuracy"]
    assert eq["fft"]["err"] <= speedup.TARGET and eq["table"]["err"] <= speedup.TARGET
    assert eq["table"]["n"] >= eq["fft"]["n"] - 1
    # the network's error does not depend on dx (its training error), so it never reaches 1e-3 here
    assert eq["operator"]["s"] is None


def test_cli_json(monkeypatch, capsys):
    monkeypatch.setattr(speedup, "compute", lambda quick, loop_T=None: {"rows": [], "quick": quick})
    assert main(["bench", "speedup", "--quick", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"rows": [], "quick": True}
    assert main(["bench", "kernels", "--json"]) == 3  # a table-only benchmark refuses --json
