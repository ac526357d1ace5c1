"""Shared fixtures: float64 everywhere, a seeded generator, the Agg backend for figures."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(autouse=True)
def _arb_context_restored():
    """Every test starts at the Arb context it found and leaves it so: a test that sets
    ``flint.ctx.prec`` (or ``cap``) for its references must not change the precision of the
    enclosures a later test computes (the order of the suite then changed a verdict margin)."""
    import flint

    prec, cap = flint.ctx.prec, flint.ctx.cap
    yield
    flint.ctx.prec, flint.ctx.cap = prec, cap
