import numpy as np
import pytest

from workbench import plants
from workbench.bounds import estimate_bounds


def test_chebyshev_bounds_closed_form():
    """Sups of the paper's plant: |β| ≤ A, |β_ν| = A θ|sin(mθ)| ≤ Aπ/2, β_x and β_xν peak at x = 1."""
    A, g, B_nu = 5.0, 3.0, 0.1
    b = estimate_bounds(plants.chebyshev(g, A), B_nu)
    assert b.B_beta == pytest.approx(A, rel=1e-12)
    # β_ν(0, ν) = -A (π/2) sin((γ+ν)π/2) ; at γ = 3, ν = 0 that is A π/2 exactly
    assert b.B_beta_nu == pytest.approx(A * np.pi / 2, rel=1e-9)
    assert b.B_beta_x == pytest.approx(A * (g + B_nu) ** 2, rel=1e-12)
    assert b.B_beta_xnu == pytest.approx(2 * A * (g + B_nu), rel=1e-12)
    assert b.sampled == (b.B_beta, b.B_beta_nu, b.B_beta_x, b.B_beta_xnu)
    assert b.upper == tuple(v + b.errors[n] for v, n in zip(b.sampled, ("B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu")))


def test_lipschitz_of_exponential_plant():
    """β = a e^{λx} with a = 1 + ν/2, λ = -1 + ν: sup|∇f| over the box, checked on a very fine grid."""
    p = plants.exponential()
    b = estimate_bounds(p, 0.5)
    x = np.linspace(0, 1, 3001)[:, None]
    nu = np.linspace(-0.5, 0.5, 1001)[None, :]
    lip_beta = np.max(np.hypot(p.beta_x(x, nu), p.beta_nu(x, nu)))
    assert b.lipschitz["beta"] == pytest.approx(lip_beta, rel=1e-3)
    assert b.K >= b.lipschitz["beta"]
    assert b.B_beta == pytest.approx(np.max(np.abs(p.beta(x, nu))), rel=1e-9)


def test_refinement_finds_interior_peak_between_grid_points():
    """A narrow interior peak between coarse grid nodes: refinement must raise the estimate."""
    p = plants.expression("exp(-((x-0.5037)**2)/1e-4)*(1+nu)")
    b = estimate_bounds(p, 0.2, nx=21, nnu=5)
    assert b.B_beta == pytest.approx(1.2, rel=2e-3)
    assert b.errors["B_beta"] > 0


@pytest.mark.parametrize("B_nu", [0.0, -1.0, np.nan, np.inf])
def test_bad_B_nu(B_nu):
    with pytest.raises(ValueError, match="B_nu"):
        estimate_bounds(plants.chebyshev(3.0), B_nu)


@pytest.mark.parametrize("B_nu", [1e-320, 1e-300, 1e-10])
def test_a_B_nu_too_small_to_sample_is_refused(B_nu):
    """Below 2e-9 the finest ν spacing of the refinement is < 1e-12 and the finite differences
    of K are rounding noise (at 1e-320 a division by zero gave NaN bounds, and --json exit 4)."""
    with pytest.raises(ValueError, match="too small for the sampled estimates"):
        estimate_bounds(plants.chebyshev(3.0), B_nu)
    b = estimate_bounds(plants.chebyshev(3.0), 2e-9)
    assert all(np.isfinite(v) for v in (*b.upper, b.K))


def test_the_cli_prints_one_value_per_bound(monkeypatch, capsys):
    """``workbench bounds``: the value on each bound's line is the one in the bounds vector (the
    sampled sup plus its error estimate; issue 43: the two differed whenever the estimate was not 0)."""
    from workbench.bounds import Bounds
    from workbench.cli import main
    from workbench.commands import bounds as bounds_command

    fake = Bounds(5.0, 7.0, 48.0, 31.0, 188.0, 0.1,
                  errors={"B_beta": 0.5, "B_beta_nu": 0.0, "B_beta_x": 2.0, "B_beta_xnu": 0.25, "K": 1.0})
    monkeypatch.setattr(bounds_command, "estimate_bounds", lambda *a, **k: fake)
    assert main(["bounds", "--plant", "chebyshev", "--gamma", "3"]) == 0
    err = capsys.readouterr().err
    lines = {ln.split("=")[0].strip(): ln for ln in err.splitlines() if "=" in ln and "sampled" in ln}
    vector = err.split("--bounds`): ")[1].split()[0].split(",")
    assert vector == ["5.5", "7", "50", "31.25"]
    for name, want in zip(("B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu"), vector):
        assert lines[name].split("=")[1].split()[0] == want, lines[name]
    assert lines["K"].split("=")[1].split()[0] == "189"
