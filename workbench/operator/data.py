"""Training data for the kernel operator β(·, ν) ↦ k(·, ν) (Section X, "training process").

The paper's recipe: γ_1 … γ_100 ~ U(3, 8) and, for each γ, ν_1 … ν_200 ~ U(-5, 5), giving
20,000 pairs of β(x, ν) = 5 cos((γ+ν) arccos x) sampled on the sensor grid and the kernel
k(x, ν) of eq. `kernel` on the same grid.  Here the targets also include k_ν, k_x, k_xν
(the operator M of Definition `def-operatorK`) for derivative-aware training, and the
β_ν samples the chain rule ∂_ν k̂ = J_g u_ν needs.

Targets
-------
``targets="solver"`` (default): :func:`workbench.kernels.solve_kernel` with the
``reference`` (Romberg, ~1e-12) method on the grid x_i = i/n with the smallest n that
contains every model grid point (the paper grid 0.01 … 1 lies on n = 100), so the values
are picked, not interpolated.  A grid that lies on no i/n (n ≤ 10⁴) is served by a cubic
spline from the n = 2000 solution (the spline error is recorded in ``target_error``).

``targets="notebook"``: the paper notebook's first-order recursion on its own grid
(:func:`notebook_kernel`), for a faithful reproduction of the published network; the
derivative targets still come from the solver (the notebook has none).

Everything is seeded (``numpy.random.default_rng(seed)``) and cached to
``cache_dir/<config hash>.safetensors`` (arrays only: no pickle).
"""

from __future__ import annotations

import hashlib
import json
import os
import pathlib
import sys
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline
from tqdm import tqdm

from ..errors import InputError, InputTypeError
from .. import kernels, plants
from ..kernels import notebook_kernel
from .model import paper_grid

DATA_FORMAT = 1
ARRAYS = ("gamma", "nu", "beta", "beta_nu", "k", "k_nu", "k_x", "k_xnu")
TARGETS = ("k", "k_nu", "k_x", "k_xnu")
DEFAULT_CACHE = pathlib.Path(".workbench-cache") / "operator"
_MAX_N = 10_000


MAX_SEED = 2**63 - 1  # numpy's default_rng takes any integer >= 0; torch.manual_seed a signed 64-bit one


