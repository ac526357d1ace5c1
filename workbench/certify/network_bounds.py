"""Rigorous enclosures of the DeepONet k̂(x, ν) and its derivatives over cells.

What is enclosed
----------------
The network of :mod:`workbench.operator.model` (DeepXDE's ``DeepONetCartesianProd``),

    k̂(x, ν) = Σ_q g_q(u(ν)) φ_q(x) + b,      φ_q(x) = σ(f_q(t(x))),

with branch MLP g, trunk MLP f (σ after every hidden layer, σ once more on the trunk
output), branch input u(ν) = β(s_1 … s_G, ν) with ν inserted at ``nu_index``, and trunk
input t(x) = x, or t(x) = c − x with c = fl(s_1 + s_G) (exactly the float constant
``OperatorModel.trunk_points`` uses) for an ``output_reversed`` model.  The weights are
the stored float32/float64 numbers, cast exactly to float64: the enclosed function is
the *real-arithmetic* network with those weights.  Every routine here returns, for
every cell, an interval [lo, hi] that contains the exact real value of the quantity for
every point of the cell, in spite of floating-point rounding.

Taylor mode.  Along a scalar parameter s (s = x for the trunk, s = ν for the branch) the
derivatives z, z', z'', z''' of every layer are propagated as intervals: linear layers
map every order exactly (y^{(m)} = W z^{(m)}, the bias only on order 0), activations by
Faà di Bruno, (σ∘z)' = σ'z', (σ∘z)'' = σ''z'² + σ'z'', (σ∘z)''' = σ'''z'³ + 3σ''z'z'' +
σ'z''', where σ^{(j)} is enclosed over the whole pre-activation interval (range over an
interval = hull of the endpoint values and of the values at the critical points inside,
see :func:`activation_range`).  Because each factor encloses the corresponding function
over the whole cell, the products enclose the derivative at every point of it (the
inclusion property of interval extensions, the "fundamental theorem of interval
arithmetic"; Moore, Kearfott & Cloud, *Introduction to Interval Analysis*, SIAM 2009).
ReLU: orders 0 and 1 only, σ' enclosed by the Clarke generalised derivative ({1}, {0},
or [0, 1] on an interval that meets 0); then the order-1 enclosure contains Clarke's
generalised derivative of the composite (chain rule and generalised Jacobian, Clarke,
*Optimization and Nonsmooth Analysis*, Wiley 1983, §2.6), hence every classical
derivative where it exists and, by Lebourg's mean-value theorem (ibid. §2.3), every
difference quotient over the cell.  Order ≥ 2 with ReLU raises ``ValueError``.  Where a
branch neuron switches inside a ν-cell, ∂_ν k̂ jumps, and [0, 1] per neuron turns the p
branch derivatives into independent intervals (a box); :func:`branch_pattern_hull`
replaces that by the hull over the 2^m activation patterns of the m uncertain neurons.

Soundness of the floating-point arithmetic (IEEE-754 binary64, round-to-nearest,
unit roundoff u = 2^-53)
-------------------------------------------------------------------------------
1. Elementwise +, −, ×, / are correctly rounded, so the exact result lies between
   ``nextafter(r, -inf)`` and ``nextafter(r, +inf)`` of the computed r (also for
   underflow and overflow); every elementwise interval operation widens its computed
   end points outward by one ulp this way ("one-ulp outward widening").
2. Matrix products use midpoint–radius arithmetic (Rump, "Fast and parallel interval
   arithmetic", BIT 39 (1999) 534–554): for A = ⟨A_m, A_r⟩, B = ⟨B_m, B_r⟩ the exact
   product set lies in ⟨A_m B_m, |A_m| B_r + A_r (|B_m| + B_r)⟩.  The computed
   C = fl(A_m B_m) obeys |C − A_m B_m| ≤ γ_k |A_m||B_m| + k η with γ_k = k u/(1 − k u)
   for *any* order of summation, with or without FMA (Higham, *Accuracy and Stability of
   Numerical Algorithms*, 2nd ed., SIAM 2002, §3.1, the inner-product bound
   |fl(xᵀy) − xᵀy| ≤ γ_n |x|ᵀ|y|; the k η term covers underflow, η = 2^-1021 also
   covers flush-to-zero).  Products of
   non-negative matrices X, Y (the radius terms) satisfy X Y ≤ (fl(X Y) + k η)/(1 − γ_k)
   ≤ (fl(X Y) + k η)(1 + (k + 1) 2^-51), each step rounded upward with 1.  The
   radius is then |A_m|(B_r + γ_k |B_m|) + A_r(|B_m| + B_r) + k η, computed that way, and
   the result interval is [↓(C − R), ↑(C + R)].  This assumes BLAS computes each entry of
   a product as a sum of the pairwise products in some order (true for OpenBLAS/MKL
   dgemm; a Strassen-type algorithm would break it).
3. ``exp`` and ``tanh`` are not correctly rounded.  *Assumption*: numpy's float64
   versions are accurate to 8 ulp; their results are widened by 2^-49·|y| + 2^-1000.
   (Measured against arb: below 2 ulp, ``test_libm_accuracy_assumption``.)  This is
   the one ingredient that rests on an accuracy claim rather than on IEEE-754.
4. Critical points of σ^{(j)} (j ≤ 3) are isolated once, rigorously, with arb ball
   arithmetic (python-flint) on [−40, 40]; outside it there are none (see
   :func:`_critical_table`), so the range of σ^{(j)} over an interval is the hull of its
   end-point values and the (arb-enclosed) values on the critical clusters it meets.

So each operation maps enclosures to enclosures, and by induction over the network the
outputs enclose the exact values.  Width: the enclosures are first-order (width O(h) on
cells of width h); a point cell (lo == hi) gives width of a few ulp times the
magnitudes involved.

Affine mode (the default for the trunk; for the branch when ``u_center`` is given).
Plain intervals forget that all inputs of a cell move with one scalar, so the width
grows like the |W|-norm of every layer (the wrapping effect): on the paper-size net
≈ 170× the true variation of k̂ over a cell.  In affine mode each Taylor coefficient is
also carried as c + s·δ + [−e, e] in the cell offset δ (|δ| ≤ r): linear layers map c
and s exactly, σ^{(j)} is linearised about c with remainder (σ^{(j+1)}(ξ) − σ^{(j+1)}(c))·
(y − c) (σ^{(j+1)} enclosed as above, hence order-4 ranges for the order-3 jet), ReLU by
its chord relaxation, and the kernel sum Σ_q g_q φ_q multiplies the affine forms before
taking the range, so the cancellations of the p-term sum survive.  The width then tends
to 2 r_ν |∂_ν k̂| + 2 r_x |∂_x k̂| (the true variation) with an O(r²) excess; every
returned enclosure is the intersection of the interval and affine ones.  Rounding in
affine mode: see the comment block before :func:`_fin`.

The fast non-rigorous path :func:`kernel_derivatives_points` evaluates the same Taylor
recursion in plain float64 on a tensor grid (for dense lower-bound sampling).
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from workbench.operator.model import DeepONet, OperatorModel

__all__ = [
    "Enclosure",
    "Jet",
    "matmul",
    "activation_range",
    "mlp_taylor",
    "trunk_taylor",
    "branch_taylor",
    "branch_input_derivs",
    "kernel_derivative",
    "kernel_enclosures",
    "kernel_derivatives_points",
    "ReluPatterns",
    "branch_pattern_hull",
    "cell_center",
    "MAX_ORDER",
]

MAX_ORDER = 3
U = 2.0**-53  # unit roundoff of binary64
ETA = 2.0**-1021  # absolute error allowance per matrix-product term (underflow, incl. flush-to-zero)
LIBM_REL = 2.0**-49  # allowance for exp/tanh: 8 ulp relative
LIBM_ABS = 2.0**-1000  # ... plus an absolute allowance in the subnormal range
TAIL = 40.0  # σ^{(j+1)}, j ≤ 3, has no zero outside [-TAIL, TAIL]

_RELU_MSG = (
    "ReLU networks have no enclosure of order >= 2: the second derivative of ReLU is zero "
    "almost everywhere plus Dirac jumps at the kinks (a step in the first derivative), so "
    "derivatives of order 2 and 3 of the network do not exist as functions; use a tanh or "
    "silu network for order >= 2"
)


def _down(x):
    return np.nextafter(x, -np.inf)


def _up(x):
    return np.nextafter(x, np.inf)


# ---------------------------------------------------------------------------
# Interval type and elementwise interval operations
# ---------------------------------------------------------------------------


def _add(a, b):
    return _down(a[0] + b[0]), _up(a[1] + b[1])


def _sub(a, b):
    return _down(a[0] - b[1]), _up(a[1] - b[0])


def _mul(a, b):
    p1 = a[0] * b[0]
    p2 = a[0] * b[1]
    p3 = a[1] * b[0]
    p4 = a[1] * b[1]
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    return _down(lo), _up(hi)


def _scale(c: float, a):
    """c·a for an exact float c."""
    if c >= 0:
        return _down(c * a[0]), _up(c * a[1])
    return _down(c * a[1]), _up(c * a[0])


def _sq(a):
    lo, hi = a
    l2 = lo * lo
    h2 = hi * hi
    straddle = (lo < 0) & (hi > 0)
    low = np.where(straddle, 0.0, np.maximum(_down(np.minimum(l2, h2)), 0.0))
    return low, _up(np.maximum(l2, h2))


def _cube(a):
    """x³ is increasing; two roundings are covered by three ulps (|err| < 2.0001 u |x³|)."""
    lo, hi = a
    c_lo = lo * lo * lo
    c_hi = hi * hi * hi
    return _down(_down(_down(c_lo))), _up(_up(_up(c_hi)))


def _midrad(lo, hi):
    """Any float midpoint and a radius rounded upward so that [lo, hi] ⊂ ⟨mid, rad⟩."""
    mid = 0.5 * lo + 0.5 * hi
    rad = _up(np.maximum(mid - lo, hi - mid))
    return mid, np.maximum(rad, 0.0)


@dataclass(frozen=True, eq=False)
class Enclosure:
    """An interval array [lo, hi] (float64, lo ≤ hi elementwise, finite).

    Arithmetic (+, −, ×, :meth:`sq`) rounds outward (one ulp per operation), so the
    result encloses every exact result over the members of the operands; ``@`` is the
    rounding-safe midpoint–radius product of :func:`matmul`.  See the module docstring
    for the soundness argument (Rump 1999; Higham 2002, ch. 3).
    """

    lo: np.ndarray
    hi: np.ndarray

    __array_ufunc__ = None  # make ``ndarray op Enclosure`` defer to the reflected Enclosure op

    def __post_init__(self):
        lo = np.asarray(self.lo, dtype=np.float64)
        hi = np.asarray(self.hi, dtype=np.float64)
        if lo.shape != hi.shape:
            lo, hi = np.broadcast_arrays(lo, hi)
            lo, hi = lo.copy(), hi.copy()
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ValueError("enclosure is not finite (NaN/inf input, or the bound overflowed)")
        if np.any(lo > hi):
            raise ValueError("enclosure needs lo <= hi elementwise")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    # constructors -----------------------------------------------------------
    @classmethod
    def point(cls, x) -> "Enclosure":
        x = np.asarray(x, dtype=np.float64)
        return cls(x, x.copy())

    @classmethod
    def zeros(cls, shape) -> "Enclosure":
        return cls(np.zeros(shape), np.zeros(shape))

    @classmethod
    def from_mid_rad(cls, mid, rad) -> "Enclosure":
        """[mid − rad, mid + rad], rounded outward (rad ≥ 0)."""
        mid = np.asarray(mid, dtype=np.float64)
        rad = np.asarray(rad, dtype=np.float64)
        if np.any(rad < 0):
            raise ValueError("radius must be >= 0")
        return cls(_down(mid - rad), _up(mid + rad))

    @classmethod
    def coerce(cls, obj) -> "Enclosure":
        """An Enclosure, a (lo, hi) pair, or an array of exact points."""
        if isinstance(obj, Enclosure):
            return obj
        if isinstance(obj, tuple) and len(obj) == 2:
            return cls(obj[0], obj[1])
        return cls.point(obj)

    @classmethod
    def _raw(cls, pair) -> "Enclosure":
        e = object.__new__(cls)
        object.__setattr__(e, "lo", pair[0])
        object.__setattr__(e, "hi", pair[1])
        return e

    # views ---------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, ...]:
        return self.lo.shape

    @property
    def T(self) -> "Enclosure":
        return Enclosure._raw((self.lo.T, self.hi.T))

    def __getitem__(self, idx) -> "Enclosure":
        return Enclosure._raw((self.lo[idx], self.hi[idx]))

    def _pair(self):
        return self.lo, self.hi

    # measures ------------------------------------------------------------
    def mid(self) -> np.ndarray:
        """A float midpoint (approximate; for the rigorous radius use :meth:`rad`)."""
        return 0.5 * self.lo + 0.5 * self.hi

    def rad(self) -> np.ndarray:
        """An upper bound of the radius about :meth:`mid`."""
        return _midrad(self.lo, self.hi)[1]

    def width(self) -> np.ndarray:
        """Upper bound of hi − lo."""
        return _up(self.hi - self.lo)

    def mag(self) -> np.ndarray:
        """max |v| over the interval (exact)."""
        return np.maximum(np.abs(self.lo), np.abs(self.hi))

    def mig(self) -> np.ndarray:
        """min |v| over the interval (exact; 0 where the interval contains 0)."""
        m = np.minimum(np.abs(self.lo), np.abs(self.hi))
        return np.where((self.lo <= 0) & (self.hi >= 0), 0.0, m)

    def contains(self, x, tol: float = 0.0) -> np.ndarray:
        """Elementwise lo − tol ≤ x ≤ hi + tol."""
        x = np.asarray(x, dtype=np.float64)
        return (x >= self.lo - tol) & (x <= self.hi + tol)

    def hull(self, other: "Enclosure") -> "Enclosure":
        return Enclosure(np.minimum(self.lo, other.lo), np.maximum(self.hi, other.hi))

    def intersect(self, other: "Enclosure") -> "Enclosure":
        """Intersection (both must enclose the same quantity, so it is never empty)."""
        lo = np.maximum(self.lo, other.lo)
        hi = np.minimum(self.hi, other.hi)
        if np.any(lo > hi):
            raise ValueError("empty intersection: the two enclosures are inconsistent")
        return Enclosure._raw((lo, hi))

    # arithmetic ----------------------------------------------------------
    def __add__(self, other) -> "Enclosure":
        return Enclosure._raw(_add(self._pair(), Enclosure.coerce(other)._pair()))

    __radd__ = __add__

    def __sub__(self, other) -> "Enclosure":
        return Enclosure._raw(_sub(self._pair(), Enclosure.coerce(other)._pair()))

    def __rsub__(self, other) -> "Enclosure":
        return Enclosure._raw(_sub(Enclosure.coerce(other)._pair(), self._pair()))

    def __neg__(self) -> "Enclosure":
        return Enclosure._raw((-self.hi, -self.lo))

    def __mul__(self, other) -> "Enclosure":
        return Enclosure._raw(_mul(self._pair(), Enclosure.coerce(other)._pair()))

    __rmul__ = __mul__

    def __matmul__(self, other) -> "Enclosure":
        return matmul(self, other)

    def __rmatmul__(self, other) -> "Enclosure":
        return matmul(other, self)

    def sq(self) -> "Enclosure":
        return Enclosure._raw(_sq(self._pair()))

    def cube(self) -> "Enclosure":
        return Enclosure._raw(_cube(self._pair()))

    def __repr__(self) -> str:
        return f"Enclosure(shape={self.shape}, max width={float(np.max(self.width(), initial=0.0)):.3g})"


# ---------------------------------------------------------------------------
# Rounding-safe matrix products (Rump 1999 midpoint-radius, Higham ch. 3 error terms)
# ---------------------------------------------------------------------------


def _gamma_up(k: int) -> float:
    """k·2^-52 ≥ γ_k = k u / (1 − k u) (valid for k u ≤ 1/2)."""
    return k * 2.0**-52


def _mm_upper(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """An upper bound of the exact product X Y of non-negative float matrices."""
    k = X.shape[-1]
    P = X @ Y
    P = _up(P + k * ETA)
    return _up(P * (1.0 + (k + 1) * 2.0**-51))  # ≥ 1/(1 − γ_k), exactly representable


def _matmul_exact_right(lo, hi, W: np.ndarray, radW: np.ndarray):
    """Enclosure of {a W : a ∈ [lo, hi]} for an exact float matrix W (k, m).

    ``radW`` = vstack(|W|, ↑(γ_k |W|)) precomputed (see :func:`_rad_stack`).
    """
    k = W.shape[0]
    Am, Ar = _midrad(lo, hi)
    C = Am @ W
    R = _mm_upper(np.concatenate([Ar, np.abs(Am)], axis=-1), radW)
    R = _up(R + k * ETA)
    return _down(C - R), _up(C + R)


def _matmul_intervals(A, B):
    """Enclosure of {a b : a ∈ A, b ∈ B} for interval matrices A (n, k), B (k, m)."""
    k = A[0].shape[-1]
    Am, Ar = _midrad(*A)
    Bm, Br = _midrad(*B)
    C = Am @ Bm
    aBm = np.abs(Bm)
    g = _gamma_up(k)
    right = np.concatenate([_up(Br + _up(g * aBm)), _up(aBm + Br)], axis=0)
    R = _mm_upper(np.concatenate([np.abs(Am), Ar], axis=-1), right)
    R = _up(R + k * ETA)
    return _down(C - R), _up(C + R)


def _rad_stack(W: np.ndarray) -> np.ndarray:
    absW = np.abs(W)
    return np.concatenate([absW, _up(_gamma_up(W.shape[0]) * absW)], axis=0)


def matmul(A, B) -> Enclosure:
    """Rigorous A @ B where each of A, B is an :class:`Enclosure` or an exact float array.

    Midpoint–radius product with the a-priori rounding terms of the module docstring.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        if isinstance(A, Enclosure) and isinstance(B, Enclosure):
            pair = _matmul_intervals(A._pair(), B._pair())
        elif isinstance(A, Enclosure):
            W = np.asarray(B, dtype=np.float64)
            pair = _matmul_exact_right(A.lo, A.hi, W, _rad_stack(W))
        elif isinstance(B, Enclosure):
            W = np.asarray(A, dtype=np.float64)
            lo, hi = _matmul_exact_right(B.lo.T, B.hi.T, W.T, _rad_stack(W.T))
            pair = (lo.T, hi.T)
        else:
            return matmul(Enclosure.point(A), B)
    return Enclosure(*pair)


