"""The gain-scheduled backstepping kernel k(x, ν) and its derivatives (eq. `kernel`, Lemma 1).

For each ν the kernel solves the convolution Volterra equation of the second kind

    k(x, ν) = -β(x, ν) + ∫₀ˣ β(x-y, ν) k(y, ν) dy                          (eq. `kernel`)

and the inverse kernel solves l = k + k∗l (eq. `l_def_exact_k`).  Differentiating
eq. `kernel` as in the proof of Lemma 1 (eqs. `iteration_knu`, `delta_kn_x`,
`kn_nu_x`, summed over n) gives

    k_ν  = -β_ν + β_ν∗k + β∗k_ν                       (same operator I - β∗ as k)
    k_x  = -β_x + β(0,ν) k + β_x∗k                    (explicit once k is known)
    k_xν = -β_xν + β_ν(0,ν) k + β(0,ν) k_ν + β_xν∗k + β_x∗k_ν   (explicit)
    l_ν  = k_ν + k_ν∗l + k∗l_ν                        (same operator I - k∗ as l)

Discretisation
--------------
Grid x_i = i h, h = 1/n, i = 0..n.  Every convolution is the composite trapezoid rule

    (a∗b)_i ≈ h [ ½ a_i b_0 + Σ_{j=1}^{i-1} a_{i-j} b_j + ½ a_0 b_i ],

which is second order and, for smooth β, has an error expansion in even powers of h
(Euler–Maclaurin), so Richardson (Romberg) extrapolation over nested grids converges
fast: that is the ``reference`` method.

The discrete equation (I - h T) y = f is lower-triangular Toeplitz once y_0 = f_0 is
taken out: for i ≥ 1,

    (1 - hβ_0/2) y_i - h Σ_{j=1}^{i-1} β_{i-j} y_j = f_i + (h/2) β_i y_0.

Its inverse is the lower-triangular Toeplitz matrix of the power-series reciprocal
g(z) = 1 / c(z), c = (1 - hβ_0/2, -hβ_1, ..., -hβ_{n-1}), computed once by Newton's
iteration g ← g(2 - c g) with FFT products (O(n log n)); every right-hand side that
shares the operator (k and k_ν; l and l_ν) is then one FFT product with g.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.fft as sfft

from .errors import InputError, InputTypeError
from .plants import Plant

QUANTITIES = ("k", "k_nu", "k_x", "k_xnu", "l", "l_nu")
_NEWTON_DIRECT = 32
_ROUNDING_FLOOR = 64 * np.finfo(float).eps  # relative error floor of the reference mode  # reciprocal coefficients computed by direct recursion before Newton


@dataclass(frozen=True)
class KernelSolution:
    """Kernel k(x, ν), its derivatives and the inverse kernel on the grid x_i = i/n.

    Every array field has shape (len(nus), n+1); quantities not in ``quantities`` were not
    solved for and hold NaN (``sup`` refuses them).  ``error_estimate`` maps each quantity
    to an estimate of its sup-norm error (the ``reference`` method: the last Romberg
    correction; the ``fft`` method: the difference to the solve on the grid n/2,
    divided by 3, which is the leading O(h²) error term of the trapezoid rule).
    """

    x: np.ndarray
    nus: np.ndarray
    k: np.ndarray
    k_nu: np.ndarray
    k_x: np.ndarray
    k_xnu: np.ndarray
    l: np.ndarray
    l_nu: np.ndarray
    method: str = "fft"
    error_estimate: dict = field(default_factory=dict)
    quantities: tuple[str, ...] = QUANTITIES  # the ones solved for; the other arrays are NaN

    def _require(self, name: str) -> None:
        if name not in self.quantities:
            raise InputError(f"{name} was not computed (solve_kernel(..., quantities={self.quantities}))")

    @property
    def n(self) -> int:
        return len(self.x) - 1

    def __repr__(self) -> str:  # short: no arrays (issue 23)
        nus = np.asarray(self.nus)
        span = f"[{nus.min():g}, {nus.max():g}]" if nus.size else "[]"
        sups = ", ".join(f"sup|{q}|={self.sup(q):.4g}" for q in ("k", "k_nu") if q in self.quantities)
        return (f"KernelSolution(n={self.n}, nus={nus.size} in {span}, method={self.method!r}, "
                f"quantities={self.quantities}{', ' + sups if sups else ''})")

    def sup(self, name: str) -> float:
        """sup over the grid and all ν of |quantity|."""
        self._require(name)
        return float(np.max(np.abs(getattr(self, name))))

    def at(self, index: int) -> dict[str, np.ndarray]:
        """The arrays for the ``index``-th ν, as 1-D arrays keyed by name (plus ``x``)."""
        out = {"x": self.x}
        for q in QUANTITIES:
            out[q] = getattr(self, q)[index]
        return out


# ---------------------------------------------------------------------------
# Low-level FFT machinery (batched over the leading axis)
# ---------------------------------------------------------------------------


def _conv(a: np.ndarray, b: np.ndarray, length: int) -> np.ndarray:
    """First ``length`` terms of the discrete convolution Σ_j a_{i-j} b_j along the last axis."""
    size = sfft.next_fast_len(a.shape[-1] + b.shape[-1] - 1, real=True)
    fa = sfft.rfft(a, size, axis=-1)
    fb = sfft.rfft(b, size, axis=-1)
    return sfft.irfft(fa * fb, size, axis=-1)[..., :length]


def _trapezoid_ends(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """½(a_i b_0 + a_0 b_i): the trapezoid rule is h[(a⊛b)_i - this], ⊛ the discrete convolution."""
    return 0.5 * (a * b[..., :1] + a[..., :1] * b)


def trapezoid_convolution(a: np.ndarray, b: np.ndarray, h: float) -> np.ndarray:
    """Trapezoid rule for (a∗b)(x_i) = ∫₀^{x_i} a(x_i - y) b(y) dy on the grid x_i = i h."""
    return h * (_conv(a, b, a.shape[-1]) - _trapezoid_ends(a, b))


def series_reciprocal(c: np.ndarray) -> np.ndarray:
    """Coefficients of 1/c(z) mod z^N for each row of ``c`` (shape (m, N)), c_0 ≠ 0.

    Direct recursion for the first few terms, then Newton's iteration g ← g (2 - c g),
    which doubles the number of correct coefficients per step.
    """
    m, N = c.shape
    d = min(N, _NEWTON_DIRECT)
    g = np.zeros((m, d))
    inv0 = 1.0 / c[:, 0]
    g[:, 0] = inv0
    for i in range(1, d):
        g[:, i] = -inv0 * np.einsum("mj,mj->m", c[:, i:0:-1], g[:, :i])
    L = d
    while L < N:
        L2 = min(2 * L, N)
        # first L2 terms of (length-L2) x (length-L) products: no wrap-around for size >= L2 + L - 1
        size = sfft.next_fast_len(L2 + L - 1, real=True)
        Fg = sfft.rfft(g, size, axis=-1)
        e = -sfft.irfft(sfft.rfft(c[:, :L2], size, axis=-1) * Fg, size, axis=-1)[:, :L2]
        e[:, 0] += 2.0
        g = sfft.irfft(Fg * sfft.rfft(e, size, axis=-1), size, axis=-1)[:, :L2]
        L = L2
    return g


class _LowerToeplitzOperator:
    """The discretised operator (I - h·T(a)) of y = f + a∗y, inverted once, applied many times.

    All products use one FFT length L ≥ 2(n+1) - 1, so transforms of shared factors
    (the reciprocal series g, the samples of β) are computed once and reused.
    """

    def __init__(self, a: np.ndarray, h: float):
        self.a = a
        self.h = h
        n = a.shape[-1] - 1
        self.L = sfft.next_fast_len(2 * n + 1, real=True)
        c = -h * a[:, :n]
        c[:, 0] = 1.0 - 0.5 * h * a[:, 0]
        if np.any(c[:, 0] == 0.0):
            raise InputError("grid too coarse: 1 - h*beta(0)/2 vanishes; increase n")
        self.G = sfft.rfft(series_reciprocal(c), self.L, axis=-1)

    def fft(self, v: np.ndarray) -> np.ndarray:
        return sfft.rfft(v, self.L, axis=-1)

    def ifft(self, V: np.ndarray, length: int) -> np.ndarray:
        return sfft.irfft(V, self.L, axis=-1)[..., :length]

    def trapezoid(self, a: np.ndarray, FA: np.ndarray, b: np.ndarray, FB: np.ndarray) -> np.ndarray:
        """(a∗b) by the trapezoid rule, from the samples and their transforms."""
        return self.h * (self.ifft(FA * FB, a.shape[-1]) - _trapezoid_ends(a, b))

    def solve(self, f: np.ndarray) -> np.ndarray:
        """y with y_i - h[½ a_i y_0 + Σ_{j=1}^{i-1} a_{i-j} y_j + ½ a_0 y_i] = f_i."""
        n = f.shape[-1] - 1
        y = np.empty_like(f)
        y[:, 0] = f[:, 0]
        rhs = f[:, 1:] + 0.5 * self.h * self.a[:, 1:] * y[:, :1]
        y[:, 1:] = self.ifft(self.G * self.fft(rhs), n)
        return y


def _solve_on_grid(s: dict[str, np.ndarray], h: float, want: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Solve the kernel equations for sampled β, β_ν, β_x, β_xν (arrays (m, n+1))."""
    out: dict[str, np.ndarray] = {}
    beta = s["beta"]
    op = _LowerToeplitzOperator(beta, h)
    k = op.solve(-beta)
    out["k"] = k
    need_knu = any(q in want for q in ("k_nu", "k_xnu", "l_nu"))
    need_fk = need_knu or "k_x" in want or "k_xnu" in want
    Fk = op.fft(k) if need_fk else None
    if need_knu:
        Fbnu = op.fft(s["beta_nu"])
        out["k_nu"] = op.solve(-s["beta_nu"] + op.trapezoid(s["beta_nu"], Fbnu, k, Fk))
    if "k_x" in want or "k_xnu" in want:
        Fbx = op.fft(s["beta_x"])
    if "k_x" in want:
        out["k_x"] = -s["beta_x"] + beta[:, :1] * k + op.trapezoid(s["beta_x"], Fbx, k, Fk)
    if "k_xnu" in want:
        k_nu = out["k_nu"]
        Fknu = op.fft(k_nu)
        Fbxnu = op.fft(s["beta_xnu"])
        n1 = k.shape[-1]
        # β_xν∗k + β_x∗k_ν summed in the frequency domain: one inverse transform.
        conv = h * (
            op.ifft(Fbxnu * Fk + Fbx * Fknu, n1)
            - _trapezoid_ends(s["beta_xnu"], k)
            - _trapezoid_ends(s["beta_x"], k_nu)
        )
        out["k_xnu"] = -s["beta_xnu"] + s["beta_nu"][:, :1] * k + beta[:, :1] * k_nu + conv
    if "l" in want or "l_nu" in want:
        op_k = _LowerToeplitzOperator(k, h)
        l = op_k.solve(k)
        out["l"] = l
        if "l_nu" in want:
            k_nu = out["k_nu"]
            out["l_nu"] = op_k.solve(k_nu + op_k.trapezoid(k_nu, op_k.fft(k_nu), l, op_k.fft(l)))
    return {q: out[q] for q in want}


