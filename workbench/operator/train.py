"""Training the DeepONet (Section X): the paper's settings as defaults, optional Sobolev loss.

Defaults (the paper notebook): Adam, lr 1e-3, weight decay 1e-4; StepLR, step 50 epochs,
factor 0.5; batch 100; 500 epochs; a seeded random 90/10 split over all 20,000 pairs;
loss = MSE of k̂ against k on the grid (``torch.nn.MSELoss``); float32.

``loss="sobolev"`` also fits derivatives through the explicit forward-mode tangents of
:mod:`workbench.operator.model` — ∂_ν k̂ through both the β samples (β_ν) and ν; with
``sobolev_terms="full"`` also ∂_x k̂ and ∂_xν k̂ (the full-kernel approach, operator M of
Definition `def-operatorK`; ``"nu"`` is the gain-only approach of Section IX):

    L = Σ_q w_q · mean((q̂ − q)²),   q ∈ {k, k_ν[, k_x, k_xν]},
    w_q = 1                          (``normalise=False``: the naive sum),
    w_q = mean(k²) / mean(q²)        (``normalise=True``: every term a relative MSE,
                                      scaled to k's units; means over the training set).

The paper reports that derivative terms "dominate the loss … even when standard
normalization techniques are applied"; the ``operator`` report measures that.

Determinism: the weights are initialised after ``torch.manual_seed(seed)``; epoch e
shuffles with ``numpy.random.default_rng([seed, e])``, so a run resumed from its last
saved epoch (``resume=True``) reproduces the uninterrupted run.

Speed (CPU).  ``optimizer="fused"`` (default) is ``torch.optim.Adam(fused=True)``: one
kernel for all 282,625 parameters instead of a Python loop over the 12 tensors
(``"foreach"``: multi-tensor, ``"loop"``: the per-tensor loop torch uses by default on
CPU).  Each epoch gathers the shuffled training tensors once, so every batch is a
contiguous slice (a view), not a fancy-index copy.  The test MSE of the terms that are not
in the loss (k_ν, k_x, k_xν for ``loss="mse"``) needs the network's tangents, ≈5× the cost
of k alone: it is computed every ``full_eval_every`` and every ``save_every`` epochs (default 10) and
at the last (evaluation never changes the training).  Numbers measured on the 2-core
machine are in ``workbench bench operator``.

Output order.  A model with ``output_reversed=True`` (the paper notebook's layout:
its targets are ``np.flip(kappa)``, so the network at trunk point s_j is fitted to
k(s_{G+1-j})) is trained on the flipped targets (and sign-flipped x-derivatives), so
:meth:`OperatorModel.predict` returns natural order as for an imported notebook model.
"""

from __future__ import annotations

import pathlib
import sys
import time
from dataclasses import asdict, dataclass, field

import numpy as np
import torch
from tqdm import tqdm

from ..errors import InputError, InputTypeError
from . import io
from .data import TARGETS, Dataset
from .model import DeepONet, ModelConfig, OperatorModel, branch_input, count_parameters, sobolev_outputs


OPTIMIZERS = ("fused", "foreach", "loop")


def make_adam(params, config: "TrainConfig") -> torch.optim.Adam:
    """Adam with the paper's lr and weight decay, in the implementation ``config.optimizer`` names."""
    impl = {"fused": {"fused": True}, "foreach": {"foreach": True}, "loop": {"foreach": False}}[config.optimizer]
    return torch.optim.Adam(params, lr=config.lr, weight_decay=config.weight_decay, **impl)


