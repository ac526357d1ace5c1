r"""Rigorous enclosures of the gain-scheduled kernel k(x, ν) and its partial derivatives.

The kernel solves, for every ν (eq. `kernel`),

    k(x, ν) = −β(x, ν) + ∫₀ˣ β(x − y, ν) k(y, ν) dy,        x ∈ [0, 1].

:func:`kernel_points` returns guaranteed enclosures (rounding included) of
∂_x^a ∂_ν^b k at the points of a tensor grid, :func:`kernel_cells` over the cells of a
tensor grid.  β enters as a :class:`PolynomialBeta`: a polynomial β_P in x whose
coefficients are computable at any ν (an ``arb`` point or ball, with derivatives in ν via
truncated power series), together with rigorous bounds on β − β_P.

Method and soundness
====================

Notation.  Fix a centre ν_c and let t = ν − ν_c.  R_L = ℝ[t]/(t^L) with the weighted norm
‖Σ c_b t^b‖_ρ = Σ_b ρ^b |c_b| (ρ > 0) is a commutative Banach algebra: the truncated
Cauchy product only drops non-negative terms of the full one, so ‖fg‖_ρ ≤ ‖f‖_ρ ‖g‖_ρ.
Write f(x) := f(x, ν_c + t) mod t^L for any smooth f; then [t^b] f = ∂_ν^b f(x, ν_c)/b!,
and the kernel equation holds in R_L: k = −β + β∗k (convolution in x).  All bounds below
are sup-norms over x ∈ [0, 1] of ‖·‖_ρ; a bound E on ‖g(x)‖_ρ gives |∂_ν^b g| ≤ b! E ρ^{-b}
for every ρ, and we take the best ρ of a grid.

Lemma G (Volterra derivative bound).  If u = β∗u + f on [0, 1] in R_L, with
sup‖β^{(j)}‖ ≤ S_j, ‖β^{(i)}(0)‖ ≤ Z_i, sup‖f^{(j)}‖ ≤ F_j (derivatives in x), then
    U_0 := F_0 e^{S_0} ≥ sup‖u‖,   U_j := F_j + Σ_{i<j} Z_i U_{j−1−i} + S_j U_0 ≥ sup‖u^{(j)}‖.
Proof: Gronwall on ‖u(x)‖ ≤ F_0 + S_0 ∫₀ˣ ‖u‖ (submultiplicativity), and the exact formula
(β∗u)^{(j)} = Σ_{i<j} β^{(i)}(0) u^{(j−1−i)}(x) + β^{(j)}∗u  (x ≤ 1).  If moreover
u^{(i)}(0) = 0 for i < j, then (β∗u)^{(j)} = β∗u^{(j)} and Gronwall gives U_j ≤ F_j e^{S_0}.

Step 1 (exact Taylor coefficients of k_P).  For β_P = Σ_{i≤J} a_i x^i (a_i ∈ R_L) the
kernel k_P of β_P is entire in x and its Taylor coefficients κ_n satisfy (from
∫₀ˣ (x−y)^i y^j dy = x^{i+j+1} i! j!/(i+j+1)!) the Borel-transformed relation
K̂ = −Â + z Â K̂ with Â = Σ i! a_i z^i, K̂ = Σ n! κ_n z^n, i.e. K̂ = −Â/(1 − zÂ): one
power-series division per t-order (ball arithmetic, ``arb_series``), giving κ_0..κ_N.
Step 2 (truncation).  k_N := Σ_{n≤N} κ_n x^n has residual r := k_N + β_P − β_P∗k_N, an
exact polynomial with only degrees N < n ≤ N+J+1 (n! r_n = Â_n − [z^{n−1}](Â K̂_N)),
enclosed in balls because every κ_n ball contains the exact value.  e := k_P − k_N solves
e = β_P∗e − r with e = O(x^{N+1}); Lemma G (both forms) with F_j = Σ_n ‖r_n‖ n!/(n−j)!
bounds every x-derivative of e.
Step 3 (approximation of β).  With δβ = β − β_P, sup‖∂_x^j δβ‖_ρ ≤ η_j(ρ) (supplied by the
β family, proved there), δk := k − k_P solves δk = β∗δk + f, f = −δβ + δβ∗k_P, and
f^{(j)} = −δβ^{(j)} + Σ_{i<j} δβ^{(i)}(0) k_P^{(j−1−i)} + δβ^{(j)}∗k_P, so
F_j = η_j + Σ_{i<j} η_i K_{j−1−i} + η_j K_0 where K_j ≥ sup‖k_P^{(j)}‖ (from k_N plus
Step 2); Lemma G with the true β (S_j = bound(β_P) + η_j, Z_i likewise) bounds δk.
Sup-norms of polynomials are bounded by the sum of the absolute values of their
coefficients in the shifted Chebyshev basis T*_k(x) = T_k(2x − 1) (|T*_k| ≤ 1 on [0, 1]);
a family may supply a sharper analytic bound for sup‖β‖_ρ.
Step 4 (floating-point evaluation).  Each ∂_x^a [t^b] k_N is converted (exactly, in balls)
to the T* basis, truncated where the tail is negligible and rounded to float64 with the
dropped/rounded part bounded (:func:`.series.round_cheb`), and evaluated by Clenshaw
in float64 with a proved running error bound (:func:`.series.clenshaw`).  The
enclosure is value ± (Clenshaw error + conversion error + kernel error of Steps 2–3),
scaled by b! and rounded outward.
Cells.  For a ν-cell [ν_c − h, ν_c + h] Taylor's theorem in ν gives, with c_m := [t^m]k,
    c_b(x, ν) = Σ_{j<L−b} C(b+j, b) c_{b+j}(x, ν_c) s^j + C(L, b) c_L(x, ξ) s^{L−b},
|s| ≤ h.  The c_{b+j}(·, ν_c) come from the point model at ν_c (length L); c_L over the
whole cell is bounded a priori by Lemma G for k = −β + β∗k itself in R_{L+1} (F = S),
with the β bounds taken over the ν-ball: |∂_x^a c_L| ≤ U_a(ρ) ρ^{−L}.  In x, over
[x_c − w, x_c + w]: g(x) ∈ g(x_c) ± (|g'(x_c)| w + |g''(x_c)| w²/2 + sup|g'''| w³/6) for
the polynomial part g (its derivatives are exact polynomials with rigorous float forms),
plus the uniform kernel error.  Large cells are split internally and the pieces united.

Anchored models (opt-in, :func:`use_anchors`).  A model costs ~70 ms (Steps 1–3 in Arb), and a
branch and bound asks for one at every new ν-centre.  With anchors of spacing Δ (a power of two)
only the lattice points ν_A ∈ Δℤ get a model of their own (length L_A = :data:`ANCHOR_L`); any
other ν = ν_A + s, |s| ≤ Δ/2, gets the Taylor shift of its nearest anchor's model (≈ 1 ms):
    c_m(x, ν) = Σ_{j<L_A−m} C(m+j, m) c_{m+j}(x, ν_A) s^j + C(L_A, m) c_{L_A}(x, ξ) s^{L_A−m},
m < L = :data:`ANCHORED_L` (Taylor in ν with Lagrange remainder, for every x and x-derivative).
The polynomial part of the shifted model is g_m = Σ_j w_j P_{m+j} (w_j = C(m+j, m) s^j, exact in
rationals; P the anchor's exact polynomials), stored as the float combination of the anchor's
float T*-forms; its representation error adds the anchor's, weighted by |w_j|, the error of
rounding w_j, and γ_{2L_A} Σ|ŵ_j||G| for the float combination; its kernel error adds the
anchor's kernel errors weighted by |w_j| and C(L_A, m)|s|^{L_A−m} R_a, with R_a the a-priori
bound of |∂_x^a c_{L_A}| over |ξ − ν_A| ≤ Δ/2 (the cell remainder below).  Every shifted model
has the same lengths (L, :data:`ANCHORED_A_POLY`, :data:`ANCHORED_A_KER`) whatever was asked, so
an enclosure does not depend on which models were built before (a Dask worker gets the same
floats as the client).  A ν whose shift remainder at a point order (m ≤ 2, a ≤ 2) would exceed
:data:`ANCHOR_TAIL_TOL` × (1 + sup) gets a model of its own instead (a strongly ν-dependent β).
With L_A = 12, Δ = 2^-8 the remainder is below 1e-12 for m ≤ 2, a ≤ 2 on the paper's plant: far
below the errors a certificate bounds.

No a-priori bound of the Lemma-1 type enters a point value: the Gronwall factors e^{S_0}
(≈ e^{7.5} for the paper's plant) only multiply the residual (≈ 1e-40) and η (≈ 1e-25).
They do enter the ν-Taylor remainder of a cell (Lemma G for c_L), which is why ν-cells are
split to width ≤ ``max_nu_width`` (remainder ∝ h^{L−b}).

API
===
* :class:`PolynomialBeta` and the constructors :func:`chebyshev_polynomial_beta`,
  :func:`exponential_polynomial_beta`, :func:`polynomial_beta` (plain parameters);
  ``pb.eta[(a, b)]`` gives sup_D |∂_x^a ∂_ν^b (β − β_P)| bounds.
* :func:`kernel_points` (pb, xs, nus, orders) → {(a, b): (lo, hi)}, arrays (len(nus), len(xs)).
* :func:`kernel_cells` (pb, x_edges, nu_edges, orders) → {(a, b): (lo, hi)}, arrays
  (n_nu_cells, n_x_cells).
Per-ν models are cached on the PolynomialBeta object (reused across calls).
* :func:`use_anchors` (pb, spacing) turns on anchored models (see above) for that object.
"""