# ---------------------------------------------------------------------------
# Activations: rigorous values at points and ranges over intervals, orders 0..3
# ---------------------------------------------------------------------------


def _libm(y):
    """Enclosure of the exact value of a libm result y (exp, tanh): 8 ulp + 2^-1000."""
    a = np.abs(y) * LIBM_REL
    return _down(_down(y - a) - LIBM_ABS), _up(_up(y + a) + LIBM_ABS)


def _act_points(act: str, x: np.ndarray, M: int):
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
        tl, th = _libm(np.tanh(x))
        T = (np.maximum(tl, -1.0), np.minimum(th, 1.0))
        out = [T]
        if M == 0:
            return out
        # q = tanh' = 1 − tanh² = 4E/(1+E)², E = exp(−2|x|) ∈ [0, 1]; q is increasing in E.
        el, eh = _libm(np.exp(-2.0 * np.abs(x)))
        el = np.clip(el, 0.0, 1.0)
        eh = np.clip(eh, 0.0, 1.0)
        d_lo = _up(_up(1.0 + el) ** 2)
        d_hi = _down(_down(1.0 + eh) ** 2)
        Q = (np.maximum(_down(4.0 * el / d_lo), 0.0), np.minimum(_up(4.0 * eh / d_hi), 1.0))
        out.append(Q)
        if M >= 2:
            out.append(_scale(-2.0, _mul(T, Q)))  # tanh'' = −2 t q
        if M >= 3:
            out.append(_sub(_scale(4.0, Q), _scale(6.0, _sq(Q))))  # tanh''' = q(6t² − 2) = 4q − 6q²
        if M >= 4:
            out.append(_scale(8.0, _mul(_mul(T, Q), _sub(_scale(3.0, Q), (1.0, 1.0)))))  # 8tq(3q − 1)
        return out
    if act == "silu":
        # s = sigmoid(x), c = 1 − s, both from e = exp(−|x|) ∈ [0, 1] without cancellation.
        el, eh = _libm(np.exp(-np.abs(x)))
        el = np.clip(el, 0.0, 1.0)
        eh = np.clip(eh, 0.0, 1.0)
        A = (_down(1.0 / _up(1.0 + eh)), _up(1.0 / _down(1.0 + el)))  # 1/(1+e), decreasing in e
        B = (_down(el / _up(1.0 + el)), _up(eh / _down(1.0 + eh)))  # e/(1+e), increasing in e
        pos = x >= 0
        S = (np.where(pos, A[0], B[0]), np.where(pos, A[1], B[1]))
        C = (np.where(pos, B[0], A[0]), np.where(pos, B[1], A[1]))
        out = [_mul(X, S)]  # σ = x s
        if M >= 1:
            out.append(_mul(S, _add((1.0, 1.0), _mul(X, C))))  # σ' = s(1 + x c)
        if M >= 2:
            SC = _mul(S, C)
            CmS = _sub(C, S)
            out.append(_mul(SC, _add((2.0, 2.0), _mul(X, CmS))))  # σ'' = s c (2 + x(c − s))
        if M >= 3:
            inner = _add(_scale(3.0, CmS), _mul(X, _sub((1.0, 1.0), _scale(6.0, SC))))
            out.append(_mul(SC, inner))  # σ''' = s c (3(c − s) + x(1 − 6 s c))
        if M >= 4:  # σ'''' = s c (x(c − s)(1 − 12 s c) + 4(1 − 6 s c))
            inner = _add(
                _mul(X, _mul(CmS, _sub((1.0, 1.0), _scale(12.0, SC)))), _scale(4.0, _sub((1.0, 1.0), _scale(6.0, SC)))
            )
            out.append(_mul(SC, inner))
        return out
    raise ValueError(f"unknown activation {act!r}")


