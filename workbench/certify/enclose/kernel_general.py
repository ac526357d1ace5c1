r"""A :class:`.kernel_beta.PolynomialBeta` for any smooth β the expression parser accepts.

What it proves: :func:`general_polynomial_beta` returns β_P(x, ν) = Σ_{k≤J, j≤K} c_kj T*_k(x) T_j(ν/B')
(shifted Chebyshev in x ∈ [0, 1], Chebyshev in ν ∈ [−B', B'], B' = B_ν(1 + 2⁻²⁰) or 2⁻¹⁰ when B_ν = 0;
the c_kj are exact dyadic numbers, so β_P is one fixed polynomial) together with proved bounds

    D_ab(box) ≥ sup_box |∂_x^a ∂_ν^b (β − β_P)| / b!,      a ≤ 4 (:data:`A_MAX`), b < :data:`NU_TERMS`,

on the boxes of a partition of D' = [0, 1] × [−B', B'], from which the η function of the
kernel series is η_a(ρ, ν-ball) = Σ_{b<NU_TERMS} ρ^b max_{boxes meeting the ball} D_ab.  The
kernel series (:mod:`.kernel`) works in R_L = ℝ[t]/(t^L) with L ≤ NU_TERMS, where the norm
Σ_{b<L} ρ^b |c_b| only sees b < L, so this η is a valid bound there
(:attr:`PolynomialBeta.nu_terms` makes :mod:`.kernel` check L ≤ NU_TERMS).

How each box bound is proved.  On a box [x_c ± h_x] × [ν_c ± h_ν] write δ = β − β_P and expand
δ_ab := ∂_x^a ∂_ν^b δ in s = x − x_c, t = ν − ν_c to total order m:

    δ_ab = Σ_{i+j<m} (β − β_P)_{a+i, b+j}(x_c, ν_c) W + R_m[β_ab] − R_m[β_{P,ab}],
    W = (a+i)!/i! (b+j)!/j! s^i t^j   (Taylor coefficients f_{pq} = ∂_x^p ∂_ν^q f / (p! q!))

* the centre coefficients of β: Arb Taylor jets at the exact centre (:mod:`.jet2`);
* those of β_P: exact polynomial shifts of β_P to the centre, in balls;
* R_m[β_ab] (Lagrange, along the segment from the centre): Σ_{i+j=m} sup_box |β_{a+i,b+j}| W with
  the sup from the same jets evaluated on the whole box (ball inputs);
* R_m[β_{P,ab}] = the exact Taylor tail of the polynomial, Σ_{i+j≥m} |β_{P,a+i,b+j}| W.
Floats enter only at the end, as upper bounds of Arb balls summed with :func:`..arith.floats.up_sum`.
Boxes whose remainder exceeds the tolerance are bisected (in x or ν, whichever dominates).

Refusals (:class:`workbench.errors.InputError`, CLI exit 3): a β not finite somewhere on D, or
whose Taylor jets stay non-finite on a box after bisection down to width 2⁻¹⁶ (a pole, a
branch point, a kink of the composite: "not C²" when the failing derivative has order ≤ 2,
otherwise "not smooth enough": the enclosure needs derivatives of order up to 3 + 8 + m);
a β whose Chebyshev degree would exceed :data:`MAX_X_DEGREE` / :data:`MAX_NU_DEGREE`, or
whose error cannot be brought below the tolerance within :data:`MAX_BOXES` boxes.  Note that
a formula can be smooth while a piece of it is not: ``cos(m*acos(x))`` is analytic on [0, 1]
but ``acos`` has no derivative at x = 1, so the jets of that formula are refused there
(the Chebyshev family has its own enclosure, :func:`.kernel_beta.chebyshev_polynomial_beta`).

What it assumes: Arb's guarantees, and A1/A4 of :mod:`..arith.floats` for the final float sums.
"""

from __future__ import annotations

import math

import numpy as np
from flint import arb, arb_mat, arb_poly, arb_series

from ...errors import InputError
from ..arith.arb_float import abs_upper, lower, upper, working_precision
from ..arith.floats import up_sum
from .jet2 import jet_evaluator
from .series import cheb01_derivative, cheb_abs_sum
from .kernel_beta import PolynomialBeta


