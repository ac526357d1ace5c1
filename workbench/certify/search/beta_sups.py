"""Branch and bound for sup_D |f| of an Arb function, and B̆ and K with guaranteed upper ends.

Theorems 3 and 5 of the paper assume B̆ = (B_β, B_βν, B_βx, B_βxν), the sups of |β|, |β_ν|,
|β_x|, |β_xν| over D = [0, 1] × [−B_ν, B_ν], and the Lipschitz constant K = max_f sup_D |∇f|₂
over f ∈ {β, β_x, β_ν, β_xν}.  ``workbench.bounds`` samples them; this module *encloses* them.

What it proves: :func:`rigorous_sup_abs` returns lower ≤ sup_D |f| ≤ upper (upper from box
enclosures of :mod:`..enclose.beta`, lower from point enclosures at box centres, each rounded
outward to floats by :mod:`..arith.arb_float`); :func:`rigorous_bounds` does so for the four
B̆ entries and K, with decimal strings ≥ the uppers for the constants engine.

What it assumes: the enclosures of :mod:`..enclose.beta` (Arb's guarantees); the boxes cover D.
"""

from __future__ import annotations

import math
import heapq
import time
from dataclasses import dataclass
from typing import Sequence

import sympy as sp

from ...balls import arb_precision
from ..arith.arb_float import decimal_down, decimal_up, exact_arb, float_down, float_up, interval_ball
from ..arith.arb_interval import ball_nan, ball_sq, ball_sqrt
from ..enclose.beta import ArbFn, DEFAULT_PREC, FUNCTIONS, GRADIENTS, normalise_family, family_functions


@dataclass(frozen=True)
class SupBound:
    """Rigorous enclosure lower ≤ sup_D |f| ≤ upper.

    ``upper`` is a float ≥ the Arb upper end (``inf`` when some box's enclosure stayed
    infinite); ``lower`` is a float ≤ |f(argmax)|'s Arb lower end.  ``converged`` means
    upper ≤ (1 + tol_rel)·lower + tol_abs was reached within the box budget.
    """

    lower: float
    upper: float
    argmax: tuple[float, float]
    boxes: int
    converged: bool
    message: str = ""
    elapsed_s: float = 0.0

    @property
    def finite(self) -> bool:
        return math.isfinite(self.upper)

    @property
    def interval(self) -> tuple[float, float]:
        return (self.lower, self.upper)

    @property
    def upper_decimal(self) -> str:
        """Decimal string ≥ ``upper`` (exact input for the constants engine)."""
        return decimal_up(self.upper)

    @property
    def lower_decimal(self) -> str:
        return decimal_down(self.lower)

    def to_json(self) -> dict:
        return {
            "lower": self.lower,
            "upper": self.upper,
            "upper_decimal": self.upper_decimal,
            "argmax": list(self.argmax),
            "boxes": self.boxes,
            "converged": self.converged,
            "message": self.message,
            "elapsed_s": self.elapsed_s,
        }


