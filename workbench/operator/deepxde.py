"""Import of DeepXDE ``DeepONetCartesianProd`` (PyTorch backend) state_dicts, without DeepXDE.

What such a state_dict holds: ``b`` (a scalar; ``b.0`` from DeepXDE 1.11 on, when ``b``
became a ParameterList), ``branch.linears.{i}.{weight,bias}`` and
``trunk.linears.{i}.{weight,bias}``.  DeepXDE's FNN applies the activation after every
layer but its last; ``DeepONetCartesianProd`` then applies it once more to the trunk's
output and returns ``einsum("bi,ni->bn", branch, act(trunk)) + b``.
:class:`workbench.operator.model.DeepONet` is that forward pass, so importing is
renaming ``b.0`` → ``b`` and reading the layer sizes off the weight shapes.

The file is read with ``torch.load(..., weights_only=True)``: a pickle that would build
any object other than tensors and plain containers is refused by torch's restricted
unpickler before it can run.  A full DeepXDE checkpoint (``model.save``:
``{"model_state_dict": …, "optimizer_state_dict": …}``) is accepted too.

Layouts (the sidecar records which):

* ``paper-notebook``: the published notebook — sensors and trunk points
  x = linspace(0.01, 1, 100), ν inserted *before the last entry* of the branch input, and
  targets ``np.flip(kappa)``, so the network at trunk point s_j returns k(s_{101-j});
  the imported model has ``output_reversed=True`` and ``predict`` flips back.
* ``paper-notebook-unflipped``: the same inputs, outputs in natural order.
"""

from __future__ import annotations

import io
import pathlib
import pickle
import re
from collections.abc import Mapping

import torch

from ..errors import InputError
from .model import ACTIVATIONS, DeepONet, ModelConfig, OperatorModel, paper_grid

LAYOUTS = {
    "paper-notebook": {"nu_index": 99, "output_reversed": True},
    "paper-notebook-unflipped": {"nu_index": 99, "output_reversed": False},
}
_KEY = re.compile(r"^(branch|trunk)\.linears\.(\d+)\.(weight|bias)$")


def _mlp_sizes(state: Mapping[str, torch.Tensor], part: str) -> tuple[int, ...]:
    layers: dict[int, dict[str, torch.Tensor]] = {}
    for key, t in state.items():
        m = _KEY.match(key)
        if m and m.group(1) == part:
            layers.setdefault(int(m.group(2)), {})[m.group(3)] = t
    if not layers:
        raise InputError(f"state_dict has no {part}.linears.* tensors")
    if sorted(layers) != list(range(len(layers))):
        raise InputError(f"state_dict {part} layers must be numbered 0..{len(layers) - 1}, got {sorted(layers)}")
    sizes: list[int] = []
    for i in range(len(layers)):
        w, b = layers[i].get("weight"), layers[i].get("bias")
        if w is None or b is None:
            raise InputError(f"state_dict is missing {part}.linears.{i}.{'weight' if w is None else 'bias'}")
        if w.ndim != 2 or b.ndim != 1 or b.shape[0] != w.shape[0]:
            raise InputError(f"{part}.linears.{i}: weight {tuple(w.shape)} and bias {tuple(b.shape)} do not form a Linear layer")
        if sizes and sizes[-1] != w.shape[1]:
            raise InputError(f"{part}.linears.{i} takes {w.shape[1]} inputs but the previous layer gives {sizes[-1]}")
        if not sizes:
            sizes.append(int(w.shape[1]))
        sizes.append(int(w.shape[0]))
    return tuple(sizes)