from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Iterable

import numpy as np
from flint import arb, arb_poly, arb_series

from ..arith.floats import ETA, gamma_up, mm_upper, next_up, outward, scale_interval, up_sum
from ..arith.arb_float import upper, working_precision
from .series import cheb01_derivative, cheb_abs_sum, clenshaw, mono_to_cheb01, round_cheb
from .kernel_beta import ALL_ORDERS, CELL_ORDERS, POINT_ORDERS, PolynomialBeta, _RHO_CELL, _RHO_POINT


@dataclass
class _Model:
    """Float representation of c_b(x) = [t^b] k(x, ν + t), b < L, at one ν.

    For b < L and a ≤ a_poly: G[b][a] float T*-coefficients of ∂_x^a [t^b] k_N, conv[b][a] the
    bound on sup_[0,1] of their representation error, sup[b][a] ≥ sup_[0,1] |∂_x^a [t^b] k_N|,
    lip[b][a] ≥ Σ k²|G_k| (for Clenshaw's argument error).  ker[b][a] (a ≤ a_ker) ≥
    sup_[0,1] |∂_x^a [t^b] (k − k_N)| (Steps 2–3).  diag: diagnostics.
    """

    nu: float
    L: int
    a_poly: int
    a_ker: int
    G: list
    conv: np.ndarray
    sup: np.ndarray
    lip: np.ndarray
    ker: np.ndarray
    diag: dict = field(default_factory=dict)


