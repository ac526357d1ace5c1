"""Safe checkpoints: safetensors weights plus a JSON sidecar; nothing is ever unpickled.

A checkpoint is a directory::

    MODEL/model.json           sidecar: format, architecture, input layout, provenance,
                               sha256 of the weights file
    MODEL/weights.safetensors  the DeepONet's state_dict (float32)
    MODEL/train_state.*        optional: optimiser / scheduler state for ``--resume``

:func:`load_model` checks, in order: the sidecar parses and names this format; every field
satisfies the schema of :func:`validate_sidecar` (types, ranges, the plant spec through the
safe expression parser) before any is used; the architecture is valid; the weights file is a plain name inside the directory; its sha256
matches the sidecar (so corruption and truncation are caught before parsing); the
safetensors header parses; the tensor names, shapes and dtypes are exactly those of the
architecture; every value is finite.  Each failure is a ``ValueError`` saying which.

Every file of a checkpoint is read by :func:`read_regular`: opened without blocking and
checked on the open descriptor to be a regular file under a size cap before a byte is read,
so a symlink to ``/dev/zero`` or ``/dev/urandom`` (or a FIFO) is refused at once instead of
being hashed forever.

:func:`network_identity` is the one identity of a network (certificates, ROA keys, Dask
workers): the sha256 of the weights bytes together with every architecture field the loader
builds the function from (:data:`IDENTITY_FIELDS`); :func:`weights_sha256` is the weights'
sha256 alone, as the sidecar records it.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import pathlib
import platform
import re
import stat

import numpy as np
import torch

from ..errors import InputError
from .model import DeepONet, ModelConfig, OperatorModel, count_parameters

FORMAT = "workbench-deeponet"
FORMAT_VERSION = 1
SIDECAR = "model.json"
WEIGHTS = "weights.safetensors"
STATE = "train_state.safetensors"
STATE_JSON = "train_state.json"
_MAX_JSON = 50 * 2**20
_BETA_PARAM_RANGE = re.compile(r"beta_param:[A-Za-z][A-Za-z0-9_]{0,31}")  # a --beta formula's parameter


def versions() -> dict:
    import safetensors

    try:
        from importlib.metadata import version

        wb = version("workbench")
    except Exception:  # not installed: running from the source tree
        wb = "source"
    return {
        "python": platform.python_version(),
        "torch": torch.__version__,
        "numpy": np.__version__,
        "safetensors": safetensors.__version__,
        "workbench": wb,
    }


# Size caps of the files a checkpoint is made of (checked before a byte is read).
_MAX_WEIGHT_BYTES = 8 * 100_000_000 + (64 << 20)  # _MAX_PARAMETERS float64 values plus a header
_MAX_STATE_BYTES = 4 * _MAX_WEIGHT_BYTES  # training state: weights, two Adam moments, steps


def read_regular(path, what: str, max_bytes: int) -> bytes:
    """The bytes of ``path``, which must be a regular file of at most ``max_bytes``.

    The file is opened without blocking (a FIFO cannot stall the open), then checked with
    ``fstat`` on the open descriptor (so a symlink swapped after a check cannot matter):
    anything else than a regular file (``/dev/zero``, ``/dev/urandom``, a FIFO, a socket, a
    folder) and any file over the cap is an :class:`InputError` naming ``what`` before a byte is
    read; a missing file is ``FileNotFoundError``.  Never blocks, never reads without bound.
    """
    path = pathlib.Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        raise FileNotFoundError(f"{what}: {path} does not exist") from None
    except IsADirectoryError:
        raise InputError(f"{what}: {path} is a folder, expected a regular file") from None
    except NotADirectoryError:
        raise InputError(f"{what}: {path}: {path.parent} is not a folder (expected a checkpoint folder)") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file (a device, FIFO or socket)"
            raise InputError(f"{what}: {path} is {kind}; expected a regular file")
        if st.st_size > max_bytes:
            raise InputError(f"{what}: {path} is {st.st_size} bytes, more than the {max_bytes} a {what} may have")
        chunks, total = [], 0
        while True:
            chunk = os.read(fd, min(1 << 24, max_bytes + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > max_bytes:  # the file grew while being read
                raise InputError(f"{what}: {path} is more than the {max_bytes} bytes a {what} may have")
        return b"".join(chunks)
    finally:
        os.close(fd)


def sha256_file(path: pathlib.Path, what: str = "file", max_bytes: int = _MAX_STATE_BYTES) -> str:
    """sha256 of a regular file of at most ``max_bytes`` (see :func:`read_regular`)."""
    return hashlib.sha256(read_regular(path, what, max_bytes)).hexdigest()


def _dir_of(path) -> pathlib.Path:
    p = pathlib.Path(path)
    if p.name == SIDECAR or p.name == WEIGHTS:
        return p.parent
    return p


def read_json(path: pathlib.Path, what: str) -> dict:
    """Parse a JSON object from ``path`` (size-limited), or raise an InputError naming ``what``.

    Parsed by :func:`workbench.strict_json.loads`: duplicate keys, ``NaN`` / ``Infinity``
    literals, nesting too deep for the parser and integers too long to convert are refused as
    bad input.
    """
    from ..strict_json import loads

    raw = read_regular(path, what, _MAX_JSON)
    obj = loads(raw, f"{what}: {path}")  # duplicate keys and NaN refused
    if not isinstance(obj, dict):
        raise InputError(f"{what}: {path} must hold a JSON object")
    return obj


# ---------------------------------------------------------------------------
# The sidecar's schema: checked in full before any field is used
# ---------------------------------------------------------------------------

_MAX_WIDTH = 1 << 16
_MAX_LAYERS = 64
_MAX_GRID = 10_000
_MAX_PARAMETERS = 100_000_000
_MAX_DRAWS = 10_000_000
_MAX_TEXT = 4096
_MAX_DEPTH = 32


class _Schema:
    """Small typed checks; each failure names the sidecar field and what was expected."""

    def __init__(self, where):
        self.where = where

    def fail(self, field: str, expected: str, got) -> InputError:
        shown = json.dumps(got, allow_nan=True)[:80] if _jsonable(got) else type(got).__name__
        return InputError(f"model sidecar {self.where}: {field} must be {expected}, got {shown}")

    def integer(self, obj, field, lo=None, hi=None):
        if isinstance(obj, bool) or not isinstance(obj, int) or (lo is not None and obj < lo) or \
                (hi is not None and obj > hi):
            rng = f" in [{lo}, {hi}]" if lo is not None and hi is not None else (f" >= {lo}" if lo is not None else "")
            raise self.fail(field, f"an integer{rng}", obj)
        return obj

    def number(self, obj, field, allow_none=False):
        if obj is None and allow_none:
            return obj
        if isinstance(obj, bool) or not isinstance(obj, (int, float)) or not math.isfinite(obj):
            raise self.fail(field, "a finite number" + (" or null" if allow_none else ""), obj)
        return obj

    def boolean(self, obj, field):
        if not isinstance(obj, bool):
            raise self.fail(field, "true or false", obj)
        return obj

    def text(self, obj, field, choices=None, max_len=_MAX_TEXT):
        if not isinstance(obj, str) or len(obj) > max_len or (choices is not None and obj not in choices):
            expected = f"one of {sorted(choices)}" if choices is not None else f"a string of at most {max_len} characters"
            raise self.fail(field, expected, obj)
        return obj

    def mapping(self, obj, field, allowed=None, required=()):
        if not isinstance(obj, dict):
            raise self.fail(field, "a JSON object", obj)
        if allowed is not None:
            extra = sorted(set(obj) - set(allowed))
            if extra:
                raise self.fail(field, f"an object with keys among {sorted(allowed)}", extra)
        missing = [k for k in required if k not in obj]
        if missing:
            raise self.fail(field, f"an object with keys {list(required)}", f"missing {missing}")
        return obj

    def sequence(self, obj, field, lo, hi):
        if not isinstance(obj, list) or not lo <= len(obj) <= hi:
            raise self.fail(field, f"a list of {lo} to {hi} entries", obj)
        return obj

    def pair(self, obj, field):
        self.sequence(obj, field, 2, 2)
        a, b = (self.number(v, f"{field}[{i}]") for i, v in enumerate(obj))
        if a > b:
            raise self.fail(field, "[low, high] with low <= high", obj)
        return obj

    def plant_spec(self, obj, field):
        self.text(obj, field)
        if obj == "chebyshev":
            return obj
        from .. import plants

        try:
            plants.from_spec(obj)  # expressions go through the safe parser, never evaluated
        except (InputError, TypeError, ValueError) as exc:
            raise InputError(f"model sidecar {self.where}: {field} is not a valid plant spec: {exc}") from None
        return obj

    def plain(self, obj, field, depth=0):
        """Any JSON value of bounded depth with finite numbers (data only; never interpreted)."""
        if depth > _MAX_DEPTH:
            raise self.fail(field, f"JSON nested at most {_MAX_DEPTH} deep", "deeper")
        if isinstance(obj, dict):
            for k, v in obj.items():
                self.plain(v, f"{field}.{k}", depth + 1)
        elif isinstance(obj, list):
            for i, v in enumerate(obj):
                self.plain(v, f"{field}[{i}]", depth + 1)
        elif isinstance(obj, float) and not math.isfinite(obj):
            raise self.fail(field, "a finite number", obj)
        return obj


def _jsonable(v) -> bool:
    try:
        json.dumps(v)
        return True
    except (TypeError, ValueError, RecursionError):
        return False


def validate_sidecar(side: dict, where="model.json") -> dict:
    """Check a checkpoint sidecar against the format's schema; InputError naming the field.

    Every field the workbench reads is typed and range-checked here, before any is used:
    the architecture (layer sizes bounded, so a sidecar cannot ask for terabytes), the
    weights entry (a plain file name and a sha256), the input layout, the data and training
    configuration (the plant spec through the safe expression parser), provenance.  Unknown
    extra fields are allowed as plain JSON data (finite numbers, bounded depth).
    """
    S = _Schema(where)
    S.mapping(side, "the sidecar", required=("format", "format_version", "architecture", "weights"))
    S.text(side["format"], "format", choices={FORMAT})
    S.integer(side["format_version"], "format_version", FORMAT_VERSION, FORMAT_VERSION)
    arch = S.mapping(side["architecture"], "architecture",
                     allowed={"branch", "trunk", "activation", "grid", "nu_index", "output_reversed"},
                     required=("branch", "trunk", "activation", "grid"))
    from .model import ACTIVATIONS

    sizes = {}
    for part in ("branch", "trunk"):
        S.sequence(arch[part], f"architecture.{part}", 2, _MAX_LAYERS)
        sizes[part] = [S.integer(v, f"architecture.{part}[{i}]", 1, _MAX_WIDTH) for i, v in enumerate(arch[part])]
    n_params = sum(a * b + b for part in sizes.values() for a, b in zip(part[:-1], part[1:]))
    if n_params > _MAX_PARAMETERS:
        raise S.fail("architecture", f"a network of at most {_MAX_PARAMETERS} parameters", f"{n_params} parameters")
    S.text(arch["activation"], "architecture.activation", choices=set(ACTIVATIONS))
    S.sequence(arch["grid"], "architecture.grid", 2, _MAX_GRID)
    for i, v in enumerate(arch["grid"]):
        S.number(v, f"architecture.grid[{i}]")
    if "nu_index" in arch:
        S.integer(arch["nu_index"], "architecture.nu_index", 0, len(arch["grid"]))
    if "output_reversed" in arch:
        S.boolean(arch["output_reversed"], "architecture.output_reversed")
    if "parameters" in side:
        S.integer(side["parameters"], "parameters", 0, _MAX_PARAMETERS)
    w = S.mapping(side["weights"], "weights", allowed={"file", "sha256", "dtype"}, required=("file", "sha256"))
    S.text(w["file"], "weights.file", max_len=255)
    if not (isinstance(w["sha256"], str) and len(w["sha256"]) == 64 and all(c in "0123456789abcdef" for c in w["sha256"])):
        raise S.fail("weights.sha256", "64 lower-case hexadecimal digits", w["sha256"])
    if "dtype" in w:
        S.text(w["dtype"], "weights.dtype", choices={"float32", "float64"})
    if "versions" in side:
        for k, v in S.mapping(side["versions"], "versions").items():
            S.text(v, f"versions.{k}", max_len=200)
    if "input_layout" in side:
        lay = S.mapping(side["input_layout"], "input_layout", allowed={"name", "nu_index", "output_reversed"})
        if "name" in lay:
            S.text(lay["name"], "input_layout.name", max_len=100)
        if "nu_index" in lay:
            S.integer(lay["nu_index"], "input_layout.nu_index", 0, _MAX_GRID)
        if "output_reversed" in lay:
            S.boolean(lay["output_reversed"], "input_layout.output_reversed")
    if "data" in side:
        data = S.mapping(side["data"], "data")
        if "config" in data:
            _validate_data_config(S, data["config"])
        if "hash" in data:
            S.text(data["hash"], "data.hash", max_len=200)
        if "target_error" in data and data["target_error"] is not None:
            for k, v in S.mapping(data["target_error"], "data.target_error").items():
                S.number(v, f"data.target_error.{k}", allow_none=True)
        for k in ("n_train", "n_test"):
            if k in data:
                S.integer(data[k], f"data.{k}", 0, _MAX_DRAWS)
        S.plain(data, "data")
    if "plant_family" in side:
        S.plant_spec(side["plant_family"], "plant_family")
    if "family" in side:
        from .family import FAMILY_KEYS, FamilyRange

        fam = S.mapping(side["family"], "family", allowed={*FAMILY_KEYS, "B_nu"},
                        required=("plant", "parameter", "range", "fixed", "B_nu"))
        FamilyRange.from_json({k: fam[k] for k in FAMILY_KEYS if k in fam}, f"{where}: family")
        S.number(fam["B_nu"], "family.B_nu")
    if "training_ranges" in side:
        from .family import RANGE_FAMILIES

        known = {"nu", *(k for params in RANGE_FAMILIES.values() for k in params)}
        tr = S.mapping(side["training_ranges"], "training_ranges")
        extra = sorted(k for k in tr if k not in known and not _BETA_PARAM_RANGE.fullmatch(k))
        if extra:
            raise S.fail("training_ranges", f"an object with keys among {sorted(known)} or beta_param:NAME", extra)
        for k, v in tr.items():
            S.pair(v, f"training_ranges.{k}")
    if "seed" in side:
        S.integer(side["seed"], "seed")
    if "result" in side:
        for k, v in S.mapping(side["result"], "result").items():
            S.number(v, f"result.{k}", allow_none=True)
    if "source" in side:
        src = S.mapping(side["source"], "source")
        for k, v in src.items():
            S.text(v, f"source.{k}", max_len=1000)
    for key in side:
        S.plain(side[key], key)
    return side


def _validate_data_config(S: _Schema, cfg) -> None:
    fields = {"family", "gamma_range", "n_gamma", "amplitude", "nu_range", "n_nu", "grid", "targets", "seed"}
    S.mapping(cfg, "data.config", allowed=fields)
    if "family" in cfg:
        S.plant_spec(cfg["family"], "data.config.family")
    for k in ("gamma_range", "nu_range"):
        if k in cfg:
            S.pair(cfg[k], f"data.config.{k}")
    for k in ("n_gamma", "n_nu"):
        if k in cfg:
            S.integer(cfg[k], f"data.config.{k}", 1, _MAX_DRAWS)
    if "amplitude" in cfg:
        S.number(cfg["amplitude"], "data.config.amplitude")
    if "grid" in cfg:
        S.sequence(cfg["grid"], "data.config.grid", 2, _MAX_GRID)
        for i, v in enumerate(cfg["grid"]):
            S.number(v, f"data.config.grid[{i}]")
    if "targets" in cfg:
        S.text(cfg["targets"], "data.config.targets", choices={"solver", "notebook"})
    if "seed" in cfg:
        S.integer(cfg["seed"], "data.config.seed")


def write_json(path: pathlib.Path, obj: dict) -> None:
    """Write ``obj`` to ``path`` whole or not at all (:mod:`workbench.atomic_write`)."""
    from ..atomic_write import write_text

    write_text(path, json.dumps(obj, indent=1, allow_nan=False) + "\n", "checkpoint file")


def save_tensors(path: pathlib.Path, tensors: dict[str, torch.Tensor]) -> str:
    """Write tensors with safetensors (atomically); returns the file's sha256."""
    from safetensors.torch import save

    from ..atomic_write import write_bytes

    write_bytes(path, save({k: v.detach().contiguous().cpu() for k, v in tensors.items()}), "checkpoint file")
    return sha256_file(path)


