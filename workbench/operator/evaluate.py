"""Accuracy of a trained operator against the project's kernel solver, per term.

For fresh (γ, ν) draws from the model's training ranges (or given ranges), compares
k̂, ∂_ν k̂, ∂_x k̂, ∂_xν k̂ of the network (:func:`workbench.operator.model.derivatives`,
float64) with k, k_ν, k_x, k_xν from :func:`workbench.kernels.solve_kernel` on the model
grid, and reports for each term

    MSE      = mean over samples and grid of (q̂ − q)²        (the paper's "L2 error" is this for k),
    rel. L2  = ‖q̂ − q‖₂ / ‖q‖₂  over all samples and grid points,
    max abs  = max |q̂ − q|       (the quantity ε of Theorems 2 and 4, on the grid only).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .data import TARGETS, DataConfig, Dataset, generate
from .model import OperatorModel, derivatives_from_samples


@dataclass(frozen=True)
class TermError:
    mse: float
    rel_l2: float
    max_abs: float
    sup_target: float

    def to_json(self) -> dict:
        return {"mse": self.mse, "rel_l2": self.rel_l2, "max_abs": self.max_abs, "sup_target": self.sup_target}


@dataclass(frozen=True)
class Evaluation:
    """Errors per term (k, k_nu, k_x, k_xnu) on ``n_samples`` fresh samples."""

    terms: dict
    n_samples: int
    data_config: DataConfig
    data_hash: str

    def to_json(self) -> dict:
        return {
            "n_samples": self.n_samples,
            "data": self.data_config.to_json() | {"hash": self.data_hash},
            "terms": {q: e.to_json() for q, e in self.terms.items()},
        }


def default_eval_config(model: OperatorModel, n_gamma: int = 10, n_nu: int = 20, seed: int = 12345,
                        gamma_range=None, nu_range=None, targets: str = "solver") -> DataConfig:
    """An evaluation set drawn from the model's training ranges (the paper's when unknown)."""
    data_meta = (model.metadata.get("data") or {}).get("config") or {}
    family = data_meta.get("family", "chebyshev")
    amplitude = data_meta.get("amplitude", 5.0)
    g = tuple(gamma_range) if gamma_range is not None else tuple(data_meta.get("gamma_range", (3.0, 8.0)))
    v = tuple(nu_range) if nu_range is not None else tuple(data_meta.get("nu_range", (-5.0, 5.0)))
    return DataConfig(family=family, gamma_range=g, n_gamma=n_gamma if family == "chebyshev" else 1,
                      amplitude=amplitude, nu_range=v, n_nu=n_nu, grid=model.config.grid, targets=targets, seed=seed)


def evaluate_on(model: OperatorModel, data: Dataset) -> Evaluation:
    """Per-term errors of ``model`` on ``data`` (its grid must be the model's)."""
    if len(data.config.grid) != len(model.config.grid) or not np.allclose(data.config.grid, model.config.grid, atol=1e-12):
        raise InputError("evaluation data must be sampled on the model grid")
    pred = derivatives_from_samples(model, data.beta, data.beta_nu, data.nu)
    terms = {}
    for q in TARGETS:
        ref = getattr(data, q)
        diff = pred[q] - ref
        norm = float(np.sqrt(np.sum(ref**2)))
        terms[q] = TermError(
            mse=float(np.mean(diff**2)),
            rel_l2=float(np.sqrt(np.sum(diff**2)) / norm) if norm > 0 else float("inf"),
            max_abs=float(np.max(np.abs(diff))),
            sup_target=float(np.max(np.abs(ref))),
        )
    return Evaluation(terms=terms, n_samples=len(data), data_config=data.config, data_hash=data.hash)


def evaluate(model: OperatorModel, config: DataConfig | None = None, progress: bool = False) -> Evaluation:
    """Generate an evaluation set (``config`` or :func:`default_eval_config`) and score the model."""
    cfg = config if config is not None else default_eval_config(model)
    return evaluate_on(model, generate(cfg, cache_dir=None, progress=progress))
