"""One point of an ROA sweep: the boundary amplitude by bisection; horizon dependence; decay M."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .. import plants
from ..errors import InputError
from ..simulate import controllers as ctl
from ..simulate import initial, schemes
from ..simulate.run import simulate
from .points import DECAY_SAMPLES, Band, Criterion, Evaluation, PointResult, RoaPoint


# ---------------------------------------------------------------------------
# One point: bisection
# ---------------------------------------------------------------------------


def _finite_or_none(v) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def _controller(point: RoaPoint) -> ctl.Controller:
    s = point.settings
    op = point.controller == "gs-operator"
    # the network must still be the one the point is keyed by (on a Dask worker too)
    return ctl.make(point.controller, kernel=s.kernel, table_range=tuple(s.table_range), table_points=s.table_points,
                    model=s.model if op else None, model_identity=s.model_sha256 if op else None)


def run_amplitude(point: RoaPoint, amplitude: float, plant: plants.Plant | None = None):
    """The simulation of ``point`` from u₀ = amplitude · shape (returns the SimResult)."""
    plant = plant or plants.from_spec(point.plant)
    s = point.settings
    x = schemes.grid(s.scheme, s.n if s.scheme == "accurate" else None)
    u0 = amplitude * initial.shape_values(point.shape, x)
    c = point.criterion
    return simulate(plant, _controller(point), u0, scheme=s.scheme, dt=s.dt, T=c.horizon,
                    n=s.n if s.scheme == "accurate" else None,
                    blowup_omega=c.blowup_omega, blowup_l2=c.blowup_l2, converge_fraction=c.fraction,
                    strict_range=s.strict_range)


def _evaluation(amplitude: float, r, phase: str = "bisect") -> Evaluation:
    return Evaluation(
        amplitude=float(amplitude), stable=bool(r.converged[0]), omega_initial=float(r.omega_initial[0]),
        omega_final=_finite_or_none(r.omega_final[0]), omega_max=_finite_or_none(r.omega_max[0]),
        blew_up_at=None if np.isnan(r.blew_up_at[0]) else float(r.blew_up_at[0]), outcome=r.outcome(0),
        phase=phase,
    )


def scan_amplitudes(lo: float, hi: float, count: int, width: float) -> np.ndarray:
    """``count`` amplitudes evenly spaced over [lo (1 - width), hi (1 + width)]."""
    return np.linspace(lo * (1.0 - width), hi * (1.0 + width), count)


def band_of(evaluations, tolerance: float, resolution: float | None = None, scan_lo=None, scan_hi=None) -> Band:
    """The :class:`Band` of a set of evaluations (amplitude, stable)."""
    fails = [e.amplitude for e in evaluations if not e.stable]
    oks = [e.amplitude for e in evaluations if e.stable]
    ff = min(fails) if fails else None
    ls = max(oks) if oks else None
    return Band(first_failure=ff, last_success=ls, interleaved=ff is not None and ls is not None and ff < ls,
                resolution=resolution, tolerance=float(tolerance), scan_lo=scan_lo, scan_hi=scan_hi)


def bisect_and_scan(stable, amp_min: float, amp_max: float, rtol: float, scan: int = 0, width: float = 0.01):
    """Bracket and bisect ``stable(a) -> bool`` geometrically, then scan ``scan`` amplitudes
    around the result (:func:`scan_amplitudes`).  Returns (bracket, lo, hi, band, calls) with
    calls = [(amplitude, stable, phase)] in order; ``stable`` may be any function (tests use
    synthetic stability maps)."""
    calls = []

    def ask(a, phase="bisect"):
        ok = bool(stable(a, phase))
        calls.append((float(a), ok, phase))
        return ok

    lo = hi = None
    if not ask(amp_min):
        bracket, hi = "unstable_at_min", amp_min
    elif ask(amp_max):
        bracket, lo = "stable_at_max", amp_max
    else:
        bracket, lo, hi = "bracketed", amp_min, amp_max
        while hi / lo > 1.0 + rtol:
            mid = math.sqrt(lo) * math.sqrt(hi)  # lo * hi could overflow or underflow
            if not lo < mid < hi:  # adjacent doubles: the bracket cannot shrink further
                break
            if ask(mid):
                lo = mid
            else:
                hi = mid
    resolution = scan_lo = scan_hi = None
    if bracket == "bracketed" and scan > 0:
        amps = scan_amplitudes(lo, hi, scan, width)
        amps = amps[(amps > 0) & (amps <= amp_max)]
        for a in amps:
            ask(float(a), "scan")
        if len(amps) > 1:
            resolution = float((amps[1] - amps[0]) / amps[len(amps) // 2])
            scan_lo, scan_hi = float(amps[0]), float(amps[-1])

    class _E:  # the band needs amplitude/stable only
        def __init__(self, a, ok):
            self.amplitude, self.stable = a, ok

    band = band_of([_E(a, ok) for a, ok, _ in calls], rtol, resolution, scan_lo, scan_hi)
    return bracket, lo, hi, band, calls


def find_boundary(point: RoaPoint) -> PointResult:
    """Bisect for the stability boundary of ``point`` (failures are returned, not raised)."""
    t0, c0 = time.perf_counter(), time.process_time()
    evals: list[Evaluation] = []
    try:
        plant = plants.from_spec(point.plant)
        runs = {}

        def stable(a: float, phase: str = "bisect") -> bool:
            r = run_amplitude(point, a, plant)
            if phase == "bisect":
                runs[a] = r
            evals.append(_evaluation(a, r, phase))
            return evals[-1].stable

        bracket, lo, hi, band, _ = bisect_and_scan(stable, point.amp_min, point.amp_max, point.rtol,
                                                   point.scan, point.scan_width)
        decay_t: tuple = ()
        decay_om: tuple = ()
        om0 = None
        nu_max = None
        if lo is not None:
            r = runs[lo]
            if r.nu_max_visited is not None:
                nu_max = float(r.nu_max_visited[0])
            om0 = float(r.omega_initial[0])
            idx = np.unique(np.linspace(0, len(r.t) - 1, DECAY_SAMPLES).astype(int))
            decay_t = tuple(float(v) for v in r.t[idx])
            decay_om = tuple(float(v) if math.isfinite(v) else None for v in r.omega[0, idx])
        return PointResult(point=point, status="ok", bracket=bracket, boundary=lo, unstable_at=hi,
                           Omega0_boundary=om0, evaluations=tuple(evals), decay_t=decay_t,
                           decay_omega=decay_om, elapsed_s=time.perf_counter() - t0, band=band,
                           cpu_s=time.process_time() - c0, nu_max_visited=nu_max,
                           certified_B_nu=_certified_B_nu(point, plant))
    except Exception as exc:  # a failed point is data, the sweep goes on
        return PointResult(point=point, status="failed", error=f"{type(exc).__name__}: {exc}",
                           evaluations=tuple(evals), elapsed_s=time.perf_counter() - t0,
                           cpu_s=time.process_time() - c0)


def _certified_B_nu(point: RoaPoint, plant) -> float | None:
    """The B_ν a PASS certificate next to the point's network certifies for its plant (None: none)."""
    if point.controller != "gs-operator" or point.settings.model is None:
        return None
    import pathlib

    from ..operator.coverage import certified_B_nu

    got = certified_B_nu(pathlib.Path(point.settings.model), plant)
    return None if got is None else got[0]