def _arb_act(act: str, k: int, z):
    """σ^{(k)}(z), k = 0..5, in arb ball arithmetic (a rigorous interval extension)."""
    if act == "tanh":
        t = z.tanh()
        q = 1 - t * t
        t2 = t * t
        return [t, q, -2 * t * q, q * (6 * t2 - 2), 8 * t * q * (2 - 3 * t2), 8 * q * (2 - 15 * t2 + 15 * t2 * t2)][k]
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
    """For j = 0..4: clusters (c_lo, c_hi, y_lo, y_hi) of the critical points of σ^{(j)}.

    Every zero of σ^{(j+1)} lies in some [c_lo, c_hi], and σ^{(j)}([c_lo, c_hi]) ⊂
    [y_lo, y_hi].  Found by bisection of [−40, 40] into dyadic pieces with arb ball
    arithmetic: a piece on which the ball value of σ^{(j+1)} excludes 0 has no zero;
    pieces narrower than 2^-40 that are not excluded are kept and merged.

    No zeros outside [−40, 40] (k = j + 1 = 1..5): tanh^{(k)} = (1 − t²) q_k(t) with
    q_1 = 1, q_2 = −2t, q_3 = 6t² − 2, q_4 = 8t(2 − 3t²), q_5 = 8(2 − 15t² + 15t⁴),
    nonzero for |t| > 0.99.  SiLU: σ^{(k)} = z s^{(k)} + k s^{(k−1)}; for z ≤ −40,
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
        for j in range(MAX_ORDER + 2):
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
                ylo = float(np.nextafter(float(v.lower()), -np.inf))
                yhi = float(np.nextafter(float(v.upper()), np.inf))
                rows.append((a, b, ylo, yhi))
            table.append(tuple(rows))
        return tuple(table)
    finally:
        ctx.prec = old


def _relu_slope(lo, hi, pattern=None):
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


def _act_range(act: str, lo: np.ndarray, hi: np.ndarray, M: int, pattern=None):
    """[(L, H) ⊇ σ^{(j)}([lo, hi]) for j = 0..M] elementwise."""
    if act == "relu":
        if M >= 2:
            raise ValueError(_RELU_MSG)
        out = [(np.maximum(lo, 0.0), np.maximum(hi, 0.0))]
        if M >= 1:
            out.append(_relu_slope(lo, hi, pattern))
        return out
    n = lo.size
    both = _act_points(act, np.concatenate([lo.ravel(), hi.ravel()]), M)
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


def activation_range(activation: str, z, order: int = 0) -> list[Enclosure]:
    """Enclosures of σ, σ', …, σ^{(order)} over the intervals z (an Enclosure or (lo, hi)).

    tanh/silu: hull of rigorous end-point values and of the arb-enclosed values at the
    critical points inside (tight: exact range up to a few ulp).  relu: orders 0, 1 with
    the Clarke derivative; order ≥ 2 raises ``ValueError``.
    """
    _check_order(order, activation)
    z = Enclosure.coerce(z)
    with np.errstate(over="ignore", invalid="ignore"):
        return [Enclosure(*p) for p in _act_range(activation, z.lo, z.hi, order)]


# ---------------------------------------------------------------------------
# Taylor-mode propagation through an MLP
# ---------------------------------------------------------------------------


class _Layer:
    """One linear layer y = z Wᵀ + b as exact float64 arrays, with |Wᵀ| stacks precomputed."""

    __slots__ = ("Wt", "b", "rad", "rad3")

    def __init__(self, W: np.ndarray, b: np.ndarray):
        self.Wt = np.ascontiguousarray(np.asarray(W, dtype=np.float64).T)
        self.b = np.asarray(b, dtype=np.float64)
        k = self.Wt.shape[0]
        self.rad = _rad_stack(self.Wt)  # [|W|; ↑γ_k|W|]
        self.rad3 = np.concatenate([self.rad, self.rad[k:]], axis=0)  # [|W|; ↑γ_k|W|; ↑γ_k|W|]


def _layers_of(mlp) -> list[_Layer]:
    """Exact float64 copies of an MLP's layers (module with ``linears``, or (W, b) pairs)."""
    if hasattr(mlp, "linears"):
        pairs = []
        for lin in mlp.linears:
            W = lin.weight.detach().cpu()
            b = lin.bias.detach().cpu()
            if not (W.is_floating_point() and b.is_floating_point()):
                raise ValueError("MLP weights must be floating point")
            pairs.append((W.double().numpy(), b.double().numpy()))
    else:
        pairs = list(mlp)
    return [_Layer(W, b) for W, b in pairs]


