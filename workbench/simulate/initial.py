"""Initial conditions u(x, 0) on a simulator grid, from compact specs.

Specs (the CLI's ``--ic``):

* ``const:A``         u₀ = A
* ``sin:M:A``         u₀ = A sin(Mπx)
* ``random:SEED:A``   a smooth random shape, Σ_{k=0}^{5} (a_k cos kπx + b_k sin kπx)/(1+k)²
                      with a, b ~ N(0, 1) from ``numpy.random.default_rng(SEED)``,
                      scaled so that max|u₀| = A
* ``file:PATH.npy``   the array in a .npy file (loaded with ``allow_pickle=False``), one
                      value per grid node

A *shape* (for ROA sweeps) is the same without the amplitude: ``const``, ``sin:M``,
``random:SEED``, ``file:PATH.npy``; :func:`shape_values` scales it to max|·| = 1, so
the initial condition of amplitude A is A · shape.
"""

from __future__ import annotations

import pathlib

import numpy as np
from ..errors import InputError

_RANDOM_MODES = 6


def _number(spec: str, text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"initial condition {spec!r}: {what} must be a number, got {text!r}") from None
    if not np.isfinite(v):
        raise InputError(f"initial condition {spec!r}: {what} must be finite, got {text!r}")
    return v


def _integer(spec: str, text: str, what: str) -> int:
    """A non-negative integer (a seed of ``numpy.random.default_rng``) from ``text``."""
    try:
        v = int(text)
    except ValueError:
        raise InputError(f"initial condition {spec!r}: {what} must be an integer, got {text!r}") from None
    if v < 0:
        raise InputError(f"initial condition {spec!r}: {what} must be a non-negative integer, got {text!r}")
    return v


def _load_file(spec: str, path_text: str, n_nodes: int) -> np.ndarray:
    path = pathlib.Path(path_text)
    if path.suffix != ".npy":
        raise InputError(f"initial condition {spec!r}: expected a .npy file, got {path_text!r}")
    if not path.is_file():
        raise FileNotFoundError(f"initial condition file not found: {path_text}")
    try:
        arr = np.load(path, allow_pickle=False)
    except Exception as exc:  # corrupt header, pickled object array, ...
        raise InputError(f"initial condition {spec!r}: cannot read {path_text} as a plain .npy array ({exc})") from None
    if not isinstance(arr, np.ndarray) or arr.dtype.kind not in "fiu" or arr.ndim != 1:
        raise InputError(f"initial condition {spec!r}: expected a 1-D real array, got "
                         f"{getattr(arr, 'dtype', type(arr))} with shape {getattr(arr, 'shape', '?')}")
    if arr.size != n_nodes:
        raise InputError(f"initial condition {spec!r}: the array has {arr.size} values but the grid has {n_nodes} nodes")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"initial condition {spec!r}: the array contains NaN or inf")
    return arr


def random_shape(seed: int, x: np.ndarray) -> np.ndarray:
    """The smooth random shape of ``random:SEED`` (max|·| = 1)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"random shape: SEED must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(seed)
    a = rng.standard_normal(_RANDOM_MODES)
    b = rng.standard_normal(_RANDOM_MODES)
    k = np.arange(_RANDOM_MODES)
    w = 1.0 / (1.0 + k) ** 2
    s = (a * w) @ np.cos(np.pi * np.outer(k, x)) + (b * w) @ np.sin(np.pi * np.outer(k, x))
    return s / np.max(np.abs(s))


def shape_values(shape: str, x: np.ndarray) -> np.ndarray:
    """A unit-amplitude shape (``const``, ``sin:M``, ``random:SEED``, ``file:PATH.npy``) on ``x``."""
    if not isinstance(shape, str):
        raise InputError(f"shape must be a string such as 'const', 'sin:2', 'random:7', got {shape!r}")
    kind, _, rest = shape.partition(":")
    x = np.asarray(x, dtype=float)
    if kind == "const" and rest == "":
        return np.ones_like(x)
    if kind == "sin":
        parts = rest.split(":")
        if len(parts) != 1 or parts[0] == "":
            raise InputError(f"shape {shape!r}: expected sin:M")
        s = np.sin(_number(shape, parts[0], "M") * np.pi * x)
        peak = np.max(np.abs(s))
        if peak == 0.0:
            raise InputError(f"shape {shape!r} vanishes on the grid")
        return s / peak
    if kind == "random":
        parts = rest.split(":")
        if len(parts) != 1 or parts[0] == "":
            raise InputError(f"shape {shape!r}: expected random:SEED")
        return random_shape(_integer(shape, parts[0], "SEED"), x)
    if kind == "file":
        arr = _load_file(shape, rest, len(x))
        peak = np.max(np.abs(arr))
        if peak == 0.0:
            raise InputError(f"shape {shape!r}: the array is identically zero")
        return arr / peak
    raise InputError(f"unknown shape {shape!r}; expected const, sin:M, random:SEED or file:PATH.npy")


def initial_condition(spec: str, x: np.ndarray) -> np.ndarray:
    """u(x, 0) on the grid ``x`` from ``const:A``, ``sin:M:A``, ``random:SEED:A`` or ``file:PATH.npy``."""
    if not isinstance(spec, str):
        raise InputError(f"initial condition must be a string spec, got {spec!r}")
    kind, _, rest = spec.partition(":")
    x = np.asarray(x, dtype=float)
    if kind == "file":
        return _load_file(spec, rest, len(x))
    if kind == "const":
        if rest == "" or ":" in rest:
            raise InputError(f"initial condition {spec!r}: expected const:A")
        return np.full_like(x, _number(spec, rest, "A"))
    if kind == "sin":
        parts = rest.split(":")
        if len(parts) != 2:
            raise InputError(f"initial condition {spec!r}: expected sin:M:A")
        return _number(spec, parts[1], "A") * np.sin(_number(spec, parts[0], "M") * np.pi * x)
    if kind == "random":
        parts = rest.split(":")
        if len(parts) != 2:
            raise InputError(f"initial condition {spec!r}: expected random:SEED:A")
        return _number(spec, parts[1], "A") * random_shape(_integer(spec, parts[0], "SEED"), x)
    raise InputError(f"unknown initial condition {spec!r}; expected const:A, sin:M:A, random:SEED:A or file:PATH.npy")
