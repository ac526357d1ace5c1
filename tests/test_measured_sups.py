"""constants.sups.measured_sups: every measured sup is at least the true sup (issue 19).

The independent reference is the certifier's rigorous kernel enclosure
(:mod:`workbench.certify.enclose.kernel`, a power-series solver with proved error bounds, nothing
shared with the Romberg solver of ``measured_sups``): at a dense grid of points its enclosures'
lower ends |·| give a *rigorous lower bound* of each sup, which an upper estimate must not
undercut.  Before the fix sup|k_xν| of the Chebyshev plant γ = 3, B_ν = 0.1 was 151.41297, below
that lower bound (151.41362...): k_x and k_xν had no margin between grid points.
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench import plants
from workbench.certify.arith.floats import mig
from workbench.certify.enclose.kernel_provider import kernel_provider
from workbench.constants.sups import measured_sups

ORDERS = {"k": (0, 0), "k_nu": (0, 1), "k_x": (1, 0), "k_xnu": (1, 1)}


def _rigorous_lower(plant, B_nu, n_x=4097, n_nu=9):
    kern = kernel_provider(plant, B_nu)
    xs = np.linspace(0.0, 1.0, n_x)
    nus = np.linspace(-B_nu, B_nu, n_nu)
    enc = kern.points(xs, nus, sorted(ORDERS.values()))
    return {q: float(np.max(mig(enc[o]))) for q, o in ORDERS.items()}


@pytest.mark.parametrize("plant, B_nu", [(plants.chebyshev(gamma=3.0), 0.1), (plants.exponential(), 0.1),
                                         (plants.chebyshev(gamma=3.0), 0.3)], ids=["chebyshev-g3-0.1", "exponential-0.1",
                                                                                  "chebyshev-g3-0.3"])
def test_measured_sups_are_not_below_rigorous_lower_bounds(plant, B_nu):
    got = measured_sups(plant, B_nu)
    lower = _rigorous_lower(plant, B_nu)
    for q in ORDERS:
        assert got[q] >= lower[q], (q, got[q], lower[q])
        assert got[q] <= 1.10 * lower[q], (q, got[q], lower[q])  # an estimate, not a vacuous one


def test_the_reported_k_xnu_case():
    lower = _rigorous_lower(plants.chebyshev(gamma=3.0), 0.1)
    assert lower["k_xnu"] > 151.4136  # the true sup (an independent spectral solver: 151.41362)
    assert measured_sups(plants.chebyshev(gamma=3.0), 0.1)["k_xnu"] >= lower["k_xnu"]