def load_tensors(path: pathlib.Path, sha256: str | None, what: str,
                 max_bytes: int = _MAX_STATE_BYTES) -> dict[str, torch.Tensor]:
    """Read a safetensors file after checking its sha256; ValueError on any corruption."""
    return _load_tensors(path, sha256, what, max_bytes)[0]


def _load_tensors(path: pathlib.Path, sha256: str | None, what: str,
                  max_bytes: int = _MAX_STATE_BYTES) -> tuple[dict[str, torch.Tensor], str]:
    """(tensors, sha256 of the bytes read): the file is read once (a regular file under the
    cap), hashed and parsed from the same bytes."""
    from safetensors.torch import load as load_bytes

    raw = read_regular(path, what, max_bytes)
    got = hashlib.sha256(raw).hexdigest()
    if sha256 is not None and got != sha256:
        raise InputError(
            f"{what}: {path} is corrupt or does not belong to this sidecar (sha256 {got[:16]}…, expected {sha256[:16]}…)"
        )
    try:
        return load_bytes(raw), got
    except Exception as exc:  # safetensors raises SafetensorError and others on bad headers
        raise InputError(f"{what}: {path} is not a readable safetensors file ({exc})") from None


def save_model(model: OperatorModel, path, extra: dict | None = None) -> pathlib.Path:
    """Write ``model`` as a checkpoint directory; returns the directory."""
    d = _dir_of(path)
    d.mkdir(parents=True, exist_ok=True)
    state = {k: v.to(torch.float32) for k, v in model.net.state_dict().items()}
    digest = save_tensors(d / WEIGHTS, state)
    sidecar = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "architecture": model.config.to_json(),
        "parameters": count_parameters(model.net),
        "weights": {"file": WEIGHTS, "sha256": digest, "dtype": "float32"},
        "versions": versions(),
        **{k: v for k, v in model.metadata.items() if k not in ("architecture", "weights", "format", "format_version")},
        **(extra or {}),
    }
    write_json(d / SIDECAR, sidecar)
    return d


