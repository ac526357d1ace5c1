"""Boundary controllers U(t) = ∫₀¹ k̂(1-y, u(0,t)) u(y,t) dy (eq. `U_def`), one interface.

A :class:`Controller` names the law; :func:`bind` ties it to a plant and a simulator grid
and returns a :class:`BoundController` whose ``kernel(nu, beta_rows)`` gives the gain
kernel rows k̂(x_i, ν_m) used by the scheme's boundary quadrature.

* ``open``        — U = 0.
* ``linear``      — k(·, 0) frozen: the paper's linearisation baseline (Fig. `gainScheduleLinear`).
* ``gs-exact``    — eq. `kernel` re-solved at every step at ν = u(0,t) (exact gain scheduling).
* ``gs-table``    — k tabulated once on a uniform ν-grid [ν_min, ν_max] and interpolated
                    linearly in ν; outside the table the end row is held (classic GS).
* ``gs-operator`` — any callable ``predict(beta_samples (m, p), nu (m,)) -> (m, p)`` on
                    its own grid ``grid_x`` (p increasing points in [0, 1]); its output is
                    interpolated linearly onto the simulator grid (extended linearly past
                    the grid's end points).  The trained DeepONet
                    (``workbench.operator.io.load_model(path)``: ``model.grid``,
                    ``model.predict``) plugs in here.

``kernel`` chooses how k is computed on the simulator grid for linear / gs-exact /
gs-table: ``"notebook"`` = the notebook's first-order recursion (paper scheme only; its
default there), ``"trapezoid"`` = the project's second-order solver (``workbench.kernels``;
the accurate scheme's default).  The older names ``"paper"`` / ``"accurate"`` are accepted
as aliases.  Results report the kernel actually used (``SimResult.kernel_method`` and
``controller["kernel"]``), never None for a controller that has one.
"""

from __future__ import annotations

import enum
import functools
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import InputError
from ..plants import Plant
from . import schemes

CONTROLLERS = ("open", "linear", "gs-exact", "gs-table", "gs-operator")
KERNELS = ("notebook", "trapezoid")
KERNEL_ALIASES = {"paper": "notebook", "accurate": "trapezoid"}


@dataclass(frozen=True)
class Controller:
    """A boundary feedback law (see the module docstring for the kinds)."""

    kind: str
    kernel: str | None = None  # "notebook" | "trapezoid" | None = the scheme's default
    table_range: tuple[float, float] = (-1.0, 1.0)
    table_points: int = 201
    predict: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = field(default=None, repr=False, compare=False)
    grid_x: np.ndarray | None = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        if self.kind not in CONTROLLERS:
            raise InputError(f"controller must be one of {', '.join(CONTROLLERS)}, got {self.kind!r}")
        if self.kernel in KERNEL_ALIASES:
            object.__setattr__(self, "kernel", KERNEL_ALIASES[self.kernel])
        if self.kernel is not None and self.kernel not in KERNELS:
            raise InputError(f"kernel must be one of {', '.join(KERNELS)}, got {self.kernel!r}")
        if self.kind == "gs-table":
            lo, hi = (float(v) for v in self.table_range)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise InputError(f"table_range must be finite (nu_min, nu_max) with nu_min < nu_max, got {self.table_range!r}")
            if isinstance(self.table_points, bool) or not isinstance(self.table_points, (int, np.integer)) or self.table_points < 2:
                raise InputError(f"table_points must be an integer >= 2, got {self.table_points!r}")
        if self.kind == "gs-operator":
            if self.predict is None or not callable(self.predict):
                raise InputError("gs-operator needs predict: a callable (beta_samples (m, p), nu (m,)) -> (m, p)")
            g = np.asarray(self.grid_x, dtype=float) if self.grid_x is not None else None
            if g is None or g.ndim != 1 or g.size < 2 or not np.all(np.isfinite(g)) or np.any(np.diff(g) <= 0):
                raise InputError("gs-operator needs grid_x: a strictly increasing 1-D array of points in [0, 1]")
            if g[0] < 0.0 or g[-1] > 1.0:
                raise InputError(f"grid_x must lie in [0, 1]; got [{g[0]}, {g[-1]}]")

    def describe(self) -> dict:
        d = {"kind": self.kind, "kernel": self.kernel}
        if self.kind == "gs-table":
            d.update(table_range=list(self.table_range), table_points=int(self.table_points))
        if self.kind == "gs-operator":
            d.update(grid_points=int(len(self.grid_x)))
        return d


