"""``workbench fit OUT --quick --json``: the checkpoint loads, its identity is stable, and the
dense error it prints is what a recomputation on the loaded network gives (issue 20)."""

from __future__ import annotations

import json
import shutil

import pytest

from workbench import plants
from workbench.cli import main
from workbench.operator.io import load_model, network_identity, save_model
from workbench.operator.single_plant import TERMS, dense_sup_errors

BETA = "3+2*x*cos(nu)"
B_NU = 0.1
QUICK_DENSE_N = 129  # fit --quick: the dense check on 129 × 129


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    out = tmp_path_factory.mktemp("fit") / "net"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["fit", str(out), "--beta", BETA, "--B-nu", str(B_NU), "--quick", "--json"])
    assert rc == 0
    return out, json.loads(buf.getvalue())


def test_fit_json_names_the_plant_and_the_checkpoint(fitted):
    out, res = fitted
    assert res["out"] == str(out) and res["B_nu"] == B_NU
    assert res["plant"] == plants.expression(BETA).describe()
    assert set(res["dense"]) >= {*TERMS, "four_term", "two_term"}
    assert 0 < res["dense"]["four_term"] < 1e-2  # the single-plant recipe fits this smooth plant well


def test_fit_checkpoint_loads_with_a_stable_identity(fitted, tmp_path):
    out, _ = fitted
    model = load_model(out)
    ident = network_identity(out)
    assert ident == network_identity(out) == network_identity(model)
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    assert network_identity(copy) == ident  # the identity is the network, not the path
    assert network_identity(load_model(copy)) == ident
    resaved = save_model(load_model(out), tmp_path / "resaved")
    assert network_identity(resaved) == ident


def test_fit_printed_dense_error_matches_a_recomputation(fitted):
    out, res = fitted
    again = dense_sup_errors(load_model(out), plants.expression(BETA), B_NU, QUICK_DENSE_N)
    for k in (*TERMS, "four_term", "two_term"):
        assert again[k] == pytest.approx(res["dense"][k], rel=1e-9, abs=1e-15), k
