r"""Rigorous weighted integrals of the true kernels for Lemma S (docs/sharp_roa.md).

What it proves.  :func:`kernel_cells` returns, for every cell [x_j, x_{j+1}] × [ν_i, ν_{i+1}] of
a uniform grid of [0, 1] × [−B_ν, B_ν], float intervals containing

* β, β_x, β_ν, β_xν (Arb functions of :mod:`..enclose.beta`),
* k, k_ν, k_xν (the certifier's kernel enclosures, :mod:`workbench.certify.enclose.kernel`),
* g = −β_ν + β_ν∗k and g_x = −β_xν + β_ν(0, ν) k + β_xν∗k (by an interval quadrature of the
  convolution: for s in cell j, ∫₀ˢ f(s − y) k(y) dy ∈ Σ_{i<j} h·hull(F_{j−i−1}, F_{j−i})·K_i
  + [0, h]·F_0·K_j, since s − y ∈ cells j−i−1 ∪ j−i for y in cell i),
* φ = 1 − ∫₀ˣ k and γ_g(s) = ∫₀ˢ g(1 − y) dy (the same interval quadrature of a primitive).

:func:`scalars` turns them into the weighted norms of Lemma S at a decay parameter c: every
value is an upper bound of the sup over |ν| ≤ B_ν of the integral it names (a Riemann sum of
cell magnitudes times the weight's maximum on the cell, rounded up).

What it assumes.  The enclosures of β (Arb) and of k (the certifier's, Lemma G of its
docstrings); IEEE round-to-nearest for the float interval operations (:mod:`..arith.floats`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ...errors import InputError
from ...plants import Plant
from ..arith import floats as fl
from ..arith.intervals import matmul_exact_right, matmul_intervals, rad_stack

DEFAULT_X_CELLS = 128   # x-cells of width 1/128 (exact in binary)
DEFAULT_NU_WIDTH = 0.004  # the kernel enclosure's own ν-cell width


@dataclass(frozen=True)
class KernelCells:
    """Interval enclosures on an (ν-cell, x-cell) grid: each field a pair (lo, hi) of arrays of
    shape (n_nu, n_x); ``beta_nu0`` (lo, hi) of shape (n_nu,) encloses β_ν(0, ν)."""

    B_nu: float
    n_x: int
    beta: tuple
    beta_x: tuple
    beta_nu: tuple
    beta_nu0: tuple
    k: tuple
    k_nu: tuple
    k_xnu: tuple
    g: tuple
    g_x: tuple
    phi: tuple
    gamma_g: tuple


def _hull0(lo, hi):
    """The hull of the interval with 0 (for a partial cell: its length is in [0, h])."""
    return np.minimum(lo, 0.0), np.maximum(hi, 0.0)


def convolution_cells(f: tuple, k: tuple, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Enclosure of (f∗k)(s) = ∫₀ˢ f(s − y) k(y) dy for s in each x-cell (module docstring).

    ``f``, ``k``: (lo, hi) arrays (n_nu, n_x) of cell enclosures; ``h`` the (exact) cell width.
    Per ν-row the sum over i < j is the interval product K · M with M[i, j] = h·hull(F_{j−i−1},
    F_{j−i}) (0 on and above the diagonal), by :func:`..arith.intervals.matmul_intervals`."""
    f_lo, f_hi = f
    n = f_lo.shape[1]
    d = np.arange(n).reshape(1, -1) - np.arange(n).reshape(-1, 1)  # d[i, j] = j − i
    below = d >= 1
    dd = np.clip(d, 1, n - 1)
    lo, hi = np.empty_like(f_lo), np.empty_like(f_hi)
    for r in range(f_lo.shape[0]):  # s − y over cells (j−i−1) ∪ (j−i): the hull of the two enclosures
        M_lo = np.where(below, np.minimum(f_lo[r, dd - 1], f_lo[r, dd]) * h, 0.0)  # h = 2^-m: exact
        M_hi = np.where(below, np.maximum(f_hi[r, dd - 1], f_hi[r, dd]) * h, 0.0)
        row_lo, row_hi = matmul_intervals((k[0][r:r + 1], k[1][r:r + 1]), (M_lo, M_hi))
        lo[r], hi[r] = row_lo[0], row_hi[0]
    diag_lo, diag_hi = fl.fmul((f_lo[:, :1], f_hi[:, :1]), k)  # y in cell j: s − y ∈ [0, h] = cell 0
    return fl.fadd((lo, hi), _hull0(diag_lo * h, diag_hi * h))