def _beta_bounds(pb: PolynomialBeta, P, nu_ball: arb, a_max: int, rhos: Iterable[float], etas: dict):
    """S[ρ][a] ≥ sup_x ‖∂_x^a β(x)‖_ρ and Z[ρ][i] ≥ ‖∂_x^i β(0)‖_ρ (true β, in R_L), a, i ≤ a_max.

    β_P part: Chebyshev-coefficient sums of ∂_x^a [t^b] β_P, plus η_a(ρ) for β − β_P.
    """
    L = len(P)
    J1 = pb.degree + 1
    cheb = mono_to_cheb01(P, J1)
    sb = []  # sb[b][a]
    for b in range(L):
        c = cheb[b]
        row = []
        for a in range(a_max + 1):
            row.append(cheb_abs_sum(c))
            c = cheb01_derivative(c)
        sb.append(row)
    zb = [[(P[b][i] * arb.fac_ui(i)).abs_upper() if i < J1 else arb(0) for i in range(a_max + 1)] for b in range(L)]
    S, Z = {}, {}
    for r in rhos:
        rho = arb(r)
        eta = etas[r]
        Sa, Za = [], []
        for a in range(a_max + 1):
            s = sum((rho**b * sb[b][a] for b in range(L)), arb(0)) + eta[a]
            if a == 0 and pb.norm0_fn is not None:
                # valid for β_P as well as β: ‖β_P‖ ≤ ‖β‖ + ‖δβ‖
                s = arb.min(s.upper(), (pb.norm0_fn(rho, nu_ball) + eta[0]).upper())
            Sa.append(s.upper())
            Za.append((sum((rho**b * zb[b][a] for b in range(L)), arb(0)) + eta[a]).upper())
        S[r], Z[r] = Sa, Za
    return S, Z


def _lemma_g(F, S, Z, n):
    """U_0 = F_0 e^{S_0}, U_j = F_j + Σ_{i<j} Z_i U_{j−1−i} + S_j U_0 (j < n), all arb upper bounds."""
    U = [(F[0] * S[0].exp()).upper()]
    for j in range(1, n):
        u = F[j] + S[j] * U[0]
        for i in range(j):
            u += Z[i] * U[j - 1 - i]
        U.append(u.upper())
    return U


def _kernel_series(P, N: int):
    """κ[b][n] (n ≤ N) and residual coefficients r[b][n] (N < n ≤ N+J+1), b < L, in balls."""
    L = len(P)
    J1 = len(P[0])
    n1 = N + 1
    Ahat = [arb_series([P[b][i] * arb.fac_ui(i) if i < J1 else arb(0) for i in range(min(J1, n1))], prec=n1) for b in range(L)]
    z = arb_series([arb(0), arb(1)], prec=n1)
    zA = [z * Ah for Ah in Ahat]
    E0 = 1 / (1 - zA[0])
    Khat = [-Ahat[0] * E0]
    for b in range(1, L):
        acc = -Ahat[b]
        for i in range(1, b + 1):
            acc = acc + zA[i] * Khat[b - i]
        Khat.append(E0 * acc)
    fac = [arb.fac_ui(n) for n in range(N + J1 + 2)]
    kappa = [[Khat[b][n] / fac[n] for n in range(n1)] for b in range(L)]
    # residual: n! r_n = Â_n − [z^{n−1}] Σ_i Â_i K̂_{b−i}  for n > N (full products, arb_poly)
    Apoly = [arb_poly([P[b][i] * fac[i] for i in range(J1)]) for b in range(L)]
    Kpoly = [arb_poly([Khat[b][n] for n in range(n1)]) for b in range(L)]
    resid = []
    for b in range(L):
        prod = arb_poly([])
        for i in range(b + 1):
            prod = prod + Apoly[i] * Kpoly[b - i]
        rb = []
        for n in range(n1, N + J1 + 1):
            an = P[b][n] * fac[n] if n < J1 else arb(0)
            rb.append((n, (an - prod[n - 1]) / fac[n]))
        resid.append(rb)
    return kappa, resid


