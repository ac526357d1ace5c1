"""The data of an ROA sweep: criterion, simulation settings, points and results (frozen)."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

from ..errors import InputError
from ..simulate import controllers as ctl
from ..simulate import schemes


RESULT_VERSION = 4  # 4: nu_max_visited, certified_B_nu, left_certified_range (gs-operator);
# 2: ‖u‖_L2 blow-up criterion, outcomes, bands, model keyed by its identity;
                    # 3: ``omega0_boundary`` renamed ``Omega0_boundary`` (one vocabulary, docs/vocabulary.md)
READ_VERSIONS = (2, 3, 4)  # versions load_results reads (2 through migrate_record); 1 is recomputed
DECAY_SAMPLES = 200
# Bounds checked when a point is made, so that a sweep refuses a bad setting before any run
# (and no FAILED row for it reaches the results file):
MIN_AMPLITUDE = 1e-150  # Ω(u₀) ∝ A² stays a normal double (A = 1e-160 gives Ω ~ 1e-320: 0/0 in the ratio)
MAX_AMPLITUDE = 1e150   # ... and finite
MIN_RTOL = 1e-12        # the bisection's hi/lo <= 1 + rtol must be reachable in doubles
MAX_SCAN = 10_000       # scan amplitudes per point (each one is a simulation)
MAX_N = 10_000_000      # accurate-scheme grid (every step is O(n); n steps per unit time)


def network_identity(model: str) -> str:
    """The network identity of the checkpoint at ``model`` (:func:`workbench.operator.io.network_identity`:
    the weights' bytes and every architecture field of the sidecar); the checkpoint is checked
    (a regular file under the size cap, a valid sidecar) before a byte of it is hashed."""
    from ..operator.io import network_identity as identity

    return identity(model)


def _positive_finite(name: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise InputError(f"{name} must be a positive finite number, got {v!r}")
    return float(v)


@dataclass(frozen=True)
class Criterion:
    """Stable = no blow-up on [0, horizon] and Ω(u(horizon)) ≤ fraction · Ω(u₀).

    Blow-up = ‖u‖_L2 > ``blowup_l2`` (grid-independent; see ``simulate.run``), or Ω >
    ``blowup_omega`` when that is given (off by default).
    """

    horizon: float = 10.0
    fraction: float = 1e-2
    blowup_omega: float | None = None
    blowup_l2: float = 100.0

    def __post_init__(self):
        for name in ("horizon", "fraction", "blowup_omega", "blowup_l2"):
            v = getattr(self, name)
            if v is None and name == "blowup_omega":
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise InputError(f"criterion {name} must be a positive finite number, got {v!r}")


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
    # the network identity of ``model`` (filled in from it; workbench.operator.io.network_identity:
    # weights and architecture), which is what enters the point's key — the name is kept for the
    # results files' format
    model_sha256: str | None = None
    # gs-operator: stop a run at the first step whose ν = u(0, t) leaves |ν| ≤ strict_range (the
    # network's certified B_ν): the boundary is then where the *certified* loop holds (None: off)
    strict_range: float | None = None

    def __post_init__(self):
        if self.scheme not in schemes.SCHEMES:
            raise InputError(f"scheme must be one of {', '.join(schemes.SCHEMES)}, got {self.scheme!r}")
        if self.scheme == "paper" and self.n not in (None, 99):
            raise InputError("n: the paper scheme has a fixed grid (n = 99); leave n unset")
        if self.scheme == "accurate" and self.n is not None and (
                isinstance(self.n, bool) or not isinstance(self.n, int) or not 4 <= self.n <= MAX_N):
            raise InputError(f"n must be an integer in [4, {MAX_N}] for the accurate scheme, got {self.n!r}")
        if self.dt is not None:
            _positive_finite("dt", self.dt)
        from ..simulate.run import _check_dt

        _check_dt(self.scheme, self.dt, 1.0 / (99 if self.scheme == "paper" else (self.n or 100)))
        if self.kernel is not None and self.kernel not in ctl.KERNELS and self.kernel not in ctl.KERNEL_ALIASES:
            raise InputError(f"kernel must be one of {', '.join(ctl.KERNELS)}, got {self.kernel!r}")
        try:
            lo, hi = (float(v) for v in self.table_range)
        except (TypeError, ValueError):
            raise InputError(f"table_range must be (nu_min, nu_max), got {self.table_range!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InputError(f"table_range must be finite (nu_min, nu_max) with nu_min < nu_max, got {self.table_range!r}")
        if isinstance(self.table_points, bool) or not isinstance(self.table_points, int) or self.table_points < 2:
            raise InputError(f"table_points must be an integer >= 2, got {self.table_points!r}")
        if self.model is not None and (not isinstance(self.model, str) or not self.model):
            raise InputError(f"model must be a checkpoint path (string), got {self.model!r}")
        if self.model is not None and self.model_sha256 is None:
            object.__setattr__(self, "model_sha256", network_identity(self.model))
        if self.strict_range is not None:
            _positive_finite("strict_range", self.strict_range)
            if self.model is None:
                raise InputError("strict_range applies to the gs-operator controller (its network's certified B_ν)")

    def dt_effective(self) -> float:
        """The time step every run of these settings takes (the scheme's default when ``dt`` is None)."""
        if self.scheme == "paper":
            from ..simulate.run import DEFAULT_DT

            return float(self.dt) if self.dt is not None else DEFAULT_DT["paper"]
        return 1.0 / (self.n or 100)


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
    scan: int = 0  # after bisection: this many amplitudes evenly spaced around the result
    scan_width: float = 0.01  # ... over [lo (1 - w), hi (1 + w)]

    def __post_init__(self):
        if isinstance(self.scan, bool) or not isinstance(self.scan, int) or self.scan < 0:
            raise InputError(f"scan must be a non-negative integer, got {self.scan!r}")
        if not (isinstance(self.scan_width, (int, float)) and 0 < self.scan_width < 0.5):
            raise InputError(f"scan_width must lie in (0, 0.5), got {self.scan_width!r}")
        if self.controller not in ctl.CONTROLLERS:
            raise InputError(f"controller must be one of {', '.join(ctl.CONTROLLERS)}, got {self.controller!r}")
        if self.controller == "gs-operator" and self.settings.model is None:
            raise InputError("controller gs-operator needs settings.model (a checkpoint path, --model PATH)")
        if self.scan > MAX_SCAN:
            raise InputError(f"scan must be at most {MAX_SCAN} amplitudes (each is a simulation), got {self.scan!r}")
        for name in ("amp_min", "amp_max"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not MIN_AMPLITUDE <= v <= MAX_AMPLITUDE:
                raise InputError(f"{name} must be a number in [{MIN_AMPLITUDE:g}, {MAX_AMPLITUDE:g}] (Ω(u0) ∝ A² must "
                                 f"stay a normal double), got {v!r}")
        if not self.amp_min < self.amp_max:
            raise InputError(f"need amp_min < amp_max, got amp_min={self.amp_min!r}, amp_max={self.amp_max!r}")
        if isinstance(self.rtol, bool) or not isinstance(self.rtol, (int, float)) or not MIN_RTOL <= self.rtol < 1:
            raise InputError(f"rtol must lie in [{MIN_RTOL:g}, 1), got {self.rtol!r}")
        from ..simulate.run import DEFAULT_MAX_STEPS

        dt = self.settings.dt_effective()
        steps = self.criterion.horizon / dt
        if steps > DEFAULT_MAX_STEPS + 1:
            raise InputError(f"horizon T={self.criterion.horizon:g} at dt={dt:g} needs {steps:.4g} steps per run, "
                             f"above the simulator's cap of {DEFAULT_MAX_STEPS}")

    @property
    def key(self) -> str:
        """Identity of the point in the results file (every parameter, canonical JSON; a model
        enters by its network identity — weights and architecture — not by its path)."""
        d = asdict(self)
        if d["settings"].get("model_sha256"):
            d["settings"]["model"] = None
        if d["settings"].get("strict_range") is None:  # off: the key of every point made before it
            d["settings"].pop("strict_range", None)
        return json.dumps(d, sort_keys=True)


@dataclass(frozen=True)
class Evaluation:
    amplitude: float
    stable: bool
    omega_initial: float
    omega_final: float | None
    omega_max: float | None
    blew_up_at: float | None
    outcome: str | None = None  # simulate's outcome: converged | blew_up | settled_elsewhere | not_settled | left_range
    phase: str = "bisect"  # bisect | scan


@dataclass(frozen=True)
class Band:
    """Where stable and unstable amplitudes meet, from every evaluation of a point.

    ``first_failure`` = the smallest unstable amplitude tried, ``last_success`` = the largest
    stable one.  ``interleaved`` when first_failure < last_success: stability is not monotone
    there, and the boundary is the band [first_failure, last_success], not a number; else the
    boundary lies in [last_success, first_failure].  ``resolution`` = relative spacing of the
    scan (None without a scan), ``tolerance`` = the bisection's rtol.
    """

    first_failure: float | None
    last_success: float | None
    interleaved: bool
    resolution: float | None
    tolerance: float
    scan_lo: float | None = None
    scan_hi: float | None = None

    @property
    def lo(self) -> float | None:
        vals = [v for v in (self.first_failure, self.last_success) if v is not None]
        return min(vals) if vals else None

    @property
    def hi(self) -> float | None:
        vals = [v for v in (self.first_failure, self.last_success) if v is not None]
        return max(vals) if vals else None


@dataclass(frozen=True)
class PointResult:
    """Outcome of one bisection.  ``bracket``: ``bracketed`` | ``unstable_at_min`` | ``stable_at_max``.

    ``Omega0_boundary``: Ω(u₀) at ``boundary``, the empirical counterpart of the theorems' Ω₀.
    ``decay_t`` / ``decay_omega``: Ω(u(t)) of the run at ``boundary`` (sampled), for the
    decay check.  ``status`` is ``ok`` or ``failed`` (then ``error`` says why).
    """

    point: RoaPoint
    status: str
    error: str | None = None
    bracket: str | None = None
    boundary: float | None = None
    unstable_at: float | None = None
    Omega0_boundary: float | None = None
    evaluations: tuple[Evaluation, ...] = ()
    decay_t: tuple[float, ...] = ()
    decay_omega: tuple[float, ...] = ()
    elapsed_s: float = 0.0
    band: Band | None = None
    cpu_s: float = 0.0
    # gs-operator: max |ν| the network was scheduled at in the run at ``boundary``, and the B_ν that a
    # PASS certificate next to the network certifies for the point's plant (None: none, or no network)
    nu_max_visited: float | None = None
    certified_B_nu: float | None = None

    @property
    def left_certified_range(self) -> bool | None:
        """Whether the boundary run scheduled the network beyond its certified B_ν (None: unknown)."""
        if self.nu_max_visited is None or self.certified_B_nu is None:
            return None
        return self.nu_max_visited > self.certified_B_nu

    @property
    def omega0_boundary(self) -> float | None:
        """Deprecated alias of :attr:`Omega0_boundary` (the name before results version 3)."""
        import warnings

        warnings.warn("PointResult.omega0_boundary is deprecated: use Omega0_boundary", DeprecationWarning, stacklevel=2)
        return self.Omega0_boundary

    def to_json(self) -> dict:
        d = asdict(self)
        if d["point"]["settings"].get("strict_range") is None:
            d["point"]["settings"].pop("strict_range", None)
        d["left_certified_range"] = self.left_certified_range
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
            boundary=d.get("boundary"), unstable_at=d.get("unstable_at"), Omega0_boundary=d.get("Omega0_boundary"),
            evaluations=tuple(Evaluation(**e) for e in d.get("evaluations", ())),
            decay_t=tuple(d.get("decay_t", ())), decay_omega=tuple(d.get("decay_omega", ())),
            elapsed_s=float(d.get("elapsed_s", 0.0)),
            band=Band(**d["band"]) if d.get("band") else None, cpu_s=float(d.get("cpu_s", 0.0)),
            nu_max_visited=d.get("nu_max_visited"), certified_B_nu=d.get("certified_B_nu"),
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

    def __repr__(self) -> str:  # short: counts, not every point (issue 23)
        return (f"RoaResult(points={len(self.results)}, failed={len(self.failed)}, computed={self.computed}, "
                f"reused={self.reused}, results_path={self.results_path!r})")
