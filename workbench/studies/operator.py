"""Experiments behind the ``operator`` report (computing only; the report draws).

* :func:`notebook_target_gap` — how far the paper notebook's training targets (first-order
  recursion, :func:`workbench.operator.data.notebook_kernel`) are from the kernel of
  eq. `kernel`, measured in the paper's own metric (MSE over the training distribution),
  next to the paper's reported test MSE 2.04e-3.
* :func:`sobolev_study` — the same network trained with the plain MSE loss, the naive
  Sobolev sum and the normalised Sobolev loss (``workbench.operator.train``), with the
  test MSE of every term per epoch: does normalisation stop the derivative terms from
  swamping the k term (Section X: "… even when standard normalization techniques are
  applied")?
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..operator.data import TARGETS, DataConfig, Dataset, generate
from ..operator.model import ModelConfig
from ..operator.train import TrainConfig, TrainResult, train

PAPER_TEST_MSE = 2.04e-3
PAPER_TRAIN_MSE = 1.96e-3


@dataclass(frozen=True)
class TargetGap:
    """Notebook targets vs solver targets on the same (γ, ν) draws."""

    n_samples: int
    mse: float
    rel_l2: float
    max_abs: float
    mean_square_k: float
    sup_k: float
    worst_gamma_plus_nu: float
    mse_by_band: tuple  # ((lo, hi, mse, count), ...) over |γ+ν| bands


def notebook_target_gap(n_gamma: int = 20, n_nu: int = 50, seed: int = 0, cache_dir=None) -> TargetGap:
    """MSE between the notebook's κ and the solver's k over the paper's (γ, ν) distribution."""
    base = DataConfig(n_gamma=n_gamma, n_nu=n_nu, seed=seed)
    sol = generate(base, cache_dir=cache_dir, progress=False)
    nb = generate(DataConfig(n_gamma=n_gamma, n_nu=n_nu, seed=seed, targets="notebook"), cache_dir=cache_dir,
                  progress=False)
    diff = nb.k - sol.k
    m = sol.gamma + sol.nu
    row_mse = np.mean(diff**2, axis=1)
    bands = []
    for lo, hi in ((0.0, 1.0), (1.0, 3.0), (3.0, 6.0), (6.0, 13.0)):
        sel = (np.abs(m) >= lo) & (np.abs(m) < hi)
        bands.append((lo, hi, float(np.mean(row_mse[sel])) if sel.any() else float("nan"), int(sel.sum())))
    worst = int(np.argmax(np.max(np.abs(diff), axis=1)))
    return TargetGap(
        n_samples=len(sol),
        mse=float(np.mean(diff**2)),
        rel_l2=float(np.linalg.norm(diff) / np.linalg.norm(sol.k)),
        max_abs=float(np.max(np.abs(diff))),
        mean_square_k=float(np.mean(sol.k**2)),
        sup_k=float(np.max(np.abs(sol.k))),
        worst_gamma_plus_nu=float(m[worst]),
        mse_by_band=tuple(bands),
    )


@dataclass(frozen=True)
class SobolevStudy:
    """One :class:`TrainResult` per variant: "mse", "sobolev-naive", "sobolev-normalised"."""

    data: Dataset
    results: dict
    terms: str

    def final(self, variant: str) -> dict[str, float]:
        h = self.results[variant].history
        return {q: h[f"test_mse_{q}"][-1] for q in TARGETS}


def sobolev_study(data: Dataset, model_config: ModelConfig, epochs: int, terms: str = "full",
                  batch_size: int = 100, seed: int = 0, progress: bool = True) -> SobolevStudy:
    """Train the three variants with identical data, initialisation and schedule."""
    step = max(1, epochs // 4)
    variants = {
        "mse": TrainConfig(epochs=epochs, batch_size=batch_size, step_size=step, seed=seed),
        "sobolev-naive": TrainConfig(epochs=epochs, batch_size=batch_size, step_size=step, seed=seed,
                                     loss="sobolev", sobolev_terms=terms, normalise=False),
        "sobolev-normalised": TrainConfig(epochs=epochs, batch_size=batch_size, step_size=step, seed=seed,
                                          loss="sobolev", sobolev_terms=terms, normalise=True),
    }
    results: dict[str, TrainResult] = {}
    for name, cfg in variants.items():
        results[name] = train(model_config, data, cfg, progress=progress)
    return SobolevStudy(data=data, results=results, terms=terms)
