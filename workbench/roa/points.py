"""The data of an ROA sweep: criterion, simulation settings, points and results (frozen)."""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import pathlib
from dataclasses import asdict, dataclass, field

from ..errors import InputError
from ..simulate import controllers as ctl
from ..simulate import schemes


RESULT_VERSION = 2  # 2: ‖u‖_L2 blow-up criterion, outcomes, bands, model keyed by sha256
DECAY_SAMPLES = 200
WEIGHTS_FILE = "weights.safetensors"  # workbench.operator.io.WEIGHTS


@functools.lru_cache(maxsize=32)
def _sha256_cached(path: str, mtime_ns: int, size: int) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def weights_sha256(model: str) -> str:
    """sha256 of a checkpoint's weights (``MODEL/weights.safetensors``, or the file itself)."""
    p = pathlib.Path(model)
    f = p / WEIGHTS_FILE if p.is_dir() else p
    try:
        st = os.stat(f)
    except OSError as exc:
        raise InputError(f"model {model}: cannot read its weights ({exc.strerror}: {f})") from None
    return _sha256_cached(str(f), st.st_mtime_ns, st.st_size)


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
    model_sha256: str | None = None  # the weights' sha256 (filled in from ``model``): the point's identity

    def __post_init__(self):
        if self.model is not None and (not isinstance(self.model, str) or not self.model):
            raise InputError(f"model must be a checkpoint path (string), got {self.model!r}")
        if self.model is not None and self.model_sha256 is None:
            object.__setattr__(self, "model_sha256", weights_sha256(self.model))
        if self.scheme not in schemes.SCHEMES:
            raise InputError(f"scheme must be one of {', '.join(schemes.SCHEMES)}, got {self.scheme!r}")
        if self.scheme == "paper" and self.n not in (None, 99):
            raise InputError("n: the paper scheme has a fixed grid (n = 99); leave n unset")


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
        if not (0 < self.amp_min < self.amp_max and math.isfinite(self.amp_max)):
            raise InputError(f"need 0 < amp_min < amp_max < inf, got amp_min={self.amp_min!r}, amp_max={self.amp_max!r}")
        if not (0 < self.rtol < 1):
            raise InputError(f"rtol must lie in (0, 1), got {self.rtol!r}")

    @property
    def key(self) -> str:
        """Identity of the point in the results file (every parameter, canonical JSON; a model
        enters by the sha256 of its weights, not by its path)."""
        d = asdict(self)
        if d["settings"].get("model_sha256"):
            d["settings"]["model"] = None
        return json.dumps(d, sort_keys=True)


@dataclass(frozen=True)
class Evaluation:
    amplitude: float
    stable: bool
    omega_initial: float
    omega_final: float | None
    omega_max: float | None
    blew_up_at: float | None
    outcome: str | None = None  # simulate's outcome: converged | blew_up | settled_elsewhere | not_settled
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
    band: Band | None = None
    cpu_s: float = 0.0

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
            band=Band(**d["band"]) if d.get("band") else None, cpu_s=float(d.get("cpu_s", 0.0)),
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
