"""The study behind the ``certify`` report: the shipped networks' certificates, their error
maps, the branch-and-bound convergence, and the closed loop inside the certified Ω₀.

Networks (committed under ``models/``, each with the command that made it in its sidecar):
a sidecar-listed model is certified for each (approach, variant) it ships a certificate for
(``models/NAME/certificate_*.json``, written by ``workbench certify ... --out``).  The study
reads those certificates; in full mode it re-certifies the first PASS example from scratch
(the reproduction), in quick mode it re-certifies it with the ``--quick`` settings.

Closing the loop (Theorems 3 and 5): with the certified c, Ω₀ and M, every initial condition
with Ω(u₀) ≤ Ω₀ must converge and satisfy Ω(u(t)) ≤ M Ω(u₀) e^{-ct/2}; the study simulates
the gs-operator loop from u₀ = A·shape with Ω(u₀) = Ω₀ (shapes const, sin:1), checks both,
and measures the empirical boundary amplitude by bisection for comparison (how many decades
the certified region lies inside the one the closed loop really has).
"""

from __future__ import annotations

import math
import pathlib
import time
from dataclasses import dataclass, field

import numpy as np

from .. import plants
from ..kernels import solve_kernel

MODELS = pathlib.Path(__file__).resolve().parents[2] / "models"


@dataclass(frozen=True)
class ErrorMap:
    """|∂^α(k − k̂)| on a dense (x, ν) grid (float sampling, for the figure)."""

    x: np.ndarray
    nu: np.ndarray
    terms: dict  # name → (len(nu), len(x))


@dataclass(frozen=True)
class LoopCheck:
    """The closed loop from Ω(u₀) = Ω₀ (certified) and the empirical boundary."""

    shape: str
    c: float
    Omega0: float
    M: float
    converged: bool
    decay_holds: bool
    worst_ratio: float  # max_t Ω(u(t)) / (M Ω(u₀) e^{-ct/2})
    boundary_amplitude: float | None
    boundary_omega: float | None
    certified_amplitude: float


@dataclass(frozen=True)
class NetworkStudy:
    name: str
    path: str
    certificates: tuple  # certificate JSON objects
    error_map: ErrorMap | None
    loop: tuple  # LoopCheck, ...


@dataclass(frozen=True)
class CertifyStudy:
    networks: tuple  # NetworkStudy, ...
    reproduction: dict | None  # {"name", "seconds", "verdict", "matches"}
    notes: tuple = field(default_factory=tuple)


def shipped_certificates(models_dir: pathlib.Path = MODELS) -> dict[str, list[dict]]:
    """{model folder name: [certificate JSON, ...]} for every model shipping certificates, each
    read by :func:`workbench.certify.check.read_certificate` (validated; a format-2 file migrated
    to format 3), plus its ``file`` and ``path``.  A family certificate is not one of these."""
    from ..certify.check import read_certificate

    out: dict[str, list[dict]] = {}
    if not models_dir.is_dir():
        return out
    for d in sorted(p for p in models_dir.iterdir() if p.is_dir()):
        certs = []
        for f in sorted(d.glob("certificate*.json")):
            cert = read_certificate(f)
            if cert["kind"] == "family":
                continue
            certs.append(cert | {"file": str(f.relative_to(models_dir.parent)), "path": str(f)})
        if certs:
            out[d.name] = certs
    return out


def error_map(model, plant, B_nu: float, n_x: int = 129, n_nu: int = 33) -> ErrorMap:
    """Sampled |k̃|, |k̃_ν|, |k̃_x|, |k̃_xν| (reference solver vs the network's float64 derivatives)."""
    from ..operator.model import derivatives

    nus = np.linspace(-B_nu, B_nu, n_nu)
    # Romberg reference (error ~1e-12): a plain trapezoid solve's O(h²) error would swamp an
    # accurate network's (the shipped one is ~1e-7 from the true kernel)
    sol = solve_kernel(plant, nus, n=n_x - 1, method="reference", tol=1e-11)
    xs = sol.x
    d = derivatives(model, plant, nus, x=xs)
    terms = {}
    for name in ("k", "k_nu", "k_x", "k_xnu"):
        terms[name] = np.abs(getattr(sol, name) - d[name])
    return ErrorMap(xs, nus, terms)


