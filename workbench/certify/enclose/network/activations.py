"""Activations σ ∈ {tanh, relu, silu} and σ^{(j)}: rigorous values at points, ranges over intervals.

Jets go to order 4 for tanh, 3 for SiLU and 1 for ReLU (:data:`MAX_ORDER_BY_ACTIVATION`); the
affine mode needs one order more over intervals, so σ^{(j)} is enclosed for j ≤ 5 (tanh), 4 (SiLU).

What it proves: :func:`activation_range` returns intervals containing σ^{(j)} over each
pre-activation interval: the hull of the end-point values and of the values at the critical
points inside, the critical points isolated once, rigorously, with Arb on [−40, 40] (outside,
there are none: :func:`_critical_table`).  ReLU: σ' by the Clarke generalised derivative ({1},
{0}, or [0, 1] on an interval meeting 0).

What it assumes: A1 and A3 (exp/tanh within 8 ulp) of :mod:`...arith.floats`; Arb's guarantees.
"""

from __future__ import annotations

import functools

import numpy as np

from ...arith.floats import fadd, fmul, fscale, fsq, fsub, libm_enclosure, next_down, next_up
from ...arith.arb_float import lower, upper
from ...arith.intervals import Enclosure


TAIL = 40.0  # σ^{(k)}, k ≤ 6 (tanh) / 5 (SiLU), has no zero outside [-TAIL, TAIL]

# the highest jet order per activation (the affine mode uses σ^{(order+1)}, the critical table σ^{(order+2)})
MAX_ORDER_BY_ACTIVATION = {"relu": 1, "tanh": 4, "silu": 3}
MAX_ORDER = max(MAX_ORDER_BY_ACTIVATION.values())

_RELU_MSG = (
    "ReLU networks have no enclosure of order >= 2: the second derivative of ReLU is zero "
    "almost everywhere plus Dirac jumps at the kinks (a step in the first derivative), so "
    "derivatives of order 2 and 3 of the network do not exist as functions; use a tanh or "
    "silu network for order >= 2"
)


def act_points(act: str, x: np.ndarray, M: int):
    """[(lo, hi) of σ^{(j)}(x) for j = 0..M] at the exact float points x."""
    X = (x, x)
    if act == "relu":
        if M >= 2:
            raise ValueError(_RELU_MSG)
        out = [(np.maximum(x, 0.0), np.maximum(x, 0.0))]
        if M >= 1:
            out.append((np.where(x > 0, 1.0, 0.0), np.where(x < 0, 0.0, 1.0)))
        return out
    if act == "tanh":
        tl, th = libm_enclosure(np.tanh(x))
        T = (np.maximum(tl, -1.0), np.minimum(th, 1.0))
        out = [T]
        if M == 0:
            return out
        # q = tanh' = 1 − tanh² = 4E/(1+E)², E = exp(−2|x|) ∈ [0, 1]; q is increasing in E.
        el, eh = libm_enclosure(np.exp(-2.0 * np.abs(x)))
        el = np.clip(el, 0.0, 1.0)
        eh = np.clip(eh, 0.0, 1.0)
        d_lo = next_up(next_up(1.0 + el) ** 2)
        d_hi = next_down(next_down(1.0 + eh) ** 2)
        Q = (np.maximum(next_down(4.0 * el / d_lo), 0.0), np.minimum(next_up(4.0 * eh / d_hi), 1.0))
        out.append(Q)
        if M >= 2:
            out.append(fscale(-2.0, fmul(T, Q)))  # tanh'' = −2 t q
        if M >= 3:
            out.append(fsub(fscale(4.0, Q), fscale(6.0, fsq(Q))))  # tanh''' = q(6t² − 2) = 4q − 6q²
        if M >= 4:
            out.append(fscale(8.0, fmul(fmul(T, Q), fsub(fscale(3.0, Q), (1.0, 1.0)))))  # 8tq(3q − 1)
        if M >= 5:  # tanh^(5) = 8q(15q² − 15q + 2) = 8q(2 − 15q(1 − q))
            inner = fsub((2.0, 2.0), fscale(15.0, fmul(Q, fsub((1.0, 1.0), Q))))
            out.append(fscale(8.0, fmul(Q, inner)))
        if M >= 6:
            raise ValueError("tanh: derivatives of order > 5 are not enclosed at points")
        return out
    if act == "silu":
        # s = sigmoid(x), c = 1 − s, both from e = exp(−|x|) ∈ [0, 1] without cancellation.
        el, eh = libm_enclosure(np.exp(-np.abs(x)))
        el = np.clip(el, 0.0, 1.0)
        eh = np.clip(eh, 0.0, 1.0)
        A = (next_down(1.0 / next_up(1.0 + eh)), next_up(1.0 / next_down(1.0 + el)))  # 1/(1+e), decreasing in e
        B = (next_down(el / next_up(1.0 + el)), next_up(eh / next_down(1.0 + eh)))  # e/(1+e), increasing in e
        pos = x >= 0
        S = (np.where(pos, A[0], B[0]), np.where(pos, A[1], B[1]))
        C = (np.where(pos, B[0], A[0]), np.where(pos, B[1], A[1]))
        out = [fmul(X, S)]  # σ = x s
        if M >= 1:
            out.append(fmul(S, fadd((1.0, 1.0), fmul(X, C))))  # σ' = s(1 + x c)
        if M >= 2:
            SC = fmul(S, C)
            CmS = fsub(C, S)
            out.append(fmul(SC, fadd((2.0, 2.0), fmul(X, CmS))))  # σ'' = s c (2 + x(c − s))
        if M >= 3:
            inner = fadd(fscale(3.0, CmS), fmul(X, fsub((1.0, 1.0), fscale(6.0, SC))))
            out.append(fmul(SC, inner))  # σ''' = s c (3(c − s) + x(1 − 6 s c))
        if M >= 4:  # σ'''' = s c (x(c − s)(1 − 12 s c) + 4(1 − 6 s c))
            inner = fadd(
                fmul(X, fmul(CmS, fsub((1.0, 1.0), fscale(12.0, SC)))), fscale(4.0, fsub((1.0, 1.0), fscale(6.0, SC)))
            )
            out.append(fmul(SC, inner))
        if M >= 5:
            raise ValueError("silu: derivatives of order > 4 are not enclosed at points")
        return out
    raise ValueError(f"unknown activation {act!r}")