class Mode(enum.IntEnum):
    """How a bound controller gets its kernel rows; the compiled loop (``_compiled.py``) uses
    the same integers for the modes it runs (all but OPERATOR)."""

    OPEN = 0  # U = 0
    FIXED = 1  # one kernel row for every step (linear)
    SOLVED = 2  # eq. `kernel` re-solved every step at ν = u(0,t) (gs-exact)
    TABLE = 3  # rows tabulated in ν, interpolated linearly (gs-table)
    OPERATOR = 4  # a predict(β samples, ν) callable, e.g. a DeepONet (gs-operator; numpy loop)


def load_operator(path: str, identity: str | None = None):
    """The checkpoint at ``path`` (``workbench.operator.io.load_model``), loaded once per process
    and network identity (a checkpoint changed in place is loaded again, not served stale).

    ``identity``: the network identity (``workbench.operator.io.network_identity``) the caller
    expects; a checkpoint at ``path`` that is another network now is an InputError.  torch is
    imported only here; one thread, since each time step makes one small forward call and a
    multi-thread pool costs more than it saves.
    """
    from ..operator.io import network_identity

    now = network_identity(path)
    if identity is not None and now != identity:
        raise InputError(f"model {path}: the checkpoint is another network now (identity {now[:12]}…, expected "
                         f"{identity[:12]}…): it changed since the run was set up")
    return _load_operator(str(path), now)


@functools.lru_cache(maxsize=4)
def _load_operator(path: str, identity: str):
    import torch

    from ..operator.io import load_model

    torch.set_num_threads(1)
    return load_model(path)


def make(name: str, *, kernel: str | None = None, table_range=(-1.0, 1.0), table_points: int = 201,
         model: str | None = None, predict=None, grid_x=None, model_identity: str | None = None) -> Controller:
    """The one controller factory: a :class:`Controller` from its name and options.

    ``model`` (a checkpoint path) is the gs-operator's network, loaded once per process by
    :func:`load_operator` (``model_identity``: the network identity it must have); ``predict``/``grid_x`` pass any other operator instead.  Options
    that the named controller does not use are refused, so nothing is silently ignored.
    """
    if name not in CONTROLLERS:
        raise InputError(f"controller must be one of {', '.join(CONTROLLERS)}, got {name!r}")
    if name == "gs-operator":
        if model is None and predict is None:
            raise InputError("controller gs-operator needs a model (a checkpoint path, --model PATH)")
        if model is not None:
            net = load_operator(str(model), model_identity)
            predict, grid_x = net.predict, net.grid
        return Controller("gs-operator", predict=predict, grid_x=grid_x)
    if model is not None or predict is not None:
        raise InputError(f"a model is only used by controller gs-operator, not {name!r}")
    if name == "gs-table":
        return Controller("gs-table", kernel=kernel, table_range=tuple(table_range), table_points=table_points)
    return Controller(name, kernel=kernel)


def from_name(name: str, **kw) -> Controller:
    """Controller from its CLI name (see :func:`make`)."""
    return make(name, **kw)


@dataclass(frozen=True)
class BoundController:
    """A controller tied to a plant and a grid.

    ``mode`` (:class:`Mode`): OPEN, FIXED (``fixed`` row), SOLVED per step, TABLE (``table``
    rows at ``table_nu``), OPERATOR (``kernel`` calls ``predict`` once for the batch and
    interpolates every row onto ``x`` with the precomputed ``weights``).
    """

    controller: Controller
    kernel_method: str
    mode: Mode
    x: np.ndarray
    fixed: np.ndarray | None = None
    table_nu: np.ndarray | None = None
    table: np.ndarray | None = None
    weights: InterpolationWeights | None = None  # OPERATOR: its grid onto x

    def kernel(self, nu: np.ndarray, beta_rows: np.ndarray, plant: Plant) -> np.ndarray | None:
        """k̂(x_i, ν_m) rows (m, N) for the batch; ``beta_rows`` = β(x_i, ν_m). None for open loop."""
        m = len(nu)
        if self.mode is Mode.OPEN:
            return None
        if self.mode is Mode.FIXED:
            return np.broadcast_to(self.fixed, (m, len(self.x)))
        if self.mode is Mode.SOLVED:
            return solve_rows(beta_rows, self.kernel_method, self.x[1] - self.x[0])
        if self.mode is Mode.TABLE:
            return table_lookup(self.table_nu, self.table, nu)
        return operator_rows(self.controller, plant, self.x, nu, self.weights)


def default_kernel(scheme: str) -> str:
    """The kernel a controller uses on ``scheme`` unless told otherwise."""
    return "notebook" if scheme == "paper" else "trapezoid"


