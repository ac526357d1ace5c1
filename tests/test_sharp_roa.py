"""Lemma S (docs/sharp_roa.md): the certified sharp region of attraction.

Independent checks: float kernels from ``solve_kernel`` must lie in the Arb/interval cell
enclosures; the two approaches' code paths agree at ε = 0; the bounds hold on sampled states
(quadrature); trajectories started on the certified boundary stay inside and decay (simulator);
the certified Ω₀ is below the simulated boundary of the roa report.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from workbench import kernels, plants
from workbench.certify.sharp import region as sharp
from workbench.certify.sharp.scalars import convolution_cells, kernel_cells, primitive_cells
from workbench.errors import InputError

B_NU = 0.1
pytestmark = pytest.mark.xdist_group("sharp_roa")  # build the γ = 3 kernel cells once per run


@pytest.fixture(scope="module")
def paper():
    p = plants.chebyshev(3.0)
    return p, kernel_cells(p, B_NU)


@pytest.fixture(scope="module")
def region(paper):
    p, cells = paper
    return sharp.sharp_region(p, B_NU, "gain-only", cells=cells)


def test_cells_contain_float_kernels(paper):
    """g, g_x, φ, k_ν of a fine float solve (error ~1e-6) lie in the cell enclosures."""
    p, cells = paper
    n = 2048
    x = np.arange(n + 1) / n
    h = 1.0 / n
    nus = np.array([-0.0999, -0.031, 0.0, 0.047, 0.0999])
    sol = kernels.solve_kernel(p, nus, n)
    s = p.samples(x, nus)
    conv = kernels.trapezoid_convolution
    n_nu = cells.g[0].shape[0]
    edges = np.linspace(-B_NU, B_NU, n_nu + 1)
    for r, nu in enumerate(nus):
        i = min(int(np.searchsorted(edges, nu, side="right")) - 1, n_nu - 1)
        g = -s["beta_nu"][r] + conv(s["beta_nu"][r], sol.k[r], h)
        g_x = -s["beta_xnu"][r] + s["beta_nu"][r][0] * sol.k[r] + conv(s["beta_xnu"][r], sol.k[r], h)
        phi = 1 - np.concatenate([[0.0], np.cumsum((sol.k[r][1:] + sol.k[r][:-1]) / 2 * h)])
        j = np.minimum((x * cells.n_x).astype(int), cells.n_x - 1)
        for name, f in (("g", g), ("g_x", g_x), ("phi", phi), ("k_nu", sol.k_nu[r])):
            lo, hi = getattr(cells, name)
            tol = 1e-4 * (1 + np.abs(f))
            assert np.all(lo[i, j] - tol <= f) and np.all(f <= hi[i, j] + tol), name


def test_interval_convolution_closed_form():
    """f = 1, k = 1: (f∗k)(s) = s and ∫₀ˢ 1 = s must lie in each cell's enclosure, tightly."""
    n = 16
    one = (np.ones((1, n)), np.ones((1, n)))
    lo, hi = convolution_cells(one, one, 1.0 / n)
    s_lo, s_hi = np.arange(n) / n, (np.arange(n) + 1) / n
    assert np.all(lo[0] <= s_lo) and np.all(hi[0] >= s_hi)
    assert np.all(hi[0] - lo[0] <= 2.0 / n + 1e-12)
    plo, phi = primitive_cells(one, 1.0 / n)
    assert np.all(plo[0] <= s_lo) and np.all(phi[0] >= s_hi) and np.all(phi[0] - plo[0] <= 1.0 / n + 1e-12)


def test_targets_and_approaches_agree_at_eps_zero(paper, region):
    """ε = 0: full-kernel and gain-only are different code paths for the same loop."""
    p, cells = paper
    fk = sharp.certify_region(cells, "full-kernel", region.b, region.c)
    assert fk.certified and region.certified
    assert fk.Omega0.value == region.Omega0.value
    assert region.Omega0.log10 >= -4.0          # the target at γ = 3 (B_ν = 0.1)
    assert region.Omega0.log10 <= 2 * math.log10(B_NU)  # the structural cap B_ν²


def test_eps_shrinks_region_and_refuses_large_eps(paper, region):
    p, cells = paper
    for approach in sharp.APPROACHES:
        small = sharp.certify_region(cells, approach, region.b, region.c, eps=1e-3)
        assert small.certified and small.Omega0.log10 < region.Omega0.log10
        big = sharp.certify_region(cells, approach, region.b, region.c, eps=1.0)
        assert not big.certified and big.Omega0.log10 == -math.inf