# x-derivative orders of β − β_P bounded: the kernel's x-order 4, so an own plant's cells get the third-order
# Taylor form as a built-in family's do (issue 40, item 6; was 3, which kept a --beta plant at the second)
A_MAX = 4
NU_TERMS = 9  # ν-Taylor terms bounded: b < 9 (the kernel's cell remainder works in R_{L+1}, L = 8)
MAX_X_DEGREE = 128
MAX_NU_DEGREE = 64
MAX_BOXES = 3000
MIN_WIDTH = 2.0**-16
FIT_PREC = 192
JET_PREC = 128  # the β jets: their differences with β_P are resolved to ~1e-38 relative


def _cheb_matrix(n: int) -> arb_mat:
    """(n × n): c = M f gives the Chebyshev interpolation coefficients at the n first-kind nodes."""
    rows = []
    pi = arb.pi()
    for i in range(n):
        for k in range(n):
            v = (pi * i * (2 * k + 1) / (2 * n)).cos() * 2 / n
            rows.append(v / 2 if i == 0 else v)
    return arb_mat(n, n, rows)


def _nodes(n: int) -> list[arb]:
    pi = arb.pi()
    return [(pi * (2 * k + 1) / (2 * n)).cos() for k in range(n)]


def _tstar_monomials(J: int) -> list[list[arb]]:
    """Monomial coefficients (exact integers) of T*_k(x) = T_k(2x − 1), k ≤ J."""
    u = arb_poly([-1, 2])
    T = [arb_poly([1]), u]
    for _ in range(2, J + 1):
        T.append(2 * u * T[-1] - T[-2])
    out = []
    for k in range(J + 1):
        c = T[k].coeffs()
        out.append(c + [arb(0)] * (J + 1 - len(c)))
    return out