def _build_model(pb: PolynomialBeta, nu: float, L: int, a_poly: int, a_ker: int, N: int | None = None) -> _Model:
    """The rigorous float model of [t^b] ∂_x^a k at ν (see the module docstring)."""
    J = pb.degree
    pb.check_nu_terms(L)
    if N is None:
        N = max(J + 24, 2 * a_poly + 20, 48)
    a_ker = min(a_ker, a_poly)
    for _attempt in range(6):
        cap = N + J + 8
        with working_precision(pb.prec, cap):
            nu_a = arb(nu)
            P = pb.monomials(nu_a, L)
            kappa, resid = _kernel_series(P, N)
            # Chebyshev form of k_N's t-coefficients and their x-derivatives
            cheb = mono_to_cheb01(kappa, N + 1)
            chebd = []  # chebd[b][a]
            for b in range(L):
                c = cheb[b]
                row = [c]
                for a in range(a_poly):
                    c = cheb01_derivative(c)
                    row.append(c)
                chebd.append(row)
            ksum = [[cheb_abs_sum(chebd[b][a]) for a in range(a_ker + 1)] for b in range(L)]
            # residual sums f[b][a] = Σ_n |r_n| n!/(n−a)!
            fres = [
                [sum(((rv.abs_upper() * arb.fac_ui(n) / arb.fac_ui(n - a)) for n, rv in resid[b]), arb(0)).upper() for a in range(a_ker + 1)]
                for b in range(L)
            ]
            etas = pb._eta_table((float(nu), 0.0), a_ker, nu_a, _RHO_POINT)
            S, Z = _beta_bounds(pb, P, nu_a, a_ker, _RHO_POINT, etas)
            best = np.full((L, a_ker + 1), np.inf)
            best_res = np.inf
            for r in _RHO_POINT:
                rho = arb(r)
                Sr, Zr = S[r], Z[r]
                F = [sum((rho**b * fres[b][a] for b in range(L)), arb(0)) for a in range(a_ker + 1)]
                Ug = _lemma_g(F, Sr, Zr, a_ker + 1)
                e0 = Sr[0].exp()
                Ures = [arb.min(Ug[a], (F[a] * e0).upper()) for a in range(a_ker + 1)]
                E = list(Ures)
                if not pb.exact:
                    eta = etas[r]
                    K = [(sum((rho**b * ksum[b][a] for b in range(L)), arb(0)) + Ures[a]).upper() for a in range(a_ker + 1)]
                    Fd = []
                    for a in range(a_ker + 1):
                        f = eta[a] + eta[a] * K[0]
                        for i in range(a):
                            f += eta[i] * K[a - 1 - i]
                        Fd.append(f)
                    Ud = _lemma_g(Fd, Sr, Zr, a_ker + 1)
                    E = [Ures[a] + Ud[a] for a in range(a_ker + 1)]
                for b in range(L):
                    for a in range(a_ker + 1):
                        best[b, a] = min(best[b, a], upper(E[a] / rho**b))
                best_res = min(best_res, upper(Ures[a_ker]))
            scale = 1.0 + max(upper(ksum[b][a]) for b in range(L) for a in range(a_ker + 1))
            if best_res <= 1e-20 * scale or _attempt == 5:
                # rigorous float forms
                D1 = 0
                Gs, conv, sup, lip = [], np.zeros((L, a_poly + 1)), np.zeros((L, a_poly + 1)), np.zeros((L, a_poly + 1))
                for b in range(L):
                    row = []
                    for a in range(a_poly + 1):
                        g, eps = round_cheb(chebd[b][a])
                        row.append(g)
                        conv[b, a] = eps
                        sup[b, a] = float(up_sum(np.sum(np.abs(g)) + eps))
                        lip[b, a] = float(up_sum(np.abs(g) @ (np.arange(g.size, dtype=float) ** 2)))
                        D1 = max(D1, g.size)
                    Gs.append(row)
                diag = {"N": N, "J": J, "prec": pb.prec, "residual_bound": best_res, "max_degree": D1 - 1}
                return _Model(nu=float(nu), L=L, a_poly=a_poly, a_ker=a_ker, G=Gs, conv=conv, sup=sup, lip=lip, ker=best, diag=diag)
        N = int(N * 1.5) + 10
    raise AssertionError("unreachable")


def _cell_remainder(pb: PolynomialBeta, nu_c: float, nu_h: float, L: int, a_max: int) -> np.ndarray:
    """R[a] ≥ sup_{x∈[0,1], |ν−nu_c|≤nu_h} |∂_x^a [t^L] k(x, ν + t)|, a ≤ a_max (a priori, Lemma G in R_{L+1})."""
    pb.check_nu_terms(L + 1)
    with working_precision(pb.prec, 64):
        ball = arb(nu_c) + arb(0, nu_h)
        P = pb.monomials(ball, L + 1)
        etas = pb._eta_table((float(nu_c), float(nu_h)), a_max, ball, _RHO_CELL)
        S, Z = _beta_bounds(pb, P, ball, a_max, _RHO_CELL, etas)
        best = np.full(a_max + 1, np.inf)
        for r in _RHO_CELL:
            U = _lemma_g(S[r], S[r], Z[r], a_max + 1)  # k = −β + β∗k: F = S
            for a in range(a_max + 1):
                best[a] = min(best[a], upper(U[a] / arb(r) ** L))
    return best


# ---------------------------------------------------------------------------
# Anchored models: the Taylor shift of a lattice model (module docstring)
# ---------------------------------------------------------------------------

ANCHOR_L = 12  # ν-Taylor length of an anchor's own model
ANCHORED_L = 8  # ... and of every model shifted from it (remainder O(s^{ANCHOR_L − m}))
ANCHORED_A_POLY = 6  # x-derivative orders of the polynomial part: kernel_cells' a ≤ 3, plus 3
ANCHORED_A_KER = 3  # x-derivative orders of the kernel error bound
# ... with ``use_anchors(x_order=4)`` (the certifier's third-order Taylor form): 7 and 4
ANCHOR_X_ORDERS = (3, 4)
DEFAULT_ANCHOR_SPACING = 2.0**-8
ANCHORED_CELL_H = 2.0**-11  # ν-pieces of half-width up to this take their anchor's cell remainder
ANCHOR_TAIL_TOL = 1e-12  # a shift whose Taylor remainder at a point order exceeds this × (1 + sup) is not taken