def check_seed(name: str, seed) -> int:
    """``seed`` as a random seed: an integer in [0, 2**63 - 1], or an InputError naming ``name``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"{name} must be an integer in [0, 2**63 - 1], got {seed!r}")
    return int(seed)


@dataclass(frozen=True)
class DataConfig:
    """What data to generate.

    ``family``: ``"chebyshev"`` (γ drawn from ``gamma_range``, amplitude fixed) or a fixed
    plant spec accepted by :func:`workbench.plants.from_spec` (then ``n_gamma`` must be 1
    and only ν varies).
    """

    family: str = "chebyshev"
    gamma_range: tuple[float, float] = (3.0, 8.0)
    n_gamma: int = 100
    amplitude: float = 5.0
    nu_range: tuple[float, float] = (-5.0, 5.0)
    n_nu: int = 200
    grid: tuple[float, ...] = field(default_factory=lambda: tuple(paper_grid().tolist()))
    targets: str = "solver"
    seed: int = 0

    def __post_init__(self):
        for name in ("gamma_range", "nu_range"):
            r = tuple(float(v) for v in getattr(self, name))
            if len(r) != 2 or not all(np.isfinite(r)) or r[0] > r[1]:
                raise InputError(f"{name} must be (low, high) finite with low <= high, got {getattr(self, name)!r}")
            object.__setattr__(self, name, r)
        for name in ("n_gamma", "n_nu"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise InputError(f"{name} must be a positive integer, got {v!r}")
        object.__setattr__(self, "grid", tuple(float(v) for v in self.grid))
        g = np.asarray(self.grid)
        if g.size < 3 or not np.all(np.isfinite(g)) or np.any(np.diff(g) <= 0) or g[0] < 0 or g[-1] > 1:
            raise InputError("grid must be >= 3 strictly increasing points in [0, 1]")
        if self.targets not in ("solver", "notebook"):
            raise InputError(f"targets must be 'solver' or 'notebook', got {self.targets!r}")
        if self.targets == "notebook":
            h = g[1] - g[0]
            if not np.allclose(np.diff(g), h, rtol=0, atol=1e-12) or not np.isclose(g[0], h, atol=1e-12):
                raise InputError("targets='notebook' needs the notebook grid h, 2h, …, 1 (e.g. linspace(0.01, 1, 100))")
        if self.family != "chebyshev":
            plants.from_spec(self.family)  # validates the spec
            if self.n_gamma != 1:
                raise InputError(f"a fixed plant family ({self.family!r}) needs n_gamma = 1, got {self.n_gamma}")
        if not np.isfinite(self.amplitude):
            raise InputError("amplitude must be finite")
        check_seed("seed", self.seed)

    @property
    def size(self) -> int:
        return self.n_gamma * self.n_nu

    def to_json(self) -> dict:
        d = asdict(self)
        d["gamma_range"] = list(self.gamma_range)
        d["nu_range"] = list(self.nu_range)
        d["grid"] = list(self.grid)
        return d

    @classmethod
    def from_json(cls, d: dict) -> "DataConfig":
        return cls(**d)

    def key(self) -> str:
        """Hash of the configuration (the cache file name)."""
        text = json.dumps({"format": DATA_FORMAT, **self.to_json()}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:20]


@dataclass(frozen=True)
class Dataset:
    """N = n_gamma·n_nu samples: arrays (N,) for gamma, nu and (N, G) for the rest.

    ``target_error``: sup-norm error estimate of each target array against the exact
    kernel (the solver's Romberg estimate or the spline error); for ``targets="notebook"``
    the "k" entry is the measured sup distance of the notebook recursion from the solver.
    ``hash``: sha256 of the arrays' bytes (the checkpoint's data hash).
    """

    config: DataConfig
    gamma: np.ndarray
    nu: np.ndarray
    beta: np.ndarray
    beta_nu: np.ndarray
    k: np.ndarray
    k_nu: np.ndarray
    k_x: np.ndarray
    k_xnu: np.ndarray
    target_error: dict
    hash: str

    @property
    def grid(self) -> np.ndarray:
        return np.asarray(self.config.grid)

    def __len__(self) -> int:
        return self.nu.shape[0]

    def split(self, test_fraction: float = 0.1, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Seeded random train/test index split (the paper: 90/10 over all pairs)."""
        if not 0.0 < test_fraction < 1.0:
            raise InputError(f"test_fraction must be in (0, 1), got {test_fraction!r}")
        n = len(self)
        n_test = max(1, int(round(test_fraction * n)))
        if n_test >= n:
            raise InputError(f"dataset of {n} samples is too small for a test split")
        perm = np.random.default_rng(seed).permutation(n)
        return np.sort(perm[n_test:]), np.sort(perm[:n_test])


def _coinciding_n(grid: np.ndarray) -> int | None:
    """Smallest n ≤ 10⁴ with every grid point on x_i = i/n, or None."""
    for n in range(2, _MAX_N + 1):
        v = grid * n
        if np.all(np.abs(v - np.round(v)) < 1e-9 * n):
            return n
    return None


def _plant_for(config: DataConfig, gamma: float) -> plants.Plant:
    if config.family == "chebyshev":
        return plants.chebyshev(gamma, config.amplitude)
    return plants.from_spec(config.family)


def solver_targets(plant: plants.Plant, nus: np.ndarray, grid: np.ndarray) -> tuple[dict, dict]:
    """(k, k_ν, k_x, k_xν on ``grid``, sup error estimates) from the project's solver."""
    n = _coinciding_n(grid)
    if n is not None:
        sol = kernels.solve_kernel(plant, nus, n=n, method="reference", tol=1e-11, quantities=TARGETS)
        idx = np.round(grid * n).astype(int)
        return {q: getattr(sol, q)[:, idx] for q in TARGETS}, dict(sol.error_estimate)
    fine, coarse = 2000, 1000
    sols = [kernels.solve_kernel(plant, nus, n=m, method="reference", tol=1e-11, quantities=TARGETS) for m in (fine, coarse)]
    out, err = {}, {}
    for q in TARGETS:
        vals = [CubicSpline(s.x, getattr(s, q), axis=1)(grid) for s in sols]
        out[q] = vals[0]
        err[q] = float(np.max(np.abs(vals[0] - vals[1]))) + sols[0].error_estimate.get(q, 0.0)
    return out, err


