"""``simulate(plant, controller, u0, *, scheme, dt, T, ...) -> SimResult``.

Closed loop of u_t = u_x + β(x, u(0,t)) u(0,t), u(1,t) = U(t) (eqs. `ut_def`, `u1_def`)
with a boundary feedback of ``controllers.py``, batched over initial conditions (rows of
``u0``).  Schemes and diagnostics are described in ``schemes.py``.

Two engines compute the same discrete scheme:

* ``numpy``  — a Python loop over time steps, vectorised over the batch (the reference;
               any plant, every controller, including ``gs-operator``);
* ``numba``  — the compiled loops of ``_compiled.py`` (every plant with a sympy form: the
               chebyshev and exponential families by their own code, formula and polynomial
               plants as a lowered program, ``_program.py``; controllers open, linear,
               gs-exact, gs-table).
* ``auto``   — numba when it applies, numpy otherwise; ``SimResult.engine_note`` says why
               numpy ran (the gs-operator network, a plant with no sympy form, a sympy
               function the interpreter lacks).

Both evaluate each β(·, ν) once per step and ν (the numpy loop caches the last rows by ν,
and the accurate scheme's fixed point asks for β(0, ν) alone); a β that does not read ν is
evaluated once per run.  The gs-operator network is called once per kernel evaluation for
the whole batch, and its output interpolated onto the grid for all rows at once.

Blow-up is a result, not an exception.  The criterion is grid-independent: a trajectory
is stopped as blown up when ‖u‖_L2 (trapezoid rule; it converges with the grid, jumps
included) exceeds ``blowup_l2`` (default 100, 30× the norm of the second equilibrium
‖u‖ ≈ 3.08 of γ = 3) or any number becomes non-finite; ``blowup_omega`` (an Ω threshold,
off by default) can be added, but Ω sees jumps through ‖u_x‖² and is grid-dependent on the
paper scheme.  The time is recorded in ``blew_up_at`` (NaN = no blow-up).
``converged`` = no blow-up and Ω(u(T)) ≤ ``converge_fraction`` · Ω(u₀).  ``outcome`` names
one of ``converged``, ``blew_up``, ``settled_elsewhere`` and ``not_settled``; settled
elsewhere = neither converged nor blown up, u(0, t) and ‖u(t)‖ within 10 % of their level
over the last 2 time units, and ‖u(T)‖ ≥ ‖u₀‖ (another equilibrium: above the linear
controller's γ = 3 boundary most runs end at u(0) ≈ -3.985, ‖u‖ ≈ 3.02).

Long runs: the compiled loop runs in chunks of a fraction of a second, with a progress
bar on stderr for runs of more than a few seconds; with ``interruptible=True`` a Ctrl-C
stops between chunks and the result so far comes back with ``interrupted = True`` (the
CLI exits 130).  More than ``max_steps`` steps (default 10⁷) are refused up front.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, InputTypeError
from ..plants import NU, Plant
from . import controllers as ctl
from . import schemes

ENGINES = ("auto", "numba", "numpy")
DEFAULT_DT = {"paper": 1e-4}
MAX_RECORDS = 2000
DEFAULT_MAX_STEPS = 10_000_000
DEFAULT_BLOWUP_L2 = 100.0
OUTCOMES = ("converged", "blew_up", "settled_elsewhere", "not_settled")
STATIONARY_TOL = 0.1  # "settled elsewhere": relative spread of u(0,t) and ‖u‖ over the last window
STATIONARY_WINDOW = 2.0
_CHUNK_SECONDS = 0.25


@dataclass(frozen=True)
class SimResult:
    """Trajectories of a batch of initial conditions (row r of every (m, ...) array).

    ``t`` are the recorded times (every ``record_every`` steps, t[0] = 0); ``omega`` is
    Ω(u(t)) (eq. `u_norm_def`), ``l2`` is ‖u(t)‖, ``u_boundary`` is u(0,t), ``control``
    is the boundary value U(t) = u(1,t); ``states`` (only with ``record_state``) is
    u(x_i, t_j).  Entries after a blow-up are NaN.  ``omega_max`` is the max over every
    step (not only recorded ones); ``effort`` is ∫₀ᵀ U(t)² dt (rectangle rule).
    ``jump_final`` is the jump carried by the accurate scheme at T (node ``jump_node``).
    """

    x: np.ndarray
    t: np.ndarray
    dt: float
    T: float
    steps: int
    record_every: int
    scheme: str
    engine: str
    kernel_method: str
    controller: dict
    plant: dict
    u_initial: np.ndarray
    u_final: np.ndarray
    omega: np.ndarray
    l2: np.ndarray
    u_boundary: np.ndarray
    control: np.ndarray
    states: np.ndarray | None
    omega_initial: np.ndarray
    omega_max: np.ndarray
    omega_final: np.ndarray
    l2_final: np.ndarray
    effort: np.ndarray
    blew_up_at: np.ndarray
    steps_done: np.ndarray
    converge_fraction: float
    blowup_omega: float
    blowup_l2: float = DEFAULT_BLOWUP_L2
    jump_final: np.ndarray | None = None
    jump_node: int | None = None
    interrupted: bool = False
    wall_s: float = 0.0
    engine_note: str = ""  # why the numpy loop ran ("" when the compiled one did)
    # gs-operator: max |ν| over every ν the network was scheduled at (u(0, t), t ≤ T), per row, and the
    # time a row was stopped on leaving |ν| ≤ nu_limit (``strict_range``; NaN: not stopped)
    nu_max_visited: np.ndarray | None = None
    left_range_at: np.ndarray | None = None
    nu_limit: float | None = None

    @property
    def converged(self) -> np.ndarray:
        ok = np.isnan(self.blew_up_at) & np.isfinite(self.omega_final)
        if self.left_range_at is not None:
            ok &= np.isnan(self.left_range_at)
        return ok & (self.omega_final <= self.converge_fraction * self.omega_initial)

    @property
    def batch(self) -> int:
        return self.u_initial.shape[0]

    def __repr__(self) -> str:  # short: no arrays (issue 23)
        blew = int(np.count_nonzero(~np.isnan(self.blew_up_at)))
        return (f"SimResult(batch={self.batch}, scheme={self.scheme!r}, engine={self.engine!r}, "
                f"controller={self.controller.get('kind', '?')!r}, T={self.T:g}, "
                f"dt={self.dt:.3g}, steps={self.steps}, nx={len(self.x)}, "
                f"converged={int(np.count_nonzero(self.converged))}/{self.batch}, blew_up={blew}, "
                f"omega_max={float(np.nanmax(self.omega_max)) if self.batch else float('nan'):.4g}, "
                f"wall_s={self.wall_s:.2f}{', interrupted' if self.interrupted else ''})")

    @property
    def l2_initial(self) -> np.ndarray:
        h = float(self.x[1] - self.x[0])
        return np.sqrt(np.maximum(schemes.l2_squared(self.u_initial, h), 0.0))

    @property
    def settle_time(self) -> np.ndarray:
        """Per row: the last recorded time with Ω > fraction·Ω(u₀) (0 if never), i.e. the run
        is below the threshold for good after it; NaN if it blew up or is above at T."""
        out = np.full(self.batch, np.nan)
        for r in range(self.batch):
            if not self.converged[r]:
                continue
            om = self.omega[r]
            above = np.nonzero(~(om <= self.converge_fraction * self.omega_initial[r]))[0]
            out[r] = float(self.t[above[-1]]) if above.size else 0.0
        return out

    def stationary(self, r: int) -> bool:
        """u(0, t) and ‖u(t)‖ stay within STATIONARY_TOL of their level (relative to it) over the
        last STATIONARY_WINDOW time units (a quarter of the run if shorter)."""
        T_end = float(self.t[-1])
        sel = self.t >= T_end - min(STATIONARY_WINDOW, 0.25 * T_end)
        if np.sum(sel) < 3:
            return False
        for arr in (self.u_boundary[r, sel], self.l2[r, sel]):
            if not np.all(np.isfinite(arr)):
                return False
            level = abs(float(np.mean(arr)))
            if not float(np.max(arr) - np.min(arr)) <= STATIONARY_TOL * level:
                return False
        return True

    def outcome(self, r: int = 0) -> str:
        """``converged`` | ``blew_up`` | ``settled_elsewhere`` | ``not_settled`` (module docstring), or
        ``left_range`` (stopped by ``strict_range`` when ν left |ν| ≤ ``nu_limit``)."""
        if self.left_range_at is not None and not np.isnan(self.left_range_at[r]):
            return "left_range"
        if not np.isnan(self.blew_up_at[r]) or not np.isfinite(self.omega_final[r]):
            return "blew_up"
        if self.converged[r]:
            return "converged"
        if self.stationary(r) and self.l2_final[r] >= self.l2_initial[r]:
            return "settled_elsewhere"
        return "not_settled"

    def summary(self, r: int = 0) -> dict:
        """JSON-ready verdict of trajectory ``r`` (non-finite numbers become None)."""

        def num(v):
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "converged": bool(self.converged[r]),
            "outcome": self.outcome(r),
            "settle_time": num(self.settle_time[r]),
            "Omega_initial": num(self.omega_initial[r]),
            "Omega_final": num(self.omega_final[r]),
            "Omega_max": num(self.omega_max[r]),
            "L2_final": num(self.l2_final[r]),
            "u0_final": num(self.u_final[r, 0]),
            "effort": num(self.effort[r]),
            "blew_up_at": num(self.blew_up_at[r]) if not np.isnan(self.blew_up_at[r]) else None,
            "T": self.T,
            "dt": self.dt,
            "steps": self.steps,
            "steps_done": int(self.steps_done[r]),
            "interrupted": bool(self.interrupted),
            "wall_s": float(self.wall_s),
            "scheme": self.scheme,
            "engine": self.engine,
            "kernel": None if self.kernel_method == "none" else self.kernel_method,  # = controller["kernel"]
            "controller": self.controller,
            "plant": self.plant,
            "converge_fraction": self.converge_fraction,
            "blowup_l2": self.blowup_l2,
            "blowup_omega": num(self.blowup_omega),
        } | ({} if self.nu_max_visited is None else {
            "nu_max_visited": num(self.nu_max_visited[r]), "nu_limit": self.nu_limit,
            "left_range_at": None if np.isnan(self.left_range_at[r]) else num(self.left_range_at[r])})

    def save(self, path, r: int = 0, states_every: int | None = None) -> None:
        """Write row ``r`` to ``path`` (.npz): t, u0 = u(0,t), U, L2, Omega, x, and with
        ``states_every`` the state u(x, t) every that many records (decimated); plus a JSON
        summary under ``summary``.  ``numpy.load(path)`` reads it back (no pickle)."""
        import json

        arrays = {"t": self.t, "u0": self.u_boundary[r], "U": self.control[r], "L2": self.l2[r],
                  "Omega": self.omega[r], "x": self.x, "u_initial": self.u_initial[r], "u_final": self.u_final[r]}
        if states_every is not None:
            if self.states is None:
                raise InputError("saving u needs a run with record_state=True")
            arrays["u"] = self.states[r, ::states_every]
            arrays["t_u"] = self.t[::states_every]
        arrays["summary"] = np.array(json.dumps(self.summary(r), default=str))
        from ..atomic_write import write_with

        write_with(path, lambda fh: np.savez(fh, **arrays), "--save")


# ---------------------------------------------------------------------------
# Argument checks
# ---------------------------------------------------------------------------


def _positive(name: str, v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a positive number, got {v!r}") from None
    if not (math.isfinite(f) and f > 0):
        raise InputError(f"{name} must be a positive finite number, got {v!r}")
    return f


def _check_dt(scheme: str, dt, h: float) -> float:
    if scheme == "paper":
        dt = _positive("dt", DEFAULT_DT["paper"] if dt is None else dt)
        if dt / h > 1.0 + 1e-12:
            raise InputError(f"dt={dt}: CFL = dt/h = {dt / h:.4g} exceeds the paper scheme's limit 1 (h = 1/99)")
        return dt
    if dt is None:
        return h
    dt = _positive("dt", dt)
    if dt > h * (1 + 1e-9):
        raise InputError(f"dt={dt}: CFL = dt/h = {dt / h:.4g} exceeds the accurate scheme's limit 1 (h = {h:.6g})")
    if abs(dt - h) > 1e-9 * h:
        raise InputError(f"dt={dt}: the accurate scheme transports along characteristics at CFL = 1 exactly; "
                         f"dt must equal h = 1/n = {h:.6g} (choose n instead)")
    return h


def _check_u0(u0, n_nodes: int) -> np.ndarray:
    try:
        u = np.array(u0, dtype=float)
    except (TypeError, ValueError):
        raise InputError("u0 must be a real array of shape (N,) or (m, N)") from None
    if u.ndim == 1:
        u = u[None, :]
    if u.ndim != 2 or u.shape[1] != n_nodes or u.shape[0] == 0:
        raise InputError(f"u0 must have shape ({n_nodes},) or (m, {n_nodes}) on the scheme's grid; got {np.shape(u0)}")
    if not np.all(np.isfinite(u)):
        raise InputError("u0 contains NaN or inf")
    return np.ascontiguousarray(u)


@dataclass(frozen=True)
class CompiledBeta:
    """How the compiled loop evaluates β: a family's own ``code`` and parameter vector
    (chebyshev, exponential), or ``BETA_PROGRAM`` and the lowered ``program`` of its sympy form."""

    code: int
    params: np.ndarray
    program: object | None = None  # _program.BetaProgram


def compiled_beta(plant: Plant) -> tuple[CompiledBeta | None, str]:
    """(how the compiled loop evaluates the plant's β, "") or (None, why it cannot)."""
    from ..plants import FAMILIES
    from . import _compiled as cc
    from ._program import Unsupported, lower

    fam = FAMILIES.get(plant.name)
    if fam is not None and fam.compiled_code is not None:
        return CompiledBeta(fam.compiled_code, np.asarray(fam.compiled_params(plant), dtype=float)), ""
    if plant.sympy_beta is None:
        return None, f"plant {plant.name!r} has no sympy form of beta to compile"
    try:
        program = lower(plant.sympy_beta)
    except Unsupported as exc:
        return None, f"plant {plant.name!r}: {exc}"
    return CompiledBeta(cc.BETA_PROGRAM, np.zeros(1), program), ""


def step_count(T: float, dt: float) -> int:
    return max(1, int(math.ceil(T / dt - 1e-9)))


# ---------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------


def _checked(plant, controller, u0, scheme, dt, T, n, engine, record_every, blowup_omega, blowup_l2,
             converge_fraction, max_steps):
    """:func:`simulate`'s arguments, checked: (the controller, the grid x and its step h, dt, T,
    the blow-up thresholds, the convergence fraction, the initial conditions as rows, the step
    count, the record stride)."""
    if not isinstance(plant, Plant):
        raise InputTypeError(f"plant must be a workbench.plants.Plant, got {type(plant).__name__}")
    if isinstance(controller, str):
        controller = ctl.from_name(controller)
    if not isinstance(controller, ctl.Controller):
        raise InputError(f"controller must be a Controller or one of {', '.join(ctl.CONTROLLERS)}, got {controller!r}")
    if engine not in ENGINES:
        raise InputError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    x = schemes.grid(scheme, n)
    h = float(x[1] - x[0])
    dt = _check_dt(scheme, dt, h)
    T = _positive("T", T)
    blowup_l2 = _positive("blowup_l2", blowup_l2)
    blowup_omega = math.inf if blowup_omega is None else _positive("blowup_omega", blowup_omega)
    converge_fraction = _positive("converge_fraction", converge_fraction)
    if not converge_fraction < 1.0:
        raise InputError(f"converge_fraction must lie in (0, 1), got {converge_fraction!r}")
    if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
        raise InputError(f"max_steps must be a positive integer, got {max_steps!r}")
    u = _check_u0(u0, len(x))
    if T / dt > max_steps + 1:
        raise InputError(f"T={T:g} at dt={dt:g} needs {T / dt:.4g} steps, above the cap max_steps = {max_steps} "
                         f"(--max-steps raises it)")
    nsteps = step_count(T, dt)
    if record_every is None:
        record_every = max(1, int(math.ceil(nsteps / MAX_RECORDS)))
    if isinstance(record_every, bool) or not isinstance(record_every, (int, np.integer)) or record_every < 1:
        raise InputError(f"record_every must be a positive integer, got {record_every!r}")
    return controller, x, h, dt, T, blowup_l2, blowup_omega, converge_fraction, u, nsteps, record_every


def _buffers(u, n_rec: int, record_state: bool, nx: int) -> dict:
    """The run's records (NaN until written) and per-row results, for m = len(u) rows."""
    m = u.shape[0]
    return {
        "rec_omega": np.full((m, n_rec), np.nan),
        "rec_l2": np.full((m, n_rec), np.nan),
        "rec_u0": np.full((m, n_rec), np.nan),
        "rec_U": np.full((m, n_rec), np.nan),
        "rec_state": np.full((m, n_rec if record_state else 0, nx), np.nan),
        "blew": np.full(m, np.nan),
        "omega_max": np.zeros(m),
        "effort": np.zeros(m),
        "u_final": u.copy(),
        "steps_done": np.zeros(m, dtype=np.int64),
        "jump": np.zeros(m),
    }


def _final_norms(out: dict, scheme: str, done: int, nx: int, h: float):
    """(Ω(u(T)) per row, ‖u(T)‖ per row, the jump node J and jumps of the accurate scheme); a row
    that blew up at step k carries the jump of step k, so its Ω is recomputed with its own node."""
    J = schemes.jump_node(done, nx - 1) if scheme == "accurate" else None
    Dj = out["jump"] if scheme == "accurate" else None
    omega_final = schemes.omega(out["u_final"], h, J, Dj)
    if scheme == "accurate":
        for r in np.nonzero(out["steps_done"] != done)[0]:
            Jr = schemes.jump_node(int(out["steps_done"][r]), nx - 1)
            omega_final[r] = schemes.omega(out["u_final"][r:r + 1], h, Jr, out["jump"][r:r + 1])[0]
    l2_final = np.sqrt(np.maximum(schemes.l2_squared(out["u_final"], h, J, Dj), 0.0))
    with np.errstate(invalid="ignore"):
        l2_final = np.where(np.isfinite(omega_final), l2_final, np.nan)
    return omega_final, l2_final, J


def _record_start(out: dict, u, scheme: str, h: float, beta_at, kernel_at):
    """Step 0: the record of u₀ and, on the accurate scheme, the jump the feedback puts at
    x = 1 (u(1⁻, 0) = u₀(1)); returns Ω(u₀) per row."""
    m = u.shape[0]
    if scheme == "accurate":
        k = kernel_at(u[:, 0], beta_at(u[:, 0]))
        U0 = np.zeros(m) if k is None else schemes.trapezoid_boundary(k, u, h, end=u[:, -1])  # u(1⁻, 0) = u₀(1)
        out["jump"][:] = schemes.initial_jump(u, U0)
    else:
        U0 = u[:, -1]
    om0 = schemes.omega(u, h)
    _record_numpy(out, np.arange(m), 0, u, U0, h, None, None)
    out["omega_max"][:] = om0
    return om0


def _keep_records(out: dict, n_keep: int, record_state: bool) -> int:
    """An interrupted run's records cut to the ``n_keep`` written; returns n_keep."""
    for key in ("rec_omega", "rec_l2", "rec_u0", "rec_U"):
        out[key] = out[key][:, :n_keep]
    out["rec_state"] = out["rec_state"][:, :n_keep] if record_state else out["rec_state"]
    return n_keep


def simulate(
    plant: Plant,
    controller: ctl.Controller | str,
    u0,
    *,
    scheme: str = "paper",
    dt: float | None = None,
    T: float = 10.0,
    n: int | None = None,
    engine: str = "auto",
    record_every: int | None = None,
    record_state: bool = False,
    blowup_omega: float | None = None,
    blowup_l2: float = DEFAULT_BLOWUP_L2,
    converge_fraction: float = 1e-2,
    progress: bool = False,
    max_steps: int = DEFAULT_MAX_STEPS,
    interruptible: bool = False,
    strict_range: float | None = None,
) -> SimResult:
    """Simulate the closed loop from the rows of ``u0`` (values on ``schemes.grid(scheme, n)``).

    ``dt`` defaults to 1e-4 for ``paper`` and must equal h = 1/n for ``accurate`` (CFL = 1;
    ``n`` defaults to 100).  Runs ceil(T/dt) steps (at most ``max_steps``); the final time
    is ``result.T``.  Blow-up: ‖u‖ > ``blowup_l2`` (or Ω > ``blowup_omega`` when given).

    Parameters
    ----------
    plant : Plant
    controller : Controller or str
        ``"open"``, ``"linear"``, ``"gs-exact"``, ... (``workbench.simulate.controllers``), or a
        built controller (a network's ``gs-operator``, a ``gs-table``).
    u0 : array_like, shape (m, n+1) or (n+1,)
        The initial conditions, one per row (``workbench.simulate.initial`` builds them).
    scheme : {"paper", "accurate"}, optional
    dt, T : float, optional
        Time step and horizon (default T = 10).
    n : int, optional
        Grid points (default: the scheme's).
    engine : str, optional
        ``"auto"`` (compiled when available), ``"numpy"`` or ``"numba"``.
    record_every : int, optional
        Record every this many steps (default: about 1000 records).
    record_state : bool, optional
        Also record u(x, t) (``result.states``; needed by ``plot_trajectory``).
    blowup_omega, blowup_l2 : float, optional
        The blow-up thresholds.
    converge_fraction : float, optional
        Converged: Ω(u(T)) ≤ this × Ω(u₀) (default 0.01).
    progress : bool, optional
        A tqdm bar on stderr.
    max_steps : int, optional
        Refuse runs longer than this.
    interruptible : bool, optional
        Ctrl-C returns the partial run (``result.interrupted``) instead of raising.
    strict_range : float, optional
        gs-operator only: stop a row at the first step whose scheduling value ν = u(0, t) leaves
        |ν| ≤ ``strict_range`` (its outcome ``left_range``, not converged) — the network's
        certified B_ν, so a sweep asks where the *certified* loop holds.  Every gs-operator run
        records ``nu_max_visited`` (max |ν| the network was evaluated at) either way.

    Returns
    -------
    SimResult

    Raises
    ------
    InputError
        On a bad argument (scheme, dt, sizes, an initial condition of the wrong shape).
    """
    wall0 = time.perf_counter()
    controller, x, h, dt, T, blowup_l2, blowup_omega, converge_fraction, u, nsteps, record_every = _checked(
        plant, controller, u0, scheme, dt, T, n, engine, record_every, blowup_omega, blowup_l2, converge_fraction,
        max_steps)
    bound = ctl.bind(controller, plant, scheme, x)

    if bound.mode is ctl.Mode.OPERATOR:
        compiled, why = None, "the gs-operator controller's network runs in torch, outside the compiled loop"
    else:
        compiled, why = compiled_beta(plant)
    if engine == "numba" and compiled is None:
        raise InputError(f"engine='numba' cannot run this case: {why}; use engine='numpy' or 'auto'")
    use_numba = engine != "numpy" and compiled is not None
    engine_note = "" if use_numba else (why or "engine='numpy' was asked for")

    n_rec = nsteps // record_every + 1
    out = _buffers(u, n_rec, record_state, len(x))
    beta_at = _BetaRows(plant, x)
    operator = bound.mode is ctl.Mode.OPERATOR
    if strict_range is not None:
        if not operator:
            raise InputError("strict_range applies to the gs-operator controller (a network's certified B_ν)")
        strict_range = _positive("strict_range", strict_range)
    track = _NuTrack(u.shape[0]) if operator else None

    def kernel_at(nu, b):
        if track is not None:
            track.see(nu)
        return bound.kernel(nu, b, plant)

    om0 = _record_start(out, u, scheme, h, beta_at, kernel_at)
    args = dict(scheme=scheme, x=x, h=h, dt=dt, nsteps=nsteps, stride=record_every, blowup_l2=blowup_l2,
                blowup_omega=blowup_omega, progress=progress)
    interrupted = False
    try:
        if use_numba:
            _run_numba(u, bound, compiled, out, plant.name, **args)
        else:
            _run_numpy(bound, out, beta_at, kernel_at, track=track, nu_limit=strict_range, **args)
    except KeyboardInterrupt:
        if not interruptible:
            raise
        interrupted = True
    done = int(np.max(out["steps_done"])) if interrupted else nsteps
    if interrupted:
        n_rec = _keep_records(out, done // record_every + 1, record_state)

    omega_final, l2_final, J = _final_norms(out, scheme, done, len(x), h)
    method = (bound.kernel_method if bound.mode in (ctl.Mode.FIXED, ctl.Mode.SOLVED, ctl.Mode.TABLE)
              else ("operator" if bound.mode is ctl.Mode.OPERATOR else "none"))
    desc = controller.describe()
    desc["kernel"] = method if method not in ("none",) else None
    return SimResult(
        x=x, t=np.arange(n_rec) * record_every * dt, dt=dt, T=done * dt, steps=done,
        record_every=int(record_every), scheme=scheme, engine="numba" if use_numba else "numpy",
        kernel_method=method, controller=desc, plant=plant.describe(),
        u_initial=u, u_final=out["u_final"], omega=out["rec_omega"], l2=out["rec_l2"],
        u_boundary=out["rec_u0"], control=out["rec_U"],
        states=out["rec_state"] if record_state else None,
        omega_initial=om0, omega_max=out["omega_max"], omega_final=omega_final,
        l2_final=l2_final, effort=out["effort"], blew_up_at=out["blew"], steps_done=out["steps_done"],
        converge_fraction=converge_fraction, blowup_omega=blowup_omega, blowup_l2=blowup_l2,
        jump_final=out["jump"] if scheme == "accurate" else None, jump_node=J, interrupted=interrupted,
        wall_s=time.perf_counter() - wall0, engine_note=engine_note,
        nu_max_visited=None if track is None else track.max.copy(),
        left_range_at=None if track is None else out["left"], nu_limit=strict_range,
    )


class _NuTrack:
    """max |ν| per row over every ν the gs-operator's network is scheduled at; ``rows`` are the rows
    still running (the numpy loop drops a row when it blows up or leaves the strict range)."""

    def __init__(self, m: int):
        self.max = np.zeros(m)
        self.rows = np.arange(m)

    def see(self, nu) -> None:
        a = np.abs(np.asarray(nu, dtype=float)).reshape(-1)
        if a.size == self.rows.size:
            self.max[self.rows] = np.fmax(self.max[self.rows], a)
        else:  # not one value per live row: charge every live row with the largest
            self.max[self.rows] = np.fmax(self.max[self.rows], float(np.max(a)) if a.size else 0.0)


def _progress(total: int, enabled: bool, desc: str):
    from tqdm import tqdm

    # shown only for runs that last more than a couple of seconds
    return tqdm(total=total, disable=not enabled, file=sys.stderr, desc=desc, leave=False, delay=2.0,
                unit="step", unit_scale=True)


def _run_numba(u, bound, compiled, out, plant_name, *, scheme, x, h, dt, nsteps, stride, blowup_l2, blowup_omega, progress):
    from . import _compiled as cc
    from ._program import bind

    theta = np.arccos(x)
    if compiled.program is not None:
        prog = bind(compiled.program, x)
        code, consts, slots = prog.code, prog.consts, prog.slots
    else:
        code, consts, slots = np.zeros(2, dtype=np.int64), np.zeros(1), np.zeros((0, len(x)))  # unused
    method = 0 if bound.kernel_method == "notebook" else 1
    empty1 = np.zeros(1)
    empty2 = np.zeros((2, 1))
    fixed = np.ascontiguousarray(bound.fixed if bound.fixed is not None else empty1, dtype=float)
    tnu = bound.table_nu if bound.table_nu is not None else np.zeros(2)
    table = bound.table if bound.table is not None else empty2
    state = out["u_final"]  # advanced in place
    beta_bad = np.full(state.shape[0], np.nan)  # time at which a program's β was not finite
    sch = 0 if scheme == "paper" else 1
    import threading

    parallel = state.shape[0] > 1 and threading.current_thread() is threading.main_thread()
    kernel = cc.run_chunk if parallel else cc.run_chunk_serial
    k0 = 0
    chunk = 256
    with _progress(nsteps, progress, f"simulate {scheme}/{bound.controller.kind}") as bar:
        while k0 < nsteps and np.any(np.isnan(out["blew"])):
            k1 = min(nsteps, k0 + chunk)
            t0 = time.perf_counter()
            kernel(sch, state, out["jump"], x, theta, compiled.code, compiled.params, code, consts, slots,
                   int(bound.mode), method, fixed, tnu, table, dt, h, k0, k1, stride, blowup_l2, blowup_omega,
                   out["rec_omega"], out["rec_l2"], out["rec_u0"], out["rec_U"], out["rec_state"],
                   out["blew"], out["omega_max"], out["effort"], out["steps_done"], beta_bad)
            bad = np.nonzero(~np.isnan(beta_bad))[0]
            if bad.size:
                r = int(bad[0])
                raise InputError(f"plant {plant_name!r} gives non-finite beta on the requested (x, nu) "
                                 f"(trajectory {r}, t = {beta_bad[r]:.6g}); beta and its derivatives must be "
                                 "finite on [0,1] x [-B_nu, B_nu]")
            el = time.perf_counter() - t0
            bar.update(k1 - k0)
            k0 = k1
            # aim at chunks of about _CHUNK_SECONDS (Ctrl-C and the progress bar act between chunks)
            chunk = int(min(max(chunk * min(4.0, _CHUNK_SECONDS / max(el, 1e-6)), 64), 10_000_000))


class _BetaRows:
    """β(x_i, ν_m) on the grid for a batch of ν (the numpy loop's ``beta_at``), each distinct
    ν evaluated once: the last call's rows are reused when ν repeats, and a β that does not
    read ν (its sympy form has no ν) is evaluated once per run.  ``at_zero(ν)`` = β(0, ν)
    alone, for the accurate scheme's fixed point (it needs no row)."""

    def __init__(self, plant: Plant, x: np.ndarray):
        self.plant = plant
        self.x = x[None, :]
        self.x0 = x[None, :1]
        sym = plant.sympy_beta
        self.frozen = None
        if sym is not None and NU not in sym.free_symbols:
            self.frozen = plant.beta(self.x, np.zeros((1, 1)))  # (1, N): β(x) alone
        self.last_nu = None
        self.last = None

    def __call__(self, nu: np.ndarray) -> np.ndarray:
        if self.frozen is not None:
            return np.broadcast_to(self.frozen, (len(nu), self.x.shape[1]))
        if self.last_nu is not None and np.array_equal(nu, self.last_nu):
            return self.last
        rows = self.plant.beta(self.x, nu[:, None])
        self.last_nu, self.last = np.array(nu), rows
        return rows

    def at_zero(self, nu: np.ndarray) -> np.ndarray:
        if self.frozen is not None:
            return np.full(len(nu), self.frozen[0, 0])
        return self.plant.beta(self.x0, nu[:, None])[:, 0]


def _record_numpy(out, rows, j, u, U, h, J, D):
    om = schemes.omega(u, h, J, D)
    with np.errstate(invalid="ignore"):
        l2 = np.sqrt(schemes.l2_squared(u, h, J, D))
    out["rec_omega"][rows, j] = om
    out["rec_l2"][rows, j] = l2
    out["rec_u0"][rows, j] = u[:, 0]
    out["rec_U"][rows, j] = U
    if out["rec_state"].shape[1] > 0:
        out["rec_state"][rows, j] = u


def _run_numpy(bound, out, beta_at, kernel_at, *, scheme, x, h, dt, nsteps, stride, blowup_l2, blowup_omega,
               progress, track=None, nu_limit=None):
    m = out["u_final"].shape[0]
    rows = np.arange(m)
    out["left"] = np.full(m, np.nan)
    state = out["u_final"].copy()
    D = out["jump"].copy()
    if nu_limit is not None:  # already outside at t = 0 (the initial record scheduled the network there)
        left0 = track.max > nu_limit
        out["left"][left0] = 0.0
        rows, state, D = rows[~left0], state[~left0], D[~left0]
        track.rows = rows
    bar = _progress(nsteps, progress, f"simulate {scheme}/{bound.controller.kind} (numpy)")
    with bar, np.errstate(over="ignore", invalid="ignore"):
        for step in range(nsteps):
            if rows.size == 0:
                break
            if scheme == "paper":
                nu = state[:, 0]
                b = beta_at(nu)
                k = kernel_at(nu, b)
                U = np.zeros(len(rows)) if k is None else schemes.paper_boundary(k, state, h)
                new = schemes.paper_step(state, b, U, dt, h)
                J = None
                Dr = None
            else:
                new, D, J, U = schemes.accurate_step(state, D, step, beta_at, kernel_at, h, beta_at.at_zero)
                Dr = D
            state = new
            done = step + 1
            out["effort"][rows] += dt * U * U
            om = schemes.omega(state, h, J, Dr)
            l2sq = schemes.l2_squared(state, h, J, Dr)
            out["omega_max"][rows] = np.fmax(out["omega_max"][rows], np.where(np.isfinite(om), om, -np.inf))
            bad = ~((l2sq <= blowup_l2 * blowup_l2) & (om <= blowup_omega))
            left = np.zeros(len(rows), dtype=bool)
            if nu_limit is not None:  # stop where ν left the certified range (strict_range)
                left = track.max[rows] > nu_limit
                out["left"][rows[left]] = done * dt
            out["u_final"][rows] = state
            out["steps_done"][rows] = done
            out["jump"][rows] = D
            if done % stride == 0:
                keep = ~bad
                _record_numpy(out, rows[keep], done // stride, state[keep], U[keep], h, J,
                              None if Dr is None else Dr[keep])
            if np.any(bad) or np.any(left):
                out["blew"][rows[bad & ~left]] = done * dt
                keep = ~(bad | left)
                rows = rows[keep]
                state = state[keep]
                D = D[keep]
                if track is not None:
                    track.rows = rows
            bar.update(1)
