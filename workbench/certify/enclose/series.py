"""Chebyshev series helpers of :mod:`.kernel`: basis change, derivative, rounding, Clenshaw.

Everything here is either exact/ball arithmetic (python-flint ``arb``, ``arb_poly``,
``arb_series``) or IEEE-754 double arithmetic with a *proved* error bound.

* :func:`mono_to_cheb01` — monomial coefficients on [0, 1] → coefficients in the shifted
  Chebyshev basis T*_k(x) = T_k(2x − 1) (exact rational matrix, ball arithmetic).
* :func:`cheb01_derivative` — Chebyshev coefficients of d/dx (recurrence, ball arithmetic).
* :func:`round_cheb` — float64 coefficients plus a rigorous bound on sup_[0,1] of what the
  rounding and the truncation left out (|T*_k| ≤ 1 on [0, 1]).
* :func:`clenshaw` — float64 Clenshaw evaluation with a running (a-posteriori) rigorous
  error bound; the proof is in its docstring.

What it assumes: Arb's guarantees and A1/A4 of :mod:`..arith.floats` (the float Clenshaw
error bound is a-posteriori, from correctly rounded operations).
"""

from __future__ import annotations

import functools
from typing import Sequence

import numpy as np
from flint import arb, arb_mat, ctx

from ..arith.floats import U, up_sum
from ..arith.arb_float import upper, working_precision


@functools.lru_cache(maxsize=32)
def _mono_to_cheb01_matrix(n: int, prec: int) -> arb_mat:
    """(n × n) matrix M with x^i = Σ_k M[k, i] T*_k(x) on [0, 1], T*_k(x) = T_k(2x − 1).

    x^i = 2^{1−2i} Σ'_{k=0}^{i} C(2i, i−k) T*_k(x), the primed sum halving the k = 0 term
    (from x = (1 + cos φ)/2 = cos²(φ/2) and cos^{2i}(φ/2) expanded in cos(kφ)).  The entries
    are dyadic rationals; ``arb`` rounds them into balls when ``prec`` is too small.
    """
    with working_precision(prec, ctx.cap):
        entries = []
        for k in range(n):
            for i in range(n):
                if k > i:
                    entries.append(arb(0))
                    continue
                c = arb.bin_uiui(2 * i, i - k)
                e = (2 * i) if k == 0 else (2 * i - 1)
                entries.append(c * arb(2) ** (-e))
        return arb_mat(n, n, entries)


def mono_to_cheb01(columns: Sequence[Sequence[arb]], n: int | None = None) -> list[list[arb]]:
    """Convert several monomial coefficient vectors (on [0, 1]) to T*_k coefficients.

    ``columns``: list of coefficient lists (index = power); all are padded to length ``n``.
    Returns the list of T*-coefficient lists (length ``n`` each).  One ball matrix product.
    """
    if n is None:
        n = max(1, max(len(c) for c in columns))
    m = len(columns)
    if m == 0:
        return []
    M = _mono_to_cheb01_matrix(n, ctx.prec)
    V = arb_mat(n, m)
    for j, col in enumerate(columns):
        for i, c in enumerate(col[:n]):
            V[i, j] = c
        if len(col) > n:
            raise ValueError("coefficient vector longer than the conversion size")
    W = M * V
    return [[W[k, j] for k in range(n)] for j in range(m)]


def cheb01_derivative(c: Sequence[arb]) -> list[arb]:
    """T*-coefficients of p' where p = Σ c_k T*_k on [0, 1] (ball arithmetic).

    With y = 2x − 1, d/dx = 2 d/dy, and for q = Σ_{k≤n} c_k T_k(y) the derivative
    q' = Σ_{k<n} d_k T_k has d_{k−1} = d_{k+1} + 2k c_k (d_n = d_{n+1} = 0), d_0 then halved.
    """
    n = len(c) - 1
    if n <= 0:
        return [arb(0)]
    d = [arb(0)] * (n + 2)
    for k in range(n, 0, -1):
        d[k - 1] = d[k + 1] + 2 * k * c[k]
    d[0] = d[0] / 2
    return [2 * v for v in d[:n]]


def cheb_abs_sum(c: Sequence[arb]) -> arb:
    """Σ |c_k| (upper bound of sup_[0,1] |Σ c_k T*_k| since |T*_k| ≤ 1), as an exact arb."""
    s = arb(0)
    for v in c:
        s += v.abs_upper()
    return s.upper()