def _check_state(state: dict[str, torch.Tensor], net: DeepONet, where: pathlib.Path) -> None:
    expected = net.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    if missing or unexpected:
        raise InputError(
            f"weights {where} do not match the architecture: missing {missing[:5]}, unexpected {unexpected[:5]}"
        )
    for name, ref in expected.items():
        t = state[name]
        if tuple(t.shape) != tuple(ref.shape):
            raise InputError(f"weights {where}: {name} has shape {tuple(t.shape)}, architecture needs {tuple(ref.shape)}")
        if t.dtype not in (torch.float32, torch.float64):
            raise InputError(f"weights {where}: {name} has dtype {t.dtype}, expected float32 or float64")
        if not torch.all(torch.isfinite(t)):
            raise InputError(f"weights {where}: {name} contains NaN or inf")


def weights_sha256(path) -> str:
    """The weights sha256 a checkpoint's sidecar records (:func:`load_model` checks the weights
    file against it).  It covers the weights only: a network's identity is
    :func:`network_identity`."""
    d = _dir_of(path)
    side = validate_sidecar(read_json(d / SIDECAR, "model sidecar"), d / SIDECAR)
    return side["weights"]["sha256"]


IDENTITY_VERSION = 1
# The sidecar fields that make up the function a checkpoint computes: every field
# :meth:`ModelConfig.from_json` reads to build the network (layer sizes, activation, sensor
# grid = output points, where ν enters the branch input, whether the trunk coordinate is
# reversed).  Nothing else of the sidecar reaches :func:`load_model`'s network or
# :meth:`OperatorModel.predict`: training metadata (data, seed, history, versions, result,
# plant_family, training_ranges, input_layout — the last a description of the same layout)
# does not change the function and is not part of the identity.
IDENTITY_FIELDS = ("branch", "trunk", "activation", "grid", "nu_index", "output_reversed")