def _find_boundary_json(point: RoaPoint) -> dict:
    """Worker entry point: the result as a JSON-ready dict (robust to ship back)."""
    return find_boundary(point).to_json()


# ---------------------------------------------------------------------------
# Horizon dependence and the decay claim
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class HorizonVerdicts:
    """Verdict of one run for each horizon T: stable(T) = no blow-up before T and
    Ω(u(T)) ≤ fraction·Ω(u₀).  ``settle_time`` = last recorded time with Ω > fraction·Ω(u₀)
    (the verdict is 'stable' for every horizon beyond it); None if the run blows up or is
    still above the threshold at the longest horizon."""

    amplitude: float
    horizons: tuple[float, ...]
    stable: tuple[bool, ...]
    omega_at: tuple[float | None, ...]
    omega_initial: float
    blew_up_at: float | None
    settle_time: float | None
    t: tuple[float, ...]
    omega: tuple[float | None, ...]
    outcome: str = ""
    l2: tuple[float | None, ...] = ()


def horizon_verdicts(point: RoaPoint, amplitude: float, horizons) -> HorizonVerdicts:
    """Run ``point`` at ``amplitude`` up to max(horizons); the verdict at every horizon."""
    horizons = tuple(sorted(float(h) for h in horizons))
    if not horizons or horizons[0] <= 0:
        raise InputError(f"horizons must be positive numbers, got {horizons!r}")
    c = point.criterion
    long = RoaPoint(**{**{f: getattr(point, f) for f in point.__dataclass_fields__},
                       "criterion": Criterion(horizons[-1], c.fraction, c.blowup_omega, c.blowup_l2)})
    r = run_amplitude(long, amplitude)
    om, t = r.omega[0], r.t
    om0 = float(r.omega_initial[0])
    thr = point.criterion.fraction * om0
    blew = None if np.isnan(r.blew_up_at[0]) else float(r.blew_up_at[0])
    stable, at = [], []
    for T in horizons:
        j = min(int(np.searchsorted(t, T - 1e-12)), len(t) - 1)
        v = om[j]
        ok = (blew is None or blew > T) and math.isfinite(v) and v <= thr
        stable.append(bool(ok))
        at.append(_finite_or_none(v))
    above = np.nonzero(~(om <= thr))[0]
    if blew is not None or (above.size and above[-1] == len(t) - 1):
        settle = None  # blew up, or still above the threshold at the last horizon
    else:
        settle = float(t[above[-1]]) if above.size else 0.0
    idx = np.unique(np.linspace(0, len(t) - 1, 400).astype(int))
    return HorizonVerdicts(amplitude=float(amplitude), horizons=horizons, stable=tuple(stable), omega_at=tuple(at),
                           omega_initial=om0, blew_up_at=blew, settle_time=settle,
                           t=tuple(float(v) for v in t[idx]), omega=tuple(_finite_or_none(v) for v in om[idx]),
                           outcome=r.outcome(0), l2=tuple(_finite_or_none(v) for v in r.l2[0, idx]))


def decay_constant(t, omega, omega0: float, c: float) -> float | None:
    """Smallest M with Ω(u(t)) ≤ M Ω(u₀) e^{-ct/2} at the sampled times (eq. `Omega_bound`).

    A lower bound of the true M over [0, T] (only sampled times are seen).  None if a
    sample is missing (blow-up) or Ω(u₀) = 0.
    """
    t = np.asarray(t, dtype=float)
    om = np.array([np.nan if v is None else v for v in omega], dtype=float)
    if omega0 <= 0 or not np.all(np.isfinite(om)):
        return None
    with np.errstate(over="ignore"):
        return float(np.max(om * np.exp(0.5 * c * t)) / omega0)