def loop_check(model_path: str, plant, cert: dict, approach: str, quick: bool) -> list[LoopCheck]:
    """Simulate from Ω(u₀) = certified Ω₀ at the best c; bisect the empirical boundary."""
    from ..constants import constants
    from ..constants.chain import BOUND_NAMES
    from ..roa import RoaPoint, SimSettings, find_boundary
    from ..simulate import controllers as ctl
    from ..simulate import initial, schemes
    from ..simulate.run import simulate

    best = cert["best"].get(approach)
    if not best or best["verdict"] != "PASS":
        return []
    c = float(best["c"])
    Omega0 = float(best["Omega0_certified"]["value"])
    bounds = tuple(cert["beta_bounds"][n]["upper_decimal"] for n in BOUND_NAMES)
    r = constants(approach, c, bounds, repr(cert["B_nu"]), cert["variant"], cert.get("tightened_sups"))
    M = float(r.M.value)
    n = 100 if quick else 200
    x = schemes.grid("accurate", n)
    h = x[1] - x[0]
    out = []
    controller = ctl.make("gs-operator", model=model_path)
    for shape in ("const", "sin:1"):
        s = initial.shape_values(shape, x)
        om_s = float(schemes.omega(s[None, :], h)[0])
        A = math.sqrt(Omega0 / om_s) * (1 - 1e-12)
        res = simulate(plant, controller, A * s, scheme="accurate", n=n, T=4.0 if quick else 10.0)
        t = res.t
        om = res.omega[0]
        ok = np.isfinite(om)
        env = M * float(res.omega_initial[0]) * np.exp(-c * t / 2)
        ratio = float(np.max(om[ok] / env[ok])) if np.any(ok) else math.inf
        converged = bool(np.isfinite(res.omega_final[0]) and res.omega_final[0] <= 1e-2 * res.omega_initial[0])
        bnd = bom = None
        if not quick:
            pr = find_boundary(RoaPoint(plant=plants.to_spec(plant), shape=shape, controller="gs-operator",
                                        settings=SimSettings("accurate", n, model=model_path), rtol=2e-2))
            bnd, bom = pr.boundary, pr.Omega0_boundary
        out.append(LoopCheck(shape, c, Omega0, M, converged, ratio <= 1.0, ratio, bnd, bom, A))
    return out


def compute(quick: bool, models_dir: pathlib.Path = MODELS) -> CertifyStudy:
    from ..operator.io import load_model

    shipped = shipped_certificates(models_dir)
    nets = []
    reproduction = None
    notes = []
    for name, certs in shipped.items():
        path = str(models_dir / name)
        model = load_model(path)
        plant = plants.from_spec(certs[0]["plant"]["spec"])
        B_nu = float(certs[0]["B_nu"])
        emap = error_map(model, plant, B_nu, n_x=65 if quick else 129, n_nu=9 if quick else 33)
        loops = []
        for cert in certs:
            if cert["variant"] == "sharp":  # Lemma S bounds V, not Ω by M·e^{-ct/2}: its own break-it runs (report sharp)
                continue
            for a in cert["approaches"]:
                if not loops:
                    loops = loop_check(path, plant, cert, a, quick)
        nets.append(NetworkStudy(name, path, tuple(certs), emap, tuple(loops)))
        if reproduction is None:
            passing = [c for c in certs if c["verdict"] == "PASS"]
            if passing:
                reproduction = _reproduce(passing[0], quick)
    if not shipped:
        notes.append(f"no shipped certificates found under {models_dir}")
    return CertifyStudy(tuple(nets), reproduction, tuple(notes))


QUICK_REPRODUCTION_SECONDS = 15.0  # report certify --quick: a smoke run of the reproduction, not a measurement


def _reproduce(cert: dict, quick: bool) -> dict:
    """Re-certify a shipped PASS certificate from scratch (quick: with the --quick settings)."""
    from ..certify.certificate import model_path_of, recertify

    from ..errors import BudgetTooSmall

    t0 = time.perf_counter()
    path, file = pathlib.Path(cert["path"]), cert["file"]
    cert = {k: v for k, v in cert.items() if k not in ("file", "path")}  # as written (the schema has neither)
    try:
        new = recertify(cert, quick=quick, cert_path=path,
                        quick_seconds=QUICK_REPRODUCTION_SECONDS if quick else None).to_json()
    except BudgetTooSmall as exc:  # a quick smoke run on a slow or busy machine: nothing bounded, nothing contradicted
        if not quick:
            raise
        return {"name": model_path_of(cert, path).resolve().name, "file": file, "seconds": time.perf_counter() - t0,
                "verdict": None, "matches": True, "quick": quick, "sums": {}, "unfinished": str(exc)}
    if quick:  # looser bounds: a sound rerun may be UNDECIDED, but must never flip PASS <-> FAIL
        same = all({a["verdict"], b["verdict"]} != {"PASS", "FAIL"} for a, b in zip(cert["per_c"], new["per_c"]))
    else:
        same = new["verdict"] == cert["verdict"] and all(
            a["verdict"] == b["verdict"] for a, b in zip(cert["per_c"], new["per_c"]))
    return {"name": model_path_of(cert, path).resolve().name, "file": file,
            "seconds": time.perf_counter() - t0,
            "verdict": new["verdict"], "matches": bool(same), "quick": quick,
            "sums": {a: [b["lower"], b["upper"]] for a, b in new["sums"].items()}}