def round_cheb(c: Sequence[arb], rel_tol: float = 2.0**-64, abs_tol: float = 1e-40) -> tuple[np.ndarray, float]:
    """Float64 T*-coefficients ĝ and ε with sup_[0,1] |Σ c_k T*_k − Σ ĝ_k T*_k| ≤ ε (rigorous).

    The series is truncated after the last index D whose tail Σ_{k>D} |c_k| (exact upper
    bound) is ≤ max(abs_tol, rel_tol · Σ |c_k|); ε = Σ_{k≤D} |c_k − ĝ_k| + Σ_{k>D} |c_k|
    (each |c_k − ĝ_k| is the upper bound of a ball containing it, radius of c_k included).
    """
    n = len(c)
    # floats only *choose* D (rigour comes from the arb error sum below)
    mags = [abs(float(v.mid())) + float(v.rad()) for v in c]
    total = float(np.sum(mags))
    thresh = max(abs_tol, rel_tol * total)
    # tail sums from the back (floats used only to *choose* D; the bound below is in arb)
    D = n - 1
    tail = 0.0
    for k in range(n - 1, 0, -1):
        if tail + mags[k] > thresh:
            break
        tail += mags[k]
        D = k - 1
    g = np.array([float(v.mid()) for v in c[: D + 1]], dtype=float)
    err = arb(0)
    for k in range(D + 1):
        err += (c[k] - arb(g[k])).abs_upper()
    for k in range(D + 1, n):
        err += c[k].abs_upper()
    return g, upper(err)


def clenshaw(G: np.ndarray, x: np.ndarray, lip: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """S = Σ_k G[..., k] T*_k(x) in float64 with a rigorous bound on |S_computed − S_exact|.

    ``G``: shape (m, D+1) float coefficients (one row per polynomial; exact as given);
    ``x``: shape (n,) floats in [0, 1].  Returns (S, err), both shape (m, n), with
    |S − Σ_k G_k T_k(2x − 1)| ≤ err exactly (x as given, real arithmetic).

    Proof.  Let y = 2x − 1 (computed ŷ = fl(2x − 1), its exact error δ = (2x − 1) − ŷ
    obtained by Knuth's TwoSum, exact in round-to-nearest) and t = 2ŷ (exact).  Clenshaw:
    b_{D+1} = b_{D+2} = 0, b_k = G_k + t b_{k+1} − b_{k+2} (k = D..1), S = G_0 + ŷ b_1 − b_2.
    In floats each step is p = fl(t b_{k+1}), q = fl(G_k + p), b_k = fl(q − b_{k+2}); with
    round-to-nearest fl(z) = z/(1+δ'), |δ'| ≤ u, hence |z − fl(z)| ≤ u |fl(z)|, so the
    computed b̂_k = G_k + t b̂_{k+1} − b̂_{k+2} + ε_k with |ε_k| ≤ u (|p| + |q| + |b̂_k|)
    (computed quantities).  The differences d_k = b̂_k − b_k obey the same recurrence driven
    by ε_k, so d_k = Σ_{j≥k} ε_j U_{j−k}(ŷ), and S_computed − S(ŷ) = ŷ d_1 − d_2 + ε_0 =
    Σ_j ε_j T_j(ŷ) (ŷ U_{j−1} − U_{j−2} = T_j); |T_j| ≤ 1 on [−1, 1] gives
    |S_computed − S(ŷ)| ≤ u Σ_j (|p_j| + |q_j| + |b̂_j|).  Finally |S(ŷ) − S(y)| ≤ |δ| sup|S'|
    ≤ |δ| Σ_k k² |G_k| (Markov: |T_k'| ≤ k² on [−1, 1]); δ = 0 whenever x ≥ 1/4 (Sterbenz).
    The accumulated sum is itself rounded (non-negative terms): slack ``up``.  Subnormal
    results (relative model invalid) err by ≤ 2^-1075 each: covered by TINY.
    """
    G = np.atleast_2d(np.asarray(G, dtype=float))
    x = np.asarray(x, dtype=float).reshape(1, -1)
    m, D1 = G.shape
    a = 2.0 * x  # exact
    yh = a - 1.0
    # TwoSum(a, -1): exact error of the rounded sum
    bb = yh - a
    dl = (a - (yh - bb)) + (-1.0 - bb)
    t = 2.0 * yh
    b1 = np.zeros((m, x.shape[1]))
    b2 = np.zeros((m, x.shape[1]))
    acc = np.zeros((m, x.shape[1]))
    for k in range(D1 - 1, 0, -1):
        p = t * b1
        q = G[:, k : k + 1] + p
        bk = q - b2
        acc += np.abs(p)
        acc += np.abs(q)
        acc += np.abs(bk)
        b2 = b1
        b1 = bk
    p = yh * b1
    q = G[:, :1] + p
    S = q - b2
    acc += np.abs(p) + np.abs(q) + np.abs(S)
    err = up_sum(U * acc)
    if np.any(dl != 0.0):
        if lip is None:
            k2 = np.arange(D1, dtype=float) ** 2
            lip = up_sum(np.abs(G) @ k2)
        err = up_sum(err + np.abs(dl) * np.asarray(lip).reshape(-1, 1))
    if not (np.all(np.isfinite(S)) and np.all(np.isfinite(err))):
        raise FloatingPointError("non-finite value in the Clenshaw evaluation")
    return S, err