def rigorous_sup_abs(
    f_arb: ArbFn,
    B_nu: float,
    tol_rel: float = 1e-3,
    max_boxes: int = 200_000,
    *,
    tol_abs: float = 0.0,
    min_width: float = 2.0**-45,
    inf_min_width: float = 2.0**-24,
    max_infinite_boxes: int = 2048,
    prec: int = DEFAULT_PREC,
    hints: Sequence[tuple[float, float]] = (),
    time_limit_s: float | None = None,
) -> SupBound:
    """Branch and bound for sup |f| over D = [0, 1] × [-B_nu, B_nu].

    ``f_arb(x_ball, nu_ball)`` must return an arb ball containing f on the box.  Upper
    bound: the max over the current partition of the boxes' |f| upper ends (boxes whose
    upper end falls below the lower bound are dropped; their max is remembered).  Lower
    bound: the best Arb lower end of |f| at box centres, D's corners and ``hints``.  The
    box with the largest upper end is bisected along its longer side, widths normalised by
    D's (1 and 2·B_nu), until upper ≤ (1+tol_rel)·lower + tol_abs.  Boxes with an infinite
    enclosure come first, newest first (depth first).

    Stops unconverged when ``max_boxes`` evaluations or ``time_limit_s`` are used up (the
    upper bound is still valid), and with upper = inf when a box with an infinite
    enclosure is narrower than ``inf_min_width`` (normalised) or more than
    ``max_infinite_boxes`` such boxes are alive: f may be singular in D.
    """
    B_nu = float(B_nu)
    if not (math.isfinite(B_nu) and B_nu >= 0):
        raise ValueError(f"B_nu must be finite and >= 0, got {B_nu!r}")
    if not tol_rel >= 0 or not tol_abs >= 0:
        raise ValueError("tolerances must be >= 0")
    t0 = time.perf_counter()
    with arb_precision(prec):
        search = _SupSearch(f_arb, B_nu, min_width, inf_min_width, max_infinite_boxes)
        starts = [(xv, nv) for xv in (0.0, 0.5, 1.0) for nv in (-B_nu, 0.0, B_nu)]
        for xv, nv in [*starts, *hints]:
            if 0.0 <= xv <= 1.0 and -B_nu <= nv <= B_nu:
                search.point(float(xv), float(nv))
        search.start()
        converged, message = False, ""
        while True:
            if search.current_upper() <= (1.0 + tol_rel) * search.best_lo + tol_abs:
                converged = True
                break
            if not search.heap:  # only stuck boxes remain above the target
                message = f"boxes reached the minimum width {min_width:g} before the tolerance"
                break
            if search.evals >= max_boxes:
                message = f"box budget {max_boxes} used up"
                break
            if time_limit_s is not None and time.perf_counter() - t0 > time_limit_s:
                message = f"time limit {time_limit_s:g} s reached"
                break
            message = search.step()
            if message:
                break
        U = search.current_upper()
    if math.isinf(U):
        converged = False
        if not message:
            message = "infinite enclosure"
    return SupBound(lower=search.best_lo, upper=U, argmax=search.best_at, boxes=search.evals, converged=converged,
                    message=message, elapsed_s=time.perf_counter() - t0)


