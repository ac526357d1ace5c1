"""The neural operator: DeepONet model, data, training, safe checkpoints, DeepXDE import.

Modules: :mod:`.model` (architecture, ``predict``, autograd-free exact derivatives),
:mod:`.data` (datasets from the kernel solver), :mod:`.train`, :mod:`.evaluate`,
:mod:`.io` (safetensors + JSON sidecar), :mod:`.deepxde` (import of DeepXDE state_dicts),
:mod:`.single_plant` (a certifiable full-kernel network for one plant: :func:`fit_single_plant`).

The names below are imported on first use (PEP 562), so that a torch-free module of the package
(:mod:`.family`: a family range and its checks) loads no torch: the CLI's argument checks run
before the heavy imports.
"""

from __future__ import annotations

# name → the module it lives in
_LAZY = {"load_model": "io", "save_model": "io", "ModelConfig": "model", "OperatorModel": "model",
         "derivatives": "model", "paper_config": "model", "paper_grid": "model",
         "fit_single_plant": "single_plant", "train_single_plant": "single_plant"}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    from .._lazy import attribute

    return attribute(globals(), _LAZY, name)