class _Fit:
    """The fixed polynomial β_P: Chebyshev coefficients C (mids, exact) and its x-monomial form."""

    def __init__(self, C: list[list[arb]], Bp: float, prec: int):
        self.C = C
        self.J = len(C) - 1
        self.K = len(C[0]) - 1
        self.Bp = float(Bp)
        self.prec = prec
        with working_precision(prec, 16):
            tm = _tstar_monomials(self.J)
            self.M = [[sum((C[k][j] * tm[k][i] for k in range(i, self.J + 1)), arb(0)) for j in range(self.K + 1)]
                      for i in range(self.J + 1)]
            self.Mmat = arb_mat(self.J + 1, self.K + 1, [v for row in self.M for v in row])

    def nu_cheb_series(self, nu: arb, L: int) -> list:
        """T_j((ν + t)/B') as arb_series of length L, j ≤ K."""
        u = arb_series([nu / self.Bp, 1 / arb(self.Bp)], prec=L)
        T = [arb_series([arb(1)], prec=L), u]
        for _ in range(2, self.K + 1):
            T.append(2 * u * T[-1] - T[-2])
        return T[: self.K + 1]

    def coeffs(self, nu: arb, L: int) -> list[list[arb]]:
        """[t^b] x-monomial coefficients of β_P(x, ν_c + t), b < L, at the centre ν_c of ``nu``.

        For a ball ν_c ± r these are the centre's coefficients (exact points): the variation
        β_P(·, ν + t) − β_P(·, ν_c + t) over the ball goes into η (:meth:`variation`), which is all
        the kernel's a-priori cell bound needs (β = Q + R, Q from these coefficients, ‖R‖ ≤ η), and
        keeps the monomial coefficients — large and cancelling for a high x-degree — free of
        ball radii.
        """
        return self._point_coeffs(arb(nu.mid()) if nu.rad() > 0 else nu, L)

    def variation(self, nu: arb, a_max: int) -> np.ndarray:
        """V[a, b] ≥ sup_{x, ν∈ball} |∂_x^a [t^b] (β_P(x, ν + t) − β_P(x, ν_c + t))|, b < NU_TERMS.

        [t^b] β_P(x, ν_c + δ + t) = Σ_{q≥b} C(q, b) P_q(x) δ^{q−b} with P_q = [t^q] β_P(x, ν_c + t),
        |δ| ≤ r; sup_x |∂_x^a P_q| by the T*-coefficient abs sum of its derivative (exact in balls).
        """
        V = np.zeros((a_max + 1, NU_TERMS))
        r = nu.rad()
        if r == 0 or self.K == 0:
            return V
        with working_precision(self.prec, self.K + 2):
            T = self.nu_cheb_series(arb(nu.mid()), self.K + 1)
            Tm = arb_mat(self.K + 1, self.K + 1, [T[j][q] for j in range(self.K + 1) for q in range(self.K + 1)])
            Cm = arb_mat(self.J + 1, self.K + 1, [v for row in self.C for v in row])
            Pq = Cm * Tm  # column q: T*-coefficients of P_q
            sup = np.zeros((a_max + 1, self.K + 1))
            for q in range(self.K + 1):
                c = [Pq[k, q] for k in range(self.J + 1)]
                for a in range(a_max + 1):
                    sup[a, q] = upper(cheb_abs_sum(c))
                    c = cheb01_derivative(c) if len(c) > 1 else [arb(0)]
            rr = upper(arb(r))
        for a in range(a_max + 1):
            for b in range(NU_TERMS):
                tot = 0.0
                for q in range(b + 1, self.K + 1):
                    tot += math.comb(q, b) * sup[a, q] * rr ** (q - b)
                V[a, b] = float(up_sum(up_sum(tot) * (1 + 2.0**-50)))
        return V

    def _point_coeffs(self, nu: arb, L: int) -> list[list[arb]]:
        T = self.nu_cheb_series(nu, L)
        Tm = arb_mat(self.K + 1, L, [T[j][b] for j in range(self.K + 1) for b in range(L)])
        A = self.Mmat * Tm  # (J+1) × L
        return [[A[i, b] for i in range(self.J + 1)] for b in range(L)]

    def taylor_at(self, xc: float, nc: float) -> list[list[arb]]:
        """P[i][j] = [s^i t^j] β_P(x_c + s, ν_c + t) (exact polynomial shift, balls)."""
        shift_x = arb_poly([arb(xc), 1])
        Xs = []
        for j in range(self.K + 1):
            q = arb_poly([self.M[i][j] for i in range(self.J + 1)])(shift_x).coeffs()
            Xs.append(q + [arb(0)] * (self.J + 1 - len(q)))
        u = arb_poly([arb(nc) / self.Bp, 1 / arb(self.Bp)])
        T = [arb_poly([1]), u]
        for _ in range(2, self.K + 1):
            T.append(2 * u * T[-1] - T[-2])
        Tc = []
        for j in range(self.K + 1):
            c = T[j].coeffs()
            Tc.append(c + [arb(0)] * (self.K + 1 - len(c)))
        Xm = arb_mat(self.J + 1, self.K + 1, [Xs[j][i] for i in range(self.J + 1) for j in range(self.K + 1)])
        Tm = arb_mat(self.K + 1, self.K + 1, [Tc[j][q] for j in range(self.K + 1) for q in range(self.K + 1)])
        P = Xm * Tm
        return [[P[i, q] for q in range(self.K + 1)] for i in range(self.J + 1)]


