"""The neural operator: DeepONet model, data, training, safe checkpoints, DeepXDE import.

Modules: :mod:`.model` (architecture, ``predict``, autograd-free exact derivatives),
:mod:`.data` (datasets from the kernel solver), :mod:`.train`, :mod:`.evaluate`,
:mod:`.io` (safetensors + JSON sidecar), :mod:`.deepxde` (import of DeepXDE state_dicts),
:mod:`.single_plant` (a certifiable full-kernel network for one plant: :func:`fit_single_plant`),
:mod:`.family` (a plant family as a parameter range: torch-free).

The names below are imported on first use (PEP 562), so importing a torch-free module of the
package (``workbench.operator.family``: ``workbench bounds --gamma 3:4`` reads it) does not
import torch.
"""

from __future__ import annotations

# name → the module it lives in
_LAZY = {"load_model": "io", "save_model": "io", "ModelConfig": "model", "OperatorModel": "model",
         "derivatives": "model", "paper_config": "model", "paper_grid": "model",
         "fit_single_plant": "single_plant", "train_single_plant": "single_plant"}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
