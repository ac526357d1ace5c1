"""Enclosures of ∂_ν^k β(s_j, ν) at the sensor points over ν-intervals (the branch input).

What it proves: :func:`beta_nu_taylor` returns lo ≤ ∂_ν^k β(s_j, ν) ≤ hi for every ν in each
interval: vectorised float64 interval arithmetic for the two closed-form families
(Chebyshev, exponential), Arb (:mod:`.beta`) otherwise.

What it assumes: A1 and A3 of :mod:`..arith.floats` (libm sin/cos/exp within 2^-44 for
arguments below 2^20; beyond that the Arb path is taken) and Arb's guarantees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...balls import arb_precision
from ..arith.floats import fadd, fmul
from ..arith.floats import LIBM_EXP_REL, LIBM_MAX_ARG, LIBM_TRIG_ABS, next_down, next_up
from ..arith.arb_float import exact_arb, float_down, float_up, interval_ball, is_interval_param, param_bounds
from .beta import DEFAULT_PREC, normalise_family, family_functions


@dataclass(frozen=True)
class TaylorEnclosure:
    """lo[k, i, j] ≤ ∂_ν^k β(s_j, ν) ≤ hi[k, i, j] for all ν in [nu_lo[i], nu_hi[i]]."""

    lo: np.ndarray
    hi: np.ndarray
    method: str

    def pair(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi), each of shape (n_intervals, n_sensors), for ∂_ν^k β."""
        return self.lo[k], self.hi[k]

    def __getitem__(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        return self.pair(k)

    @property
    def order(self) -> int:
        return self.lo.shape[0] - 1


def _cos_deriv_range(k: int, tlo: np.ndarray, thi: np.ndarray):
    """Range of cos^{(k)}(t) = cos(t + kπ/2) on [tlo, thi], widened for libm error."""
    k %= 4
    if k == 0:
        g = np.cos
        sgn = 1.0
    elif k == 1:
        g, sgn = np.sin, -1.0
    elif k == 2:
        g, sgn = np.cos, -1.0
    else:
        g, sgn = np.sin, 1.0
    v1 = sgn * g(tlo)
    v2 = sgn * g(thi)
    lo = np.minimum(v1, v2)
    hi = np.maximum(v1, v2)
    # extrema of cos(t + kπ/2) at t = jπ - kπ/2 with value (-1)^j
    a = tlo / np.pi + 0.5 * k
    b = thi / np.pi + 0.5 * k
    a = a - 1e-9 * (1.0 + np.abs(a))
    b = b + 1e-9 * (1.0 + np.abs(b))
    jmin = np.ceil(a)
    jmax = np.floor(b)
    has = jmin <= jmax
    two = jmax >= jmin + 1
    even_first = np.mod(jmin, 2.0) == 0.0
    # a single extremum j: value +1 if j even else -1; two or more: both
    hi = np.where(two | (has & even_first), 1.0, hi)
    lo = np.where(two | (has & ~even_first), -1.0, lo)
    return np.maximum(lo - LIBM_TRIG_ABS, -1.0), np.minimum(hi + LIBM_TRIG_ABS, 1.0)


def _theta_enclosure(s: np.ndarray, prec: int) -> tuple[np.ndarray, np.ndarray]:
    lo = np.empty_like(s)
    hi = np.empty_like(s)
    with arb_precision(prec):
        for j, sj in enumerate(s):
            th = exact_arb(float(sj)).acos()
            lo[j] = max(float_down(th), 0.0)
            hi[j] = float_up(th)
    return lo, hi


def _taylor_chebyshev_float(p: dict, s, nlo, nhi, order: int, prec: int):
    # A and γ: floats, or intervals (a parameter box): m = γ + ν over [γ_lo + ν_lo, γ_hi + ν_hi]
    A = param_bounds(p["amplitude"])
    g_lo, g_hi = param_bounds(p["gamma"])
    th_lo, th_hi = _theta_enclosure(s, prec)
    th_lo, th_hi = th_lo[None, :], th_hi[None, :]
    mlo = next_down(g_lo + nlo)[:, None]
    mhi = next_up(g_hi + nhi)[:, None]
    # t = m θ with θ ≥ 0: min at m_lo, max at m_hi (θ at either end)
    tlo = next_down(np.minimum(mlo * th_lo, mlo * th_hi))
    thi = next_up(np.maximum(mhi * th_lo, mhi * th_hi))
    if np.any(np.abs(tlo) > LIBM_MAX_ARG) or np.any(np.abs(thi) > LIBM_MAX_ARG):
        return None
    n_int, n_s = nlo.shape[0], s.shape[0]
    LO = np.empty((order + 1, n_int, n_s))
    HI = np.empty((order + 1, n_int, n_s))
    pk_lo = np.ones_like(th_lo)  # θ^k
    pk_hi = np.ones_like(th_hi)
    for k in range(order + 1):
        if k:
            pk_lo, pk_hi = next_down(pk_lo * th_lo), next_up(pk_hi * th_hi)  # θ ≥ 0: monotone
        clo, chi = _cos_deriv_range(k, tlo, thi)
        alo, ahi = fmul(A, (pk_lo, pk_hi))
        LO[k], HI[k] = fmul((alo, ahi), (clo, chi))
    return LO, HI


def _exp_dnu_natural(p: dict, S, NL, NH, k: int):
    """Natural float-interval extension of ∂_ν^k β = e^{λ x}[a (lam1 x)^k + k a1 (lam1 x)^{k-1}]."""
    a0, a1, l0, l1 = p["a0"], p["a1"], p["lam0"], p["lam1"]
    alo, ahi = fadd((a0, a0), fmul((a1, a1), (NL, NH)))
    llo, lhi = fadd((l0, l0), fmul((l1, l1), (NL, NH)))
    elo_arg, ehi_arg = fmul((llo, lhi), (S, S))
    Elo = next_down(np.exp(elo_arg) * (1.0 - LIBM_EXP_REL))
    Ehi = next_up(np.exp(ehi_arg) * (1.0 + LIBM_EXP_REL))
    ls_lo, ls_hi = fmul((l1, l1), (S, S))
    c_lo, c_hi = np.ones_like(S), np.ones_like(S)  # (lam1 x)^k
    cm_lo, cm_hi = np.zeros_like(S), np.zeros_like(S)  # (lam1 x)^{k-1}
    for _ in range(k):
        cm_lo, cm_hi = c_lo, c_hi
        c_lo, c_hi = fmul((c_lo, c_hi), (ls_lo, ls_hi))
    plo, phi = fmul((alo, ahi), (c_lo, c_hi))
    if k:
        ka_lo, ka_hi = next_down(np.float64(k * a1)), next_up(np.float64(k * a1))
        plo, phi = fadd((plo, phi), fmul((ka_lo, ka_hi), (cm_lo, cm_hi)))
    return fmul((plo, phi), (Elo, Ehi))


def _taylor_exponential_float(p: dict, s, nlo, nhi, order: int):
    """Exact range (up to rounding): g = ∂_ν^k β = E(ν)·P(ν) with E = e^{λ(ν)x}, P affine,
    has g' = E·(lam1 x)^k·[lam1 x a(ν) + (k+1) a1]: at most one critical point
    ν* = (-(k+1) a1/(lam1 x) - a0)/a1.  The range is the hull of g at the two ends and,
    when ν* may lie inside, of g's natural extension on a tiny interval certainly holding ν*."""
    a0, a1, l0, l1 = p["a0"], p["a1"], p["lam0"], p["lam1"]
    S = s[None, :]
    NL = np.broadcast_to(nlo[:, None], (nlo.shape[0], s.shape[0]))
    NH = np.broadcast_to(nhi[:, None], NL.shape)
    big = np.abs(l0) + np.abs(l1) * np.maximum(np.abs(nlo), np.abs(nhi))
    if np.any(big > 700):
        return None
    LO = np.empty((order + 1,) + NL.shape)
    HI = np.empty((order + 1,) + NL.shape)
    ls = l1 * S
    for k in range(order + 1):
        lo1, hi1 = _exp_dnu_natural(p, S, NL, NL, k)
        lo2, hi2 = _exp_dnu_natural(p, S, NH, NH, k)
        lo, hi = np.minimum(lo1, lo2), np.maximum(hi1, hi2)
        if a1 != 0.0:
            with np.errstate(all="ignore"):
                q = (k + 1) * a1 / ls
                star = (-q - a0) / a1
                # float error of star: a few ulps of the magnitudes involved; take 1e-10
                delta = 1e-10 * (1.0 + (np.abs(q) + abs(a0)) / abs(a1))
            ok = (ls != 0.0) & np.isfinite(star) & np.isfinite(delta)
            clo = np.maximum(NL, np.where(ok, star - delta, np.inf))
            chi = np.minimum(NH, np.where(ok, star + delta, -np.inf))
            inside = ok & (clo <= chi)
            if np.any(inside):
                clo_s = np.where(inside, clo, NL)
                chi_s = np.where(inside, chi, NL)
                lo3, hi3 = _exp_dnu_natural(p, S, clo_s, chi_s, k)
                lo = np.where(inside, np.minimum(lo, lo3), lo)
                hi = np.where(inside, np.maximum(hi, hi3), hi)
        LO[k], HI[k] = lo, hi
    return LO, HI


def _taylor_arb(fns: dict, s, nlo, nhi, order: int, prec: int):
    n_int, n_s = nlo.shape[0], s.shape[0]
    LO = np.empty((order + 1, n_int, n_s))
    HI = np.empty((order + 1, n_int, n_s))
    with arb_precision(prec):
        xs = [exact_arb(float(v)) for v in s]
        for i in range(n_int):
            N = interval_ball(nlo[i], nhi[i])
            for k in range(order + 1):
                f = fns[f"beta_nu{k}"]
                for j, X in enumerate(xs):
                    v = f(X, N)
                    LO[k, i, j] = float_down(v)
                    HI[k, i, j] = float_up(v)
    return LO, HI


def beta_nu_taylor(
    family: str,
    params,
    s_points,
    nu_lo,
    nu_hi,
    order: int = 3,
    *,
    method: str = "auto",
    prec: int = DEFAULT_PREC,
) -> TaylorEnclosure:
    """Enclosures of ∂_ν^k β(s_j, ν), k = 0..order, for ν in each [nu_lo[i], nu_hi[i]].

    Returns a :class:`TaylorEnclosure` with ``lo``/``hi`` of shape
    (order+1, n_intervals, n_sensors); ``enc[k]`` is the (lo, hi) pair for ∂_ν^k β.

    ``method="auto"`` uses vectorised float64 interval arithmetic for the Chebyshev and
    exponential families: every float operation is rounded outward by one ulp
    (``nextafter``), θ_j = arccos s_j comes from Arb, and libm's sin/cos/exp are widened
    by 2^-44 (absolute for sin/cos, relative for exp), far above their ≤ 4-ulp error.
    For Chebyshev ∂_ν^k β = A θ^k cos^{(k)}(mθ) uses the exact range of cos^{(k)} on the
    interval of t = mθ (extrema detected with a conservative margin), so the enclosure is
    essentially tight.  ``method="arb"`` (and every ``expression``) evaluates the Arb
    functions ball by ball (about 10-30 µs per value).  A parameter given as an interval
    (lo, hi) (a family box) is enclosed over the whole interval: on the Chebyshev float
    path directly, the exponential family's by the Arb path.
    """
    fam, p = normalise_family(family, params)
    s = np.asarray(s_points, dtype=float).reshape(-1)
    nlo = np.atleast_1d(np.asarray(nu_lo, dtype=float)).reshape(-1)
    nhi = np.atleast_1d(np.asarray(nu_hi, dtype=float)).reshape(-1)
    order = int(order)
    if order < 0:
        raise ValueError("order must be >= 0")
    if nlo.shape != nhi.shape:
        raise ValueError(f"nu_lo and nu_hi must have the same length, got {nlo.shape} and {nhi.shape}")
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(nlo)) and np.all(np.isfinite(nhi))):
        raise ValueError("sensor points and nu intervals must be finite")
    if np.any(s < 0) or np.any(s > 1):
        raise ValueError("sensor points must lie in [0, 1]")
    if np.any(nlo > nhi):
        raise ValueError("need nu_lo <= nu_hi")
    if method not in ("auto", "arb", "float"):
        raise ValueError(f"method must be auto, arb or float, got {method!r}")
    res = None
    boxed = fam == "exponential" and any(is_interval_param(v) for v in p.values())
    if method in ("auto", "float") and fam in ("chebyshev", "exponential") and not boxed:
        with np.errstate(all="ignore"):
            if fam == "chebyshev":
                res = _taylor_chebyshev_float(p, s, nlo, nhi, order, prec)
            else:
                res = _taylor_exponential_float(p, s, nlo, nhi, order)
        if res is not None and not (np.all(np.isfinite(res[0])) and np.all(np.isfinite(res[1]))):
            res = None
        if res is not None:
            return TaylorEnclosure(lo=res[0], hi=res[1], method="float")
        if method == "float":
            raise ValueError("float path unavailable for these arguments (overflow or huge arguments)")
    elif method == "float":
        raise ValueError(f"no float path for family {fam!r}")
    fns = family_functions(fam, p, max_nu_order=order, prec=prec)
    lo, hi = _taylor_arb(fns, s, nlo, nhi, order, prec)
    return TaylorEnclosure(lo=lo, hi=hi, method="arb")