def use_anchors(pb: PolynomialBeta, spacing: float = DEFAULT_ANCHOR_SPACING, tail_tol: float = ANCHOR_TAIL_TOL,
                x_order: int = ANCHORED_A_KER) -> None:
    """Serve every ν of ``pb`` from the anchored model of its nearest lattice point ν_A ∈ spacing·ℤ.

    ``spacing``: a power of two in (0, 1/8].  ``tail_tol``: a ν whose shift remainder at a point
    order exceeds tail_tol × (1 + sup) gets its own model (``inf``: always shift; for tests).
    ``x_order`` (3 or 4): the highest x-order served from anchored models; every model then has
    the canonical lengths a_poly = x_order + 3, a_ker = x_order (3: the lengths of certificates
    made with the second-order Taylor form, which must replay to the bit; 4: cells of x-order 4).
    Refused for a β whose η covers fewer than ANCHOR_L + 1 ν-orders (``nu_terms``), and on an
    object that already holds models (their enclosures would mix with the anchored ones, and
    depend on the order of the calls).
    """
    spacing = float(spacing)
    m, e = math.frexp(spacing)
    if not (math.isfinite(spacing) and 0 < spacing <= 0.125 and m == 0.5):
        raise ValueError(f"anchor spacing must be a power of two in (0, 1/8], got {spacing!r}")
    pb.check_nu_terms(ANCHOR_L + 1)
    if pb._models:
        raise ValueError("use_anchors: this PolynomialBeta already holds models; turn anchors on before the first call")
    if not tail_tol > 0:
        raise ValueError(f"tail_tol must be > 0, got {tail_tol!r}")
    if x_order not in ANCHOR_X_ORDERS:
        raise ValueError(f"x_order must be one of {ANCHOR_X_ORDERS}, got {x_order!r}")
    pb.anchor_spacing = spacing
    pb.anchor_tail_tol = float(tail_tol)
    pb.anchor_a_ker = int(x_order)
    pb.anchor_a_poly = int(x_order) + 3


def anchor_of(nu: float, spacing: float) -> float:
    """The lattice point nearest ν (ν/spacing and the product are exact: spacing is a power of two)."""
    return float(round(nu / spacing)) * spacing


def _anchor_stack(A: _Model) -> np.ndarray:
    """The anchor's float T*-forms as one zero-padded array GA[r, a, k] (rows r < A.L, a ≤ A.a_poly)."""
    D = max(g.size for row in A.G for g in row)
    GA = np.zeros((A.L, A.a_poly + 1, D))
    for r, row in enumerate(A.G):
        for a, g in enumerate(row):
            GA[r, a, : g.size] = g
    return GA


def _shift_weights(s_exact: Fraction, L: int, LA: int):
    """Ŵ[m, r] = fl(C(r, m) s^{r−m}) (r ≥ m, else 0), |W| rounded up, and |W − Ŵ| rounded up:
    the shift's weights (exact in rationals, s is dyadic), m < L, r < LA."""
    W = np.zeros((L, LA))
    W_abs = np.zeros((L, LA))
    W_err = np.zeros((L, LA))
    for m in range(L):
        for r in range(m, LA):
            v = math.comb(r, m) * s_exact ** (r - m)
            f = float(v)
            W[m, r] = f
            W_abs[m, r] = abs(f) if Fraction(f) == v else math.nextafter(abs(f), math.inf)
            d = abs(Fraction(f) - v)
            W_err[m, r] = 0.0 if d == 0 else math.nextafter(float(d), math.inf)
    return W, W_abs, W_err


def _shifted_model(nu: float, anchor: float, s_exact: Fraction, A: _Model, GA: np.ndarray, R: np.ndarray) -> _Model:
    """The model at ν = anchor + s (``s_exact`` = ν − anchor in rationals) from the anchor's model A (length A.L; ``GA`` its
    :func:`_anchor_stack`) and R[a] ≥ sup over x ∈ [0, 1], |ξ − anchor| ≤ |s| of
    |∂_x^a c_{A.L}(x, ξ)| (module docstring).  Products of non-negative matrices by
    :func:`.mm_upper` (A2), the float combination's own rounding by γ_{2·A.L} (A2) per coefficient."""
    L, LA, P, D = ANCHORED_L, A.L, A.a_poly + 1, GA.shape[2]
    W, W_abs, W_err = _shift_weights(s_exact, L, LA)
    G2 = GA.reshape(LA, P * D)
    acc = (W @ G2).reshape(L, P, D)  # the shifted model's float T*-forms
    acc_abs = mm_upper(np.abs(W), np.abs(G2)).reshape(L, P, D)  # ≥ Σ_r |ŵ_mr| |G_rk|
    rounding = next_up(gamma_up(2 * LA) * mm_upper(acc_abs.reshape(L * P, D), np.ones((D, 1))).reshape(L, P)
                       + 2 * LA * D * ETA)
    conv = up_sum(mm_upper(W_abs, A.conv) + mm_upper(W_err, A.sup) + rounding)
    sup = mm_upper(W_abs, A.sup)
    k2 = (np.arange(D, dtype=float) ** 2).reshape(D, 1)
    lip = mm_upper(np.abs(acc).reshape(L * P, D), k2).reshape(L, P)
    tail = np.array([math.nextafter(float(math.comb(LA, m) * abs(s_exact) ** (LA - m)), math.inf) for m in range(L)])
    ker = up_sum(mm_upper(W_abs, A.ker) + next_up(tail[:, None] * R[None, :]))
    Gs = [[acc[m, a] for a in range(P)] for m in range(L)]
    diag = dict(A.diag) | {"anchor": anchor, "shift": float(s_exact)}
    return _Model(nu=float(nu), L=L, a_poly=A.a_poly, a_ker=A.a_ker, G=Gs, conv=np.asarray(conv), sup=np.asarray(sup),
                  lip=np.asarray(lip), ker=np.asarray(ker), diag=diag)


