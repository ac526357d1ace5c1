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
    from workbench.studies.sharp_checks import state_bounds

    worst = state_bounds(paper[0], region, count=20)
    assert all(0 < v <= 1 for v in worst.values()), worst


def test_bound_check_can_fail(paper, region):
    """The same check with a halved κ must report a violation (it measures something)."""
    from dataclasses import replace

    from workbench.studies.sharp_checks import state_bounds

    worst = state_bounds(paper[0], replace(region, kappa=region.kappa / 20), count=20)
    assert worst["kappa"] > 1


def test_runs_from_the_certified_boundary_stay_inside(paper, region):
    from workbench.studies.sharp_checks import boundary_runs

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
    from workbench.studies.sharp import compute

    rows = compute(quick=True)
    assert rows and all(r.Omega0.log10 > -5 for r in rows)
    assert all("Omega0" in r.to_json() and not any(k.endswith("_log10") for k in r.to_json()) for r in rows)
    for r in rows:
        if r.gap is not None:
            assert r.gap > 0, r
        if r.break_V_over_r is not None:
            assert r.break_V_over_r <= 1 + 1e-3 and r.break_decay < 1, r


def test_level_matches_the_documented_formula(region):
    """ε = 0: r*(t) = 2b m/(P² + 2b m e^c ℓ²) with P = N(g)X² + b|g₀|(ν̂²/2 + cX²/2) + b N(g_x)XY,
    ν̂² = min(θY², 2XY), ℓ = min(L_X X, L_Y Y), m = (1 − η)c, and the cap r_ν = B_ν²/max ν̂²
    (docs/sharp_roa.md, Lemma S), written out here again and compared with both approaches' code."""
    S, b, c, eta = region.scalars, region.b, region.c, region.eta
    th = (1 - math.exp(-c)) / c
    nu_max = 0.0
    for t in np.linspace(0, math.pi / 2, 33):
        X, Y = math.sqrt(2) * math.cos(t), math.sqrt(2 / b) * math.sin(t)
        nu2 = min(th * Y * Y, 2 * X * Y)
        nu_max = max(nu_max, nu2)
        P = S.N_g * X * X + b * S.g0 * (nu2 / 2 + c * X * X / 2) + b * S.N_gx * X * Y
        ell = min(S.L_X * X, S.L_Y * Y)
        m = (1 - eta) * c
        want = 2 * b * m / (P * P + 2 * b * m * math.exp(c) * ell * ell)
        G = sharp._Geometry.of(c, sharp._FloatOps)
        for approach in sharp.APPROACHES:
            got = sharp._level(approach, S, b, c, 0.0, eta, G, X, Y, 0.1, sharp._FloatOps)
            assert got == pytest.approx(want, rel=1e-12), (approach, t)
            assert sharp._nu_sq(approach, S, 0.0, G, X, Y, sharp._FloatOps) == pytest.approx(nu2, rel=1e-12)
    assert float(region.level_cap.value) == pytest.approx(B_NU ** 2 / nu_max, rel=1e-2)  # 512 cells vs 33 points
    kap = sharp._kappa("gain-only", S, b, 0.0, sharp._Geometry.of(c, sharp._FloatOps), sharp._FloatOps)
    al = np.array([S.norm_phi, S.N_phi])
    be = np.array([S.norm_k, math.exp(c / 2) * (1 + S.N_k)])
    assert kap == pytest.approx(np.linalg.eigvalsh(0.5 * np.outer(al, al) + b / 2 * np.outer(be, be)).max(), rel=1e-12)


def test_scalars_of_the_constant_one_are_above_their_closed_forms():
    """Cells enclosing a ≡ 1 exactly: every weighted integral must be ≥ its closed form
    (E = ∫e^{cs/2}, HS² = ∫(1−s)e^{cs}, θ = ∫e^{−cy}, (e^c − 1)/c = ∫e^{cs}) and close to it."""
    from workbench.certify.sharp.scalars import KernelCells, scalars

    n = 64
    one = (np.ones((2, n)), np.ones((2, n)))
    cells = KernelCells(B_nu=B_NU, n_x=n, beta=one, beta_x=one, beta_nu=one, beta_nu0=(np.ones(2), np.ones(2)),
                        k=one, k_nu=one, k_xnu=one, g=one, g_x=one, phi=one, gamma_g=one)
    c = 0.7
    S = scalars(cells, c)
    E = 2 * (math.exp(c / 2) - 1) / c
    HS = math.sqrt((math.exp(c) - 1 - c) / c ** 2)   # ∫₀¹ (1−s) e^{cs} ds = (e^c − 1 − c)/c²
    th = (1 - math.exp(-c)) / c
    ec = (math.exp(c) - 1) / c
    for got, want in ((S.N_g, min(E, HS)), (S.L_X, math.sqrt(th)), (S.norm_k, math.sqrt(ec)), (S.G1, 1.0),
                      (S.L_Y, math.sqrt(th))):
        assert want <= got <= want * (1 + 4 * c / n), (got, want)
    # a = 1 on the first cell only: Young's L¹ form is the smaller one, ∫₀^h e^{cs/2} = 2(e^{ch/2} − 1)/c
    spike = (np.zeros((2, n)), np.zeros((2, n)))
    spike[0][:, 0] = spike[1][:, 0] = 1.0
    S1 = scalars(KernelCells(B_nu=B_NU, n_x=n, beta=one, beta_x=one, beta_nu=one, beta_nu0=(np.ones(2), np.ones(2)),
                             k=one, k_nu=one, k_xnu=one, g=spike, g_x=one, phi=one, gamma_g=one), c)
    h = 1.0 / n
    young = 2 * (math.exp(c * h / 2) - 1) / c
    assert young <= S1.N_g <= young * (1 + c * h)


