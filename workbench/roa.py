"""Empirical regions of attraction: bisection on the initial amplitude, sweeps, executors.

For a plant, an initial-condition *shape* s (``initial.shape_values``: ``const``, ``sin:M``,
``random:SEED``, ``file:PATH.npy``, scaled to max|s| = 1) and a controller, the run from
u₀ = A·s is called **stable** when, over the horizon T,

    no blow-up (Ω stays finite and below ``blowup_omega``)  and  Ω(u(T)) ≤ fraction · Ω(u₀),

with Ω the norm of eq. `u_norm_def`.  The verdict depends on T and on the fraction, so
both travel with every result (:class:`Criterion`).  :func:`find_boundary` brackets the
boundary amplitude in [amp_min, amp_max] and bisects geometrically (midpoint √(lo·hi))
until hi/lo ≤ 1 + rtol; it reports the largest stable amplitude found (``boundary``), the
smallest unstable one (``unstable_at``) and Ω(u₀) at the boundary, which is what
Theorems 3 and 5 bound from below by Ω₀ (the ratio is the conservatism of the theory).
Bisection assumes the stable amplitudes form an interval [0, A*); where they do not, it
finds *a* boundary point, and the evaluations it made are all in the result.

:func:`roa_sweep` runs many points (γ × shape × controller) on local processes
(``concurrent.futures.ProcessPoolExecutor``, the default), serially (``workers=1``) or on a
Dask cluster (``scheduler`` = address or ``distributed.Client``).  Each finished point is
appended to a JSONL file at once, so an interrupted sweep resumes without redoing finished
points; a point that raises (or whose worker dies) is recorded with ``status: "failed"``
and its error, and is retried on the next resume.

:func:`theory_omega0` gives the theoretical Ω₀ of both approaches at their best c (the
constants engine, ``workbench.constants.optimal_c``) and best B_ν from a list, and
:func:`decay_constant` the empirical M in Ω(u(t)) ≤ M Ω(u₀) e^{-ct/2} (eq. `Omega_bound`
of Theorems 3 and 5).
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import json
import math
import os
import pathlib
import sys
import time
import traceback
from dataclasses import asdict, dataclass, field

import numpy as np

from . import plants
from .simulate import controllers as ctl
from .simulate import initial, schemes
from .simulate.run import simulate

RESULT_VERSION = 1
DECAY_SAMPLES = 200


@dataclass(frozen=True)
class Criterion:
    """Stable = no blow-up on [0, horizon] and Ω(u(horizon)) ≤ fraction · Ω(u₀)."""

    horizon: float = 10.0
    fraction: float = 1e-2
    blowup_omega: float = 1e8

    def __post_init__(self):
        for name in ("horizon", "fraction", "blowup_omega"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"criterion {name} must be a positive finite number, got {v!r}")


@dataclass(frozen=True)
class SimSettings:
    """Scheme and discretisation for every run of a point (see ``simulate``)."""

    scheme: str = "accurate"
    n: int | None = 100
    dt: float | None = None
    kernel: str | None = None
    table_range: tuple[float, float] = (-1.0, 1.0)
    table_points: int = 201
    model: str | None = None  # gs-operator: checkpoint path for workbench.operator.io.load_model

    def __post_init__(self):
        if self.model is not None and (not isinstance(self.model, str) or not self.model):
            raise ValueError(f"model must be a checkpoint path (string), got {self.model!r}")
        if self.scheme not in schemes.SCHEMES:
            raise ValueError(f"scheme must be one of {', '.join(schemes.SCHEMES)}, got {self.scheme!r}")
        if self.scheme == "paper" and self.n not in (None, 99):
            raise ValueError("n: the paper scheme has a fixed grid (n = 99); leave n unset")


@dataclass(frozen=True)
class RoaPoint:
    """One bisection: plant spec (``plants.from_spec``), shape, controller, settings, criterion."""

    plant: str
    shape: str
    controller: str
    settings: SimSettings = field(default_factory=SimSettings)
    criterion: Criterion = field(default_factory=Criterion)
    amp_min: float = 1e-3
    amp_max: float = 2.0
    rtol: float = 1e-2

    def __post_init__(self):
        if self.controller not in ctl.CONTROLLERS:
            raise ValueError(f"controller must be one of {', '.join(ctl.CONTROLLERS)}, got {self.controller!r}")
        if self.controller == "gs-operator" and self.settings.model is None:
            raise ValueError("controller gs-operator needs settings.model (a checkpoint path, --model PATH)")
        if not (0 < self.amp_min < self.amp_max and math.isfinite(self.amp_max)):
            raise ValueError(f"need 0 < amp_min < amp_max < inf, got amp_min={self.amp_min!r}, amp_max={self.amp_max!r}")
        if not (0 < self.rtol < 1):
            raise ValueError(f"rtol must lie in (0, 1), got {self.rtol!r}")

    @property
    def key(self) -> str:
        """Identity of the point in the results file (every parameter, canonical JSON)."""
        return json.dumps(asdict(self), sort_keys=True)


@dataclass(frozen=True)
class Evaluation:
    amplitude: float
    stable: bool
    omega_initial: float
    omega_final: float | None
    omega_max: float | None
    blew_up_at: float | None


@dataclass(frozen=True)
class PointResult:
    """Outcome of one bisection.  ``bracket``: ``bracketed`` | ``unstable_at_min`` | ``stable_at_max``.

    ``decay_t`` / ``decay_omega``: Ω(u(t)) of the run at ``boundary`` (sampled), for the
    decay check.  ``status`` is ``ok`` or ``failed`` (then ``error`` says why).
    """

    point: RoaPoint
    status: str
    error: str | None = None
    bracket: str | None = None
    boundary: float | None = None
    unstable_at: float | None = None
    omega0_boundary: float | None = None
    evaluations: tuple[Evaluation, ...] = ()
    decay_t: tuple[float, ...] = ()
    decay_omega: tuple[float, ...] = ()
    elapsed_s: float = 0.0

    def to_json(self) -> dict:
        d = asdict(self)
        d["key"] = self.point.key
        d["version"] = RESULT_VERSION
        return d

    @staticmethod
    def from_json(d: dict) -> "PointResult":
        p = dict(d["point"])
        s = dict(p.pop("settings"))
        s["table_range"] = tuple(s["table_range"])
        point = RoaPoint(settings=SimSettings(**s), criterion=Criterion(**p.pop("criterion")), **p)
        return PointResult(
            point=point, status=d["status"], error=d.get("error"), bracket=d.get("bracket"),
            boundary=d.get("boundary"), unstable_at=d.get("unstable_at"), omega0_boundary=d.get("omega0_boundary"),
            evaluations=tuple(Evaluation(**e) for e in d.get("evaluations", ())),
            decay_t=tuple(d.get("decay_t", ())), decay_omega=tuple(d.get("decay_omega", ())),
            elapsed_s=float(d.get("elapsed_s", 0.0)),
        )


@dataclass(frozen=True)
class RoaResult:
    """All point results of a sweep (in the order of the requested points)."""

    results: tuple[PointResult, ...]
    results_path: str | None
    reused: int
    computed: int

    @property
    def failed(self) -> tuple[PointResult, ...]:
        return tuple(r for r in self.results if r.status != "ok")


# ---------------------------------------------------------------------------
# Plant specs (plants travel to workers as strings)
# ---------------------------------------------------------------------------


def plant_spec(plant: plants.Plant) -> str:
    """The ``plants.from_spec`` string that rebuilds ``plant`` exactly."""
    p = dict(plant.params)
    if plant.name == "chebyshev":
        return f"chebyshev:{p['gamma']!r}:{p['amplitude']!r}"
    if plant.name == "exponential":
        return f"exponential:{p['a0']!r},{p['a1']!r},{p['lam0']!r},{p['lam1']!r}"
    if plant.name == "expression":
        return f"expr:{p['beta']}"
    raise ValueError(f"plant {plant.name!r} has no spec string; use chebyshev, exponential or expression")


# ---------------------------------------------------------------------------
# One point: bisection
# ---------------------------------------------------------------------------


def _finite_or_none(v) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


@functools.lru_cache(maxsize=4)
def _operator_model(path: str):
    """The checkpoint at ``path``, loaded once per worker process (torch imported only here)."""
    import torch

    from .operator.io import load_model

    # one small forward call per time step: a multi-thread pool costs more than it saves
    torch.set_num_threads(1)
    return load_model(path)


def _controller(point: RoaPoint) -> ctl.Controller:
    s = point.settings
    if point.controller == "gs-operator":
        model = _operator_model(s.model)
        return ctl.Controller("gs-operator", predict=model.predict, grid_x=model.grid)
    if point.controller == "gs-table":
        return ctl.Controller("gs-table", kernel=s.kernel, table_range=tuple(s.table_range), table_points=s.table_points)
    return ctl.Controller(point.controller, kernel=s.kernel)


def run_amplitude(point: RoaPoint, amplitude: float, plant: plants.Plant | None = None):
    """The simulation of ``point`` from u₀ = amplitude · shape (returns the SimResult)."""
    plant = plant or plants.from_spec(point.plant)
    s = point.settings
    x = schemes.grid(s.scheme, s.n if s.scheme == "accurate" else None)
    u0 = amplitude * initial.shape_values(point.shape, x)
    c = point.criterion
    return simulate(plant, _controller(point), u0, scheme=s.scheme, dt=s.dt, T=c.horizon,
                    n=s.n if s.scheme == "accurate" else None,
                    blowup_omega=c.blowup_omega, converge_fraction=c.fraction)


def _evaluation(amplitude: float, r) -> Evaluation:
    return Evaluation(
        amplitude=float(amplitude), stable=bool(r.converged[0]), omega_initial=float(r.omega_initial[0]),
        omega_final=_finite_or_none(r.omega_final[0]), omega_max=_finite_or_none(r.omega_max[0]),
        blew_up_at=None if np.isnan(r.blew_up_at[0]) else float(r.blew_up_at[0]),
    )


def find_boundary(point: RoaPoint) -> PointResult:
    """Bisect for the stability boundary of ``point`` (failures are returned, not raised)."""
    t0 = time.perf_counter()
    evals: list[Evaluation] = []
    try:
        plant = plants.from_spec(point.plant)
        runs = {}

        def stable(a: float) -> bool:
            r = run_amplitude(point, a, plant)
            runs[a] = r
            evals.append(_evaluation(a, r))
            return evals[-1].stable

        lo = hi = None
        if not stable(point.amp_min):
            bracket, hi = "unstable_at_min", point.amp_min
        elif stable(point.amp_max):
            bracket, lo = "stable_at_max", point.amp_max
        else:
            bracket, lo, hi = "bracketed", point.amp_min, point.amp_max
            while hi / lo > 1.0 + point.rtol:
                mid = math.sqrt(lo * hi)
                if stable(mid):
                    lo = mid
                else:
                    hi = mid
        decay_t: tuple = ()
        decay_om: tuple = ()
        om0 = None
        if lo is not None:
            r = runs[lo]
            om0 = float(r.omega_initial[0])
            idx = np.unique(np.linspace(0, len(r.t) - 1, DECAY_SAMPLES).astype(int))
            decay_t = tuple(float(v) for v in r.t[idx])
            decay_om = tuple(float(v) if math.isfinite(v) else None for v in r.omega[0, idx])
        return PointResult(point=point, status="ok", bracket=bracket, boundary=lo, unstable_at=hi,
                           omega0_boundary=om0, evaluations=tuple(evals), decay_t=decay_t,
                           decay_omega=decay_om, elapsed_s=time.perf_counter() - t0)
    except Exception as exc:  # a failed point is data, the sweep goes on
        return PointResult(point=point, status="failed", error=f"{type(exc).__name__}: {exc}",
                           evaluations=tuple(evals), elapsed_s=time.perf_counter() - t0)


def _find_boundary_json(point: RoaPoint) -> dict:
    """Worker entry point: the result as a JSON-ready dict (robust to ship back)."""
    return find_boundary(point).to_json()


# ---------------------------------------------------------------------------
# Results file
# ---------------------------------------------------------------------------


def load_results(path: str | os.PathLike) -> dict[str, PointResult]:
    """Latest record per point key from a JSONL results file ({} if it does not exist).

    A truncated last line (an interrupted write) is ignored; any other unreadable line is
    an error naming the file and the line.
    """
    path = pathlib.Path(path)
    if not path.exists():
        return {}
    if not path.is_file():
        raise ValueError(f"results path {path} exists but is not a file")
    lines = path.read_text(encoding="utf-8", errors="strict").splitlines()
    out: dict[str, PointResult] = {}
    for i, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            d = json.loads(line)
            if not isinstance(d, dict) or d.get("version") != RESULT_VERSION or "key" not in d:
                raise ValueError("not a results record of this version")
            r = PointResult.from_json(d)
            if r.point.key != d["key"]:
                raise ValueError("the record's key does not match its point")
        except (ValueError, TypeError, KeyError) as exc:
            if i == len(lines):
                print(f"roa: ignoring a truncated last line in {path}", file=sys.stderr)
                break
            raise ValueError(f"results file {path}, line {i}: unreadable record ({exc})") from None
        out[d["key"]] = r
    return out


def _append(path: pathlib.Path | None, result: PointResult) -> None:
    if path is None:
        return
    with path.open("a", encoding="utf-8") as fh:
        fh.write(json.dumps(result.to_json(), allow_nan=False) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


# ---------------------------------------------------------------------------
# Sweeps
# ---------------------------------------------------------------------------


def sweep_points(plant_specs, shapes, controllers, **common) -> list[RoaPoint]:
    """The grid of points plant × shape × controller with shared settings."""
    return [RoaPoint(plant=p, shape=s, controller=c, **common)
            for p in plant_specs for s in shapes for c in controllers]


def roa_sweep(points, *, results_path=None, workers: int | None = None, scheduler=None,
              progress: bool = True) -> RoaResult:
    """Find the boundary of every point; reuse finished points from ``results_path``.

    ``workers``: process count for the local pool (default: os.cpu_count(); 1 = serial,
    in this process).  ``scheduler``: a Dask scheduler address (or a ``distributed.Client``);
    when given, the points run on that cluster instead.
    """
    points = list(points)
    if not points:
        raise ValueError("points must be a non-empty list of RoaPoint")
    for p in points:
        if not isinstance(p, RoaPoint):
            raise ValueError(f"points must be RoaPoint instances, got {type(p).__name__}")
    path = pathlib.Path(results_path) if results_path is not None else None
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
    stored = load_results(path) if path is not None else {}
    done = {k: r for k, r in stored.items() if r.status == "ok"}
    todo = []
    seen = set()
    for p in points:
        if p.key not in done and p.key not in seen:
            todo.append(p)
            seen.add(p.key)
    fresh: dict[str, PointResult] = {}

    def finish(res: PointResult, bar) -> None:
        fresh[res.point.key] = res
        _append(path, res)
        bar.update(1)

    from tqdm import tqdm

    with tqdm(total=len(todo), disable=not progress, file=sys.stderr, desc="roa sweep") as bar:
        if todo and scheduler is not None:
            _run_dask(todo, scheduler, finish, bar)
        elif todo and (workers == 1 or len(todo) == 1):
            for p in todo:
                finish(find_boundary(p), bar)
        elif todo:
            _run_pool(todo, workers or os.cpu_count() or 1, finish, bar)
    merged = {**done, **fresh}
    results = tuple(merged[p.key] if p.key in merged else stored[p.key] for p in points)
    return RoaResult(results=results, results_path=str(path) if path else None,
                     reused=len(points) - len(todo), computed=len(todo))


def _failed(point: RoaPoint, exc: BaseException) -> PointResult:
    return PointResult(point=point, status="failed", error=f"{type(exc).__name__}: {exc}")


def _run_pool(todo, workers, finish, bar) -> None:
    with cf.ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(_find_boundary_json, p): p for p in todo}
        for fut in cf.as_completed(futures):
            p = futures[fut]
            try:
                finish(PointResult.from_json(fut.result()), bar)
            except Exception as exc:  # worker died (BrokenProcessPool), pickling, ...
                finish(_failed(p, exc), bar)


def _run_dask(todo, scheduler, finish, bar) -> None:
    from distributed import Client, as_completed

    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    try:
        futures = client.map(_find_boundary_json, todo, pure=False)
        index = {f.key: p for f, p in zip(futures, todo)}
        for fut in as_completed(futures):
            p = index[fut.key]
            try:
                finish(PointResult.from_json(fut.result()), bar)
            except Exception as exc:  # KilledWorker, lost connection, ...
                finish(_failed(p, exc), bar)
    finally:
        if own:
            client.close()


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


def horizon_verdicts(point: RoaPoint, amplitude: float, horizons) -> HorizonVerdicts:
    """Run ``point`` at ``amplitude`` up to max(horizons); the verdict at every horizon."""
    horizons = tuple(sorted(float(h) for h in horizons))
    if not horizons or horizons[0] <= 0:
        raise ValueError(f"horizons must be positive numbers, got {horizons!r}")
    long = RoaPoint(**{**{f: getattr(point, f) for f in point.__dataclass_fields__},
                       "criterion": Criterion(horizons[-1], point.criterion.fraction, point.criterion.blowup_omega)})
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
                           t=tuple(float(v) for v in t[idx]), omega=tuple(_finite_or_none(v) for v in om[idx]))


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


# ---------------------------------------------------------------------------
# Theory side: Ω₀ of Theorems 3 and 5 at their best c
# ---------------------------------------------------------------------------


def theory_omega0(plant: plants.Plant, B_nu_values=(0.01, 0.05, 0.1, 0.2, 0.5, 1.0), variant: str = "printed") -> dict:
    """Best theoretical log10 Ω₀ per approach over c (constants engine) and over B_ν in a list.

    Ω₀ = min(Ψ₀/δ, B_ν²) depends on B_ν through the bounds B̆ on [0,1]×[-B_ν, B_ν]
    (``workbench.bounds.estimate_bounds``); the largest over the list is reported with
    its B_ν and c.  ``variant="tightened"`` also measures the kernel sups of the plant on
    each range (``workbench.constants.measured_sups``).  A B_ν whose chain fails is
    recorded in ``errors`` and the others still count.
    """
    from .bounds import estimate_bounds
    from .constants import measured_sups, optimal_c

    out: dict = {"status": "ok", "variant": variant, "B_nu_values": list(B_nu_values), "errors": []}
    sups = {B: measured_sups(plant, B) for B in B_nu_values} if variant == "tightened" else {}
    bounds = {B: estimate_bounds(plant, B).vector for B in B_nu_values}
    for approach in ("full-kernel", "gain-only"):
        best = None
        for B in B_nu_values:
            try:
                o = optimal_c(approach, bounds[B], B, variant=variant, sups=sups.get(B))
            except (ValueError, RuntimeError) as exc:  # recorded, the other B_ν values still count
                out["errors"].append(f"{approach}, B_nu={B}: {type(exc).__name__}: {exc}")
                continue
            if math.isfinite(o.log10_Omega0) and (best is None or o.log10_Omega0 > best["log10_Omega0"]):
                best = {"log10_Omega0": float(o.log10_Omega0), "c": float(o.c), "B_nu": float(B),
                        "solver_status": o.solver_status}
        out[approach] = best
    return out


# ---------------------------------------------------------------------------
# Summary rows (shared by the CLI and the report)
# ---------------------------------------------------------------------------


def summary_rows(result: RoaResult, theory: dict | None = None) -> list[dict]:
    """One JSON-ready row per point: boundary, Ω(u₀) there, theory Ω₀ and the conservatism.

    ``theory`` maps plant spec → :func:`theory_omega0` output.  ``log10_ratio_<approach>``
    = log10 Ω(u₀ at the boundary) − log10 Ω₀(theory): how many decades the theorem's
    guaranteed region is smaller than the observed one.  ``M_<approach>`` is the empirical
    :func:`decay_constant` at that approach's best c, on the run at the boundary.
    """
    rows = []
    for r in result.results:
        p = r.point
        row = {"plant": p.plant, "shape": p.shape, "controller": p.controller, "status": r.status,
               "error": r.error, "bracket": r.bracket, "boundary": r.boundary, "unstable_at": r.unstable_at,
               "Omega0_boundary": r.omega0_boundary, "evaluations": len(r.evaluations),
               "horizon": p.criterion.horizon, "fraction": p.criterion.fraction, "scheme": p.settings.scheme,
               "n": p.settings.n, "dt": p.settings.dt, "rtol": p.rtol}
        th = (theory or {}).get(p.plant)
        for approach in ("full-kernel", "gain-only"):
            best = th.get(approach) if th and th.get("status") == "ok" else None
            row[f"log10_Omega0_{approach}"] = best["log10_Omega0"] if best else None
            row[f"c_{approach}"] = best["c"] if best else None
            row[f"B_nu_{approach}"] = best["B_nu"] if best else None
            ratio = None
            if best and r.omega0_boundary and r.omega0_boundary > 0:
                ratio = math.log10(r.omega0_boundary) - best["log10_Omega0"]
            row[f"log10_ratio_{approach}"] = ratio
            M = None
            if best and r.decay_t and r.omega0_boundary:
                M = decay_constant(r.decay_t, r.decay_omega, r.omega0_boundary, best["c"])
            row[f"M_{approach}"] = M
        rows.append(row)
    return rows


def format_table(rows: list[dict]) -> str:
    """Plain-text table of :func:`summary_rows`."""

    def f(v, fmt):
        return "—" if v is None else format(v, fmt)

    head = (f"{'plant':<22} {'shape':<10} {'controller':<9} {'bracket':<16} {'A*':>9} {'Ω(u0)*':>10} "
            f"{'log10Ω0 FK':>10} {'log10Ω0 GO':>10} {'ratio FK':>9} {'ratio GO':>9}")
    lines = [head, "-" * len(head)]
    for r in rows:
        if r["status"] != "ok":
            lines.append(f"{r['plant']:<22} {r['shape']:<10} {r['controller']:<9} FAILED: {r['error']}")
            continue
        lines.append(
            f"{r['plant']:<22} {r['shape']:<10} {r['controller']:<9} {r['bracket']:<16} {f(r['boundary'], '.5g'):>9} "
            f"{f(r['Omega0_boundary'], '.4g'):>10} {f(r['log10_Omega0_full-kernel'], '.2f'):>10} "
            f"{f(r['log10_Omega0_gain-only'], '.2f'):>10} {f(r['log10_ratio_full-kernel'], '.1f'):>9} "
            f"{f(r['log10_ratio_gain-only'], '.1f'):>9}")
    return "\n".join(lines)