def _check_order(order: int, activation: str) -> None:
    if not isinstance(order, (int, np.integer)) or order < 0 or order > MAX_ORDER:
        raise ValueError(f"order must be an integer in [0, {MAX_ORDER}], got {order!r}")
    if activation == "relu" and order >= 2:
        raise ValueError(_RELU_MSG)
    if activation not in ("relu", "tanh", "silu"):
        raise ValueError(f"unknown activation {activation!r}")


def _act_taylor(act: str, Y: list, pattern=None) -> list:
    """Faà di Bruno: enclosures of (σ∘y)^{(m)}, m ≤ len(Y) − 1, from enclosures of y^{(m)}."""
    M = len(Y) - 1
    D = _act_range(act, Y[0][0], Y[0][1], M, pattern)
    out = [D[0]]
    if M >= 1:
        out.append(_mul(D[1], Y[1]))
    if M >= 2:
        out.append(_add(_mul(D[2], _sq(Y[1])), _mul(D[1], Y[2])))
    if M >= 3:
        t3 = _mul(D[3], _cube(Y[1]))
        t2 = _scale(3.0, _mul(D[2], _mul(Y[1], Y[2])))
        out.append(_add(_add(t3, t2), _mul(D[1], Y[3])))
    return out


def _taylor_layers(layers: list[_Layer], act: str, Z: list, patterns=None) -> list:
    """Propagate interval Taylor coefficients through Linear → σ → … → Linear
    (``patterns``: a :class:`ReluPatterns`, one entry per hidden layer)."""
    M = len(Z) - 1
    n = Z[0][0].shape[0]
    for i, layer in enumerate(layers):
        lo = np.concatenate([z[0] for z in Z], axis=0) if M else Z[0][0]
        hi = np.concatenate([z[1] for z in Z], axis=0) if M else Z[0][1]
        ylo, yhi = _matmul_exact_right(lo, hi, layer.Wt, layer.rad)
        Y = [(ylo[m * n : (m + 1) * n], yhi[m * n : (m + 1) * n]) for m in range(M + 1)]
        Y[0] = _add(Y[0], (layer.b, layer.b))
        Z = _act_taylor(act, Y, patterns.layer(i) if patterns is not None else None) if i < len(layers) - 1 else Y
    return Z


def _as_derivs(z_derivs, n_expected=None) -> list:
    encs = [Enclosure.coerce(e) for e in z_derivs]
    if not encs:
        raise ValueError("need at least the order-0 enclosure")
    shape = encs[0].shape
    if len(shape) != 2:
        raise ValueError(f"enclosures must be 2-D (n_cells, features), got shape {shape}")
    for e in encs:
        if e.shape != shape:
            raise ValueError("all derivative enclosures must have the same shape")
    if n_expected is not None and shape[1] != n_expected:
        raise ValueError(f"input width must be {n_expected}, got {shape[1]}")
    return [e._pair() for e in encs]


@dataclass(frozen=True, eq=False)
class Jet:
    """Enclosures of a vector function and its derivatives d^m/ds^m, m = 0..order, over cells.

    ``derivs[m]`` is an :class:`Enclosure` of shape (n_cells, width).  ``bias`` carries the
    DeepONet output bias b (set by :func:`branch_taylor`, 0 for a trunk jet).  When the jet
    was computed in affine mode, ``affine[m]`` = (c, s, e) are arrays (n_cells, width) with
    d^m/ds^m ∈ c + s·δ + [−e, e] for every s = centre + δ of the cell, |δ| ≤ ``radius``
    (n_cells, 1); :func:`kernel_derivative` then multiplies the affine forms, which keeps
    the cancellations of the sum over the p features.
    """

    derivs: tuple
    bias: float = 0.0
    affine: tuple | None = None
    radius: np.ndarray | None = None

    def __getitem__(self, m: int) -> Enclosure:
        return self.derivs[m]

    def __len__(self) -> int:
        return len(self.derivs)

    @property
    def order(self) -> int:
        return len(self.derivs) - 1


def mlp_taylor(mlp, z_derivs: Sequence, order: int | None = None, activation: str | None = None,
               patterns=None) -> Jet:
    """Enclosures of y = MLP(z(s)) and y', y'', y''' over parameter intervals.

    ``mlp``: a :class:`workbench.operator.model.MLP` (or a list of (W, b) with ``activation``).
    ``z_derivs``: enclosures (Enclosure or (lo, hi), shape (n_cells, n_in)) of z, z', …
    over each parameter interval; ``order`` (default len(z_derivs) − 1) ≤ 3.
    The output is after the last linear layer (no activation).  Plain interval mode.
    """
    act = activation or getattr(mlp, "activation", None)
    if order is None:
        order = len(z_derivs) - 1
    _check_order(order, act)
    if len(z_derivs) < order + 1:
        raise ValueError(f"order {order} needs {order + 1} input enclosures, got {len(z_derivs)}")
    layers = _layers_of(mlp)
    Z = _as_derivs(z_derivs[: order + 1], layers[0].Wt.shape[0])
    with np.errstate(over="ignore", invalid="ignore"):
        out = _taylor_layers(layers, act, Z, patterns)
    return Jet(tuple(Enclosure(*p) for p in out))