def _fit(f, Bp: float, tol: float, text: str) -> tuple[_Fit, float]:
    """Chebyshev interpolation in Arb; degrees grown until the trailing coefficients are below tol."""
    nx, nn = 17, 9
    while True:
        with working_precision(FIT_PREC, 4):
            xs = [(1 + v) / 2 for v in _nodes(nx)]
            ns = [v * arb(Bp) for v in _nodes(nn)]
            vals = []
            for xk in xs:
                for nl in ns:
                    v = f(xk, nl, 1, 1)[0][0]
                    if not v.is_finite():
                        raise InputError(f"beta {text}: no finite value at (x, nu) ≈ ({float(xk.mid()):.6g}, "
                                         f"{float(nl.mid()):.6g}) in D: β must be C² on D = [0,1]×[−B_ν, B_ν]")
                    vals.append(v)
            F = arb_mat(nx, nn, vals)
            C = _cheb_matrix(nx) * F * _cheb_matrix(nn).transpose()
            mags = np.array([[abs_upper(C[i, j]) for j in range(nn)] for i in range(nx)])
        scale = max(1.0, float(np.max(np.abs([float(v.mid()) for v in vals]))))
        thr = tol * scale * 1e-3
        tail_x = float(np.max(mags[nx - 3:, :]))
        tail_n = float(np.max(mags[:, nn - 3:]))
        if tail_x <= thr and tail_n <= thr:
            break
        grow_x, grow_n = tail_x > thr, tail_n > thr
        if (grow_x and nx > MAX_X_DEGREE) or (grow_n and nn > MAX_NU_DEGREE):
            dim = "x" if grow_x and nx > MAX_X_DEGREE else "nu"
            raise InputError(f"beta {text}: its Chebyshev series in {dim} on D needs a degree above "
                             f"{MAX_X_DEGREE if dim == 'x' else MAX_NU_DEGREE} (β varies too fast or is not smooth "
                             "on D): no rigorous kernel enclosure")
        nx = 2 * nx - 1 if grow_x else nx
        nn = 2 * nn - 1 if grow_n else nn
    keep = mags > tol * scale * 1e-5
    J = int(max((i for i in range(nx) if keep[i].any()), default=0))
    K = int(max((j for j in range(nn) if keep[:, j].any()), default=0))
    Cm = [[arb(C[i, j].mid()) if keep[i, j] else arb(0) for j in range(K + 1)] for i in range(J + 1)]
    prec = max(256, 128 + 3 * J)
    return _Fit(Cm, Bp, prec), scale