def _identity(weights_digest: str, config: ModelConfig) -> str:
    arch = config.to_json()
    assert set(arch) == set(IDENTITY_FIELDS), "ModelConfig grew a field: add it to IDENTITY_FIELDS"
    canon = json.dumps({"architecture": {k: arch[k] for k in IDENTITY_FIELDS}, "format": FORMAT,
                        "identity_version": IDENTITY_VERSION, "weights_sha256": weights_digest},
                       sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canon.encode("utf-8")).hexdigest()


def network_identity(path_or_model) -> str:
    """The one identity of a network (64 hex digits): what certificates, ROA keys and Dask
    workers compare.

    sha256 of a canonical JSON (sorted keys, no spaces) of: the sha256 of the weights file's
    bytes, the architecture fields :data:`IDENTITY_FIELDS` as the loader normalises them
    (:meth:`ModelConfig.to_json`: ints, floats, a bool), the format name and
    :data:`IDENTITY_VERSION`.  Two checkpoints have the same identity iff they have the same
    weights bytes and build the same function; editing ``architecture.activation`` or
    ``output_reversed`` in ``model.json`` changes it, editing training metadata does not.

    ``path_or_model``: a checkpoint directory or its ``model.json`` (the sidecar is validated
    in full, the weights file must be a regular file under the size cap and match the sidecar's
    sha256 — so the identity is never that of a checkpoint :func:`load_model` would refuse), or
    an :class:`OperatorModel` (then the weights are its float32 state as :func:`save_model`
    would write them: the identity of a model equals that of its checkpoint written by
    :func:`save_model`; a checkpoint stored in float64 by another tool differs from its loaded,
    float32 model).
    """
    if isinstance(path_or_model, OperatorModel):
        from safetensors.torch import save as to_bytes

        state = {k: v.detach().to(torch.float32).contiguous().cpu() for k, v in path_or_model.net.state_dict().items()}
        return _identity(hashlib.sha256(to_bytes(state)).hexdigest(), path_or_model.config)
    if not isinstance(path_or_model, (str, os.PathLike)):
        raise InputError(f"network_identity: expected a checkpoint path or an OperatorModel, "
                         f"got {type(path_or_model).__name__}")
    d = _dir_of(path_or_model)
    side, config, weights = _sidecar(d)
    got = sha256_file(weights, "model weights", _MAX_WEIGHT_BYTES)
    if got != side["weights"]["sha256"]:
        raise InputError(f"model weights: {weights} is corrupt or does not belong to this sidecar (sha256 {got[:16]}…, "
                         f"expected {side['weights']['sha256'][:16]}…)")
    return _identity(got, config)