def _arb_act(act: str, k: int, z):
    """σ^{(k)}(z), k = 0..6 (tanh) / 0..5 (SiLU), in arb ball arithmetic (a rigorous interval extension)."""
    if act == "tanh":
        t = z.tanh()
        q = 1 - t * t
        t2 = t * t
        return [t, q, -2 * t * q, q * (6 * t2 - 2), 8 * t * q * (2 - 3 * t2), 8 * q * (2 - 15 * t2 + 15 * t2 * t2),
                -16 * t * q * (17 - 60 * t2 + 45 * t2 * t2)][k]
    s = 1 / (1 + (-z).exp())
    c = 1 - s
    sd = [
        s,
        s * c,
        s * c * (1 - 2 * s),
        s * c * (1 - 6 * s + 6 * s * s),
        s * c * (1 - 2 * s) * (1 - 12 * s + 12 * s * s),
        s * c * (1 - 30 * s + 150 * s**2 - 240 * s**3 + 120 * s**4),
    ]
    return z * s if k == 0 else z * sd[k] + k * sd[k - 1]


@functools.lru_cache(maxsize=None)
def _critical_table(act: str) -> tuple:
    """For j ≤ order + 1 (order = :data:`MAX_ORDER_BY_ACTIVATION`): clusters (c_lo, c_hi, y_lo, y_hi)
    of the critical points of σ^{(j)}.

    Every zero of σ^{(j+1)} lies in some [c_lo, c_hi], and σ^{(j)}([c_lo, c_hi]) ⊂
    [y_lo, y_hi].  Found by bisection of [−40, 40] into dyadic pieces with arb ball
    arithmetic: a piece on which the ball value of σ^{(j+1)} excludes 0 has no zero;
    pieces narrower than 2^-40 that are not excluded are kept and merged.

    No zeros outside [−40, 40] (k = j + 1 = 1..6): tanh^{(k)} = (1 − t²) q_k(t) with
    q_1 = 1, q_2 = −2t, q_3 = 6t² − 2, q_4 = 8t(2 − 3t²), q_5 = 8(2 − 15t² + 15t⁴),
    q_6 = −16t(17 − 60t² + 45t⁴) (zeros at |t| = 0, 0.639, 0.962), all nonzero for |t| > 0.99.
    SiLU: σ^{(k)} = z s^{(k)} + k s^{(k−1)}; for z ≤ −40,
    s^{(k)}(z) = Σ_n (−1)^{n+1} n^k e^{nz} is alternating with decreasing terms
    (e^z < 2^-5), so s^{(k)}/e^z ∈ [1 − 32e^{−40}, 1] and σ^{(k)} ≤ e^z(−40(1 − 32e^{−40})
    + 5) < 0; for z ≥ 40, σ(z) = z + σ(−z) gives σ'(z) = 1 − σ'(−z) > 1 and
    σ^{(k)}(z) = (−1)^k σ^{(k)}(−z) ≠ 0 for k ≥ 2.
    """
    from flint import arb, ctx

    old = ctx.prec
    ctx.prec = 128
    try:
        table = []
        w0 = 2 * TAIL / 256
        for j in range(MAX_ORDER_BY_ACTIVATION[act] + 2):
            stack = [(-TAIL + i * w0, -TAIL + (i + 1) * w0) for i in range(256)]
            cands = []
            while stack:
                a, b = stack.pop()
                ball = arb(0.5 * (a + b), 0.5 * (b - a))
                v = _arb_act(act, j + 1, ball)
                if not v.contains(0):
                    continue
                if b - a <= 2.0**-40:
                    cands.append((a, b))
                else:
                    m = 0.5 * (a + b)
                    stack.append((a, m))
                    stack.append((m, b))
            cands.sort()
            clusters = []
            for a, b in cands:
                if clusters and clusters[-1][1] >= a:
                    clusters[-1][1] = max(clusters[-1][1], b)
                else:
                    clusters.append([a, b])
            rows = []
            for a, b in clusters:
                # mean-value form: σ^{(j)}(C) ⊂ σ^{(j)}(m) + σ^{(j+1)}(C)·(C − m), second order in |C|
                m = arb(0.5 * (a + b))
                dev = arb(0, 0.5 * (b - a))
                v = _arb_act(act, j, m) + _arb_act(act, j + 1, m + dev) * dev
                ylo, yhi = lower(v), upper(v)
                rows.append((a, b, ylo, yhi))
            table.append(tuple(rows))
        return tuple(table)
    finally:
        ctx.prec = old