# ---------------------------------------------------------------------------
# Affine mode: first-order forms c + s·δ + [−e, e] in the cell parameter δ
# ---------------------------------------------------------------------------
#
# Plain interval propagation forgets that all inputs of a cell move together with one
# scalar (x or ν): through layers of width 512 the widths then grow like |W|·width per
# layer (the wrapping effect), ~100× the true variation for the paper net.  Affine forms
# keep the linear dependence on δ exactly (linear layers map c and s by W) and collect
# only the nonlinear remainders in e: the linearisation of σ^{(j)} about c leaves
# (σ^{(j+1)}(ξ) − σ^{(j+1)}(c))(y − c), second order in the cell size; ReLU uses the
# chord relaxation (λ = u/(u − l)).  Rounding: c and s are plain floats; the error of
# every float operation producing v is at most |spacing(v)| (correct rounding, also for
# subnormals) and is added to e; radius expressions (non-negative, < 1000 operations)
# are computed in round-to-nearest and inflated by (1 + 2^-40) and 2^-1000, which
# dominates their own γ_n (Higham, Lemma 3.1); matrix products as in :func:`_mm_upper`.

_FIN = 1.0 + 2.0**-40
_TINY = 2.0**-1000


def _fin(e):
    return e * _FIN + _TINY


def _sp(v):
    return np.abs(np.spacing(v))


def _a_point(pair):
    m, rad = _midrad(*pair)
    return m, np.zeros_like(m), rad


def _a_range(A, r):
    c, s, e = A
    w = _fin(np.abs(s) * r + e)
    return _down(c - w), _up(c + w)


def _a_add(A, B, r):
    c = A[0] + B[0]
    s = A[1] + B[1]
    return c, s, _fin(A[2] + B[2] + _sp(c) + _sp(s) * r)


def _a_scale(k: float, A, r):
    c = k * A[0]
    s = k * A[1]
    return c, s, _fin(abs(k) * A[2] + _sp(c) + _sp(s) * r)


def _a_mul(A, B, r):
    ac, as_, ae = A
    bc, bs, be = B
    c = ac * bc
    s1 = ac * bs
    s2 = as_ * bc
    s = s1 + s2
    aa = np.abs(ac) + np.abs(as_) * r
    ba = np.abs(bc) + np.abs(bs) * r
    e = np.abs(as_ * bs) * (r * r) + ae * (ba + be) + be * aa + _sp(c) + (_sp(s1) + _sp(s2) + _sp(s)) * r
    return c, s, _fin(e)


def _a_linear(c, s, e, layer: _Layer, r):
    """(c W, s W, e') for the exact float W; rounding of both products goes into e'."""
    k = layer.Wt.shape[0]
    C = c @ layer.Wt
    S = s @ layer.Wt
    E = _mm_upper(np.concatenate([e, np.abs(c), _up(np.abs(s) * r)], axis=-1), layer.rad3)
    return C, S, _fin(E + k * ETA * (1.0 + r))


def _a_act_derivs(act: str, Y0, r, M: int, pattern=None) -> list:
    """Affine forms of σ^{(j)}(y(δ)), j = 0..M, for y(δ) ∈ Y0."""
    c, s, e = Y0
    lo, hi = _a_range(Y0, r)
    if act == "relu":
        strad = (lo < 0) & (hi > 0)
        lam = np.where(strad, hi / np.where(strad, hi - lo, 1.0), np.where(lo >= 0, 1.0, 0.0))
        lam = np.clip(lam, 0.0, 1.0)
        # relu(y) − λy ∈ [0, m] on [lo, hi] for any λ ∈ [0, 1] when lo < 0 < hi (convex, piecewise linear)
        m = np.where(strad, np.maximum(_up(-lam * lo), _up(_up(1.0 - lam) * hi)), 0.0)
        h = 0.5 * m
        p = lam * c
        c0 = p + h
        s0 = lam * s
        out = [(c0, s0, _fin(lam * e + h + _sp(p) + _sp(c0) + _sp(s0) * r))]
        if M >= 1:
            out.append(_a_point(_relu_slope(lo, hi, pattern)))
        return out
    P = _act_points(act, c, M + 1)
    R = _act_range(act, lo, hi, M + 1)
    w = _fin(np.abs(s) * r + e)
    out = []
    for j in range(M + 1):
        cj, ej0 = _midrad(*P[j])
        dm = _midrad(*P[j + 1])[0]
        sj = dm * s
        dev = np.maximum(_up(R[j + 1][1] - dm), _up(dm - R[j + 1][0]))
        out.append((cj, sj, _fin(ej0 + np.abs(dm) * e + dev * w + _sp(sj) * r)))
    return out


def _a_act_taylor(act: str, Y: list, r, pattern=None) -> list:
    """Faà di Bruno on affine forms."""
    M = len(Y) - 1
    D = _a_act_derivs(act, Y[0], r, M, pattern)
    out = [D[0]]
    if M >= 1:
        out.append(_a_mul(D[1], Y[1], r))
    if M >= 2:
        Y11 = _a_mul(Y[1], Y[1], r)
        out.append(_a_add(_a_mul(D[2], Y11, r), _a_mul(D[1], Y[2], r), r))
    if M >= 3:
        t3 = _a_mul(D[3], _a_mul(Y11, Y[1], r), r)
        t2 = _a_scale(3.0, _a_mul(D[2], _a_mul(Y[1], Y[2], r), r), r)
        out.append(_a_add(_a_add(t3, t2, r), _a_mul(D[1], Y[3], r), r))
    return out


def _a_taylor_layers(layers: list[_Layer], act: str, Z: list, r, patterns=None) -> list:
    M = len(Z) - 1
    n = Z[0][0].shape[0]
    rr = np.concatenate([r] * (M + 1), axis=0)
    for i, layer in enumerate(layers):
        C, S, E = _a_linear(*(np.concatenate([z[q] for z in Z], axis=0) for q in range(3)), layer, rr)
        Y = [(C[m * n : (m + 1) * n], S[m * n : (m + 1) * n], E[m * n : (m + 1) * n]) for m in range(M + 1)]
        C0 = Y[0][0] + layer.b
        Y[0] = (C0, Y[0][1], _fin(Y[0][2] + _sp(C0)))
        Z = _a_act_taylor(act, Y, r, patterns.layer(i) if patterns is not None else None) if i < len(layers) - 1 else Y
    return Z


def _a_kernel(G, rn, P, rx):
    """Enclosure (lo, hi) of Σ_q G_q(δν) P_q(δx) over |δν| ≤ rn (n_nu, 1), |δx| ≤ rx (n_x, 1)."""
    gc, gs, ge = G
    pc, ps, pe = P
    p = gc.shape[-1]
    M1 = gc @ pc.T
    M2 = gs @ pc.T
    M3 = gc @ ps.T
    M4 = gs @ ps.T
    ga = _up(np.abs(gc) + _up(np.abs(gs) * rn))
    pa = _up(np.abs(pc) + _up(np.abs(ps) * rx))
    rows = rx.T  # (1, n_x)
    # rounding of the four products (each weighted by its δ powers) ≤ γ_p ga paᵀ + p η (1 + rν)(1 + rx)
    err = _mm_upper(ga, _up(_gamma_up(p) * pa).T)
    # remainders: ε_g (P_c + P_s δx + ε_p) + (G_c + G_s δν) ε_p
    rem = _mm_upper(np.concatenate([ge, ga], axis=-1), np.concatenate([_up(pa + pe), pe], axis=-1).T)
    rad = np.abs(M2) * rn + np.abs(M3) * rows + np.abs(M4) * (rn * rows) + err + rem
    rad = _fin(rad + 2 * p * ETA * (1.0 + rn) * (1.0 + rows))
    return _down(M1 - rad), _up(M1 + rad)


