"""The hypotheses of Theorems 3 and 5: the bound vector B̆ and the Lipschitz constant K.

For a plant β and a scheduling range B_ν > 0, on D = [0, 1] × [-B_ν, B_ν]:

    B̆ = (B_β, B_βν, B_βx, B_βxν) = (‖β‖_∞, ‖β_ν‖_∞, ‖β_x‖_∞, ‖β_xν‖_∞)   (Section IV, set H)
    K  = max over f ∈ {β, β_x, β_ν, β_xν} of the Lipschitz constant sup_D |∇f|₂.

Method: dense sampling of D on a tensor grid (boundaries included), then local
refinement: around the best grid points a fine sub-grid spanning ±1 cell is sampled,
and its best point is polished by a bounded continuous maximisation (L-BFGS-B).  The reported error estimate of each number is the
amount the refinement moved it (the grid value is a lower bound of the true sup; a
refinement that still moves the value means the grid was too coarse).

The Lipschitz constant uses the central-difference gradient of the samples of f, so it
needs no second derivatives of β; its error estimate is the change between the grid
and the refined evaluation.  These are estimates, not enclosures: a plant with a
narrower spike than the grid resolves can fool them (raise ``nx``/``nnu``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .errors import InputError, InputTypeError
from .plants import Plant

FUNCTIONS = ("beta", "beta_nu", "beta_x", "beta_xnu")
FUNCTION_BOUNDS = ("B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu")
MIN_SPACING = 1e-12  # the finest ν spacing the sampled estimates may use (see estimate_bounds)


class BetaBounds(NamedTuple):
    """B̆ = (B_β, B_βν, B_βx, B_βxν): a tuple in the paper's order whose fields are the JSON keys
    of ``beta_bounds`` (docs/vocabulary.md); ``to_json()`` gives that object."""

    B_beta: float
    B_beta_nu: float
    B_beta_x: float
    B_beta_xnu: float

    def to_json(self) -> dict:
        return {k: float(v) for k, v in zip(self._fields, self)}


@dataclass(frozen=True)
class Bounds:
    """B̆ and K for one plant on [0,1] × [-B_nu, B_nu], with error estimates and locations.

    ``errors`` maps each of ``B_beta, B_beta_nu, B_beta_x, B_beta_xnu, K`` to its
    estimated error; ``argmax`` maps them to the (x, ν) where the sup was found.
    """

    B_beta: float
    B_beta_nu: float
    B_beta_x: float
    B_beta_xnu: float
    K: float
    B_nu: float
    errors: dict = field(default_factory=dict)
    argmax: dict = field(default_factory=dict)
    lipschitz: dict = field(default_factory=dict)

    @property
    def sampled(self) -> BetaBounds:
        """The sampled maxima (B_β, B_βν, B_βx, B_βxν) themselves, before the error estimate."""
        return BetaBounds(self.B_beta, self.B_beta_nu, self.B_beta_x, self.B_beta_xnu)

    @property
    def upper(self) -> BetaBounds:
        """B̆ = (B_β, B_βν, B_βx, B_βxν) to use as the theorems' hypothesis: each sampled sup
        plus its error estimate, in the order of the paper and the constants engine.  This is
        the one bound vector every consumer reads (an estimate, not an enclosure: for sound
        verdicts use :func:`workbench.certify.search.beta_sups.rigorous_bounds`)."""
        return BetaBounds(*(float(v + self.errors.get(n, 0.0)) for v, n in zip(self.sampled, FUNCTION_BOUNDS)))

    def to_json(self) -> dict:
        return {
            "B_nu": self.B_nu,
            "B_beta": self.B_beta,
            "B_beta_nu": self.B_beta_nu,
            "B_beta_x": self.B_beta_x,
            "B_beta_xnu": self.B_beta_xnu,
            "K": self.K,
            "lipschitz": dict(self.lipschitz),
            "errors": dict(self.errors),
            "argmax": {k: list(v) for k, v in self.argmax.items()},
        }


def _eval(plant: Plant, name: str, x: np.ndarray, nu: np.ndarray) -> np.ndarray:
    return getattr(plant, name)(x, nu)


def _grid(xlo, xhi, nlo, nhi, nx, nnu):
    x = np.linspace(xlo, xhi, nx)
    nu = np.linspace(nlo, nhi, nnu)
    return x, nu, x[:, None], nu[None, :]


def _sup_abs(plant, name, B_nu, nx, nnu, n_refine, n_sub):
    x, nu, X, NU = _grid(0.0, 1.0, -B_nu, B_nu, nx, nnu)
    F = np.abs(_eval(plant, name, X, NU))
    grid_max = float(F.max())
    hx, hnu = 1.0 / (nx - 1), 2.0 * B_nu / (nnu - 1)
    best = float(grid_max)
    where = np.unravel_index(np.argmax(F), F.shape)
    loc = (float(x[where[0]]), float(nu[where[1]]))
    for flat in np.argsort(F, axis=None)[::-1][:n_refine]:
        i, j = np.unravel_index(flat, F.shape)
        xs, ns, XS, NS = _grid(
            max(0.0, x[i] - hx), min(1.0, x[i] + hx), max(-B_nu, nu[j] - hnu), min(B_nu, nu[j] + hnu), n_sub, n_sub
        )
        G = np.abs(_eval(plant, name, XS, NS))
        w = np.unravel_index(np.argmax(G), G.shape)
        z0 = (float(xs[w[0]]), float(ns[w[1]]))
        val, z = _polish(plant, name, z0, B_nu, max(float(G.max()), 0.0))
        if val > best:
            best, loc = val, z
    return best, best - grid_max, loc


def _polish(plant, name, z0, B_nu, start_value):
    """Continuous local maximisation of |f| from a sub-grid point (bounded L-BFGS-B)."""
    def neg(z):
        return -abs(float(_eval(plant, name, np.array(z[0]), np.array(z[1]))))

    from scipy.optimize import minimize  # imported here: ~0.3 s, only estimate_bounds needs it

    res = minimize(neg, np.array(z0), method="L-BFGS-B", bounds=[(0.0, 1.0), (-B_nu, B_nu)])
    if np.isfinite(res.fun) and -res.fun > start_value:
        return float(-res.fun), (float(res.x[0]), float(res.x[1]))
    return start_value, z0


def _grad_norm(plant, name, xlo, xhi, nlo, nhi, nx, nnu):
    x, nu, X, NU = _grid(xlo, xhi, nlo, nhi, nx, nnu)
    F = _eval(plant, name, X, NU)
    gx, gnu = np.gradient(F, x, nu)
    G = np.hypot(gx, gnu)
    return x, nu, G


def _lipschitz(plant, name, B_nu, nx, nnu, n_sub):
    x, nu, G = _grad_norm(plant, name, 0.0, 1.0, -B_nu, B_nu, nx, nnu)
    grid_max = float(G.max())
    i, j = np.unravel_index(np.argmax(G), G.shape)
    hx, hnu = 1.0 / (nx - 1), 2.0 * B_nu / (nnu - 1)
    xs, ns, Gs = _grad_norm(
        plant, name,
        max(0.0, x[i] - 2 * hx), min(1.0, x[i] + 2 * hx),
        max(-B_nu, nu[j] - 2 * hnu), min(B_nu, nu[j] + 2 * hnu),
        n_sub, n_sub,
    )
    refined = max(grid_max, float(Gs.max()))
    return refined, abs(float(Gs.max()) - grid_max)


def estimate_bounds(
    plant: Plant,
    B_nu: float,
    *,
    nx: int = 801,
    nnu: int = 201,
    n_refine: int = 5,
    n_sub: int = 41,
) -> Bounds:
    """B̆ and K of ``plant`` over [0,1] × [-B_nu, B_nu] by dense sampling plus local refinement.

    Parameters
    ----------
    plant : Plant
    B_nu : float
        Half-width of the scheduling range ν ∈ [-B_nu, B_nu] (> 0).
    nx, nnu : int, optional
        Sampling points in x and ν (defaults 801, 201).
    n_refine : int, optional
        How many of the largest samples are refined by a local maximisation (default 5).
    n_sub : int, optional
        Points per side of each refinement's sub-grid (default 41).

    Returns
    -------
    Bounds
        The sampled sups, their error estimates and where they lie; ``Bounds.upper`` is B̆
        to use as the theorems' hypothesis.  Sampled, not rigorous: ``certify`` encloses B̆
        rigorously.

    Raises
    ------
    InputError
        On a bad ``plant``, ``B_nu`` or size, or a β that is not finite on the domain.
    """
    if not isinstance(plant, Plant):
        raise InputTypeError(f"plant must be a workbench.plants.Plant, got {type(plant).__name__}")
    try:
        B_nu = float(B_nu)
    except (TypeError, ValueError):
        raise InputError(f"B_nu must be a positive number, got {B_nu!r}") from None
    if not (np.isfinite(B_nu) and B_nu > 0):
        raise InputError(f"B_nu must be a positive finite number (half-width of the nu range), got {B_nu!r}")
    for name, v, lo in (("nx", nx, 3), ("nnu", nnu, 3), ("n_sub", n_sub, 3), ("n_refine", n_refine, 1)):
        if not isinstance(v, (int, np.integer)) or v < lo:
            raise InputError(f"{name} must be an integer >= {lo}, got {v!r}")
    # The finest ν spacing sampled (the refinement's sub-grid over ±1 cell, 4 B_ν / ((nnu-1)(n_sub-1)))
    # must stay well above rounding: the Lipschitz estimate divides differences of β-samples by
    # it, whose rounding error is about eps·|β| / spacing (at spacing 1e-12: 2e-4·|β|; at a
    # subnormal spacing a division by zero).
    finest = 4.0 * B_nu / ((nnu - 1) * (n_sub - 1))
    if not finest >= MIN_SPACING:
        raise InputError(f"B_nu = {B_nu!r} is too small for the sampled estimates: the finest nu spacing would be "
                         f"{finest:.3g}, below {MIN_SPACING:g}, where finite differences are rounding noise; B_nu must be "
                         f"at least {MIN_SPACING * (nnu - 1) * (n_sub - 1) / 4:.3g} (with nnu = {nnu})")
    values, errors, argmax, lips = {}, {}, {}, {}
    keys = {"beta": "B_beta", "beta_nu": "B_beta_nu", "beta_x": "B_beta_x", "beta_xnu": "B_beta_xnu"}
    lip_err = {}
    for name in FUNCTIONS:
        best, err, loc = _sup_abs(plant, name, B_nu, nx, nnu, n_refine, n_sub)
        values[keys[name]], errors[keys[name]], argmax[keys[name]] = best, err, loc
        lips[name], lip_err[name] = _lipschitz(plant, name, B_nu, nx, nnu, n_sub)
    worst = max(lips, key=lambda f: lips[f])
    errors["K"] = lip_err[worst]
    bad = [k for k, v in {**values, **errors, "K": lips[worst]}.items() if not np.isfinite(v)]
    if bad:
        raise InputError(f"the bounds of beta on [0,1] x [-{B_nu:g}, {B_nu:g}] are not finite ({', '.join(sorted(set(bad)))} "
                         "is NaN or inf): beta or its derivatives overflow or are undefined there")
    return Bounds(K=lips[worst], B_nu=B_nu, errors=errors, argmax=argmax, lipschitz=lips, **values)
