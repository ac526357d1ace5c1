"""Safe checkpoints: safetensors weights plus a JSON sidecar; nothing is ever unpickled.

A checkpoint is a directory::

    MODEL/model.json           sidecar: format, architecture, input layout, provenance,
                               sha256 of the weights file
    MODEL/weights.safetensors  the DeepONet's state_dict (float32)
    MODEL/train_state.*        optional: optimiser / scheduler state for ``--resume``

:func:`load_model` checks, in order: the sidecar parses and names this format; the
architecture is valid; the weights file is a plain name inside the directory; its sha256
matches the sidecar (so corruption and truncation are caught before parsing); the
safetensors header parses; the tensor names, shapes and dtypes are exactly those of the
architecture; every value is finite.  Each failure is a ``ValueError`` saying which.
"""

from __future__ import annotations

import hashlib
import json
import os
import pathlib
import platform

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


def sha256_file(path: pathlib.Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _dir_of(path) -> pathlib.Path:
    p = pathlib.Path(path)
    if p.name == SIDECAR or p.name == WEIGHTS:
        return p.parent
    return p


def read_json(path: pathlib.Path, what: str) -> dict:
    """Parse a JSON object from ``path`` (size-limited), or raise a ValueError naming ``what``."""
    if not path.is_file():
        raise FileNotFoundError(f"{what}: {path} does not exist")
    if path.stat().st_size > _MAX_JSON:
        raise InputError(f"{what}: {path} is larger than {_MAX_JSON} bytes; not a sidecar")
    try:
        obj = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{what}: {path} is not valid JSON ({exc})") from None
    if not isinstance(obj, dict):
        raise InputError(f"{what}: {path} must hold a JSON object")
    return obj


def write_json(path: pathlib.Path, obj: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def save_tensors(path: pathlib.Path, tensors: dict[str, torch.Tensor]) -> str:
    """Write tensors with safetensors (atomically); returns the file's sha256."""
    from safetensors.torch import save_file

    tmp = path.with_name(path.name + ".tmp")
    save_file({k: v.detach().contiguous().cpu() for k, v in tensors.items()}, str(tmp))
    os.replace(tmp, path)
    return sha256_file(path)


def load_tensors(path: pathlib.Path, sha256: str | None, what: str) -> dict[str, torch.Tensor]:
    """Read a safetensors file after checking its sha256; ValueError on any corruption."""
    from safetensors.torch import load_file

    if not path.is_file():
        raise FileNotFoundError(f"{what}: {path} does not exist")
    if sha256 is not None:
        got = sha256_file(path)
        if got != sha256:
            raise InputError(
                f"{what}: {path} is corrupt or does not belong to this sidecar (sha256 {got[:16]}…, expected {sha256[:16]}…)"
            )
    try:
        return load_file(str(path))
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


def load_model(path) -> OperatorModel:
    """Load a checkpoint directory (or its model.json); never runs pickled code.

    Returns an :class:`OperatorModel` whose ``grid`` is the x points it outputs on and
    whose ``predict(beta, nu)`` is one batched float64 forward call.
    """
    d = _dir_of(path)
    sidecar = read_json(d / SIDECAR, "model sidecar")
    if sidecar.get("format") != FORMAT:
        raise InputError(f"model sidecar {d / SIDECAR}: format must be {FORMAT!r}, got {sidecar.get('format')!r}")
    if sidecar.get("format_version") != FORMAT_VERSION:
        raise InputError(f"model sidecar: format_version {sidecar.get('format_version')!r} is not supported (expected {FORMAT_VERSION})")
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
    state = load_tensors(d / name, w["sha256"], "model weights")
    net = DeepONet(config)
    _check_state(state, net, d / name)
    net.load_state_dict({k: v.to(torch.float32) for k, v in state.items()}, strict=True)
    net.eval()
    metadata = {k: v for k, v in sidecar.items() if k not in ("format", "format_version", "architecture", "weights")}
    return OperatorModel(config, net, metadata)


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

