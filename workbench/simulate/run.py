"""``simulate(plant, controller, u0, *, scheme, dt, T, ...) -> SimResult``.

Closed loop of u_t = u_x + β(x, u(0,t)) u(0,t), u(1,t) = U(t) (eqs. `ut_def`, `u1_def`)
with a boundary feedback of ``controllers.py``, batched over initial conditions (rows of
``u0``).  Schemes and diagnostics are described in ``schemes.py``.

Two engines compute the same discrete scheme:

* ``numpy``  — a Python loop over time steps, vectorised over the batch (the reference;
               any plant, every controller, including ``gs-operator``);
* ``numba``  — the compiled loops of ``_compiled.py`` (Chebyshev and exponential plants;
               controllers open, linear, gs-exact, gs-table).
* ``auto``   — numba when it applies, numpy otherwise.

Blow-up is a result, not an exception: a trajectory whose Ω becomes non-finite or exceeds
``blowup_omega`` is stopped and its time is recorded in ``blew_up_at`` (NaN = no blow-up).
``converged`` = no blow-up and Ω(u(T)) ≤ ``converge_fraction`` · Ω(u₀).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, InputTypeError
from ..plants import Plant
from . import controllers as ctl
from . import schemes

ENGINES = ("auto", "numba", "numpy")
DEFAULT_DT = {"paper": 1e-4}
MAX_RECORDS = 2000


@dataclass(frozen=True)
class SimResult:
    """Trajectories of a batch of initial conditions (row r of every (m, ...) array).

    ``t`` are the recorded times (every ``record_every`` steps, t[0] = 0); ``omega`` is
    Ω(u(t)) (eq. `u_norm_def`), ``l2`` is ‖u(t)‖, ``u_boundary`` is u(0,t), ``control``
    is the boundary value U(t) = u(1,t); ``states`` (only with ``record_state``) is
    u(x_i, t_j).  Entries after a blow-up are NaN.  ``omega_max`` is the max over every
    step (not only recorded ones); ``effort`` is ∫₀ᵀ U(t)² dt (rectangle rule).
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

    @property
    def converged(self) -> np.ndarray:
        ok = np.isnan(self.blew_up_at) & np.isfinite(self.omega_final)
        return ok & (self.omega_final <= self.converge_fraction * self.omega_initial)

    @property
    def batch(self) -> int:
        return self.u_initial.shape[0]

    def summary(self, r: int = 0) -> dict:
        """JSON-ready verdict of trajectory ``r`` (non-finite numbers become None)."""

        def num(v):
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "converged": bool(self.converged[r]),
            "Omega_initial": num(self.omega_initial[r]),
            "Omega_final": num(self.omega_final[r]),
            "Omega_max": num(self.omega_max[r]),
            "L2_final": num(self.l2_final[r]),
            "effort": num(self.effort[r]),
            "blew_up_at": num(self.blew_up_at[r]) if not np.isnan(self.blew_up_at[r]) else None,
            "T": self.T,
            "dt": self.dt,
            "steps": self.steps,
            "scheme": self.scheme,
            "engine": self.engine,
            "kernel": self.kernel_method,
            "controller": self.controller,
            "plant": self.plant,
            "converge_fraction": self.converge_fraction,
            "blowup_omega": self.blowup_omega,
        }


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


def _compiled_beta(plant: Plant):
    """(code, params) of a β family the compiled loop knows (its ``compiled_code``), or None."""
    from ..plants import family

    fam = family(plant.name)
    if fam.compiled_code is None:
        return None
    return fam.compiled_code, fam.compiled_params(plant)


# ---------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------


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
    blowup_omega: float = 1e8,
    converge_fraction: float = 1e-2,
    progress: bool = False,
) -> SimResult:
    """Simulate the closed loop from the rows of ``u0`` (values on ``schemes.grid(scheme, n)``).

    ``dt`` defaults to 1e-4 for ``paper`` and must equal h = 1/n for ``accurate`` (CFL = 1;
    ``n`` defaults to 100).  Runs ceil(T/dt) steps; the final time is ``result.T``.
    """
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
    blowup_omega = _positive("blowup_omega", blowup_omega)
    converge_fraction = _positive("converge_fraction", converge_fraction)
    u = _check_u0(u0, len(x))
    nsteps = max(1, int(math.ceil(T / dt - 1e-9)))
    if record_every is None:
        record_every = max(1, int(math.ceil(nsteps / MAX_RECORDS)))
    if isinstance(record_every, bool) or not isinstance(record_every, (int, np.integer)) or record_every < 1:
        raise InputError(f"record_every must be a positive integer, got {record_every!r}")
    bound = ctl.bind(controller, plant, scheme, x)

    compiled = _compiled_beta(plant) if bound.mode is not ctl.Mode.OPERATOR else None
    if engine == "numba" and compiled is None:
        raise InputError("engine='numba' supports the chebyshev and exponential plants with controllers "
                         "open/linear/gs-exact/gs-table; use engine='numpy' or 'auto'")
    use_numba = engine != "numpy" and compiled is not None

    m = u.shape[0]
    n_rec = nsteps // record_every + 1
    out = {
        "rec_omega": np.full((m, n_rec), np.nan),
        "rec_l2": np.full((m, n_rec), np.nan),
        "rec_u0": np.full((m, n_rec), np.nan),
        "rec_U": np.full((m, n_rec), np.nan),
        "rec_state": np.full((m, n_rec if record_state else 0, len(x)), np.nan),
        "blew": np.full(m, np.nan),
        "omega_max": np.zeros(m),
        "effort": np.zeros(m),
        "u_final": np.zeros_like(u),
        "steps_done": np.zeros(m, dtype=np.int64),
    }
    args = dict(scheme=scheme, x=x, h=h, dt=dt, nsteps=nsteps, stride=record_every, blowup=blowup_omega)
    if use_numba:
        _run_numba(u, bound, compiled, out, progress=progress, **args)
    else:
        _run_numpy(u, bound, plant, out, progress=progress, **args)

    omega_final = schemes.omega(out["u_final"], h)
    l2_final = np.sqrt(np.maximum(schemes.l2_squared(out["u_final"], h), 0.0))
    with np.errstate(invalid="ignore"):
        l2_final = np.where(np.isfinite(omega_final), l2_final, np.nan)
    return SimResult(
        x=x, t=np.arange(n_rec) * record_every * dt, dt=dt, T=nsteps * dt, steps=nsteps,
        record_every=int(record_every), scheme=scheme, engine="numba" if use_numba else "numpy",
        kernel_method=(bound.kernel_method if bound.mode in (ctl.Mode.FIXED, ctl.Mode.SOLVED, ctl.Mode.TABLE)
                       else ("operator" if bound.mode is ctl.Mode.OPERATOR else "none")),
        controller=controller.describe(), plant=plant.describe(),
        u_initial=u, u_final=out["u_final"], omega=out["rec_omega"], l2=out["rec_l2"],
        u_boundary=out["rec_u0"], control=out["rec_U"],
        states=out["rec_state"] if record_state else None,
        omega_initial=schemes.omega(u, h), omega_max=out["omega_max"], omega_final=omega_final,
        l2_final=l2_final, effort=out["effort"], blew_up_at=out["blew"], steps_done=out["steps_done"],
        converge_fraction=converge_fraction, blowup_omega=blowup_omega,
    )