def test_bounds_hold_on_sampled_states(paper, region):
    from proofs_numeric.sharp_roa import state_bounds

    worst = state_bounds(paper[0], region, count=20)
    assert all(0 < v <= 1 for v in worst.values()), worst


def test_bound_check_can_fail(paper, region):
    """The same check with a halved κ must report a violation (it measures something)."""
    from dataclasses import replace

    from proofs_numeric.sharp_roa import state_bounds

    worst = state_bounds(paper[0], replace(region, kappa=region.kappa / 20), count=20)
    assert worst["kappa"] > 1


def test_runs_from_the_certified_boundary_stay_inside(paper, region):
    from proofs_numeric.sharp_roa import boundary_runs

    out = boundary_runs(paper[0], region, count=3, T=5.0)
    assert out["runs"] == 3
    assert out["V_over_r"] <= 1 + 1e-3
    assert out["decay_ratio"] <= 1 + 1e-3
    assert out["u0_over_B"] <= 1
    assert out["final"] < 1e-3


def test_below_the_simulated_boundary(region):
    """reports/roa.md: gs-exact boundary Ω(u₀)* = 0.279 at γ = 3 (constant u₀)."""
    assert region.Omega0.log10 < math.log10(0.279)


@pytest.mark.parametrize("kw, word", [({"approach": "nope"}, "approach"), ({"eps": -1.0}, "eps"),
                                      ({"eps": float("nan")}, "eps"), ({"eta": 1.0}, "eta")])
def test_bad_input_is_named(paper, kw, word):
    p, cells = paper
    args = {"approach": "gain-only", "eps": 0.0, "eta": 0.01} | kw
    with pytest.raises(InputError, match=word):
        sharp.sharp_region(p, B_NU, args["approach"], args["eps"], eta=args["eta"], cells=cells)


def test_cli_json(capsys):
    from workbench.cli import main

    rc = main(["constants", "--variant", "sharp", "--approach", "full-kernel", "--plant", "chebyshev",
               "--gamma", "3", "--eps", "1e-4", "--json"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    obj = json.loads(out.out)
    assert obj["Omega0"]["certified"] is True and obj["Omega0"]["log10"] > -4.5
    assert obj["eps"] == 1e-4 and obj["variant"] == "sharp"
    rc = main(["constants", "--variant", "sharp", "--bounds", "1,1,1,1"])
    assert rc == 3 and "--bounds" in capsys.readouterr().err


def test_convolution_norms_bound_the_operator_norm(paper, region):
    """N(g), N(g_x), N(k) ≥ the top singular value of the weighted convolution (float SVD at
    ν ∈ {−B_ν, 0, B_ν}), and within a factor 4 of it (the bound is engaged: dropping a term
    of P, or a wrong weight, shows here)."""
    p, _ = paper
    S, c = region.scalars, region.c
    n = 400
    x = np.arange(n + 1) / n
    h = 1.0 / n
    worst = {"g": 0.0, "g_x": 0.0, "k": 0.0}
    for nu in (-B_NU, 0.0, B_NU):
        sol = kernels.solve_kernel(p, [nu], n)
        s = p.samples(x, [nu])
        conv = kernels.trapezoid_convolution
        k = sol.k[0]
        fns = {"g": -s["beta_nu"][0] + conv(s["beta_nu"][0], k, h),
               "g_x": -s["beta_xnu"][0] + s["beta_nu"][0][0] * k + conv(s["beta_xnu"][0], k, h), "k": k}
        i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
        for name, f in fns.items():
            A = np.where(j <= i, f[np.clip(i - j, 0, n)] * np.exp(c * (x[i] - x[j]) / 2), 0.0) * h
            worst[name] = max(worst[name], np.linalg.svd(A, compute_uv=False)[0])
    for name, N in (("g", S.N_g), ("g_x", S.N_gx), ("k", S.N_k)):
        assert worst[name] <= N <= 4 * worst[name], (name, worst[name], N)


@pytest.mark.slow
def test_bench_rows_below_simulated_boundary():
    """The bench's γ = 3 rows: every certified Ω₀ below the roa report's simulated boundary
    (a certified Ω₀ above it would be a bug), the break-it runs inside the set."""
    from workbench.bench import sharp as bench

    rows = bench.rows(quick=True)
    assert rows and all(r["Omega0_log10"] > -5 for r in rows)
    for r in rows:
        if r["gap"] is not None:
            assert r["gap"] > 0, r
        if r["break_it"] is not None:
            assert r["break_it"] <= 1 + 1e-3, r