def kernel_from_samples(beta: np.ndarray, h: float) -> np.ndarray:
    """Fast path: k for β sampled on x_i = i h (array (m, n+1) or (n+1,)); same shape out."""
    b = np.asarray(beta, dtype=float)
    single = b.ndim == 1
    b2 = np.atleast_2d(b)
    if b2.shape[-1] < 3:
        raise InputError(f"beta samples need at least 3 grid points, got {b2.shape[-1]}")
    if not np.all(np.isfinite(b2)):
        raise InputError("beta samples contain NaN or inf")
    k = _LowerToeplitzOperator(b2, h).solve(-b2)
    return k[0] if single else k


def notebook_kernel(beta: np.ndarray, h: float) -> np.ndarray:
    """The paper notebook's recursion κ_i = h Σ_{m=1}^{i-1} κ_{i-m} β_m − β_i (κ_0 = −β_0), rows of ``beta``.

    A first-order rectangle rule that drops the m = 0 term, so it is shifted by one cell:
    κ_i ≈ k(x_i) only to O(h).  Kept to reproduce the notebook (its targets, its
    simulations); vectorised over rows, O(n²).
    """
    b = np.atleast_2d(np.asarray(beta, dtype=float))
    kappa = np.empty_like(b)
    kappa[:, 0] = -b[:, 0]
    for i in range(1, b.shape[1]):
        s = np.einsum("rj,rj->r", kappa[:, i - 1 : 0 : -1], b[:, 1:i]) if i > 1 else 0.0
        kappa[:, i] = h * s - b[:, i]
    return kappa