def cell_center(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """(centre, radius) of cells [lo, hi] as used by the affine mode: centre = lo/2 + hi/2 in
    float64, radius an upper bound of max(centre − lo, hi − centre).  Evaluate the
    branch-input derivatives at exactly these centres for ``branch_taylor(u_center=…)``."""
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    return _midrad(lo, hi)


# ---------------------------------------------------------------------------
# The DeepONet: trunk features, branch coefficients, kernel derivatives
# ---------------------------------------------------------------------------


def _net_and_config(model):
    if isinstance(model, OperatorModel):
        return model.net, model.config
    if isinstance(model, DeepONet):
        return model, model.config
    raise TypeError("model must be an OperatorModel or a DeepONet")


def _trunk_coordinate(config, x_lo, x_hi):
    """Enclosure of t(x) over [x_lo, x_hi] and dt/dx (the model's trunk_points, exactly)."""
    if config.output_reversed:
        g = config.grid
        c = g[0] + g[-1]  # the same float constant as OperatorModel.trunk_points
        return (_down(c - x_hi), _up(c - x_lo)), -1.0
    return (x_lo, x_hi), 1.0


def _intersect_pairs(a, b):
    return np.maximum(a[0], b[0]), np.minimum(a[1], b[1])


def trunk_taylor(model, x_lo, x_hi, order: int = 1, affine: bool = True) -> Jet:
    """Enclosures of the p trunk features φ_q(x) = σ(f_q(t(x))) and d^a φ_q/dx^a, a ≤ order.

    ``x_lo``, ``x_hi``: 1-D arrays of x-interval ends (x_lo == x_hi for points).  Returns a
    :class:`Jet` whose ``[a]`` has shape (n_x, p); dt/dx = ±1 is included.  ``affine``
    (default) also propagates affine forms in x − centre and intersects both enclosures.
    """
    net, config = _net_and_config(model)
    act = config.activation
    _check_order(order, act)
    x_lo = np.asarray(x_lo, dtype=np.float64)
    x_hi = np.asarray(x_hi, dtype=np.float64)
    if x_lo.ndim != 1 or x_lo.shape != x_hi.shape or x_lo.size == 0:
        raise ValueError("x_lo and x_hi must be non-empty 1-D arrays of the same shape")
    Enclosure(x_lo, x_hi)  # validates finiteness and lo <= hi
    layers = _layers_of(net.trunk)
    n = x_lo.size
    with np.errstate(over="ignore", invalid="ignore"):
        (t_lo, t_hi), dt = _trunk_coordinate(config, x_lo, x_hi)
        Z = [(t_lo[:, None], t_hi[:, None])]
        for m in range(1, order + 1):
            v = np.full((n, 1), dt if m == 1 else 0.0)
            Z.append((v, v))
        out = _act_taylor(act, _taylor_layers(layers, act, Z))
        aff = r = None
        if affine:
            xc, r = cell_center(x_lo, x_hi)
            xc, r = xc[:, None], r[:, None]
            if config.output_reversed:
                g = config.grid
                tc = (g[0] + g[-1]) - xc
                A = [(tc, np.full_like(xc, -1.0), _sp(tc))]
            else:
                A = [(xc, np.ones_like(xc), np.zeros_like(xc))]
            zero = np.zeros_like(xc)
            for m in range(1, order + 1):
                A.append((np.full_like(xc, dt) if m == 1 else zero, zero, zero))
            aff = tuple(_a_act_taylor(act, _a_taylor_layers(layers, act, A, r), r))
            out = [_intersect_pairs(o, _a_range(a, r)) for o, a in zip(out, aff)]
    return Jet(tuple(Enclosure(*p) for p in out), 0.0, aff, r)


def branch_input_derivs(beta_derivs: Sequence, nu_lo, nu_hi, nu_index: int) -> list[Enclosure]:
    """Branch-input enclosures ∂_ν^m u over ν-cells from enclosures of ∂_ν^m β(s_j, ν).

    ``beta_derivs[m]``: Enclosure or (lo, hi) of shape (n_cells, G); the ν entry inserted
    at ``nu_index`` is [nu_lo, nu_hi], 1, 0, 0 for m = 0, 1, 2, 3 (for the cell centres
    pass nu_lo = nu_hi = the centres).
    """
    nu_lo = np.asarray(nu_lo, dtype=np.float64).reshape(-1, 1)
    nu_hi = np.asarray(nu_hi, dtype=np.float64).reshape(-1, 1)
    out = []
    for m, e in enumerate(beta_derivs):
        e = Enclosure.coerce(e)
        if e.lo.ndim != 2 or e.shape[0] != nu_lo.shape[0]:
            raise ValueError(f"beta_derivs[{m}] must have shape (n_cells={nu_lo.shape[0]}, G), got {e.shape}")
        if m == 0:
            ins = (nu_lo, nu_hi)
        else:
            v = np.full_like(nu_lo, 1.0 if m == 1 else 0.0)
            ins = (v, v)
        lo = np.concatenate([e.lo[:, :nu_index], ins[0], e.lo[:, nu_index:]], axis=1)
        hi = np.concatenate([e.hi[:, :nu_index], ins[1], e.hi[:, nu_index:]], axis=1)
        out.append(Enclosure(lo, hi))
    return out


class ReluPatterns:
    """The activation patterns of one ReLU MLP over a batch of cells, layer by layer.

    ``known[i]`` (n_cells, width): the state (1 on, 0 off) of each neuron of hidden layer i
    where some pass (interval or affine mode: both are enclosures of its pre-activation)
    proved it constant on the closed cell, NaN where none did (an *uncertain* neuron, whose
    pre-activation enclosure meets 0, so that σ' ∈ [0, 1]).  ``forces``: optional, per
    hidden layer an array (n_cells, width) of states (0 or 1, NaN: not forced); the
    derivative passes then use the forced state for a neuron they find uncertain instead of
    [0, 1] (the values are not affected: only σ' is forced).
    """

    def __init__(self, n_layers: int, forces: list | None = None):
        self.known: list = [None] * n_layers
        self.forces = forces

    @property
    def uncertain(self) -> list:
        return [None if k is None else np.isnan(k) for k in self.known]

    def layer(self, i: int) -> "_PatternLayer":
        return _PatternLayer(self, i)


class _PatternLayer:
    __slots__ = ("owner", "i")

    def __init__(self, owner: ReluPatterns, i: int):
        self.owner, self.i = owner, i

    def record(self, known: np.ndarray) -> None:
        old = self.owner.known[self.i]
        self.owner.known[self.i] = known.copy() if old is None else np.where(np.isnan(old), known, old)

    def force_for(self, shape) -> np.ndarray | None:
        if self.owner.forces is None:
            return None
        f = self.owner.forces[self.i]
        if f.shape != tuple(shape):
            raise ValueError(f"forced pattern of layer {self.i} has shape {f.shape}, the layer {tuple(shape)}")
        return f


def branch_pattern_hull(model, u_derivs, u_center, nu_lo, nu_hi, trunk_jet, patterns: ReluPatterns, a: int, b: int,
                        base: Enclosure, max_uncertain: int = 6) -> Enclosure:
    """A tighter enclosure of ∂_x^a ∂_ν^b k̂ (b ≥ 1) of a ReLU DeepONet over (ν-cell, x-cell)
    pairs: the hull, over the branch's activation patterns on each ν-cell, of the enclosure
    with that pattern's derivative, intersected with ``base``.

    Why: on a ν-cell where a branch neuron switches, the Clarke derivative σ' ∈ [0, 1] of
    that neuron makes each of the p branch derivatives g'_q an independent interval, and
    Σ_q g'_q φ_q then spans a box far wider than the two one-sided values of ∂_ν k̂ (the
    jump): 8× too wide on the paper network, and no refinement of the cell removes it.

    Soundness.  ``patterns`` holds the uncertain neurons of every hidden layer on every
    ν-cell, from the passes that computed ``base``.  A cell with 1 ≤ m ≤ ``max_uncertain``
    of them is evaluated 2^m times, each time with a different assignment of states to
    those m neurons (all others keep their state, which is the same on the whole closed
    cell).  At any ν of the cell where the branch is differentiable, its actual pattern
    agrees with one assignment, and that run encloses the derivative there (its σ' contain
    the actual ones; a neuron a rerun finds uncertain but unassigned keeps [0, 1]), so the
    hull over the 2^m runs contains ∂_ν k̂ at every such ν.  At the other ν, Clarke's
    generalised derivative is the convex hull of limits of those values (neurons of fixed
    sign on the closed cell keep it nearby, and the pattern Jacobians are continuous), which
    an interval hull contains.  Cells with m = 0 or m > ``max_uncertain`` keep ``base``.
    """
    unc = patterns.uncertain
    if b < 1 or any(u is None for u in unc):
        return base
    known = patterns.known
    counts = sum(u.sum(axis=1) for u in unc)
    sel = np.nonzero((counts >= 1) & (counts <= max_uncertain))[0]
    if sel.size == 0:
        return base
    rows, forces = [], [[] for _ in unc]
    starts = []
    for c in sel:
        idx = [(li, j) for li, u in enumerate(unc) for j in np.nonzero(u[c])[0]]
        m = len(idx)
        starts.append(len(rows))
        bits = (np.arange(2**m)[:, None] >> np.arange(m)[None, :]) & 1  # (2^m, m)
        # every neuron's state: the known ones as proved, the m uncertain ones enumerated
        block = [np.repeat(k[c][None, :], 2**m, axis=0) for k in known]
        for k, (li, j) in enumerate(idx):
            block[li][:, j] = bits[:, k]
        rows.extend([c] * 2**m)
        for li in range(len(unc)):
            forces[li].append(block[li])
    rows = np.asarray(rows)
    forced = ReluPatterns(len(unc), [np.concatenate(f, axis=0) for f in forces])
    nu_lo = np.asarray(nu_lo, dtype=np.float64)
    nu_hi = np.asarray(nu_hi, dtype=np.float64)
    pick = [Enclosure.coerce(e)[rows] for e in u_derivs]
    pick_c = [Enclosure.coerce(e)[rows] for e in u_center]
    bj = branch_taylor(model, pick, b, u_center=pick_c, nu_lo=nu_lo[rows], nu_hi=nu_hi[rows], patterns=forced)
    kv = kernel_derivative(bj, trunk_jet, a, b)
    lo = np.minimum.reduceat(kv.lo, starts, axis=0)
    hi = np.maximum.reduceat(kv.hi, starts, axis=0)
    out_lo, out_hi = base.lo.copy(), base.hi.copy()
    out_lo[sel] = np.maximum(out_lo[sel], lo)
    out_hi[sel] = np.minimum(out_hi[sel], hi)
    return Enclosure(out_lo, out_hi)


def branch_taylor(
    model,
    u_derivs: Sequence,
    order: int | None = None,
    *,
    u_center: Sequence | None = None,
    nu_lo=None,
    nu_hi=None,
    patterns=None,
) -> Jet:
    """Enclosures of the p branch coefficients g_q(u(ν)) and ∂_ν^m g_q, m ≤ order.

    ``u_derivs``: list (length ≥ order + 1) of enclosures (Enclosure or (lo, hi), shape
    (n_cells, G + 1)) of ∂_ν^m u over each ν-interval (see :func:`branch_input_derivs`).
    Returns a :class:`Jet` (``[m]`` of shape (n_cells, p)) carrying the output bias b.

    Affine mode (much tighter on wide layers): give ``nu_lo``, ``nu_hi`` (the cells),
    ``u_center`` (length ≥ order + 1: enclosures of ∂_ν^m u at the centres of
    :func:`cell_center`) and ``u_derivs`` of length ≥ order + 2 (one more order over the
    cells, for the mean-value slope: ∂^m u(ν) ∈ ∂^m u(ν_c) + ∂^{m+1} u(cell)·(ν − ν_c)).
    """
    net, config = _net_and_config(model)
    act = config.activation
    if order is None:
        order = len(u_derivs) - 1 - (u_center is not None)
    jet = mlp_taylor(net.branch, u_derivs, order, act, patterns)
    bias = float(net.b.detach().cpu().double())
    if u_center is None:
        return Jet(jet.derivs, bias)
    if nu_lo is None or nu_hi is None:
        raise ValueError("affine mode needs nu_lo and nu_hi (the ν-cells)")
    if len(u_derivs) < order + 2 or len(u_center) < order + 1:
        raise ValueError(f"affine mode of order {order} needs {order + 2} cell and {order + 1} centre enclosures")
    layers = _layers_of(net.branch)
    cells = _as_derivs(u_derivs[: order + 2], layers[0].Wt.shape[0])
    centre = _as_derivs(u_center[: order + 1], layers[0].Wt.shape[0])
    _, r = cell_center(nu_lo, nu_hi)
    r = r.reshape(-1, 1)
    if r.shape[0] != cells[0][0].shape[0] or centre[0][0].shape != cells[0][0].shape:
        raise ValueError("u_center, u_derivs and the ν-cells must have the same number of cells")
    with np.errstate(over="ignore", invalid="ignore"):
        A = []
        for m in range(order + 1):
            c, e0 = _midrad(*centre[m])
            lam, rho = _midrad(*cells[m + 1])
            A.append((c, lam, _fin(e0 + rho * r)))
        aff = tuple(_a_taylor_layers(layers, act, A, r, patterns))
        out = [_intersect_pairs(d._pair(), _a_range(a, r)) for d, a in zip(jet.derivs, aff)]
    return Jet(tuple(Enclosure(*p) for p in out), bias, aff, r)


def kernel_derivative(branch_enc, trunk_enc, a: int, b: int, bias: float | None = None) -> Enclosure:
    """Enclosure of ∂_x^a ∂_ν^b k̂ = Σ_q g_q^{(b)} φ_q^{(a)} (+ bias if a = b = 0), shape (n_nu, n_x).

    ``branch_enc``/``trunk_enc``: the :class:`Jet` of :func:`branch_taylor` /
    :func:`trunk_taylor` (or sequences of Enclosures; ``bias`` defaults to the branch
    jet's).  A rounding-safe midpoint–radius interval product for all (ν-cell, x-cell)
    pairs, intersected with the product of the affine forms when both jets carry them.
    """
    if b >= len(branch_enc) or a >= len(trunk_enc) or a < 0 or b < 0:
        raise ValueError(f"(a, b) = ({a}, {b}) exceeds the orders of the jets ({len(trunk_enc) - 1}, {len(branch_enc) - 1})")
    G = Enclosure.coerce(branch_enc[b])
    P = Enclosure.coerce(trunk_enc[a])
    if G.shape[1] != P.shape[1]:
        raise ValueError(f"branch width {G.shape[1]} and trunk width {P.shape[1]} differ")
    with np.errstate(over="ignore", invalid="ignore"):
        pair = _matmul_intervals(G._pair(), (P.lo.T, P.hi.T))
        ga = getattr(branch_enc, "affine", None)
        pa = getattr(trunk_enc, "affine", None)
        if ga is not None and pa is not None:
            pair = _intersect_pairs(pair, _a_kernel(ga[b], branch_enc.radius, pa[a], trunk_enc.radius))
        if a == 0 and b == 0:
            if bias is None:
                bias = getattr(branch_enc, "bias", 0.0)
            bias = float(bias)
            pair = _add(pair, (bias, bias))
    return Enclosure(*pair)


def kernel_enclosures(branch_enc, trunk_enc, max_a: int | None = None, max_b: int | None = None) -> dict:
    """{(a, b): :func:`kernel_derivative`} for all a ≤ max_a, b ≤ max_b (default: the jets' orders)."""
    max_a = len(trunk_enc) - 1 if max_a is None else max_a
    max_b = len(branch_enc) - 1 if max_b is None else max_b
    return {(a, b): kernel_derivative(branch_enc, trunk_enc, a, b) for a in range(max_a + 1) for b in range(max_b + 1)}


# ---------------------------------------------------------------------------
# Fast non-rigorous float64 path (dense sampling for lower bounds)
# ---------------------------------------------------------------------------


def _act_points_float(act: str, y: np.ndarray, M: int) -> list[np.ndarray]:
    if act == "relu":
        return [np.maximum(y, 0.0), (y > 0).astype(np.float64)][: M + 1]
    if act == "tanh":
        t = np.tanh(y)
        q = 1.0 - t * t
        return [t, q, -2.0 * t * q, q * (4.0 - 6.0 * q)][: M + 1]
    from scipy.special import expit

    s = expit(y)
    c = expit(-y)
    sc = s * c
    return [y * s, s * (1.0 + y * c), sc * (2.0 + y * (c - s)), sc * (3.0 * (c - s) + y * (1.0 - 6.0 * sc))][: M + 1]


def _act_taylor_float(act: str, Y: list) -> list:
    M = len(Y) - 1
    D = _act_points_float(act, Y[0], M)
    out = [D[0]]
    if M >= 1:
        out.append(D[1] * Y[1])
    if M >= 2:
        out.append(D[2] * Y[1] ** 2 + D[1] * Y[2])
    if M >= 3:
        out.append(D[3] * Y[1] ** 3 + 3.0 * D[2] * Y[1] * Y[2] + D[1] * Y[3])
    return out


def _taylor_layers_float(layers: list[_Layer], act: str, Z: list) -> list:
    for i, layer in enumerate(layers):
        Y = [z @ layer.Wt for z in Z]
        Y[0] = Y[0] + layer.b
        Z = _act_taylor_float(act, Y) if i < len(layers) - 1 else Y
    return Z


def kernel_derivatives_points(model, beta_derivs_at_nu, nus, xs, max_x_order: int | None = None) -> dict:
    """Float64 ∂_x^a ∂_ν^b k̂(x_j, ν_i) on the tensor grid nus × xs (not rigorous).

    ``beta_derivs_at_nu``: sequence (length B + 1 ≤ 4) of arrays (n_nu, G): ∂_ν^m β(s_j, ν_i).
    ``max_x_order`` (default 3, 1 for ReLU).  Exact forward-mode (Taylor) arithmetic in
    float64.  Returns {(a, b): array (n_nu, n_x)} for a ≤ max_x_order, b ≤ B.
    """
    net, config = _net_and_config(model)
    act = config.activation
    B = len(beta_derivs_at_nu) - 1
    A = (1 if act == "relu" else MAX_ORDER) if max_x_order is None else max_x_order
    _check_order(B, act)
    _check_order(A, act)
    nus = np.asarray(nus, dtype=np.float64).reshape(-1)
    xs = np.asarray(xs, dtype=np.float64).reshape(-1)
    idx = config.nu_index
    U_ = []
    for m in range(B + 1):
        beta = np.asarray(beta_derivs_at_nu[m], dtype=np.float64)
        if beta.shape != (nus.size, len(config.grid)):
            raise ValueError(f"beta_derivs_at_nu[{m}] must have shape ({nus.size}, {len(config.grid)}), got {beta.shape}")
        ins = nus if m == 0 else np.full_like(nus, 1.0 if m == 1 else 0.0)
        U_.append(np.concatenate([beta[:, :idx], ins[:, None], beta[:, idx:]], axis=1))
    g = _taylor_layers_float(_layers_of(net.branch), act, U_)
    if config.output_reversed:
        c = config.grid[0] + config.grid[-1]
        t, dt = c - xs, -1.0
    else:
        t, dt = xs, 1.0
    T = [t[:, None]] + [np.full((xs.size, 1), dt if m == 1 else 0.0) for m in range(1, A + 1)]
    phi = _act_taylor_float(act, _taylor_layers_float(_layers_of(net.trunk), act, T))
    bias = float(net.b.detach().cpu().double())
    out = {}
    for a in range(A + 1):
        for b in range(B + 1):
            k = g[b] @ phi[a].T
            out[(a, b)] = k + bias if a == b == 0 else k
    return out


# ---------------------------------------------------------------------------
# Timing table
# ---------------------------------------------------------------------------


def _timing_table(n: int = 256, seed: int = 0, repeats: int = 3) -> list[tuple[str, float, float]]:
    """Best-of-``repeats`` times on n x-cells × n ν-cells (paper ReLU net, small tanh net).

    Rows (label, seconds, median width of the (0, 0) enclosure or nan).  β(s_j, ν) =
    a_j ν + c_j ν² on ν ∈ [−1, 1], enclosed by interval Horner over each cell.
    """
    import torch

    from workbench.operator.model import ModelConfig, paper_config

    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    rows = []
    for name, cfg, order in [
        ("paper relu [101,512,256,256]/[1,128,256]", paper_config("relu"), 1),
        (
            "small tanh [101,32,32,32]/[1,32,32,32]",
            ModelConfig(branch=(101, 32, 32, 32), trunk=(1, 32, 32, 32), activation="tanh"),
            3,
        ),
    ]:
        model = OperatorModel(cfg)
        G = len(cfg.grid)
        edges = np.linspace(-1.0, 1.0, n + 1)
        nu_lo, nu_hi = edges[:-1], edges[1:]
        nu_c, _ = cell_center(nu_lo, nu_hi)
        aj = rng.uniform(-2, 2, G)
        cj = rng.uniform(-2, 2, G)

        def beta(lo, hi):
            N = Enclosure(np.repeat(lo[:, None], G, 1), np.repeat(hi[:, None], G, 1))
            two_c = Enclosure.point(np.broadcast_to(2 * cj, (n, G)))
            return [N * (aj + N * cj), aj + N * (2 * cj), two_c, Enclosure.zeros((n, G)), Enclosure.zeros((n, G))]

        u_cell = branch_input_derivs(beta(nu_lo, nu_hi)[: order + 2], nu_lo, nu_hi, cfg.nu_index)
        u_cen = branch_input_derivs(beta(nu_c, nu_c)[: order + 1], nu_c, nu_c, cfg.nu_index)
        xe = np.linspace(0.0, 1.0, n + 1)
        best = [np.inf] * 6
        for _ in range(repeats):  # best of a few: the machine is shared
            t = [time.perf_counter()]
            tj = trunk_taylor(model, xe[:-1], xe[1:], order)
            t.append(time.perf_counter())
            bi = branch_taylor(model, u_cell[: order + 1], order)
            t.append(time.perf_counter())
            ba = branch_taylor(model, u_cell, order, u_center=u_cen, nu_lo=nu_lo, nu_hi=nu_hi)
            t.append(time.perf_counter())
            ki = kernel_enclosures(bi, trunk_taylor(model, xe[:-1], xe[1:], order, affine=False))
            t.append(time.perf_counter())
            ka = kernel_enclosures(ba, tj)
            t.append(time.perf_counter())
            beta_pts = [np.zeros((n, G))] * (order + 1)
            kernel_derivatives_points(model, beta_pts, np.linspace(-1, 1, n), np.linspace(0, 1, n), order)
            t.append(time.perf_counter())
            best = [min(b, t[i + 1] - t[i]) for i, b in enumerate(best)]
        nan = float("nan")
        rows.append((f"{name}: trunk (interval + affine), order {order}", best[0], nan))
        rows.append((f"{name}: branch, interval mode, order {order}", best[1], nan))
        rows.append((f"{name}: branch, affine mode, order {order}", best[2], nan))
        rows.append((f"{name}: kernel, interval mode, {len(ki)} terms", best[3], float(np.median(ki[(0, 0)].width()))))
        rows.append((f"{name}: kernel, affine mode, {len(ka)} terms", best[4], float(np.median(ka[(0, 0)].width()))))
        rows.append((f"{name}: float64 point path, {len(ka)} terms", best[5], nan))
    return rows


if __name__ == "__main__":  # pragma: no cover
    _critical_table("tanh"), _critical_table("silu")
    print(f"{'step (256 x-cells, 256 nu-cells)':<72s} {'time':>10s}  median width of (0,0)")
    for label, sec, w in _timing_table():
        print(f"{label:<72s} {sec * 1e3:8.1f} ms  {'' if w != w else f'{w:.3g}'}")