def _sidecar(d: pathlib.Path) -> tuple[dict, ModelConfig, pathlib.Path]:
    """(validated sidecar, its ModelConfig, the weights path) of checkpoint directory ``d``."""
    sidecar = read_json(d / SIDECAR, "model sidecar")
    if sidecar.get("format") != FORMAT:
        raise InputError(f"model sidecar {d / SIDECAR}: format must be {FORMAT!r}, got {str(sidecar.get('format'))[:80]!r}")
    if sidecar.get("format_version") != FORMAT_VERSION:
        raise InputError(f"model sidecar: format_version {str(sidecar.get('format_version'))[:40]!r} is not supported "
                         f"(expected {FORMAT_VERSION})")
    validate_sidecar(sidecar, d / SIDECAR)
    try:
        config = ModelConfig.from_json(sidecar.get("architecture"))
    except (TypeError, ValueError) as exc:
        raise InputError(f"model sidecar {d / SIDECAR}: bad architecture: {exc}") from None
    w = sidecar.get("weights")
    if not isinstance(w, dict) or not isinstance(w.get("file"), str) or not isinstance(w.get("sha256"), str):
        raise InputError("model sidecar: 'weights' must give 'file' and 'sha256'")
    name = w["file"]
    if pathlib.PurePath(name).name != name or name in ("", ".", ".."):
        raise InputError(f"model sidecar: weights file must be a plain file name inside the checkpoint, got {name!r}")
    return sidecar, config, d / name