def _generate(config: DataConfig, progress: bool) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(config.seed)
    if config.family == "chebyshev":
        gammas = rng.uniform(*config.gamma_range, size=config.n_gamma)
    else:
        gammas = np.full(1, np.nan)
    nus_all = rng.uniform(*config.nu_range, size=(config.n_gamma, config.n_nu))
    grid = np.asarray(config.grid)
    h = grid[1] - grid[0]
    parts: dict[str, list] = {a: [] for a in ARRAYS}
    err = {q: 0.0 for q in TARGETS}
    bar = tqdm(range(config.n_gamma), desc="kernel data", unit="γ", file=sys.stderr, disable=not progress)
    for i in bar:
        plant = _plant_for(config, float(gammas[i]))
        nus = nus_all[i]
        s = plant.samples(grid, nus)
        t, e = solver_targets(plant, nus, grid)
        if config.targets == "notebook":
            kn = notebook_kernel(s["beta"], h)
            e = dict(e)
            e["k"] = float(np.max(np.abs(kn - t["k"])))
            t = dict(t, k=kn)
        for q in TARGETS:
            err[q] = max(err[q], float(e.get(q, 0.0)))
            parts[q].append(t[q])
        parts["beta"].append(s["beta"])
        parts["beta_nu"].append(s["beta_nu"])
        parts["nu"].append(nus)
        parts["gamma"].append(np.full(nus.shape, gammas[i]))
    arrays = {a: np.ascontiguousarray(np.concatenate(parts[a], axis=0), dtype=np.float64) for a in ARRAYS}
    arrays["_target_error"] = np.array([err[q] for q in TARGETS])
    return arrays


def _content_hash(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for a in ARRAYS:
        h.update(a.encode())
        h.update(np.ascontiguousarray(arrays[a], dtype=np.float64).tobytes())
    return h.hexdigest()


def _from_arrays(config: DataConfig, arrays: dict[str, np.ndarray]) -> Dataset:
    N, G = config.size, len(config.grid)
    for a in ARRAYS:
        want = (N,) if a in ("gamma", "nu") else (N, G)
        if a not in arrays or arrays[a].shape != want:
            got = arrays[a].shape if a in arrays else "missing"
            raise InputError(f"dataset array {a!r} must have shape {want}, got {got}")
    te = arrays["_target_error"]
    return Dataset(
        config=config,
        target_error={q: float(te[i]) for i, q in enumerate(TARGETS)},
        hash=_content_hash(arrays),
        **{a: arrays[a] for a in ARRAYS},
    )


def generate(config: DataConfig, cache_dir: str | os.PathLike | None = DEFAULT_CACHE, progress: bool = True) -> Dataset:
    """Generate (or load from the cache) the dataset described by ``config``.

    ``cache_dir=None`` disables the cache.  A cached file whose stored configuration does
    not match, or that cannot be read, is regenerated and overwritten.
    """
    from safetensors import SafetensorError
    from safetensors.numpy import load_file

    if not isinstance(config, DataConfig):
        raise InputTypeError(f"config must be a DataConfig, got {type(config).__name__}")
    path = None
    if cache_dir is not None:
        path = pathlib.Path(cache_dir) / f"{config.key()}.safetensors"
        if path.exists():
            try:
                from safetensors import safe_open

                with safe_open(str(path), framework="np") as f:
                    meta = f.metadata() or {}
                stored = json.loads(meta.get("config", "null"))
                if stored == config.to_json():
                    return _from_arrays(config, load_file(str(path)))
            except (SafetensorError, OSError, ValueError, json.JSONDecodeError):
                pass  # unreadable or stale cache: regenerate
    arrays = _generate(config, progress)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        from safetensors.numpy import save

        from ..atomic_write import write_bytes

        write_bytes(path, save(arrays, metadata={"config": json.dumps(config.to_json(), sort_keys=True)}),
                    "dataset cache")
    return _from_arrays(config, arrays)