def _progress(total: int, enabled: bool, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, file=sys.stderr, desc=desc, leave=False)


def _run_numba(u, bound, compiled, out, *, scheme, x, h, dt, nsteps, stride, blowup, progress):
    from . import _compiled as cc

    code, p = compiled
    theta = np.arccos(x)
    method = 0 if bound.kernel_method == "paper" else 1
    empty1 = np.zeros(1)
    empty2 = np.zeros((2, 1))
    fixed = bound.fixed if bound.fixed is not None else empty1
    tnu = bound.table_nu if bound.table_nu is not None else np.zeros(2)
    table = bound.table if bound.table is not None else empty2
    m = u.shape[0]
    chunk = max(1, min(m, 8))
    with _progress(m, progress and m > 1, f"simulate {scheme}/{bound.controller.kind}") as bar:
        for r0 in range(0, m, chunk):
            r1 = min(m, r0 + chunk)
            cc.run_loop(0 if scheme == "paper" else 1, u[r0:r1], x, theta, code, p, int(bound.mode), method,
                        np.ascontiguousarray(fixed, dtype=float), tnu, table, dt, h, nsteps, stride, blowup,
                        out["rec_omega"][r0:r1], out["rec_l2"][r0:r1], out["rec_u0"][r0:r1], out["rec_U"][r0:r1],
                        out["rec_state"][r0:r1], out["blew"][r0:r1], out["omega_max"][r0:r1],
                        out["effort"][r0:r1], out["u_final"][r0:r1], out["steps_done"][r0:r1])
            bar.update(r1 - r0)


def _record_numpy(out, rows, j, u, U, h):
    om = schemes.omega(u, h)
    with np.errstate(invalid="ignore"):
        l2 = np.sqrt(schemes.l2_squared(u, h))
    out["rec_omega"][rows, j] = om
    out["rec_l2"][rows, j] = l2
    out["rec_u0"][rows, j] = u[:, 0]
    out["rec_U"][rows, j] = U
    if out["rec_state"].shape[1] > 0:
        out["rec_state"][rows, j] = u


def _run_numpy(u, bound, plant, out, *, scheme, x, h, dt, nsteps, stride, blowup, progress):
    m, n1 = u.shape
    rows = np.arange(m)
    state = u.copy()
    _record_numpy(out, rows, 0, state, state[:, -1], h)
    out["omega_max"][:] = schemes.omega(state, h)
    out["u_final"][:] = state
    xr = x[None, :]

    def beta_at(nu):
        return plant.beta(xr, nu[:, None])

    bar = _progress(nsteps, progress and nsteps >= 2000, f"simulate {scheme}/{bound.controller.kind} (numpy)")
    with bar, np.errstate(over="ignore", invalid="ignore"):
        for step in range(nsteps):
            if rows.size == 0:
                break
            if scheme == "paper":
                nu = state[:, 0]
                b = beta_at(nu)
                k = bound.kernel(nu, b, plant)
                U = np.zeros(len(rows)) if k is None else schemes.paper_boundary(k, state, h)
                new = schemes.paper_step(state, b, U, dt, h)
            else:
                new, b_new, v_new = schemes.accurate_interior(state, beta_at, h)
                k = bound.kernel(v_new, b_new, plant)
                U = np.zeros(len(rows)) if k is None else schemes.trapezoid_boundary(k, new, h)
                new[:, -1] = U
            state = new
            done = step + 1
            out["effort"][rows] += dt * U * U
            om = schemes.omega(state, h)
            out["omega_max"][rows] = np.fmax(out["omega_max"][rows], np.where(np.isfinite(om), om, -np.inf))
            bad = ~(om <= blowup)
            out["u_final"][rows] = state
            out["steps_done"][rows] = done
            if done % stride == 0:
                keep = ~bad
                _record_numpy(out, rows[keep], done // stride, state[keep], U[keep], h)
            if np.any(bad):
                out["blew"][rows[bad]] = done * dt
                rows = rows[~bad]
                state = state[~bad]
            bar.update(1)

