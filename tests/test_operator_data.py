"""Training data: solver targets, the notebook recursion, seeding, caching."""

import numpy as np
import pytest

from workbench import plants
from workbench.operator import data as D


def _notebook_loop(beta, dx):
    """The paper notebook's solveKernelFunction, transcribed literally (without the flip)."""
    kappa = np.zeros(len(beta))
    for i in range(0, len(beta)):
        kappa[i] = sum(kappa[i:0:-1] * beta[0:i]) * dx - beta[i]
    return kappa


def test_notebook_kernel_matches_literal_transcription(rng):
    beta = rng.normal(0, 3, (3, 100))
    got = D.notebook_kernel(beta, 0.01)
    for r in range(3):
        np.testing.assert_allclose(got[r], _notebook_loop(beta[r], 0.01), rtol=1e-13, atol=1e-12)


def test_notebook_kernel_is_first_order():
    """κ_i − k(s_i) = O(h): halving h halves the error at fixed x (slope ≈ 1 in log-log)."""
    plant = plants.chebyshev(4.0)
    nus = np.array([0.5])
    errs = []
    for G in (100, 200, 400, 800):
        grid = np.arange(1, G + 1) / G
        beta = plant.samples(grid, nus)["beta"]
        kappa = D.notebook_kernel(beta, 1.0 / G)
        exact, _ = D.solver_targets(plant, nus, grid)
        pick = [G // 4 - 1, G // 2 - 1, G - 1]  # x = 0.25, 0.5, 1
        errs.append(np.max(np.abs(kappa[0, pick] - exact["k"][0, pick])))
    slopes = -np.diff(np.log2(errs))
    assert np.all((slopes > 0.8) & (slopes < 1.2)), (errs, slopes)


def test_solver_targets_match_closed_form_kernel():
    plant = plants.exponential(1.0, 0.5, -1.0, 1.0)
    nus = np.array([-1.5, 0.0, 0.8])
    # the paper grid lies on x_i = i/100 (values picked); the other needs the spline path
    for grid, tol in ((D.paper_grid(), 1e-9), (np.linspace(0.013, 0.97, 37), 1e-6)):
        got, err = D.solver_targets(plant, nus, grid)
        exact = plant.closed_form_kernel(grid[None, :], nus[:, None])
        for q, ref in zip(D.TARGETS, exact):
            scale = max(1.0, np.max(np.abs(ref)))
            assert np.max(np.abs(got[q] - ref)) < tol * scale, q
            assert err[q] < 10 * tol * scale


def test_generate_is_seeded_and_cached(tmp_path):
    cfg = D.DataConfig(n_gamma=3, n_nu=4, seed=7)
    a = D.generate(cfg, cache_dir=tmp_path, progress=False)
    files = list(tmp_path.glob("*.safetensors"))
    assert len(files) == 1
    b = D.generate(cfg, cache_dir=tmp_path, progress=False)  # from the cache
    assert a.hash == b.hash and np.array_equal(a.k, b.k)
    c = D.generate(cfg, cache_dir=None, progress=False)  # regenerated
    assert c.hash == a.hash
    d = D.generate(D.DataConfig(n_gamma=3, n_nu=4, seed=8), cache_dir=None, progress=False)
    assert d.hash != a.hash
    assert a.k.shape == (12, 100) and a.nu.shape == (12,)
    assert np.all((a.nu >= -5) & (a.nu <= 5)) and np.all((a.gamma >= 3) & (a.gamma <= 8))
    # β really is the Chebyshev β at the stored (γ, ν)
    np.testing.assert_allclose(a.beta[5], plants.chebyshev(a.gamma[5]).beta(a.grid, a.nu[5]), rtol=0, atol=1e-14)
    # a corrupt cache file is regenerated, not trusted
    files[0].write_bytes(b"\x00garbage" * 10)
    e = D.generate(cfg, cache_dir=tmp_path, progress=False)
    assert e.hash == a.hash


def test_notebook_targets_option_and_its_distance_from_the_solver():
    sol = D.generate(D.DataConfig(n_gamma=2, n_nu=5, seed=3), cache_dir=None, progress=False)
    nb = D.generate(D.DataConfig(n_gamma=2, n_nu=5, seed=3, targets="notebook"), cache_dir=None, progress=False)
    assert np.array_equal(sol.beta, nb.beta) and np.array_equal(sol.k_nu, nb.k_nu)
    np.testing.assert_allclose(nb.k, D.notebook_kernel(nb.beta, 0.01), rtol=0, atol=0)
    assert nb.target_error["k"] == pytest.approx(np.max(np.abs(nb.k - sol.k)))
    assert nb.target_error["k"] > 1e-3  # first order on h = 0.01: far from the solver's 1e-11


def test_split_is_disjoint_and_seeded():
    ds = D.generate(D.DataConfig(n_gamma=2, n_nu=10), cache_dir=None, progress=False)
    tr, te = ds.split(0.1, seed=0)
    assert len(te) == 2 and len(tr) == 18 and not set(tr) & set(te)
    tr2, te2 = ds.split(0.1, seed=0)
    assert np.array_equal(te, te2)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"gamma_range": (8, 3)}, "gamma_range"),
        ({"n_nu": 0}, "n_nu"),
        ({"targets": "exact"}, "targets"),
        ({"grid": (0.1, 0.3, 0.2)}, "grid"),
        ({"targets": "notebook", "grid": (0.0, 0.5, 1.0)}, "notebook grid"),
        ({"family": "exponential:1,0.5,-1,1", "n_gamma": 3}, "n_gamma = 1"),
        ({"family": "bogus"}, "plant spec"),
    ],
)
def test_data_config_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        D.DataConfig(**kwargs)