def _anchored_model(pb: PolynomialBeta, nu: float) -> _Model:
    """The model at ν under :func:`use_anchors`: the anchor's own (ν on the lattice), or its shift."""
    spacing = pb.anchor_spacing
    anchor = anchor_of(nu, spacing)
    A, GA = _anchor_entry(pb, anchor)
    if nu == anchor:
        return A
    R = _remainder(pb, anchor, 0.5 * spacing, ANCHOR_L, pb.anchor_a_ker)  # 0.5·spacing ≥ |ν − anchor|, exact
    # the shift's remainder at the point orders (ν-order m ≤ 2, x-order a ≤ 2) must stay below
    # ANCHOR_TAIL_TOL × (1 + the anchor's sup): else this ν gets a model of its own (a rule of ν
    # alone, so the enclosures still do not depend on the order of the calls)
    s_exact = Fraction(nu) - Fraction(anchor)
    for m in range(3):
        tail = float(math.comb(ANCHOR_L, m) * abs(s_exact) ** (ANCHOR_L - m))
        if np.any(tail * R[:3] > pb.anchor_tail_tol * (1.0 + A.sup[m, :3])):
            return _build_model(pb, nu, ANCHORED_L, pb.anchor_a_poly, pb.anchor_a_ker)
    return _shifted_model(nu, anchor, s_exact, A, GA, R)


def _anchor_entry(pb: PolynomialBeta, anchor: float) -> tuple:
    """(the anchor's own model, its stacked Chebyshev form), built once per lattice point at the
    canonical lengths (a function of the anchor alone: :func:`.kernel_provider._share_anchor_models`)."""
    got = pb._anchor_models.get(anchor)
    if got is None:
        A = _build_model(pb, anchor, ANCHOR_L, pb.anchor_a_poly, pb.anchor_a_ker)
        got = pb._anchor_models[anchor] = (A, _anchor_stack(A))
    return got


def prepare_cells(pb: PolynomialBeta, nu_edges, orders=CELL_ORDERS, *, deadline: float | None = None,
                  L: int = 8, max_nu_width: float = 0.004, progress=None) -> tuple[int, int]:
    """Build, before :func:`kernel_cells` on the cells with these ν-edges, the anchor models and
    cell remainders it will take, stopping at ``deadline`` (a ``time.perf_counter()`` value);
    (ν-pieces prepared, ν-pieces in all).  ``progress(done, total)`` after each piece.

    What makes a certification's first cell grid expensive is this part (about 0.1–0.2 s per
    ν-piece of width ≤ ``max_nu_width``: 175 of them on a family box's widened range), and a
    budget must be able to end inside it (issue 42).  Only the caches whose entries are functions
    of their keys are filled — the anchors' own models (:func:`_anchor_entry`) and the Lemma-G
    remainders (:func:`_remainder`) — never the per-ν models, whose reuse depends on the order of
    the calls: so the enclosures :func:`kernel_cells` then returns are the ones it returns without
    this call, bit for bit.  Nothing is prepared (0, 0) without anchors (:func:`use_anchors`)."""
    if pb.anchor_spacing is None:
        return 0, 0
    orders = _check_orders(orders, ALL_ORDERS)
    amax = max(a for a, _ in orders)
    _check_x_order(pb, amax)
    _, nu_edges = _checked_edges(np.array([0.0, 1.0]), nu_edges)
    nu_c, nu_h, _ = _split(nu_edges, max_nu_width)
    total = int(nu_c.size)
    for done, (c, h) in enumerate(zip(nu_c, nu_h)):
        if deadline is not None and time.perf_counter() >= deadline:
            return done, total
        c = float(c)
        if _served_by_anchors(pb, c, L, amax + 3, amax):  # as kernel_cells' _get_model takes it
            anchor = anchor_of(c, pb.anchor_spacing)
            _anchor_entry(pb, anchor)
            if c != anchor:  # the shift's remainder (:func:`_anchored_model`)
                _remainder(pb, anchor, 0.5 * pb.anchor_spacing, ANCHOR_L, pb.anchor_a_ker)
        _cell_remainder_cached(pb, c, float(h), L, amax)
        if progress is not None:
            progress(done + 1, total)
    return total, total


def _remainder(pb: PolynomialBeta, c: float, h: float, L: int, amax: int) -> np.ndarray:
    """:func:`_cell_remainder` (pb, c, h, L, amax), cached on ``pb`` by (c, h, L, amax)."""
    key = (c, h, L, amax)
    R = pb._remainders.get(key)
    if R is None:
        R = pb._remainders[key] = _cell_remainder(pb, c, h, L, amax)
    return R


def _cell_remainder_cached(pb: PolynomialBeta, c: float, h: float, L: int, amax: int) -> np.ndarray:
    """R[a] ≥ sup over x ∈ [0, 1], |ν − c| ≤ h of |∂_x^a c_L| (a ≤ amax), cached on ``pb``.

    Under :func:`use_anchors` a small ν-piece (h ≤ :data:`ANCHORED_CELL_H`, L = ANCHORED_L)
    takes its anchor's bound over |ν − ν_A| ≤ Δ/2 + ANCHORED_CELL_H, which contains
    [c − h, c + h] (|c − ν_A| ≤ Δ/2): one Lemma-G bound per anchor (~12 ms) instead of one per
    piece; the cell's remainder term is C(L, b) h^{L−b} R, so the larger ball costs nothing seen
    on such pieces.  Otherwise the bound over the piece itself (keyed by (c, h))."""
    spacing = pb.anchor_spacing
    if spacing is not None and h <= ANCHORED_CELL_H and L == ANCHORED_L and amax <= pb.anchor_a_ker and abs(c) <= 1e6:
        H = 0.5 * spacing + ANCHORED_CELL_H  # exact: two powers of two ≥ 2^-11
        return _remainder(pb, anchor_of(c, spacing), H, L, pb.anchor_a_ker)[: amax + 1]
    return _remainder(pb, c, h, L, amax)


# ---------------------------------------------------------------------------
# Public evaluation API
# ---------------------------------------------------------------------------


def _check_orders(orders, limit):
    orders = tuple((int(a), int(b)) for a, b in orders)
    bad = [o for o in orders if o not in limit]
    if bad:
        raise ValueError(f"orders {bad} not supported here; allowed: {limit}")
    return orders


