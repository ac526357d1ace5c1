"""The exact Lyapunov identity dV/dt = -A p² + B p + C along gs-exact closed-loop runs
(``proofs_numeric.sharp_identity``): it holds to discretisation error, the error shrinks with
the grid, and the check fails when the identity is deliberately falsified."""

import numpy as np
import pytest

from proofs_numeric.sharp_identity import identity_agreement


@pytest.fixture(scope="module")
def default_run():
    return identity_agreement()


def test_identity_holds_and_converges(default_run):
    r = default_run
    coarse, fine = r["grids"]
    assert fine["n"] == 2 * coarse["n"]
    assert r["rel_disagreement"] < 1e-2
    assert r["rel_disagreement"] < r["rel_disagreement_coarse"]
    assert r["ratio"] > 3.0  # second order: the error falls by about 4 when h halves
    # the run is a real closed-loop one: w(1, t) = 0 (compatible data), V decays, ν = w(0) moves
    for g in r["grids"]:
        assert g["w_end_max"] < 1e-10
        assert g["V"][-1] < 1e-3 * g["V"][0]
        assert g["nu"][0] == pytest.approx(0.08)
        assert np.all(np.isfinite(g["rhs"]))


@pytest.mark.parametrize("kw, floor", [
    ({"q": 0.5}, 0.1),  # B carries 2qν: the wrong sign is off by more than 100 %
    ({}, 0.03),         # default weights: B p is a small part of dV/dt, still ~6 % off
])
def test_wrong_sign_of_Bp_is_detected(kw, floor):
    right = identity_agreement(**kw)
    wrong = identity_agreement(b_sign=-1, **kw)
    assert right["rel_disagreement"] < 1e-2
    assert wrong["rel_disagreement"] > floor
    assert wrong["rel_disagreement"] > 100 * right["rel_disagreement"]
    assert wrong["ratio"] < 1.5  # a wrong identity does not converge away