def solve_kernel_direct(beta: np.ndarray, h: float) -> np.ndarray:
    """O(n²) forward substitution of the same trapezoid scheme (reference for the FFT solve)."""
    b = np.atleast_2d(np.asarray(beta, dtype=float))
    m, n1 = b.shape
    k = np.empty_like(b)
    k[:, 0] = -b[:, 0]
    denom = 1.0 - 0.5 * h * b[:, 0]
    for i in range(1, n1):
        s = 0.5 * b[:, i] * k[:, 0] + np.einsum("mj,mj->m", b[:, i - 1 : 0 : -1], k[:, 1:i])
        k[:, i] = (-b[:, i] + h * s) / denom
    return k


# ---------------------------------------------------------------------------
# Public entry point
# ---------------------------------------------------------------------------


def _check_inputs(plant: Plant, nus, n: int) -> np.ndarray:
    if not isinstance(plant, Plant):
        raise InputTypeError(f"plant must be a workbench.plants.Plant, got {type(plant).__name__}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise InputError(f"n must be an integer >= 2 (grid x_i = i/n), got {n!r}")
    nus = np.atleast_1d(np.asarray(nus, dtype=float))
    if nus.ndim != 1 or nus.size == 0:
        raise InputError("nus must be a non-empty 1-D array of scheduling values")
    if not np.all(np.isfinite(nus)):
        raise InputError("nus must be finite (got NaN or inf)")
    return nus


def _sample(plant: Plant, n: int, nus: np.ndarray) -> dict[str, np.ndarray]:
    return plant.samples(np.arange(n + 1) / n, nus)


class NotConverged(InputError, RuntimeError):
    """The reference mode did not reach the requested tolerance: the request (tol, n) was too
    strict for this β — a bad input (CLI exit 3), and a ``RuntimeError`` as before."""


def solve_kernel(
    plant: Plant,
    nus,
    n: int = 1000,
    *,
    method: str = "fft",
    tol: float = 1e-12,
    max_levels: int = 9,
    quantities: tuple[str, ...] = QUANTITIES,
    error_estimate: bool = False,
) -> KernelSolution:
    """Solve eq. `kernel` and the derivative / inverse equations for every ν in ``nus``.

    ``method="fft"``: second-order trapezoid scheme on x_i = i/n, FFT-based Toeplitz solve.
    ``error_estimate=True`` adds the O(h²) estimate from a second solve on n/2 (n even).
    ``method="reference"``: Romberg extrapolation over n, 2n, 4n, ... (up to
    ``max_levels`` grids) until the estimated sup error of every quantity is ≤ ``tol``
    (absolute, scaled by max(1, sup|quantity|)); raises if that is not reached.

    Parameters
    ----------
    plant : Plant
    nus : float or array_like
        The scheduling values ν.
    n : int, optional
        Grid x_i = i/n (default 1000).
    method : {"fft", "reference"}, optional
    tol : float, optional
        Target sup error of ``method="reference"`` (default 1e-12).
    max_levels : int, optional
        Romberg levels of ``method="reference"`` (default 9).
    quantities : tuple of str, optional
        Which of ``k, k_nu, k_x, k_xnu, l, l_nu`` to solve for (the others hold NaN).
    error_estimate : bool, optional
        Also estimate each quantity's sup error (``method="fft"``).

    Returns
    -------
    KernelSolution
        Arrays of shape (len(nus), n+1) per quantity, on ``x``.

    Raises
    ------
    InputError
        On a bad argument, or when ``method="reference"`` does not reach ``tol``.
    """
    nus = _check_inputs(plant, nus, n)
    bad = [q for q in quantities if q not in QUANTITIES]
    if bad:
        raise InputError(f"unknown kernel quantities {bad}; expected a subset of {QUANTITIES}")
    x = np.arange(n + 1) / n
    if method == "fft":
        res = _solve_on_grid(_sample(plant, n, nus), 1.0 / n, quantities)
        est = {}
        if error_estimate:
            if n % 2:
                raise InputError("error_estimate needs an even n")
            coarse = _solve_on_grid(_sample(plant, n // 2, nus), 2.0 / n, quantities)
            est = {q: float(np.max(np.abs(res[q][:, ::2] - coarse[q]))) / 3.0 for q in quantities}
    elif method == "reference":
        res, est = _romberg(plant, nus, n, tol, max_levels, quantities)
    else:
        raise InputError(f"unknown method {method!r}; expected 'fft' or 'reference'")
    arrays = {q: res.get(q, np.full((nus.size, n + 1), np.nan)) for q in QUANTITIES}
    return KernelSolution(x=x, nus=nus, method=method, error_estimate=est, quantities=tuple(quantities), **arrays)


def _romberg(plant, nus, n, tol, max_levels, quantities):
    """Richardson extrapolation of the trapezoid solution (error expansion in h², h⁴, ...)."""
    if not (tol > 0 and np.isfinite(tol)):
        raise InputError(f"tol must be a positive number, got {tol!r}")
    if tol < _ROUNDING_FLOOR:
        raise InputError(f"tol = {tol:g} is below the reference mode's rounding floor {_ROUNDING_FLOOR:.3g} "
                         "(64 ulp, relative): no number of levels can reach it")
    if max_levels < 2:
        raise InputError("max_levels must be >= 2")
    table: list[dict[str, list[np.ndarray]]] = []
    est: dict[str, float] = {}
    for level in range(max_levels):
        m = n * 2**level
        sol = _solve_on_grid(_sample(plant, m, nus), 1.0 / m, quantities)
        row = {q: [sol[q][:, :: 2**level]] for q in quantities}
        if table:
            prev = table[-1]
            for q in quantities:
                for order in range(1, level + 1):
                    fine, coarse = row[q][order - 1], prev[q][order - 1]
                    row[q].append(fine + (fine - coarse) / (4.0**order - 1.0))
        table.append(row)
        if level >= 2:
            scale = {q: max(1.0, float(np.max(np.abs(row[q][-1])))) for q in quantities}
            # last Romberg correction, floored at the rounding level of the FFT solves
            est = {
                q: max(float(np.max(np.abs(row[q][-1] - row[q][-2]))), _ROUNDING_FLOOR * scale[q])
                for q in quantities
            }
            if all(est[q] <= tol * scale[q] for q in quantities):
                return {q: row[q][-1] for q in quantities}, est
    worst = max(est, key=lambda q: est[q])
    raise NotConverged(
        f"reference kernel did not reach tol={tol:g} with {max_levels} levels "
        f"(finest n={n * 2 ** (max_levels - 1)}); worst quantity {worst}: estimated error {est[worst]:.3g}; "
        "loosen the tolerance or refine the starting grid n"
    )


def notebook_loop(beta: np.ndarray, h: float) -> np.ndarray:
    """The notebook's kernel loop as published, for timing the paper's "analytical" column:
    κ_i = h·Σ_{m=1}^{i-1} κ_{i-m} β_m − β_i, each sum Python's built-in ``sum`` over a numpy
    slice (first order, the j = 0 term dropped; :func:`notebook_kernel` is the same recursion
    vectorised)."""
    n1 = len(beta)
    k = np.zeros(n1)
    k[0] = -beta[0]
    for i in range(1, n1):
        k[i] = h * sum(k[i - 1 : 0 : -1] * beta[1:i]) - beta[i]
    return k