class _SupSearch:
    """The state of :func:`rigorous_sup_abs`' branch and bound: the best lower bound and where,
    the heap of live boxes by upper end (infinite ones newest first), the discarded and
    too-small boxes' maxima, and the evaluation count."""

    def __init__(self, f_arb: ArbFn, B_nu: float, min_width: float, inf_min_width: float, max_infinite_boxes: int):
        self.f_arb, self.B_nu = f_arb, B_nu
        self.wnu = 2.0 * B_nu if B_nu > 0 else 1.0
        self.min_width, self.inf_min_width, self.max_infinite_boxes = min_width, inf_min_width, max_infinite_boxes
        self.evals, self.best_lo, self.best_at, self.have_lower = 0, 0.0, (0.0, 0.0), False
        self.heap: list = []
        self.counter = 0
        self.dropped_max = -math.inf  # max upper of discarded boxes (all ≤ the lower bound then)
        self.stuck_max = -math.inf  # boxes too small to split
        self.n_inf = 0

    def point(self, xv: float, nv: float) -> None:
        """The Arb lower end of |f| at a point, kept if it is the best."""
        v = self.f_arb(exact_arb(xv), exact_arb(nv))
        if v.is_finite():
            lo = float_down(v.abs_lower())
            if lo > self.best_lo or not self.have_lower:
                self.best_lo, self.best_at, self.have_lower = max(lo, 0.0), (xv, nv), True

    def box_upper(self, b: tuple[float, float, float, float]) -> float:
        v = self.f_arb(interval_ball(b[0], b[1]), interval_ball(b[2], b[3]))
        if not v.is_finite():
            return math.inf
        return float_up(v.abs_upper())

    def start(self) -> None:
        """The root box D."""
        root = (0.0, 1.0, -self.B_nu, self.B_nu)
        u = self.box_upper(root)
        self.evals = 1
        self.heap.append((-u, self.counter, root))
        self.n_inf = 1 if math.isinf(u) else 0

    def current_upper(self) -> float:
        top = -self.heap[0][0] if self.heap else -math.inf
        return max(top, self.dropped_max, self.stuck_max, self.best_lo)

    def step(self) -> str:
        """Bisect the box with the largest upper end along its longer (normalised) side; a
        message when the search must stop (f may be singular in D), else ""."""
        negu, _, b = heapq.heappop(self.heap)
        ub = -negu
        if ub <= self.best_lo:
            self.dropped_max = max(self.dropped_max, ub)
            return ""
        xlo, xhi, nlo, nhi = b
        wx, wn = xhi - xlo, (nhi - nlo) / self.wnu
        infinite = math.isinf(ub)
        if infinite:
            self.n_inf -= 1
        if max(wx, wn) < (self.inf_min_width if infinite else self.min_width):
            if infinite:
                self.stuck_max = math.inf
                return (f"enclosure stays infinite on the box x∈[{xlo:.17g}, {xhi:.17g}], "
                        f"ν∈[{nlo:.17g}, {nhi:.17g}]: f may be singular in D")
            self.stuck_max = max(self.stuck_max, ub)
            return ""
        if wx >= wn:
            c = 0.5 * (xlo + xhi)
            kids = ((xlo, c, nlo, nhi), (c, xhi, nlo, nhi))
        else:
            c = 0.5 * (nlo + nhi)
            kids = ((xlo, xhi, nlo, c), (xlo, xhi, c, nhi))
        for k in kids:
            self.point(0.5 * (k[0] + k[1]), 0.5 * (k[2] + k[3]))
        for k in kids:
            self.push(k)
        if self.n_inf > self.max_infinite_boxes:
            self.stuck_max = math.inf
            return f"more than {self.max_infinite_boxes} boxes with infinite enclosures: f may be singular in D"
        return ""

    def push(self, k) -> None:
        """Evaluate a box: dropped if its upper end is below the lower bound, else on the heap
        (infinite boxes newest first — depth first — so a genuine singularity reaches
        inf_min_width in ~2·log2(1/inf_min_width) splits)."""
        uk = self.box_upper(k)
        self.evals += 1
        if uk <= self.best_lo:
            self.dropped_max = max(self.dropped_max, uk)
            return
        self.counter += 1
        if math.isinf(uk):
            self.n_inf += 1
            heapq.heappush(self.heap, (-uk, -self.counter, k))
        else:
            heapq.heappush(self.heap, (-uk, self.counter, k))


def _grad_norm(fx: ArbFn, fn: ArbFn) -> ArbFn:
    def g(x, nu):
        s = ball_sq(fx(x, nu)) + ball_sq(fn(x, nu))
        return ball_sqrt(s.nonnegative_part()) if s.is_finite() else ball_nan()

    return g