def primitive_cells(f: tuple, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Enclosure of ∫₀ˢ f for s in each x-cell: Σ_{i<j} h F_i + [0, h] F_j (the sum as the
    product with the exact matrix h·[i < j], :func:`..arith.intervals.matmul_exact_right`)."""
    lo, hi = f
    n = lo.shape[1]
    W = np.triu(np.ones((n, n)), 1) * h  # W[i, j] = h for i < j
    s = matmul_exact_right(lo, hi, W, rad_stack(W))
    return fl.fadd(s, _hull0(lo * h, hi * h))


def _beta_cells(plant: Plant, x_edges: np.ndarray, nu_edges: np.ndarray) -> dict:
    from ..arith.arb_float import interval_ball, lower, upper
    from ..enclose.beta import family_functions
    from ..enclose.plant_forms import beta_family

    fam, params = beta_family(plant)
    fns = family_functions(fam, params, max_nu_order=1)
    names = ("beta", "beta_x", "beta_nu", "beta_xnu")
    out = {n: [np.empty((len(nu_edges) - 1, len(x_edges) - 1)), np.empty((len(nu_edges) - 1, len(x_edges) - 1))]
           for n in names}
    nu0 = [np.empty(len(nu_edges) - 1), np.empty(len(nu_edges) - 1)]
    xb = [interval_ball(x_edges[j], x_edges[j + 1]) for j in range(len(x_edges) - 1)]
    zero = interval_ball(0.0, 0.0)
    for i in range(len(nu_edges) - 1):
        nb = interval_ball(nu_edges[i], nu_edges[i + 1])
        for n in names:
            f = fns[n]
            for j, x in enumerate(xb):
                v = f(x, nb)
                out[n][0][i, j], out[n][1][i, j] = lower(v), upper(v)
        v = fns["beta_nu"](zero, nb)
        nu0[0][i], nu0[1][i] = lower(v), upper(v)
    for n in names:
        if not (np.all(np.isfinite(out[n][0])) and np.all(np.isfinite(out[n][1]))):
            raise InputError(f"plant {plant.name!r}: no finite enclosure of {n} on [0, 1] × [-B_nu, B_nu]")
    return {n: tuple(v) for n, v in out.items()} | {"beta_nu0": tuple(nu0)}


_CELLS_CACHE: dict = {}
_CELLS_CACHE_MAX = 4


def kernel_cells(plant: Plant, B_nu: float, n_x: int = DEFAULT_X_CELLS, nu_width: float = DEFAULT_NU_WIDTH) -> KernelCells:
    """The cell enclosures of the module docstring on [0, 1] × [−B_ν, B_ν].

    Kept per process for the last few (plant spec, B_ν, n_x, ν-width): the enclosures are a
    function of those alone, so a report, a bench or a test asking again gets the same cells."""
    from ...plants import to_spec

    key = (to_spec(plant), float(B_nu), int(n_x), float(nu_width))
    if key not in _CELLS_CACHE:
        _CELLS_CACHE[key] = _kernel_cells(plant, B_nu, n_x, nu_width)
        while len(_CELLS_CACHE) > _CELLS_CACHE_MAX:
            _CELLS_CACHE.pop(next(iter(_CELLS_CACHE)))
    return _CELLS_CACHE[key]


def _kernel_cells(plant: Plant, B_nu: float, n_x: int, nu_width: float) -> KernelCells:
    from ..enclose.kernel_provider import kernel_provider

    if not (np.isfinite(B_nu) and B_nu > 0):
        raise InputError(f"B_nu must be a positive number, got {B_nu!r}")
    if n_x < 4 or n_x & (n_x - 1):
        raise InputError(f"n_x must be a power of two >= 4 (exact cell widths), got {n_x!r}")
    h = 1.0 / n_x
    x_edges = np.arange(n_x + 1) * h
    n_nu = max(2, int(np.ceil(2 * B_nu / nu_width)))
    nu_edges = np.linspace(-B_nu, B_nu, n_nu + 1)
    nu_edges[0], nu_edges[-1] = -B_nu, B_nu
    b = _beta_cells(plant, x_edges, nu_edges)
    kp = kernel_provider(plant, float(B_nu))
    kc = kp.cells(x_edges, nu_edges, [(0, 0), (0, 1), (1, 1)])
    k, k_nu, k_xnu = kc[(0, 0)], kc[(0, 1)], kc[(1, 1)]
    conv_nu = convolution_cells(b["beta_nu"], k, h)
    g = fl.fsub(conv_nu, b["beta_nu"])
    conv_xnu = convolution_cells(b["beta_xnu"], k, h)
    b0k = fl.fmul((b["beta_nu0"][0][:, None], b["beta_nu0"][1][:, None]), k)
    g_x = fl.fsub(fl.fadd(b0k, conv_xnu), b["beta_xnu"])
    ik = primitive_cells(k, h)
    phi = (fl.next_down(1.0 - ik[1]), fl.next_up(1.0 - ik[0]))
    g_rev = (g[0][:, ::-1], g[1][:, ::-1])  # g(1 − y) for y in cell i is g on cell n−1−i
    gamma_g = primitive_cells(g_rev, h)
    return KernelCells(B_nu=float(B_nu), n_x=n_x, beta=b["beta"], beta_x=b["beta_x"], beta_nu=b["beta_nu"],
                       beta_nu0=b["beta_nu0"], k=k, k_nu=k_nu, k_xnu=k_xnu, g=g, g_x=g_x, phi=phi,
                       gamma_g=gamma_g)


@dataclass(frozen=True)
class SharpScalars:
    """Upper bounds (sup over |ν| ≤ B_ν) of the weighted integrals of Lemma S at decay parameter c.

    N(a) = min(∫ e^{cs/2}|a|, (∫(1−s)e^{cs}a²)^{1/2}); M(a) = (∫ a(1−y)² e^{−cy} dy)^{1/2};
    ‖a‖_c = (∫ e^{cs} a²)^{1/2}; L_X = M(g), L_Y = ‖e^{−c·/2}γ_g‖."""

    c: float
    N_g: float
    N_gx: float
    g0: float
    L_X: float
    L_Y: float
    G1: float       # ∫|g|
    norm_k: float
    N_k: float
    norm_phi: float
    N_phi: float
    N_knu: float
    M_knu: float
    N_kxnu: float
    N_beta: float
    beta_L1: float
    beta0: float
    beta_x_L1: float
    N_beta_x: float

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _mag(iv) -> np.ndarray:
    return fl.mag(iv)


def _sup(v: np.ndarray) -> float:
    return float(np.max(fl.up_sum(v)))


def scalars(cells: KernelCells, c: float) -> SharpScalars:
    """The :class:`SharpScalars` of ``cells`` at c > 0 (each rounded up; module docstring)."""
    if not (np.isfinite(c) and c > 0):
        raise InputError(f"c must be a positive number, got {c!r}")
    n = cells.n_x
    h = 1.0 / n
    s_lo = np.arange(n) * h
    s_hi = s_lo + h
    w_half = fl.libm_enclosure(np.exp(c * s_hi / 2))[1]  # e^{cs/2} ≤ on the cell
    w_full = fl.libm_enclosure(np.exp(c * s_hi))[1]
    w_neg = fl.libm_enclosure(np.exp(-c * s_lo))[1]      # e^{−cy} ≤ on the cell
    one_minus = 1.0 - s_lo                               # exact

    def L1w(iv):   # ∫ e^{cs/2}|a|
        return _sup((_mag(iv) * w_half).sum(axis=1) * h)

    def HS(iv):    # (∫ (1−s) e^{cs} a²)^{1/2}
        m = _mag(iv)
        return float(fl.next_up(np.sqrt(_sup((m * m * w_full * one_minus).sum(axis=1) * h))))

    def N(iv):
        return min(L1w(iv), HS(iv))

    def norm_c(iv):
        m = _mag(iv)
        return float(fl.next_up(np.sqrt(_sup((m * m * w_full).sum(axis=1) * h))))

    def M(iv):     # a(1 − y) on cell i is a on cell n−1−i
        m = _mag(iv)[:, ::-1]
        return float(fl.next_up(np.sqrt(_sup((m * m * w_neg).sum(axis=1) * h))))

    def L1(iv):
        return _sup(_mag(iv).sum(axis=1) * h)

    gg = cells.gamma_g
    m = _mag(gg)
    L_Y = float(fl.next_up(np.sqrt(_sup((m * m * w_neg).sum(axis=1) * h))))
    return SharpScalars(
        c=float(c), N_g=N(cells.g), N_gx=N(cells.g_x), g0=float(np.max(_mag(cells.beta_nu0))),
        L_X=M(cells.g), L_Y=L_Y, G1=L1(cells.g), norm_k=norm_c(cells.k), N_k=N(cells.k),
        norm_phi=norm_c(cells.phi), N_phi=N(cells.phi), N_knu=N(cells.k_nu), M_knu=M(cells.k_nu),
        N_kxnu=N(cells.k_xnu), N_beta=N(cells.beta), beta_L1=L1(cells.beta),
        beta0=float(np.max(_mag((cells.beta[0][:, :1], cells.beta[1][:, :1])))),
        beta_x_L1=L1(cells.beta_x), N_beta_x=N(cells.beta_x))