def solve_rows(beta_rows: np.ndarray, method: str, h: float) -> np.ndarray:
    method = KERNEL_ALIASES.get(method, method)
    if method == "notebook":
        return schemes.paper_kernel(beta_rows)
    return schemes.accurate_kernel(beta_rows, h)


def table_lookup(table_nu: np.ndarray, table: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Linear interpolation of the table rows in ν, end rows held outside [ν_0, ν_last]."""
    d = table_nu[1] - table_nu[0]
    s = np.clip((nu - table_nu[0]) / d, 0.0, len(table_nu) - 1.0)
    j = np.minimum(np.floor(s).astype(int), len(table_nu) - 2)
    w = (s - j)[:, None]
    return (1.0 - w) * table[j] + w * table[j + 1]


def operator_rows(ctrl: Controller, plant: Plant, x: np.ndarray, nu: np.ndarray,
                  weights: "InterpolationWeights | None" = None) -> np.ndarray:
    """k̂ rows on ``x`` for the batch ``nu``: β sampled on the operator's grid for every row, one
    ``predict`` call for the whole batch, then one interpolation onto ``x`` for all rows."""
    g = np.asarray(ctrl.grid_x, dtype=float)
    beta = plant.beta(g[None, :], nu[:, None])
    khat = np.asarray(ctrl.predict(beta, np.asarray(nu, dtype=float)), dtype=float)
    if khat.shape != beta.shape:
        raise InputError(f"gs-operator predict returned shape {khat.shape}, expected {beta.shape}")
    if not np.all(np.isfinite(khat)):
        raise InputError("gs-operator predict returned NaN or inf")
    return (weights or interpolation_weights(x, g)).apply(khat)


@dataclass(frozen=True)
class InterpolationWeights:
    """Piecewise-linear interpolation from a grid g onto points x, as index and weight arrays:
    v(x_i) = (1 - w_i) v[j_i - 1] + w_i v[j_i], w_i = (x_i - g[j_i-1]) / (g[j_i] - g[j_i-1]), with
    1 ≤ j_i ≤ len(g) - 1, so points beyond g's ends use the end interval (linear extension)."""

    index: np.ndarray
    weight: np.ndarray

    def apply(self, values: np.ndarray) -> np.ndarray:
        """Rows of ``values`` (m, len(g)) at the points: (m, len(x)), all rows at once."""
        return (1.0 - self.weight) * values[:, self.index - 1] + self.weight * values[:, self.index]


def interpolation_weights(x: np.ndarray, g: np.ndarray) -> InterpolationWeights:
    """The weights of :class:`InterpolationWeights` from ``g`` (increasing, ≥ 2 points) onto ``x``
    (the paper's DeepONet grid, linspace(0.01, 1, 100), omits x = 0: linear extension there)."""
    x = np.asarray(x, dtype=float)
    g = np.asarray(g, dtype=float)
    j = np.clip(np.searchsorted(g, x, side="right"), 1, len(g) - 1)
    w = (x - g[j - 1]) / (g[j] - g[j - 1])
    return InterpolationWeights(j, w)


def interpolate(x: np.ndarray, g: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Piecewise-linear interpolation of ``values`` (one row) on ``g`` at ``x``, extended
    linearly beyond the end points (:class:`InterpolationWeights`)."""
    return interpolation_weights(x, g).apply(np.asarray(values, dtype=float)[None, :])[0]


def bind(ctrl: Controller, plant: Plant, scheme: str, x: np.ndarray) -> BoundController:
    """Precompute what the controller needs on the grid ``x`` of ``scheme``."""
    method = ctrl.kernel or default_kernel(scheme)
    if method == "notebook" and scheme != "paper":
        raise InputError("kernel='notebook' (the notebook's recursion) exists only on the paper scheme's grid")
    h = x[1] - x[0]
    if ctrl.kind == "open":
        return BoundController(ctrl, method, Mode.OPEN, x)
    if ctrl.kind == "linear":
        k0 = solve_rows(plant.beta(x[None, :], np.zeros((1, 1))), method, h)[0]
        return BoundController(ctrl, method, Mode.FIXED, x, fixed=k0)
    if ctrl.kind == "gs-exact":
        return BoundController(ctrl, method, Mode.SOLVED, x)
    if ctrl.kind == "gs-table":
        nus = np.linspace(ctrl.table_range[0], ctrl.table_range[1], int(ctrl.table_points))
        table = solve_rows(plant.beta(x[None, :], nus[:, None]), method, h)
        return BoundController(ctrl, method, Mode.TABLE, x, table_nu=nus, table=np.ascontiguousarray(table))
    return BoundController(ctrl, method, Mode.OPERATOR, x, weights=interpolation_weights(x, ctrl.grid_x))