def load_model(path) -> OperatorModel:
    """Load a checkpoint directory (or its model.json); never runs pickled code.

    Returns an :class:`OperatorModel` whose ``grid`` is the x points it outputs on and
    whose ``predict(beta, nu)`` is one batched float64 forward call.
    """
    d = _dir_of(path)
    sidecar, config, weights = _sidecar(d)
    state = load_tensors(weights, sidecar["weights"]["sha256"], "model weights", _MAX_WEIGHT_BYTES)
    net = DeepONet(config)
    _check_state(state, net, weights)
    net.load_state_dict({k: v.to(torch.float32) for k, v in state.items()}, strict=True)
    net.eval()
    metadata = {k: v for k, v in sidecar.items() if k not in ("format", "format_version", "architecture", "weights")}
    model = OperatorModel(config, net, metadata)
    model.source = d  # its folder: the certificates next to it say which inference arithmetic is covered
    return model


# ---------------------------------------------------------------------------
# Training state (for resume): tensors in safetensors, the rest in JSON
# ---------------------------------------------------------------------------


def save_train_state(directory, net: DeepONet, optimizer: torch.optim.Optimizer, scheduler, info: dict) -> None:
    d = pathlib.Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    tensors = {f"net.{k}": v for k, v in net.state_dict().items()}
    opt = optimizer.state_dict()
    per_param: dict[str, list[str]] = {}
    for pid, st in opt["state"].items():
        names = []
        for key, val in st.items():
            tensors[f"opt.{pid}.{key}"] = torch.as_tensor(val)
            names.append(key)
        per_param[str(pid)] = names
    digest = save_tensors(d / STATE, tensors)
    write_json(
        d / STATE_JSON,
        {
            "format": FORMAT + "-train-state",
            "sha256": digest,
            "param_groups": opt["param_groups"],
            "optimizer_state_keys": per_param,
            "scheduler": scheduler.state_dict(),
            **info,
        },
    )