def convert_state_dict(state: Mapping, layout: str = "paper-notebook", activation: str = "relu") -> OperatorModel:
    """Build an :class:`OperatorModel` from a DeepXDE ``DeepONetCartesianProd`` state_dict."""
    if layout not in LAYOUTS:
        raise InputError(f"--layout must be one of {sorted(LAYOUTS)}, got {layout!r}")
    if activation not in ACTIVATIONS:
        raise InputError(f"--activation must be one of {ACTIVATIONS}, got {activation!r}")
    if not isinstance(state, Mapping):
        raise InputError(f"expected a state_dict (a mapping of names to tensors), got {type(state).__name__}")
    if "model_state_dict" in state and isinstance(state["model_state_dict"], Mapping):
        state = state["model_state_dict"]
    bad = [k for k, v in state.items() if not isinstance(k, str) or not isinstance(v, torch.Tensor)]
    if bad:
        raise InputError(f"state_dict entries must be tensors keyed by name; offending keys {[str(k)[:40] for k in bad[:5]]}")
    prefix = None
    if state and all(k.startswith("module.") for k in state):  # saved from DataParallel / DDP
        prefix = "module."
        state = {k[len(prefix):]: v for k, v in state.items()}
    not_real = [f"{k} ({v.dtype})" for k, v in state.items() if not v.is_floating_point()]
    if not_real:
        raise InputError(f"state_dict tensors must be real floating point; refused {', '.join(sorted(not_real)[:5])}")
    dtypes = sorted({str(v.dtype).replace("torch.", "") for v in state.values()})
    b_keys = [k for k in state if k == "b" or re.fullmatch(r"b\.\d+", k)]
    if b_keys not in (["b"], ["b.0"]):
        raise InputError(f"expected one scalar bias 'b' or 'b.0' (single-output DeepONet), found {sorted(b_keys)}")
    b = state[b_keys[0]]
    if b.numel() != 1:
        raise InputError(f"bias {b_keys[0]} must be a scalar, got shape {tuple(b.shape)}")
    unexpected = [k for k in state if k not in b_keys and not _KEY.match(k)]
    if unexpected:
        raise InputError(f"state_dict has keys a DeepONetCartesianProd does not: {sorted(unexpected)[:5]}")
    branch, trunk = _mlp_sizes(state, "branch"), _mlp_sizes(state, "trunk")
    grid = paper_grid()
    if branch[0] != grid.size + 1:
        raise InputError(f"layout {layout!r} needs a branch input of {grid.size + 1} (100 β samples + ν), got {branch[0]}")
    config = ModelConfig(
        branch=branch, trunk=trunk, activation=activation, grid=tuple(grid.tolist()), **LAYOUTS[layout]
    )
    net = DeepONet(config)
    ours = {k: v for k, v in state.items() if k not in b_keys}
    ours["b"] = b.reshape(())
    for k, v in ours.items():
        if not torch.all(torch.isfinite(v)):
            raise InputError(f"state_dict tensor {k} contains NaN or inf")
    net.load_state_dict({k: v.detach().to(torch.float32) for k, v in ours.items()}, strict=True)
    net.eval()
    meta = {
        "input_layout": {"name": layout, **LAYOUTS[layout]},
        "source": {"kind": "deepxde-DeepONetCartesianProd", "bias_key": b_keys[0], "dtype": ",".join(dtypes),
                   "activation": activation},
    }
    if dtypes != ["float32"]:
        meta["source"]["cast"] = f"{','.join(dtypes)} -> float32 (the checkpoint format stores float32)"
    if prefix is not None:
        meta["source"]["stripped_prefix"] = prefix
    return OperatorModel(config, net, meta)


_ANSI = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]")


def torch_reason(exc: BaseException) -> str:
    """torch's own reason for refusing a file, on one line: ANSI codes stripped and the
    advice to retry with ``weights_only=False`` (which would run the pickle) dropped."""
    text = _ANSI.sub("", str(exc))
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    keep = [ln for ln in lines if "weights_only" not in ln.lower() or "unsupported" in ln.lower()]
    keep = [re.sub(r"(?i)re-running `?torch\.load`? with `?weights_only`? set to `?false`?[^.]*\.", "", ln).strip()
            for ln in keep]
    reason = " ".join(ln for ln in keep if ln) or type(exc).__name__
    reason = re.sub(r"(?i)weights_only\s*=\s*false", "weights_only off", reason)
    return reason[:300]


def load_deepxde(path, layout: str = "paper-notebook", activation: str = "relu") -> OperatorModel:
    """Read a DeepXDE state_dict file with ``torch.load(weights_only=True)`` and convert it.

    The activation cannot be read from a state_dict: pass the one the network was trained
    with (the CLI requires ``--activation``).
    """
    from .io import _MAX_STATE_BYTES, read_regular

    p = pathlib.Path(path)
    if p.is_dir():
        raise InputError(f"STATE.pt: {p} is a folder; give the torch.save'd state_dict file itself")
    raw = read_regular(p, "STATE.pt", _MAX_STATE_BYTES)  # a regular file under the cap: never /dev/zero
    try:
        state = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, AttributeError, ImportError, TypeError,
            KeyError, IndexError, OverflowError, UnicodeDecodeError) as exc:
        raise InputError(
            f"STATE.pt: {p} refused: not a plain tensor state_dict loadable with weights_only=True "
            f"({torch_reason(exc)})"
        ) from None
    model = convert_state_dict(state, layout, activation)
    model.metadata["source"]["file"] = p.name
    if "cast" in model.metadata["source"]:
        import warnings

        warnings.warn(f"STATE.pt: weights cast {model.metadata['source']['cast']}", stacklevel=2)
    return model