def _check_x_order(pb: PolynomialBeta, amax: int) -> None:
    """Refuse x-orders beyond what β's η bounds (``pb.max_x_order``; 3 for a general β)."""
    if amax > pb.max_x_order:
        raise ValueError(f"{pb.name} β: the kernel's x-derivatives are enclosed to order {pb.max_x_order}, "
                         f"asked for {amax}")


def _served_by_anchors(pb: PolynomialBeta, nu: float, L: int, a_poly: int, a_ker: int) -> bool:
    """Whether a new model at ν with these lengths is its anchor's shift (:func:`use_anchors`):
    anchors in use, a ν of moderate size, and lengths within the anchored models' canonical ones."""
    return (pb.anchor_spacing is not None and abs(nu) <= 1e6
            and L <= ANCHORED_L and a_poly <= pb.anchor_a_poly and a_ker <= pb.anchor_a_ker)


def _get_model(pb: PolynomialBeta, nu: float, L: int, a_poly: int, a_ker: int) -> _Model:
    """Cached model at ν; a cached model with at least the requested L, a_poly, a_ker is reused
    (its kernel-error bounds, taken in the larger algebra R_{L'}, remain valid upper bounds).
    Under :func:`use_anchors` a new ν gets its anchored model (the same lengths for every request
    up to ANCHORED_L, ``pb.anchor_a_poly``, ``pb.anchor_a_ker``; a larger request builds its own)."""
    nu = float(nu)
    for m in pb._models.get(nu, ()):
        if m.L >= L and m.a_poly >= a_poly and m.a_ker >= a_ker:
            return m
    if _served_by_anchors(pb, nu, L, a_poly, a_ker):
        m = _anchored_model(pb, nu)
    else:
        m = _build_model(pb, nu, L, a_poly, a_ker)
    if len(pb._models) > 20000:
        pb._models.clear()
    pb._models.setdefault(nu, []).append(m)
    return m


def _stack(models, b, a):
    D1 = max(m.G[b][a].size for m in models)
    G = np.zeros((len(models), D1))
    for i, m in enumerate(models):
        g = m.G[b][a]
        G[i, : g.size] = g
    lip = np.array([m.lip[b, a] for m in models])
    return G, lip


def _column(models, attr, b, a):
    return np.array([getattr(m, attr)[b, a] for m in models]).reshape(-1, 1)


def kernel_points(pb: PolynomialBeta, xs, nus, orders=POINT_ORDERS) -> dict:
    """Rigorous enclosures of ∂_x^a ∂_ν^b k at the tensor grid (ν_i, x_j).

    ``xs`` ⊂ [0, 1], ``nus`` (floats, taken as exact points); ``orders``: pairs (a, b),
    default :data:`POINT_ORDERS` (a ≤ 2, b ≤ 2, a + b ≤ 3); any a ≤ 4, b ≤ 4, a + b ≤ 5 is
    accepted (:data:`ALL_ORDERS`).  Returns {(a, b): (lo, hi)} with float arrays of shape (len(nus), len(xs))
    such that lo ≤ ∂_x^a ∂_ν^b k(x_j, ν_i) ≤ hi.  The per-ν work (series division, bounds,
    Chebyshev forms) is cached on ``pb`` per ν value; the x-evaluation is one vectorised
    float Clenshaw sweep per order.
    """
    orders = _check_orders(orders, ALL_ORDERS)
    xs = np.atleast_1d(np.asarray(xs, dtype=float))
    nus = np.atleast_1d(np.asarray(nus, dtype=float))
    if xs.ndim != 1 or nus.ndim != 1:
        raise ValueError("xs and nus must be 1-D")
    if not (np.all(np.isfinite(xs)) and np.all((xs >= 0) & (xs <= 1))):
        raise ValueError("xs must lie in [0, 1]")
    if not np.all(np.isfinite(nus)):
        raise ValueError("nus must be finite")
    L = max(b for _, b in orders) + 1
    amax = max(a for a, _ in orders)
    _check_x_order(pb, amax)
    models = [_get_model(pb, nu, L, amax, amax) for nu in nus]
    out = {}
    for a, b in orders:
        G, lip = _stack(models, b, a)
        S, err = clenshaw(G, xs, lip)
        rad = up_sum(err + _column(models, "conv", b, a) + _column(models, "ker", b, a))
        lo, hi = outward(S, rad)
        if b > 1:
            lo, hi = scale_interval(lo, hi, float(math.factorial(b)))
        out[(a, b)] = (lo, hi)
    return out


def _split(edges: np.ndarray, max_width: float):
    """Pieces of each cell [e_i, e_{i+1}] of width ≤ max_width: centres, half-widths (≥ exact), cell index."""
    centres, halves, owner = [], [], []
    for i in range(edges.size - 1):
        lo, hi = float(edges[i]), float(edges[i + 1])
        n = max(1, int(math.ceil((hi - lo) / max_width))) if max_width > 0 else 1
        pts = np.linspace(lo, hi, n + 1)
        pts[0], pts[-1] = lo, hi
        for j in range(n):
            c = 0.5 * (pts[j] + pts[j + 1])
            if not (pts[j] <= c <= pts[j + 1]):
                c = pts[j]
            h = max(c - pts[j], pts[j + 1] - c)
            centres.append(c)
            halves.append(next_up(h) if h > 0 else 0.0)
            owner.append(i)
    return np.array(centres), np.array(halves), np.array(owner)