@dataclass(frozen=True)
class TrainConfig:
    epochs: int = 500
    batch_size: int = 100
    lr: float = 1e-3
    weight_decay: float = 1e-4
    step_size: int = 50
    lr_gamma: float = 0.5
    test_fraction: float = 0.1
    seed: int = 0
    loss: str = "mse"
    sobolev_terms: str = "nu"
    normalise: bool = True
    save_every: int = 10
    optimizer: str = "fused"
    full_eval_every: int = 10

    def __post_init__(self):
        for name in ("epochs", "batch_size", "step_size", "save_every", "full_eval_every"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise InputError(f"{name} must be a positive integer, got {v!r}")
        for name in ("lr", "lr_gamma"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InputError(f"{name} must be a positive number, got {v!r}")
        if not (np.isfinite(self.weight_decay) and self.weight_decay >= 0):
            raise InputError(f"weight_decay must be >= 0, got {self.weight_decay!r}")
        if self.loss not in ("mse", "sobolev"):
            raise InputError(f"loss must be 'mse' or 'sobolev', got {self.loss!r}")
        if self.sobolev_terms not in ("nu", "full"):
            raise InputError(f"sobolev_terms must be 'nu' (k, k_ν) or 'full' (k, k_ν, k_x, k_xν), got {self.sobolev_terms!r}")
        if self.optimizer not in OPTIMIZERS:
            raise InputError(f"optimizer must be one of {OPTIMIZERS}, got {self.optimizer!r}")
        from .data import check_seed

        check_seed("seed", self.seed)

    @property
    def terms(self) -> tuple[str, ...]:
        if self.loss == "mse":
            return ("k",)
        return ("k", "k_nu") if self.sobolev_terms == "nu" else TARGETS

    def resume_key(self) -> dict:
        """Everything that must match for a resume (all but the epoch count and save period)."""
        d = asdict(self)
        d.pop("epochs")
        d.pop("save_every")
        return d


@dataclass(frozen=True)
class TrainResult:
    """The trained model and its loss history.

    ``history`` keys: ``train_loss`` (the optimised loss, batch mean), ``test_loss`` (same
    loss on the test split) and ``test_mse_<q>`` for every q in k, k_nu, k_x, k_xnu — one
    entry per epoch for the terms of the loss; the other terms are evaluated only every
    ``full_eval_every`` epochs and at the last one, at the epochs (1-based) listed in
    ``full_eval_epoch``.
    """

    model: OperatorModel
    history: dict
    seconds: float
    epochs: int
    resumed_from: int
    weights: dict = field(default_factory=dict)


class _Tensors:
    """The split dataset as float32 tensors: branch inputs u, their ν-tangents du, targets."""

    def __init__(self, data: Dataset, idx: np.ndarray, nu_index: int, reversed_output: bool = False):
        self.u = torch.from_numpy(branch_input(data.beta[idx], data.nu[idx], nu_index).astype(np.float32))
        ones = np.ones(idx.size)
        self.du = torch.from_numpy(branch_input(data.beta_nu[idx], ones, nu_index).astype(np.float32))
        self.y = {}
        for q in TARGETS:
            a = getattr(data, q)[idx]
            if reversed_output:  # trunk order t_j = s_1 + s_G - x: flip, and d/dt = -d/dx
                a = a[:, ::-1] * (-1.0 if q in ("k_x", "k_xnu") else 1.0)
            self.y[q] = torch.from_numpy(np.ascontiguousarray(a, dtype=np.float32))

    def shuffled(self, perm: torch.Tensor, terms) -> "_Tensors":
        """A copy gathered in ``perm`` order once (batches are then contiguous views)."""
        out = _Tensors.__new__(_Tensors)
        out.u = self.u[perm]
        out.du = self.du[perm] if any(q != "k" for q in terms) else self.du
        out.y = {q: self.y[q][perm] for q in terms}
        return out

    def __len__(self) -> int:
        return self.u.shape[0]


def _check_compatible(model_config: ModelConfig, data: Dataset) -> None:
    if len(model_config.grid) != len(data.config.grid) or not np.allclose(model_config.grid, data.config.grid, atol=1e-12):
        raise InputError("model grid and data grid differ: build the ModelConfig with grid=data.config.grid")


def _outputs(net: DeepONet, u, du, t, terms) -> dict[str, torch.Tensor]:
    if terms == ("k",):
        return {"k": net(u, t)}
    return sobolev_outputs(net, u, du, t, want_x="k_x" in terms)


def _loss(out, y, terms, weights) -> torch.Tensor:
    total = 0.0
    for q in terms:
        total = total + weights[q] * torch.mean((out[q] - y[q]) ** 2)
    return total


def _evaluate_split(net: DeepONet, T: _Tensors, t: torch.Tensor, terms, weights, chunk: int = 2000,
                    want: tuple[str, ...] = TARGETS) -> dict[str, float]:
    """Test loss and per-term MSE of the quantities in ``want`` (and the loss terms; no gradients).

    Only what is asked for is computed: k alone is one forward pass, k_ν adds the branch's
    tangent, k_x / k_xν the trunk's.
    """
    want = tuple(q for q in TARGETS if q in want or q in terms)
    sums = {q: 0.0 for q in want}
    loss_sum = 0.0
    n = len(T)
    for s in range(0, n, chunk):
        sl = slice(s, min(n, s + chunk))
        if want == ("k",):
            out = {"k": net(T.u[sl], t)}
        else:
            out = sobolev_outputs(net, T.u[sl], T.du[sl], t, want_x=("k_x" in want or "k_xnu" in want))
        y = {q: T.y[q][sl] for q in want}
        m = sl.stop - sl.start
        for q in want:
            sums[q] += float(torch.mean((out[q] - y[q]) ** 2)) * m
        loss_sum += float(_loss(out, y, terms, weights)) * m
    res = {f"test_mse_{q}": sums[q] / n for q in want}
    res["test_loss"] = loss_sum / n
    return res


def term_weights(data: Dataset, idx: np.ndarray, config: TrainConfig) -> dict[str, float]:
    """w_q of the module docstring (from the training split only)."""
    if not config.normalise or config.loss == "mse":
        return {q: 1.0 for q in TARGETS}
    ms = {q: float(np.mean(getattr(data, q)[idx] ** 2)) for q in TARGETS}
    return {q: ms["k"] / ms[q] if ms[q] > 0 else 1.0 for q in TARGETS}


def train(
    model_config: ModelConfig,
    data: Dataset,
    config: TrainConfig = TrainConfig(),
    out_dir=None,
    resume: bool = False,
    progress: bool = True,
    metadata: dict | None = None,
) -> TrainResult:
    """Train a DeepONet on ``data``; with ``out_dir`` save the model and resumable state there.

    ``resume=True`` continues from ``out_dir``'s last saved epoch (the configurations and
    the data hash must match) up to ``config.epochs``.
    """
    if not isinstance(data, Dataset):
        raise InputTypeError(f"data must be a workbench.operator.data.Dataset, got {type(data).__name__}")
    _check_compatible(model_config, data)
    if config.batch_size > len(data):
        raise InputError(f"batch_size {config.batch_size} exceeds the dataset size {len(data)}")
    out = pathlib.Path(out_dir) if out_dir is not None else None
    if resume and out is None:
        raise InputError("resume needs out_dir (the checkpoint directory to continue)")

    train_idx, test_idx = data.split(config.test_fraction, config.seed)
    torch.manual_seed(config.seed)
    net = DeepONet(model_config)
    opt = make_adam(net.parameters(), config)
    sched = torch.optim.lr_scheduler.StepLR(opt, step_size=config.step_size, gamma=config.lr_gamma)
    history: dict[str, list[float]] = {k: [] for k in ("train_loss", "test_loss", *(f"test_mse_{q}" for q in TARGETS),
                                                        "full_eval_epoch")}
    start, elapsed = 0, 0.0
    key = {"model": model_config.to_json(), "train": config.resume_key(), "data_hash": data.hash}
    if resume:
        if not (out / io.STATE_JSON).exists():
            raise FileNotFoundError(f"--resume: no training state in {out}")
        info = io.load_train_state(out, net, opt, sched)
        if info.get("key") != key:
            raise InputError(f"--resume: the state in {out} was made with another model, training or data configuration")
        start = int(info["epoch"])
        history = {k: list(v) for k, v in info["history"].items()}
        elapsed = float(info.get("seconds", 0.0))
    resumed_from = start

    terms = config.terms
    weights = term_weights(data, train_idx, config)
    rev = model_config.output_reversed
    Tr = _Tensors(data, train_idx, model_config.nu_index, rev)
    Te = _Tensors(data, test_idx, model_config.nu_index, rev)
    t = torch.from_numpy(data.grid.astype(np.float32)).reshape(-1, 1)
    n_train = len(Tr)

    def save_state(epoch: int) -> None:
        io.save_train_state(out, net, opt, sched, {"key": key, "epoch": epoch, "history": history, "seconds": elapsed})

    bar = tqdm(range(start, config.epochs), desc="train", unit="epoch", file=sys.stderr, disable=not progress,
               initial=start, total=config.epochs)
    for epoch in bar:
        t0 = time.perf_counter()
        net.train()
        perm = torch.from_numpy(np.random.default_rng([config.seed, epoch]).permutation(n_train))
        S = Tr.shuffled(perm, terms)
        total, batches = 0.0, 0
        for s in range(0, n_train, config.batch_size):
            b = slice(s, s + config.batch_size)
            opt.zero_grad(set_to_none=True)
            o = _outputs(net, S.u[b], S.du[b], t, terms)
            loss = _loss(o, {q: S.y[q][b] for q in terms}, terms, weights)
            loss.backward()
            opt.step()
            total += float(loss.detach())
            batches += 1
        sched.step()
        net.eval()
        with torch.no_grad():
            # at multiples of full_eval_every and of save_every (so a run resumed from a save
            # point has the uninterrupted run's history) and at the last epoch
            full = ((epoch + 1) % config.full_eval_every == 0 or (epoch + 1) % config.save_every == 0
                    or epoch + 1 == config.epochs)
            ev = _evaluate_split(net, Te, t, terms, weights, want=TARGETS if full else terms)
        if full:
            history["full_eval_epoch"].append(epoch + 1)
        history["train_loss"].append(total / batches)
        for k, v in ev.items():
            history[k].append(v)
        elapsed += time.perf_counter() - t0
        bar.set_postfix(train=f"{history['train_loss'][-1]:.3g}", test=f"{ev['test_loss']:.3g}")
        if not np.isfinite(history["train_loss"][-1]):
            raise RuntimeError(f"training diverged at epoch {epoch} (loss {history['train_loss'][-1]}); lower the learning rate")
        if out is not None and ((epoch + 1) % config.save_every == 0 or epoch + 1 == config.epochs):
            save_state(epoch + 1)
    bar.close()

    meta = {
        "input_layout": {"name": "custom", "nu_index": model_config.nu_index, "output_reversed": False},
        "data": {"config": data.config.to_json(), "hash": data.hash, "target_error": data.target_error,
                 "n_train": int(train_idx.size), "n_test": int(test_idx.size)},
        "plant_family": data.config.family,
        "training_ranges": {"gamma": list(data.config.gamma_range), "nu": list(data.config.nu_range)},
        "seed": config.seed,
        "train": asdict(config) | {"term_weights": {q: weights[q] for q in terms}},
        "result": {
            "epochs": config.epochs,
            "seconds": elapsed,
            "final_train_loss": history["train_loss"][-1] if history["train_loss"] else None,
            **{k: v[-1] for k, v in history.items() if k != "train_loss" and v},
        },
        # the per-epoch curves of the optimised loss and of k's test MSE (a few kB of JSON)
        "history": {k: [float(f"{x:.6g}") for x in history[k]] for k in ("train_loss", "test_mse_k")},
        **(metadata or {}),
    }
    meta["input_layout"]["output_reversed"] = bool(rev)
    if model_config.nu_index == len(model_config.grid) - 1:
        meta["input_layout"]["name"] = "paper-notebook" if rev else "paper-notebook-unflipped"
    model = OperatorModel(model_config, net, meta)
    model.net.eval()
    if out is not None:
        io.save_model(model, out)
    return TrainResult(model=model, history=history, seconds=elapsed, epochs=config.epochs,
                       resumed_from=resumed_from, weights={q: weights[q] for q in terms})


__all__ = ["OPTIMIZERS", "TrainConfig", "TrainResult", "make_adam", "train", "term_weights", "count_parameters"]