@dataclass(frozen=True)
class RigorousBounds:
    """Guaranteed B̆ = (B_β, B_βν, B_βx, B_βxν) and K on [0,1] × [-B_nu, B_nu].

    Each entry of ``sups`` (keys ``beta, beta_nu, beta_x, beta_xnu``) and ``lipschitz``
    (same keys: sup |∇f|₂) is a :class:`SupBound`; ``K`` combines the four Lipschitz
    enclosures (max of lowers, max of uppers).  Use :attr:`upper_strings` as the
    ``bounds`` argument of ``workbench.constants.constants``.
    """

    family: str
    params: tuple
    B_nu: float
    tol_rel: float
    sups: dict
    lipschitz: dict
    K: SupBound | None
    elapsed_s: float = 0.0

    @property
    def pairs(self) -> tuple[tuple[float, float], ...]:
        """((lower, upper) for B_β, B_βν, B_βx, B_βxν)."""
        return tuple(self.sups[n].interval for n in FUNCTIONS)

    @property
    def upper(self) -> tuple[float, float, float, float]:
        return tuple(self.sups[n].upper for n in FUNCTIONS)

    @property
    def upper_strings(self) -> tuple[str, str, str, str]:
        """Decimal strings ≥ the upper ends, in the constants engine's order."""
        return tuple(self.sups[n].upper_decimal for n in FUNCTIONS)

    @property
    def argmax(self) -> dict:
        return {n: self.sups[n].argmax for n in FUNCTIONS}

    @property
    def boxes(self) -> dict:
        out = {n: self.sups[n].boxes for n in FUNCTIONS}
        out.update({f"K_{n}": s.boxes for n, s in self.lipschitz.items()})
        return out

    @property
    def converged(self) -> bool:
        parts = list(self.sups.values()) + list(self.lipschitz.values())
        return all(s.converged for s in parts)

    @property
    def finite(self) -> bool:
        parts = list(self.sups.values()) + ([self.K] if self.K is not None else [])
        return all(s.finite for s in parts)

    @property
    def K_upper(self) -> float:
        return self.K.upper if self.K is not None else math.nan

    def to_json(self) -> dict:
        return {
            "family": self.family,
            "params": {k: (str(v) if isinstance(v, sp.Basic) else v) for k, v in self.params},
            "B_nu": self.B_nu,
            "tol_rel": self.tol_rel,
            "bounds_upper_strings": list(self.upper_strings),
            "sups": {n: s.to_json() for n, s in self.sups.items()},
            "lipschitz": {n: s.to_json() for n, s in self.lipschitz.items()},
            "K": None if self.K is None else self.K.to_json(),
            "converged": self.converged,
            "finite": self.finite,
            "elapsed_s": self.elapsed_s,
        }


def rigorous_bounds(
    family: str,
    params,
    B_nu: float,
    tol_rel: float = 1e-3,
    max_boxes: int = 200_000,
    *,
    lipschitz: bool = True,
    prec: int = DEFAULT_PREC,
    time_limit_s: float | None = None,
) -> RigorousBounds:
    """Rigorous B̆ and K for a plant family on D = [0, 1] × [-B_nu, B_nu].

    ``family``: ``"chebyshev"`` (params {"gamma", "amplitude"=5}), ``"exponential"``
    (params {"a0", "a1", "lam0", "lam1"}, defaults 1, .5, -1, 1) or ``"expression"``
    (params: a sympy Expr in x, nu, or {"expr": Expr}).  K is the max over f ∈
    {β, β_x, β_ν, β_xν} of sup_D sqrt(f_x² + f_ν²), bounded by branch and bound on that
    function directly (``lipschitz=False`` skips it).  ``max_boxes`` and
    ``time_limit_s`` apply to each of the (up to) eight searches.
    """
    t0 = time.perf_counter()
    fam, p = normalise_family(family, params)
    fns = family_functions(fam, p, max_nu_order=2, prec=prec)
    kw = dict(tol_rel=tol_rel, max_boxes=max_boxes, prec=prec, time_limit_s=time_limit_s)
    sups = {n: rigorous_sup_abs(fns[n], B_nu, **kw) for n in FUNCTIONS}
    lips: dict = {}
    K = None
    if lipschitz:
        for n in FUNCTIONS:
            gx, gn = GRADIENTS[n]
            lips[n] = rigorous_sup_abs(_grad_norm(fns[gx], fns[gn]), B_nu, **kw)
        worst = max(lips.values(), key=lambda s: s.upper)
        K = SupBound(
            lower=max(s.lower for s in lips.values()),
            upper=max(s.upper for s in lips.values()),
            argmax=max(lips.values(), key=lambda s: s.lower).argmax,
            boxes=sum(s.boxes for s in lips.values()),
            converged=all(s.converged for s in lips.values()),
            message="; ".join(f"{n}: {s.message}" for n, s in lips.items() if s.message) or worst.message,
            elapsed_s=sum(s.elapsed_s for s in lips.values()),
        )
    return RigorousBounds(
        family=fam,
        params=tuple(sorted(p.items())),
        B_nu=float(B_nu),
        tol_rel=float(tol_rel),
        sups=sups,
        lipschitz=lips,
        K=K,
        elapsed_s=time.perf_counter() - t0,
    )