def kernel_cells(
    pb: PolynomialBeta,
    x_edges,
    nu_edges,
    orders=CELL_ORDERS,
    *,
    L: int = 8,
    max_nu_width: float = 0.004,
    max_x_width: float = 1.0 / 32,
) -> dict:
    """Rigorous enclosures of ∂_x^a ∂_ν^b k over the cells [x_j, x_{j+1}] × [ν_i, ν_{i+1}].

    ``orders``: pairs (a, b), a ≤ 4, b ≤ 4, a + b ≤ 5 (default :data:`CELL_ORDERS`: a, b ≤ 3,
    a + b ≤ 4).  Returns {(a, b): (lo, hi)} with
    arrays of shape (len(nu_edges) − 1, len(x_edges) − 1).  ``L``: Taylor length in ν (the
    remainder is O(h^{L−b}) in the ν half-width h); cells wider than ``max_nu_width`` /
    ``max_x_width`` are split internally and the pieces' enclosures united.
    """
    orders = _check_orders(orders, ALL_ORDERS)
    x_edges, nu_edges = _checked_edges(x_edges, nu_edges)
    amax = max(a for a, _ in orders)
    bmax = max(b for _, b in orders)
    if L < bmax + 1:
        raise ValueError("L must exceed the highest ν-order")
    _check_x_order(pb, amax)
    a_poly = amax + 3
    nu_c, nu_h, nu_own = _split(nu_edges, max_nu_width)
    x_c, x_w, x_own = _split(x_edges, max_x_width)
    models = []
    rems = []
    for c, h in zip(nu_c, nu_h):
        models.append(_get_model(pb, c, L, a_poly, amax))
        rems.append(_cell_remainder_cached(pb, float(c), float(h), L, amax))
    rems = np.array(rems)  # (n_nu_pieces, amax+1)
    h = nu_h.reshape(-1, 1)
    w = x_w.reshape(1, -1)
    cache = {}

    def ev(b, a):
        if (b, a) not in cache:
            G, lip = _stack(models, b, a)
            S, err = clenshaw(G, x_c, lip)
            cache[(b, a)] = (S, up_sum(err + _column(models, "conv", b, a)))
        return cache[(b, a)]

    out = {}
    for a, b in orders:
        v0, r0 = ev(b, a)
        v1, r1 = ev(b, a + 1)
        v2, r2 = ev(b, a + 2)
        M3 = _column(models, "sup", b, a + 3)
        rad = r0 + (np.abs(v1) + r1) * w + (np.abs(v2) + r2) * (w * w / 2) + M3 * (w * w * w / 6)
        rad = rad + _column(models, "ker", b, a)
        if b + 1 < L:
            v, r = ev(b + 1, a)
            loc = np.abs(v) + r + w * _column(models, "sup", b + 1, a + 1) + _column(models, "ker", b + 1, a)
            rad = rad + (b + 1) * h * loc
        hj = h * h  # powers by repeated (correctly rounded) products, not pow()
        for j in range(2, L - b):
            cb = float(math.comb(b + j, b))
            rad = rad + cb * hj * (_column(models, "sup", b + j, a) + _column(models, "ker", b + j, a))
            hj = hj * h
        hM = np.ones_like(h)
        for _ in range(L - b):
            hM = hM * h
        Ra = rems[:, a : a + 1]
        with np.errstate(invalid="ignore"):
            rem_term = np.where(hM == 0.0, 0.0, float(math.comb(L, b)) * hM * np.where(hM == 0.0, 0.0, Ra))
        rad = rad + rem_term
        rad = up_sum(rad)
        lo, hi = outward(v0, rad)
        if b > 1:
            lo, hi = scale_interval(lo, hi, float(math.factorial(b)))
        out[(a, b)] = _unite_pieces(lo, hi, nu_own, x_own, nu_edges.size - 1, x_edges.size - 1)
    return out


def _checked_edges(x_edges, nu_edges):
    """The cell edges of :func:`kernel_cells` as float arrays, checked: non-decreasing 1-D arrays
    of length ≥ 2, x in [0, 1], ν finite."""
    x_edges = np.asarray(x_edges, dtype=float)
    nu_edges = np.asarray(nu_edges, dtype=float)
    if x_edges.ndim != 1 or x_edges.size < 2 or np.any(np.diff(x_edges) < 0):
        raise ValueError("x_edges must be a non-decreasing 1-D array of length >= 2")
    if nu_edges.ndim != 1 or nu_edges.size < 2 or np.any(np.diff(nu_edges) < 0):
        raise ValueError("nu_edges must be a non-decreasing 1-D array of length >= 2")
    if not (np.all(np.isfinite(x_edges)) and x_edges[0] >= 0 and x_edges[-1] <= 1):
        raise ValueError("x_edges must lie in [0, 1]")
    if not np.all(np.isfinite(nu_edges)):
        raise ValueError("nu_edges must be finite")
    return x_edges, nu_edges


def _unite_pieces(lo, hi, nu_own, x_own, n_nu: int, n_x: int):
    """The hull, per cell, of its pieces' enclosures (``nu_own``/``x_own``: the cell of each ν-
    and x-piece): arrays (n_nu, n_x)."""
    LO = np.full((n_nu, n_x), np.inf)
    HI = np.full((n_nu, n_x), -np.inf)
    tmp_lo = np.full((n_nu, lo.shape[1]), np.inf)
    tmp_hi = np.full((n_nu, lo.shape[1]), -np.inf)
    np.minimum.at(tmp_lo, nu_own, lo)
    np.maximum.at(tmp_hi, nu_own, hi)
    np.minimum.at(LO.T, x_own, tmp_lo.T)
    np.maximum.at(HI.T, x_own, tmp_hi.T)
    return LO, HI