def load_train_state(directory, net: DeepONet, optimizer: torch.optim.Optimizer, scheduler) -> dict:
    """Restore net, optimiser and scheduler in place; returns the JSON info (epoch, history, …)."""
    d = pathlib.Path(directory)
    info = read_json(d / STATE_JSON, "training state")
    if info.get("format") != FORMAT + "-train-state":
        raise InputError(f"training state {d / STATE_JSON}: not a workbench training state")
    tensors = load_tensors(d / STATE, info.get("sha256"), "training state")
    net_state = {k[4:]: v for k, v in tensors.items() if k.startswith("net.")}
    _check_state(net_state, net, d / STATE)
    net.load_state_dict(net_state, strict=True)
    state = {}
    keys = info.get("optimizer_state_keys")
    if not isinstance(keys, dict):
        raise InputError("training state: optimizer_state_keys missing")
    for pid, names in keys.items():
        state[int(pid)] = {}
        for key in names:
            t = tensors.get(f"opt.{pid}.{key}")
            if t is None:
                raise InputError(f"training state: optimiser tensor opt.{pid}.{key} missing")
            state[int(pid)][key] = t
    try:
        optimizer.load_state_dict({"state": state, "param_groups": info["param_groups"]})
        scheduler.load_state_dict(info["scheduler"])
    except (KeyError, ValueError, TypeError) as exc:
        raise InputError(f"training state {d}: does not fit this optimiser/scheduler ({exc})") from None
    return info

