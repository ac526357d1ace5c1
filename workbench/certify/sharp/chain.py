r"""The sharp variant of ``certify``: Lemma S's ε-threshold per c, and the row of one (approach, c).

For a decay rate c, the certifier's question "is the network accurate enough?" becomes, under
Lemma S (docs/sharp_roa.md, section "Lemma S with a neural operator"): does Lemma S, at this c
and the b that is best for the exact kernel at this c, certify a positive region for a network
whose error sum is at most the certified upper bound?

**Monotone in ε** (docs/sharp_roa.md, "certify --variant sharp"): with (b, c, η) and the t-cells
fixed, every ε-term of P_ε, ℓ_ε is a polynomial in ε with non-negative coefficients (times
1/(1 − q_ε), increasing), m_ε decreases, the full-kernel cap r_ν does not depend on ε (w(1) = 0),
and the gain-only one decreases (Γ̂ grows); so r*(t) = 2b/(P_ε²/m_ε + 2b e^c ℓ_ε²), the level
min(min_t r*, r_ν) and Ω₀ = level/κ (κ non-decreasing) are non-increasing in ε.  Hence one
threshold ε*_sharp(c) separates the ε at which the computation certifies from those at which
it does not, and it is bracketed here by two evaluations in Arb:

    certify_region(ε_lo).certified = True,   certify_region(ε_hi).certified = False,
    ε_hi ≤ (1 + 1 %) ε_lo,

found from the float surrogate's threshold (a log-bisection), then stepped in Arb.  The row's
verdict is :func:`..certificate.sum_verdict` against the ball [ε_lo, ε_hi]: PASS iff the sum's
upper bound < ε_lo, FAIL iff its lower bound ≥ ε_hi (this computation certifies no region for
any network whose error is that large: a statement about Lemma S at (b, c), as the paper's FAIL
is about its ε*, not a proof of instability).  A PASS row's region is Lemma S evaluated again in
Arb at ε = the sum's upper bound (the hypothesis "each error term ≤ ε" holds there): the
certified Ω₀ of *this network*; a row of any other verdict has none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...constants.result import Quantity
from ...errors import InputError
from .region import C_MAX, DEFAULT_ETA, DEFAULT_T_CELLS, certify_region, optimise, surrogate_log10_omega0
from .scalars import KernelCells

BRACKET_REL = 0.01      # ε_hi ≤ (1 + BRACKET_REL) ε_lo
EPS_CEILING = 1.0       # the float search's top (q_ε ≥ 1 long before for full-kernel)
_SURROGATE_STEPS = 80   # log-bisection steps of the float threshold (1e-300 to 1: ~20 to 1 %)
_TINY, _HUGE = 1e-300, 1e300  # the Arb search's ends


@dataclass(frozen=True)
class SharpThreshold:
    """ε*_sharp(c) of one (approach, c), bracketed in Arb: Lemma S at (b, c) certifies a region
    at ε = ``eps_lo`` and none at ``eps_hi``.  ``failure``: why there is no threshold (no region
    even for the exact kernel at this c), else None."""

    approach: str
    c: float
    b: float
    eta: float
    t_cells: int
    eps_lo: float
    eps_hi: float
    Omega0_exact_kernel: Quantity   # the region at ε = 0 (the gs-exact loop), for reference
    failure: str | None = None

    def ball(self):
        """The arb ball [ε_lo, ε_hi] (the ε* that :func:`..certificate.sum_verdict` compares against)."""
        from ..arith.arb_float import interval_ball
        return interval_ball(self.eps_lo, self.eps_hi if math.isfinite(self.eps_hi) else 1e300)


def _certified(cells, approach, b, c, eps, eta, t_cells) -> bool:
    return certify_region(cells, approach, b, c, eps, eta, t_cells).certified


def threshold(cells: KernelCells, approach: str, c: float, eta: float = DEFAULT_ETA,
              t_cells: int = DEFAULT_T_CELLS) -> SharpThreshold:
    """ε*_sharp(c): b optimised for the exact kernel at this c (:func:`.region.optimise`), then the
    Arb bracket [ε_lo, ε_hi] of the certified/not-certified threshold (module docstring)."""
    if not (isinstance(c, (int, float)) and math.isfinite(c) and 0 < c <= C_MAX):
        raise InputError(f"c must be a positive number ≤ {C_MAX:g} (Lemma S's weights e^(cx) in double range), "
                         f"got {c!r}")
    b, _ = optimise(cells, approach, 0.0, eta, c=float(c))
    at_zero = certify_region(cells, approach, b, c, 0.0, eta, t_cells)
    if not at_zero.certified:
        return SharpThreshold(approach, float(c), b, eta, t_cells, 0.0, 0.0, Quantity.none(),
                              f"Lemma S certifies no region at c = {c:g} even for the exact kernel (ε = 0)")
    # the float threshold: certified (surrogate finite) below, not above; log-bisection
    def surrogate_certifies(e):
        return math.isfinite(surrogate_log10_omega0(cells, approach, b, c, e, eta))

    if surrogate_certifies(EPS_CEILING):
        lo, hi = EPS_CEILING, EPS_CEILING
    else:
        lo, hi = _log_bisect(surrogate_certifies, _TINY, EPS_CEILING, BRACKET_REL / 4, _SURROGATE_STEPS)
    e_lo, e_hi = _arb_bracket(lambda e: _certified(cells, approach, b, c, e, eta, t_cells), lo, hi)
    if e_lo == 0.0:
        return SharpThreshold(approach, float(c), b, eta, t_cells, 0.0, e_hi, at_zero.Omega0,
                              f"Lemma S certifies a region at c = {c:g} for the exact kernel only (none at any "
                              f"ε ≥ {_TINY:g})")
    return SharpThreshold(approach, float(c), b, eta, t_cells, e_lo, e_hi, at_zero.Omega0)


def _arb_bracket(certified, lo: float, hi: float) -> tuple[float, float]:
    """(ε_lo, ε_hi) with ``certified(ε_lo)`` and not ``certified(ε_hi)``, ε_hi ≤ (1 + BRACKET_REL) ε_lo,
    from the float threshold's bracket [lo, hi]: outward steps of ratio 1.08, squared each time
    (so a float guess far off costs few evaluations), then log-bisection.  ε_lo = 0 when nothing
    down to 1e-300 is certified; ε_hi = inf when everything up to 1e300 is."""
    step = 1.08
    while not certified(lo):
        hi, lo, step = lo, lo / step, step * step
        if lo < _TINY:
            return 0.0, hi
    hi, step = max(hi, lo * 1.08), 1.08
    while certified(hi):
        lo, hi, step = hi, hi * step, step * step
        if hi > _HUGE:
            return lo, math.inf
    return _log_bisect(certified, lo, hi, BRACKET_REL)


def _log_bisect(certified, lo: float, hi: float, rel: float, steps: int = 10_000) -> tuple[float, float]:
    """Halve [lo, hi] in log scale, keeping ``certified(lo)`` and not ``certified(hi)``, until
    hi ≤ (1 + rel) lo or ``steps`` halvings."""
    for _ in range(steps):
        if hi <= lo * (1 + rel):
            break
        mid = math.sqrt(lo * hi)
        if certified(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi


def region_at(cells: KernelCells, th: SharpThreshold, eps: float):
    """The :class:`.region.SharpRegion` of Lemma S at the threshold's (b, c, η, t-cells) and ``eps``."""
    return certify_region(cells, th.approach, th.b, th.c, eps, th.eta, th.t_cells)