def relu_slope(lo, hi, pattern=None):
    """Clarke σ' of ReLU over [lo, hi]: {1} on (0, ∞), {0} on (−∞, 0), [0, 1] where the
    interval meets 0 (an *uncertain* neuron).  ``pattern`` (a :class:`ReluPatterns` layer
    entry) records the uncertain neurons and, where it forces a state (0 or 1, not NaN),
    puts that state for an uncertain neuron instead of [0, 1]."""
    d_lo, d_hi = np.where(lo > 0, 1.0, 0.0), np.where(hi < 0, 0.0, 1.0)
    if pattern is not None:
        unc = d_lo != d_hi
        pattern.record(np.where(unc, np.nan, d_lo))
        f = pattern.force_for(unc.shape)
        if f is not None:
            use = unc & ~np.isnan(f)
            d_lo, d_hi = np.where(use, f, d_lo), np.where(use, f, d_hi)
    return d_lo, d_hi


def act_range(act: str, lo: np.ndarray, hi: np.ndarray, M: int, pattern=None):
    """[(L, H) ⊇ σ^{(j)}([lo, hi]) for j = 0..M] elementwise."""
    if act == "relu":
        if M >= 2:
            raise ValueError(_RELU_MSG)
        out = [(np.maximum(lo, 0.0), np.maximum(hi, 0.0))]
        if M >= 1:
            out.append(relu_slope(lo, hi, pattern))
        return out
    n = lo.size
    both = act_points(act, np.concatenate([lo.ravel(), hi.ravel()]), M)
    table = _critical_table(act)
    out = []
    for j in range(M + 1):
        L = np.minimum(both[j][0][:n], both[j][0][n:]).reshape(lo.shape)
        H = np.maximum(both[j][1][:n], both[j][1][n:]).reshape(lo.shape)
        for c_lo, c_hi, y_lo, y_hi in table[j]:
            meet = (lo <= c_hi) & (hi >= c_lo)
            if meet.any():
                L = np.where(meet, np.minimum(L, y_lo), L)
                H = np.where(meet, np.maximum(H, y_hi), H)
        out.append((L, H))
    return out


def check_order(order: int, activation: str) -> None:
    if activation not in MAX_ORDER_BY_ACTIVATION:
        raise ValueError(f"unknown activation {activation!r}")
    if activation == "relu" and isinstance(order, (int, np.integer)) and order >= 2:
        raise ValueError(_RELU_MSG)
    top = MAX_ORDER_BY_ACTIVATION[activation]
    if not isinstance(order, (int, np.integer)) or order < 0 or order > top:
        raise ValueError(f"order must be an integer in [0, {top}] for a {activation} network, got {order!r}")


def activation_range(activation: str, z, order: int = 0) -> list[Enclosure]:
    """Enclosures of σ, σ', …, σ^{(order)} over the intervals z (an Enclosure or (lo, hi)).

    tanh/silu: hull of rigorous end-point values and of the arb-enclosed values at the
    critical points inside (tight: exact range up to a few ulp).  relu: orders 0, 1 with
    the Clarke derivative; order ≥ 2 raises ``ValueError``.
    """
    check_order(order, activation)
    z = Enclosure.coerce(z)
    with np.errstate(over="ignore", invalid="ignore"):
        return [Enclosure(*p) for p in act_range(activation, z.lo, z.hi, order)]