def _weights(a_max: int, n: int, h: float) -> np.ndarray:
    """W[a, i] = (a+i)!/i! h^i (floats; non-negative products, covered by up_sum)."""
    W = np.zeros((a_max + 1, n))
    for a in range(a_max + 1):
        p = 1.0
        for i in range(n):
            W[a, i] = float(math.factorial(a + i) // math.factorial(i)) * p
            p *= h
    return W


class _BoxResult:
    __slots__ = ("D", "rem_x", "rem_nu", "bad_order")

    def __init__(self, D, rem_x, rem_nu, bad_order):
        self.D, self.rem_x, self.rem_nu, self.bad_order = D, rem_x, rem_nu, bad_order


def _abs_up(vals) -> np.ndarray:
    """Floats ≥ |y| for every y in each ball (+inf for a ball that is not finite)."""
    out = np.array([float(v.abs_upper()) for v in vals], dtype=float)  # round to nearest of an exact value
    out = np.where(np.isnan(out), np.inf, out)
    return np.nextafter(out, np.inf)


def _box_bound(f, fit: _Fit, xc: float, hx: float, nc: float, hn: float, m: int) -> _BoxResult:
    """D[a, b] ≥ sup_box |∂_x^a ∂_ν^b (β − β_P)| / b! (see the module docstring)."""
    S, T = A_MAX + m + 1, NU_TERMS + m
    with working_precision(JET_PREC, T + 2):
        Bc = f(arb(xc), arb(nc), S, T)
        Bb = f(arb(xc, hx) if hx > 0 else arb(xc), arb(nc, hn) if hn > 0 else arb(nc), S, T)
    with working_precision(fit.prec, T + 2):
        P = fit.taylor_at(xc, nc)
        zero = arb(0)
        diff = [Bc[i][j] - (P[i][j] if (i <= fit.J and j <= fit.K) else zero) for i in range(S) for j in range(T)]
        E = _abs_up(diff).reshape(S, T)
        Babs = _abs_up([v for row in Bb for v in row]).reshape(S, T)
        Pabs = _abs_up([v for row in P for v in row]).reshape(fit.J + 1, fit.K + 1)
    need = np.add.outer(np.arange(S), np.arange(T))
    top = m + A_MAX + NU_TERMS - 1  # the highest total order any bound below uses
    bad = None
    used = need <= top
    if not (np.all(np.isfinite(E[used])) and np.all(np.isfinite(Babs[used]))):
        orders = need[used & ~(np.isfinite(Babs) & np.isfinite(E))]
        bad = int(orders.min())
    Wx = _weights(A_MAX, max(S, fit.J + 1), hx)
    Wn = _weights(NU_TERMS - 1, max(T, fit.K + 1), hn)
    ii, jj = np.arange(m + 1)[:, None], np.arange(m + 1)[None, :]
    lt, eq = (ii + jj) < m, (ii + jj) == m
    fac = np.array([float(math.factorial(b)) for b in range(NU_TERMS)])
    D = np.zeros((A_MAX + 1, NU_TERMS))
    rem_x = rem_nu = 0.0
    with np.errstate(invalid="ignore"):
        for a in range(A_MAX + 1):
            for b in range(NU_TERMS):
                W = np.outer(Wx[a, : m + 1], Wn[b, : m + 1])
                blkE = E[a : a + m + 1, b : b + m + 1]
                blkB = Babs[a : a + m + 1, b : b + m + 1]
                cen = float(np.sum(np.where(lt, blkE * W, 0.0)))
                rb = np.where(eq, blkB * W, 0.0)
                # β_P tail: i + j ≥ m over the whole polynomial
                pi, pj = fit.J + 1 - a, fit.K + 1 - b
                tail = 0.0
                tx = 0.0
                if pi > 0 and pj > 0:
                    mi, mj = np.arange(pi)[:, None], np.arange(pj)[None, :]
                    blk = np.where(mi + mj >= m, Pabs[a:, b:] * np.outer(Wx[a, :pi], Wn[b, :pj]), 0.0)
                    tail = float(np.sum(blk))
                    if a == 0 and b == 0:
                        tx = float(np.sum(np.where(mi >= mj, blk, 0.0)))
                tot = cen + float(np.sum(rb)) + tail
                if a == 0 and b == 0:
                    rem_x = float(np.sum(np.where(ii >= jj, rb, 0.0))) + tx
                    rem_nu = float(np.sum(np.where(ii < jj, rb, 0.0))) + tail - tx
                D[a, b] = tot
    D = up_sum(up_sum(D) / fac[None, :] * (1 + 2.0**-50))
    D = np.where(np.isnan(D), np.inf, D)
    return _BoxResult(D, rem_x, rem_nu, bad)


def _check_c2(f, Bp: float, text: str, B_nu: float) -> None:
    """Refuse a β whose jets of order ≤ 2 (in x and in ν) have no finite enclosure on some box of D
    after bisection to width 2⁻¹² (a pole, a branch point, a kink — of β or of its formula)."""
    queue = [(0.5, 0.5, 0.0, Bp)]
    n = 0
    while queue:
        xc, hx, nc, hn = queue.pop()
        n += 1
        with working_precision(JET_PREC, 4):
            tab = f(arb(xc, hx), arb(nc, hn), 3, 3)
        if all(tab[i][j].is_finite() for i in range(3) for j in range(3)):
            continue
        if hx < 2.0**-12 or n > 20000:
            raise InputError(
                f"beta {text} is not C² on D = [0,1]×[−{B_nu:g}, {B_nu:g}]: β or its derivatives of order ≤ 2 have "
                f"no finite enclosure near (x, nu) ≈ ({xc:.6g}, {nc:.6g}) (a pole, a branch point or a kink there — "
                "of β, or of its formula, e.g. sqrt or a fractional power at 0)")
        queue += [(xc - hx / 2, hx / 2, nc - hn / 2, hn / 2), (xc + hx / 2, hx / 2, nc - hn / 2, hn / 2),
                  (xc - hx / 2, hx / 2, nc + hn / 2, hn / 2), (xc + hx / 2, hx / 2, nc + hn / 2, hn / 2)]


def require_c2(expr, B_nu: float, text: str | None = None) -> None:
    """Refuse (:class:`InputError`) a sympy β that is not C² on D = [0,1] × [−B_ν, B_ν], decided
    soundly: the Arb jets of β of order ≤ 2 in x and in ν are enclosed on boxes of D, bisected
    to width 2⁻¹²; a box with no finite enclosure is a pole, a branch point or a kink.  A β that
    passes has finite, enclosed derivatives of order ≤ 2 on all of D, so every bound of the
    theorems (B̆ and K) is finite for it."""
    text = str(expr) if text is None else text
    f = _jets(expr, B_nu, text, "")
    _check_c2(f, float(B_nu) if B_nu > 0 else 2.0**-10, text, B_nu)


def _jets(expr, B_nu: float, text: str, why: str):
    """The Taylor-jet evaluator of β (B_nu checked first); ``why`` ends the refusal message."""
    if not (np.isfinite(B_nu) and B_nu >= 0):
        raise InputError(f"B_nu must be finite and >= 0, got {B_nu!r}")
    try:
        return jet_evaluator(expr)
    except ValueError as e:
        raise InputError(f"beta {text}: {e}{why}") from None


def _proved_boxes(f_box, fit, Bp: float, target: float, m: int, max_boxes: int, text: str, B_nu: float) -> list:
    """Boxes of D (8 x-strips to start, bisected along the direction of the larger remainder)
    each with its proved D_ab = sup_box |∂ₓᵃ∂ᵥᵇ(β − β_P)| (:func:`_box_bound`), until every
    box's Taylor remainder is below ``target``: [(ν_lo, ν_hi, D), …].  Refused (InputError, with
    the reason) where β is not C², not smooth enough, or varies too fast."""
    n0 = 8
    queue = [((2 * k + 1) / (2 * n0), 1 / (2 * n0), 0.0, Bp) for k in range(n0)]
    boxes = []
    while queue:
        if len(boxes) + len(queue) > max_boxes:
            raise InputError(f"beta {text}: the error of its polynomial surrogate could not be bounded below "
                             f"{target:.3g} with {max_boxes} boxes (β varies too fast on D): no rigorous kernel enclosure")
        xc, hx, nc, hn = queue.pop()
        r = _box_bound(f_box, fit, xc, hx, nc, hn, m)
        rem = r.rem_x + r.rem_nu
        if r.bad_order is None and rem <= target:
            boxes.append((nc - hn, nc + hn, r.D))
            continue
        if hx < MIN_WIDTH and hn < MIN_WIDTH * Bp:
            raise _unprovable(r, f"(x, nu) ≈ ({xc:.6g}, {nc:.6g})", text, B_nu, target, m)
        split_x = (r.rem_x >= r.rem_nu or hn < MIN_WIDTH * Bp) and hx >= MIN_WIDTH
        if r.bad_order is not None:
            split_x = hx >= MIN_WIDTH and (hx >= hn / Bp or hn < MIN_WIDTH * Bp)
        if split_x:
            queue += [(xc - hx / 2, hx / 2, nc, hn), (xc + hx / 2, hx / 2, nc, hn)]
        else:
            queue += [(xc, hx, nc - hn / 2, hn / 2), (xc, hx, nc + hn / 2, hn / 2)]
    return boxes


def _unprovable(r, where: str, text: str, B_nu: float, target: float, m: int) -> InputError:
    """Why a box at the minimum width still has no bound below the target."""
    if r.bad_order is not None:
        if r.bad_order <= 2:
            return InputError(f"beta {text} is not C² on D = [0,1]×[−{B_nu:g}, {B_nu:g}]: its derivatives of "
                              f"order {r.bad_order} have no finite enclosure near {where} (a pole, branch point "
                              "or kink): no rigorous kernel enclosure")
        return InputError(f"beta {text} is not smooth enough on D near {where}: its derivatives of order "
                          f"{r.bad_order} have no finite enclosure there (the kernel enclosure needs every "
                          f"derivative up to order {A_MAX + NU_TERMS - 1 + m} bounded on D)")
    return InputError(f"beta {text}: the surrogate error near {where} stays above {target:.3g} "
                      "after bisection (β varies too fast on D): no rigorous kernel enclosure")


def _eta_function(fit, boxes: list, Bp: float):
    """(η(a_max, ρ, ν), D_max): the bound of Σ_b ρᵇ sup|∂ₓᵃ∂ᵥᵇ(β − β_P)| over the boxes meeting the
    ν-ball (plus the fit's own variation over a ν-ball of positive radius), for a ≤ a_max (inf
    beyond A_MAX); D_max the maximum over all boxes."""
    nlo = np.array([b[0] for b in boxes])
    nhi = np.array([b[1] for b in boxes])
    Dall = np.array([b[2] for b in boxes])  # (nbox, A_MAX+1, NU_TERMS)
    Dmax = Dall.max(axis=0)
    cache: dict = {}

    def D_for(nu: arb) -> np.ndarray:
        lo, hi = lower(nu), upper(nu)
        key = (lo, hi)
        d = cache.get(key)
        if d is None:
            if not (nu.is_finite() and nu.lower() >= -arb(Bp) and nu.upper() <= arb(Bp)):  # exact comparisons
                raise ValueError(f"nu-ball [{lo}, {hi}] leaves the fitted range [−{Bp}, {Bp}] of the β surrogate")
            sel = (nhi >= lo) & (nlo <= hi)
            d = Dall[sel].max(axis=0) if sel.any() else Dmax
            if len(cache) > 100000:
                cache.clear()
            cache[key] = d
        return d

    var_cache: dict = {}

    def eta_fn(a_max: int, rho: arb, nu: arb) -> list:
        d = D_for(nu)
        v = None
        if nu.rad() > 0:
            key = (float(nu.mid()), float(nu.rad()))
            v = var_cache.get(key)
            if v is None:
                if len(var_cache) > 100000:
                    var_cache.clear()
                v = var_cache[key] = fit.variation(nu, A_MAX)
        out = []
        for a in range(a_max + 1):
            if a > A_MAX:
                out.append(arb("inf"))
                continue
            s = arb(0)
            p = arb(1)
            for b in range(NU_TERMS):
                term = arb(float(d[a, b])) if v is None else arb(float(d[a, b])) + arb(float(v[a, b]))
                s += p * term
                p = p * rho
            out.append(s.upper())
        return out

    return eta_fn, Dmax


def general_polynomial_beta(expr, B_nu: float, *, text: str | None = None, tol: float = 1e-15, m: int = 16,
                            max_boxes: int = MAX_BOXES, box_expr=None, bindings=None) -> PolynomialBeta:
    """β_P and its proved error for a sympy β (parser output) on D = [0,1] × [−B_ν, B_ν].

    ``tol``: the target of sup_D |β − β_P| relative to max(1, sup|β|) (boxes are bisected until
    the Taylor remainder of each is below it); ``m``: the Taylor order of the box bounds.
    Raises :class:`InputError` for a β that cannot be enclosed (see the module docstring).

    A parameter box: ``box_expr`` the formula with the boxed parameters as symbols and
    ``bindings`` {name: arb ball} their box.  β_P is fitted to ``expr`` (the box's centre plant,
    a fixed polynomial as always) and every D_ab is proved with the jets of ``box_expr`` on the
    balls, so the centre term |(β − β_P)_ab(centre)| holds the parameter's variation and η bounds
    β − β_P for each plant of the box: the kernel series then encloses every plant's kernel.
    """
    text = str(expr) if text is None else text
    f = _jets(expr, B_nu, text, ": no rigorous kernel enclosure")
    f_box = f
    if box_expr is not None:
        try:
            f_box = jet_evaluator(box_expr, bindings)
        except ValueError as e:
            raise InputError(f"beta {text}: {e}: no rigorous kernel enclosure") from None
    # fitted (and bounded) on a ν-range a hair wider than D: the kernel's cell balls round outward
    Bp = float(B_nu) * (1 + 2.0**-20) if B_nu > 0 else 2.0**-10
    _check_c2(f, Bp, text, B_nu)
    fit, scale = _fit(f, Bp, tol, text)
    boxes = _proved_boxes(f_box, fit, Bp, tol * scale, m, max_boxes, text, B_nu)
    eta_fn, Dmax = _eta_function(fit, boxes, Bp)

    def coeff_fn(nu: arb, L: int):
        return fit.coeffs(nu, L)

    params = {"beta": text, "J": fit.J, "K": fit.K, "boxes": len(boxes), "B_fit": Bp, "m": m, "tol": tol}
    pb = PolynomialBeta("general", params, float(B_nu), fit.J, coeff_fn, eta_fn, None, fit.prec, nu_terms=NU_TERMS)
    pb.max_x_order = A_MAX  # η is bounded for a ≤ A_MAX only (kernel.kernel_cells refuses more)
    pb.fit = fit
    pb.sup_error = float(Dmax[0, 0])
    return pb