def test_one_t_cell_takes_the_far_corner(paper, region):
    """With a single t-cell [0, π/2] the certified level is r* at the corner X = √2, Y = (2/b)^{1/2}."""
    p, cells = paper
    one = sharp.certify_region(cells, "gain-only", region.b, region.c, t_cells=1)
    S = region.scalars
    G = sharp._Geometry.of(region.c, sharp._FloatOps)
    corner = sharp._level("gain-only", S, region.b, region.c, 0.0, region.eta, G, math.sqrt(2), math.sqrt(2 / region.b),
                          0.1, sharp._FloatOps)
    assert float(one.level.value) <= corner * (1 + 1e-9)
    assert float(one.level.value) < float(region.level.value)


def test_eps_terms_match_the_documented_formulas(region):
    """ε > 0 (docs/sharp_roa.md, "Lemma S with a neural operator"): P_ε, ℓ_ε, m_ε of both approaches
    written out again from the doc and compared with the code at ε = 10⁻³ on the unit ellipse."""
    S, b, c, eta, eps = region.scalars, region.b, region.c, region.eta, 1e-3
    th, E = (1 - math.exp(-c)) / c, 2 * (math.exp(c / 2) - 1) / c
    e_c, ec, sth = math.sqrt((math.exp(c) - 1) / c), math.exp(c), math.sqrt((1 - math.exp(-c)) / c)
    mb = 1 + S.N_beta
    rho = 0.05
    G = sharp._Geometry.of(c, sharp._FloatOps)
    for t in np.linspace(0.05, math.pi / 2, 9):
        X, Y = math.sqrt(2) * math.cos(t), math.sqrt(2 / b) * math.sin(t)
        # full-kernel
        q = mb * eps * E
        w0 = mb * (S.N_knu * mb * E + E) / (1 - q)
        w1 = mb * ((S.g0 + S.N_kxnu) * mb * E + 1 + E) / (1 - q)
        w2 = mb * (S.M_knu * mb * E + sth) / (1 - q)
        d0, d1 = 1 + S.beta_L1, 1 + S.beta0 + S.beta_x_L1
        nu2 = min(th * Y * Y, 2 * X * Y)
        ell = min(S.L_X * X, S.L_Y * Y) + eps * w2 * X
        D1 = eps * (d0 + rho * ell)
        P = (S.N_g * X * X + b * S.g0 * (nu2 / 2 + c * X * X / 2) + b * S.N_gx * X * Y + eps * w0 * X * X
             + b * eps * w1 * X * Y + b * ec * math.sqrt(nu2) * ell * D1)
        nuR = math.sqrt(nu2) * eps * (X * (d0 * e_c + rho * (S.N_g + eps * w0) * X)
                                      + b * Y * (d1 * e_c + rho * (S.g0 + S.N_gx + eps * w1) * X))
        m = (1 - eta) * c - nuR - (b / 2) * ec * nu2 * D1 * D1
        got = sharp._direction_full_kernel(S, b, c, eps, eta, G, X, Y, rho, sharp._FloatOps)
        assert got == pytest.approx((P, ell, m), rel=1e-12), ("full-kernel", t)
        # gain-only
        Gam = eps * sth * mb * X
        T = eps * sth * (Y + (S.beta0 + S.N_beta_x) * X)
        nu2 = min((Gam + sth * Y) ** 2, Gam * Gam + 2 * X * Y)
        E1 = T + math.sqrt(nu2) * eps * S.beta_L1
        ell = min(S.L_X * X, S.L_Y * Y + Gam * S.G1) + Gam
        P = (S.N_g * X * X + b * S.g0 * (ec * Gam * Gam / 2 + nu2 / 2 + c * X * X / 2) + b * S.N_gx * X * Y
             + b * ec * ell * E1)
        m = (1 - eta) * c - (ec / 2) * Gam * Gam - (b / 2) * ec * E1 * E1
        got = sharp._direction_gain_only(S, b, c, eps, eta, G, X, Y, sharp._FloatOps)
        assert got == pytest.approx((P, ell, m), rel=1e-12), ("gain-only", t)
