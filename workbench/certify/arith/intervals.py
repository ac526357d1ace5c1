"""Interval arrays of float64 with outward rounding: :class:`Enclosure` and :func:`matmul`.

What it proves: every operation of an :class:`Enclosure` (+, −, ×, squares, cubes, ``@``)
returns an interval array containing every exact real result over the members of its
operands.  Elementwise operations widen by one ulp (assumption A1 of :mod:`.floats`); matrix
products are midpoint–radius (Rump, "Fast and parallel interval arithmetic", BIT 39 (1999)
534–554): for A = ⟨A_m, A_r⟩, B = ⟨B_m, B_r⟩ the exact product set lies in
⟨A_m B_m, |A_m| B_r + A_r (|B_m| + B_r)⟩, the computed C = fl(A_m B_m) obeys
|C − A_m B_m| ≤ γ_k |A_m||B_m| + k η (A2), the radius |A_m|(B_r + γ_k |B_m|) + A_r(|B_m| + B_r)
+ k η is bounded above by :func:`.floats.mm_upper`, and the result is [↓(C − R), ↑(C + R)].

What it assumes: A1 and A2 of :mod:`.floats` (IEEE-754 round to nearest; BLAS sums the pairwise
products in some order).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .floats import ETA, fadd, fcube, fmul, fsq, fsub, gamma_up, midrad, mm_upper, next_down, next_up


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
        return cls(next_down(mid - rad), next_up(mid + rad))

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
        return midrad(self.lo, self.hi)[1]

    def width(self) -> np.ndarray:
        """Upper bound of hi − lo."""
        return next_up(self.hi - self.lo)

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
        return Enclosure._raw(fadd(self._pair(), Enclosure.coerce(other)._pair()))

    __radd__ = __add__

    def __sub__(self, other) -> "Enclosure":
        return Enclosure._raw(fsub(self._pair(), Enclosure.coerce(other)._pair()))

    def __rsub__(self, other) -> "Enclosure":
        return Enclosure._raw(fsub(Enclosure.coerce(other)._pair(), self._pair()))

    def __neg__(self) -> "Enclosure":
        return Enclosure._raw((-self.hi, -self.lo))

    def __mul__(self, other) -> "Enclosure":
        return Enclosure._raw(fmul(self._pair(), Enclosure.coerce(other)._pair()))

    __rmul__ = __mul__

    def __matmul__(self, other) -> "Enclosure":
        return matmul(self, other)

    def __rmatmul__(self, other) -> "Enclosure":
        return matmul(other, self)

    def sq(self) -> "Enclosure":
        return Enclosure._raw(fsq(self._pair()))

    def cube(self) -> "Enclosure":
        return Enclosure._raw(fcube(self._pair()))

    def __repr__(self) -> str:
        return f"Enclosure(shape={self.shape}, max width={float(np.max(self.width(), initial=0.0)):.3g})"


def matmul_exact_right(lo, hi, W: np.ndarray, radW: np.ndarray):
    """Enclosure of {a W : a ∈ [lo, hi]} for an exact float matrix W (k, m).

    ``radW`` = vstack(|W|, ↑(γ_k |W|)) precomputed (see :func:`rad_stack`).
    """
    k = W.shape[0]
    Am, Ar = midrad(lo, hi)
    C = Am @ W
    R = mm_upper(np.concatenate([Ar, np.abs(Am)], axis=-1), radW)
    R = next_up(R + k * ETA)
    return next_down(C - R), next_up(C + R)


def matmul_intervals(A, B):
    """Enclosure of {a b : a ∈ A, b ∈ B} for interval matrices A (n, k), B (k, m)."""
    k = A[0].shape[-1]
    Am, Ar = midrad(*A)
    Bm, Br = midrad(*B)
    C = Am @ Bm
    aBm = np.abs(Bm)
    g = gamma_up(k)
    right = np.concatenate([next_up(Br + next_up(g * aBm)), next_up(aBm + Br)], axis=0)
    R = mm_upper(np.concatenate([np.abs(Am), Ar], axis=-1), right)
    R = next_up(R + k * ETA)
    return next_down(C - R), next_up(C + R)


def rad_stack(W: np.ndarray) -> np.ndarray:
    absW = np.abs(W)
    return np.concatenate([absW, next_up(gamma_up(W.shape[0]) * absW)], axis=0)


def matmul(A, B) -> Enclosure:
    """Rigorous A @ B where each of A, B is an :class:`Enclosure` or an exact float array.

    Midpoint–radius product with the a-priori rounding terms of the module docstring.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        if isinstance(A, Enclosure) and isinstance(B, Enclosure):
            pair = matmul_intervals(A._pair(), B._pair())
        elif isinstance(A, Enclosure):
            W = np.asarray(B, dtype=np.float64)
            pair = matmul_exact_right(A.lo, A.hi, W, rad_stack(W))
        elif isinstance(B, Enclosure):
            W = np.asarray(A, dtype=np.float64)
            lo, hi = matmul_exact_right(B.lo.T, B.hi.T, W.T, rad_stack(W.T))
            pair = (lo.T, hi.T)
        else:
            return matmul(Enclosure.point(A), B)
    return Enclosure(*pair)

