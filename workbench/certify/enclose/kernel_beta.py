"""β replaced by a polynomial β_P with a proved error bound: the input of the kernel series.

What it proves: a :class:`PolynomialBeta` holds the ν-Taylor coefficients of β_P(x, ν) in x-monomials
and an η function bounding the remainder β − β_P and its x-derivatives over ν-balls (see
:mod:`.kernel` for how they enter the kernel bound).  Builders: :func:`polynomial_beta` (β
polynomial, any degree in ν: η = 0), :func:`exponential_polynomial_beta`, :func:`chebyshev_polynomial_beta`.

What it assumes: Arb's guarantees (coefficients and η are balls or Arb upper bounds).
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np
from flint import arb, arb_poly, arb_series

from ..arith.floats import SUM_SLACK
from ..arith.arb_float import param_arb, param_bounds, upper, working_precision


POINT_ORDERS = tuple((a, b) for a in range(3) for b in range(3) if a + b <= 3)
CELL_ORDERS = tuple((a, b) for a in range(4) for b in range(4) if a + b <= 4)
# every order the kernel encloses (points and cells): the third-order Taylor form of the
# certifier's ∂_x∂_ν term asks for (4, 1) and (1, 4)
ALL_ORDERS = tuple((a, b) for a in range(5) for b in range(5) if a + b <= 5)

DEFAULT_PREC = 256
_RHO_POINT = tuple(2.0**k for k in range(-6, 3))
_RHO_CELL = tuple(2.0**k for k in range(-4, 4))

# coefficient function: (ν as arb point or ball, L) -> L lists of x-monomial coefficients of
# [t^b] β_P(x, ν + t), b = 0..L-1 (each list of length degree+1)
CoeffFn = Callable[[arb, int], list]
# η function: (a_max, ρ, ν-ball) -> [η_0, ..., η_{a_max}] (arb), with
# η_a ≥ sup_{x∈[0,1], ν∈ball} Σ_{b<nu_terms} ρ^b |∂_x^a ∂_ν^b (β−β_P)| / b!
# (nu_terms = None: the sum over all b ≥ 0; the kernel works in R_L = ℝ[t]/(t^L), whose norm
# only sees b < L, so a family may bound b < nu_terms only, and the kernel checks L ≤ nu_terms)
EtaFn = Callable[[int, arb, arb], list]
# optional sharper bound of the true β: (ρ, ν-ball) -> arb ≥ sup_{x, ν∈ball} Σ_b ρ^b |∂_ν^b β| / b!
Norm0Fn = Callable[[arb, arb], arb]


def _ball(lo: float, hi: float) -> arb:
    """An arb ball containing [lo, hi] (floats)."""
    lo_a, hi_a = arb(lo), arb(hi)
    return (lo_a + hi_a) / 2 + arb(0, (hi_a - lo_a).abs_upper() / 2 * SUM_SLACK)


def _pad(seq, n):
    out = list(seq)[:n]
    return out + [arb(0)] * (n - len(out))


# ---------------------------------------------------------------------------
# β families
# ---------------------------------------------------------------------------


class PolynomialBeta:
    """β(x, ν) ≈ β_P(x, ν) = Σ_{i≤J} a_i(ν) x^i with rigorous bounds on β − β_P.

    ``coeff_fn(nu, L)``: for an ``arb`` ν (point or ball) the L lists of x-monomial
    coefficients of [t^b] β_P(x, ν + t), b < L (i.e. ∂_ν^b a_i(ν)/b!), in ball arithmetic.
    ``eta_fn(a_max, rho, nu_ball)``: the list, a = 0..a_max, of ``arb`` upper bounds of
    sup_{x∈[0,1], ν∈nu_ball} Σ_{b≥0} ρ^b |∂_x^a ∂_ν^b (β − β_P)(x, ν)| / b!  (None: exact β).
    ``norm0_fn(rho, nu_ball)`` (optional): a bound of the same form for β itself (a = 0).
    ``B_nu``: the scheduling range D = [0,1] × [−B_ν, B_ν] used by :attr:`eta`.
    ``nu_terms``: when not None, η only covers the ν-Taylor orders b < nu_terms (the truncated
    norm of R_L, L ≤ nu_terms: :func:`check_nu_terms`); None: every order.
    """

    def __init__(
        self,
        name: str,
        params: dict,
        B_nu: float,
        degree: int,
        coeff_fn: CoeffFn,
        eta_fn: EtaFn | None = None,
        norm0_fn: Norm0Fn | None = None,
        prec: int = DEFAULT_PREC,
        nu_terms: int | None = None,
    ):
        if not (np.isfinite(B_nu) and B_nu >= 0):
            raise ValueError(f"B_nu must be finite and >= 0, got {B_nu!r}")
        if degree < 0:
            raise ValueError("degree must be >= 0")
        self.name = name
        self.params = dict(params)
        self.B_nu = float(B_nu)
        self.degree = int(degree)
        self.coeff_fn = coeff_fn
        self.eta_fn = eta_fn
        self.norm0_fn = norm0_fn
        self.prec = int(prec)
        self.nu_terms = None if nu_terms is None else int(nu_terms)
        self._models: dict = {}
        self._remainders: dict = {}
        self.anchor_spacing: float | None = None  # kernel.use_anchors: models from a ν-lattice
        self.anchor_tail_tol: float = 0.0  # ... and its tolerance for the shift's remainder
        self.anchor_a_poly: int = 6  # ... and the canonical x-lengths of every anchored model
        self.anchor_a_ker: int = 3
        # the highest x-order of the kernel this β's η bounds support (general β: kernel_general.A_MAX)
        self.max_x_order: int = 4
        self._anchor_models: dict = {}
        self._eta_cache: dict = {}
        self._eta_tables: dict = {}

    @property
    def exact(self) -> bool:
        return self.eta_fn is None

    def __repr__(self) -> str:
        return f"PolynomialBeta({self.name!r}, {self.params}, B_nu={self.B_nu}, degree={self.degree})"

    def check_nu_terms(self, L: int) -> None:
        """Refuse a ν-Taylor length L that η does not cover (see ``nu_terms``)."""
        if self.nu_terms is not None and L > self.nu_terms:
            raise ValueError(f"{self.name} β: η bounds ν-orders b < {self.nu_terms} only; the kernel asked for L = {L}")

    def monomials(self, nu: arb, L: int) -> list[list[arb]]:
        """[t^b] β_P(x, ν + t) as x-monomial coefficient lists, b < L (call inside a precision context)."""
        P = self.coeff_fn(nu, L)
        return [_pad(P[b] if b < len(P) else [], self.degree + 1) for b in range(L)]

    def eta_norms(self, a_max: int, rho: arb, nu_ball: arb) -> list[arb]:
        """[η_0(ρ), ..., η_{a_max}(ρ)] over ``nu_ball`` (zeros for an exact polynomial)."""
        if self.eta_fn is None:
            return [arb(0)] * (a_max + 1)
        return list(self.eta_fn(a_max, rho, nu_ball))[: a_max + 1]

    def _eta_table(self, key, a_max: int, nu_ball: arb, rhos) -> dict:
        """Cached {ρ: [η_a(ρ)]} for a ν-ball identified by the float ``key``."""
        k = (key, a_max, tuple(rhos))
        t = self._eta_tables.get(k)
        if t is None:
            if len(self._eta_tables) > 50000:
                self._eta_tables.clear()
            t = {r: self.eta_norms(a_max, arb(r), nu_ball) for r in rhos}
            self._eta_tables[k] = t
        return t

    def eta_bound(self, a: int, b: int, nu_lo: float | None = None, nu_hi: float | None = None) -> float:
        """Rigorous float bound of sup |∂_x^a ∂_ν^b (β − β_P)| over [0,1] × [nu_lo, nu_hi] (default D)."""
        if self.eta_fn is None:
            return 0.0
        lo = -self.B_nu if nu_lo is None else nu_lo
        hi = self.B_nu if nu_hi is None else nu_hi
        with working_precision(self.prec, 64):
            ball = _ball(lo, hi)
            best = math.inf
            if self.nu_terms is not None and b >= self.nu_terms:
                return math.inf
            for r in _RHO_CELL:
                rho = arb(r)
                v = self.eta_fn(a, rho, ball)[a] * arb.fac_ui(b) / rho**b
                best = min(best, upper(v))
        return best

    @property
    def eta(self) -> dict:
        """η[(a, b)]: bounds of sup_D |∂_x^a ∂_ν^b (β − β_P)| for a ≤ 6, b ≤ 4 (0 for exact β)."""
        if not self._eta_cache:
            for a in range(7):
                for b in range(5):
                    self._eta_cache[(a, b)] = self.eta_bound(a, b)
        return dict(self._eta_cache)


def _series_coeffs(s: arb_series, L: int) -> list[arb]:
    return [s[b] for b in range(L)]


def polynomial_beta(coeffs: Sequence[Sequence[float]], B_nu: float, prec: int = DEFAULT_PREC) -> PolynomialBeta:
    """Exact polynomial β(x, ν) = Σ_j a_j(ν) x^j, a_j(ν) = Σ_q c_jq ν^q (any degree in ν; η = 0).

    ``coeffs``: one row (c_j0, c_j1, ...) per power x^j (a pair (c0, c1) is the affine case).
    """
    cs = [tuple(float(c) for c in row) for row in coeffs]
    if not cs or any(len(row) == 0 for row in cs):
        raise ValueError("need at least one coefficient per power of x")
    if not all(np.isfinite(c) for row in cs for c in row):
        raise ValueError("coefficients must be finite")

    def coeff_fn(nu: arb, L: int):
        # [t^b] a_j(ν + t): the Taylor shift of each coefficient polynomial (exact in balls)
        out = []
        shift = arb_poly([nu, 1])
        cols = []
        for row in cs:
            q = arb_poly([arb(c) for c in row])(shift).coeffs()
            cols.append(q + [arb(0)] * max(0, L - len(q)))
        for b in range(L):
            out.append([cols[j][b] for j in range(len(cs))])
        return out

    return PolynomialBeta("polynomial", {"coeffs": cs}, B_nu, len(cs) - 1, coeff_fn, None, None, prec)


def exponential_polynomial_beta(
    a0: float, a1: float, lam0: float, lam1: float, B_nu: float, J: int | None = None, prec: int = DEFAULT_PREC
) -> PolynomialBeta:
    """β = a(ν) e^{λ(ν) x}, a = a0 + a1 ν, λ = lam0 + lam1 ν, via its Taylor polynomial of degree J.

    β_P = Σ_{i≤J} a λ^i x^i / i!.  Tail: with ‖a‖ = |a(ν)| + |a1| ρ and Λ = |λ(ν)| + |lam1| ρ
    (ℓ¹_ρ norms of the affine series, submultiplicative), x ≤ 1,
    ‖∂_x^j δβ‖_ρ ≤ ‖a‖ Σ_{i>J} Λ^i i!/((i−j)! i!) = ‖a‖ Λ^j Σ_{n>J−j} Λ^n/n!
                ≤ ‖a‖ Λ^j Λ^{J−j+1}/(J−j+1)! · e^Λ.
    Sharper bound of β itself: ‖a e^{λx}‖_ρ ≤ ‖a‖ e^{(λ(ν) + |lam1|ρ) x} ≤ ‖a‖ max(1, e^{λ(ν)+|lam1|ρ}).
    """
    given = (a0, a1, lam0, lam1)
    if not all(np.isfinite(e) for v in given for e in param_bounds(v)):
        raise ValueError("parameters must be finite")
    # floats exactly, or intervals (lo, hi) as balls (a parameter box: every bound below then
    # holds for each plant of the box, β_P being that plant's Taylor polynomial)
    A0, A1, L0, L1 = (param_arb(v) for v in given)
    abs_a1, abs_l1 = A1.abs_upper(), L1.abs_upper()

    def eta_fn(a_max: int, rho: arb, nu: arb) -> list:
        na = (A0 + A1 * nu).abs_upper() + abs_a1 * rho
        Lam = (L0 + L1 * nu).abs_upper() + abs_l1 * rho
        out = []
        for a in range(a_max + 1):
            n0 = JJ - a + 1
            if n0 < 1:
                raise ValueError("J too small for the derivative order")
            out.append((na * Lam**a * Lam**n0 / arb.fac_ui(n0) * Lam.exp()).upper())
        return out

    def norm0_fn(rho: arb, nu: arb) -> arb:
        na = (A0 + A1 * nu).abs_upper() + abs_a1 * rho
        lam_up = (L0 + L1 * nu).upper() + abs_l1 * rho
        return (na * arb.max(arb(1), lam_up.exp())).upper()

    if J is None:
        with working_precision(prec, 64):
            ball = _ball(-B_nu, B_nu)
            JJ = 10
            while JJ < 400:
                if upper(eta_fn(4, arb(1), ball)[4]) < 1e-32:
                    break
                JJ += 2
    else:
        JJ = int(J)
    if JJ < 8:
        raise ValueError("J must be >= 8 (derivatives up to order 7 are bounded)")

    def coeff_fn(nu: arb, L: int):
        aser = arb_series([A0 + A1 * nu, A1], prec=L)
        lser = arb_series([L0 + L1 * nu, L1], prec=L)
        term = aser
        cols = []
        for i in range(JJ + 1):
            if i > 0:
                term = term * lser / i
            cols.append(_series_coeffs(term, L))
        return [[cols[i][b] for i in range(JJ + 1)] for b in range(L)]

    return PolynomialBeta(
        "exponential", {"a0": a0, "a1": a1, "lam0": lam0, "lam1": lam1, "J": JJ}, B_nu, JJ, coeff_fn, eta_fn, norm0_fn, prec
    )


def chebyshev_polynomial_beta(
    gamma: float, amplitude: float, B_nu: float, J: int | None = None, prec: int = DEFAULT_PREC
) -> PolynomialBeta:
    """The paper's β = A cos((γ+ν) arccos x) via its hypergeometric series at x = 1.

    cos(m arccos x) = ₂F₁(−m, m; 1/2; u), u = (1−x)/2 ∈ [0, 1/2] on [0, 1], i.e.
    Σ_j c_j(m) u^j with c_j(m) = Π_{i<j} (i² − m²) / ((1/2)_j j!)  (m = γ + ν).
    β_P keeps j ≤ J (the c_j are polynomials in m, carried as series in t; then u is
    substituted, exactly in balls).  Tail: with t = ν − ν_c, ‖i² − (m+t)²‖_ρ = |i² − m²| +
    2|m|ρ + ρ², so ‖c_j‖_ρ ≤ M_j := Π_{i<j}(|i² − m²| + 2|m|ρ + ρ²)/((1/2)_j j!), and
    ∂_x^a u^j = (−1/2)^a j!/(j−a)! u^{j−a}, |u| ≤ 1/2:
        ‖∂_x^a δβ‖_ρ ≤ |A| Σ_{j>J} M_j j!/(j−a)! 2^{−j}.
    For j ≥ |m|, |j² − m²| + 2|m|ρ + ρ² = j² − (|m| − ρ)² ≤ j² < (j+1/2)(j+1), so
    M_{j+1}/M_j < 1 and the terms decrease at least by q = (J+2)/(2(J+2−a)) < 1:
    tail ≤ T_{J+1}/(1 − q) when J + 1 ≥ max|m|.  Sharper bound of β itself:
    Σ_b ρ^b |∂_ν^b β|/b! = |A| Σ_b (ρθ)^b |cos^{(b)}(mθ)|/b! ≤ |A| e^{ρθ} ≤ |A| e^{ρπ/2}.
    """
    if not all(np.isfinite(e) for v in (gamma, amplitude) for e in param_bounds(v)):
        raise ValueError("gamma and amplitude must be finite")
    # floats exactly, or intervals (lo, hi) as balls (a parameter box: each c_j(m) ball contains
    # every plant's coefficient and the tails bound every plant's, so the kernel series holds for
    # each plant of the box)
    G, Aball = param_arb(gamma), param_arb(amplitude)
    A_abs = Aball.abs_upper()
    gamma_abs = max(abs(e) for e in param_bounds(gamma))

    def eta_fn(a_max: int, rho: arb, nu: arb) -> list:
        m = G + nu
        mabs = m.abs_upper()
        if JJ + 1 < upper(mabs) or JJ < a_max + 1:
            raise ValueError(f"J={JJ} too small for |m| ≤ {upper(mabs)} and derivative order {a_max}")
        Mj = arb(1)
        half = arb(1) / 2
        m2 = m * m
        c = 2 * mabs * rho + rho * rho
        for j in range(JJ + 1):  # M_{j+1} from M_j
            Mj = Mj * ((j * j - m2).abs_upper() + c) / ((j + half) * (j + 1))
        j = JJ + 1
        out = []
        for a in range(a_max + 1):
            T = A_abs * Mj * (arb.fac_ui(j) / arb.fac_ui(j - a)) * arb(2) ** (-j)
            q = arb(JJ + 2) / (2 * (JJ + 2 - a))
            out.append((T / (1 - q)).upper())
        return out

    def norm0_fn(rho: arb, nu: arb) -> arb:
        return (A_abs * (rho * arb.pi() / 2).exp()).upper()

    if J is None:
        with working_precision(prec, 64):
            ball = _ball(-B_nu, B_nu)
            JJ = max(20, int(gamma_abs + B_nu) + 8)
            while JJ < 600:
                if upper(eta_fn(3, arb(1), ball)[3]) < 1e-22:
                    break
                JJ += 2
    else:
        JJ = int(J)

    def coeff_fn(nu: arb, L: int):
        mser = arb_series([G + nu, arb(1)], prec=L)
        m2 = mser * mser
        half = arb(1) / 2
        c = arb_series([Aball], prec=L)
        cols = [_series_coeffs(c, L)]
        for j in range(JJ):
            c = c * (j * j - m2) / ((j + half) * (j + 1))
            cols.append(_series_coeffs(c, L))
        sub = arb_poly([half, -half])  # u = (1 − x)/2
        out = []
        for b in range(L):
            pu = arb_poly([cols[j][b] for j in range(JJ + 1)])
            out.append(_pad(pu(sub).coeffs(), JJ + 1))
        return out

    return PolynomialBeta("chebyshev", {"gamma": gamma, "amplitude": amplitude, "J": JJ}, B_nu, JJ, coeff_fn, eta_fn,
                          norm0_fn, prec)


