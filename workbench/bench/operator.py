"""``workbench bench operator``: paper-configuration training, and time per kernel prediction.

Part 1 trains the paper's DeepONet (branch [101, 512, 256, 256], trunk [1, 128, 256], ReLU,
282,625 parameters) on the paper's data (100 γ × 200 ν = 20,000 pairs, solver targets)
with the paper's settings (Adam 1e-3, wd 1e-4, StepLR 50/0.5, batch 100, 500 epochs,
90/10 split), on ``torch.set_num_threads(2)``.  The paper: ≈200 s on an RTX 3090
(0.40 s/epoch), train/test MSE 1.96e-3 / 2.04e-3 (its notebook's targets).
The trained model is saved to ``.workbench-cache/operator/paper-model`` (the ``operator``
report reads it when ``WORKBENCH_OPERATOR_MODEL`` points there).

Part 2 times one kernel computation at n = 100 … 10⁴ grid points (the paper's Table
`tab:nopspeedups`): the network (β at its 100 sensors, trunk at the n points; and with
the trunk features cached for a fixed grid, which is what a simulator does) against the
project's FFT solver (:func:`workbench.kernels.kernel_from_samples`), its O(n²) direct
substitution and the notebook's recursion (the paper's "analytical" column).

Timings are medians of repeated runs on this machine's shared CPU cores: pessimistic.
"""

from __future__ import annotations

import pathlib
import time

import numpy as np
import torch

from .. import kernels, plants
from .kernels import notebook_loop  # the published loop, built-in sum
from ..operator import data as D
from ..operator.model import OperatorModel, count_parameters, paper_config
from ..operator.train import TrainConfig, train

MODEL_DIR = pathlib.Path(".workbench-cache") / "operator" / "paper-model"


def _median_time(fn, repeats: int) -> float:
    fn()  # warm-up
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def _training(quick: bool) -> tuple[str, OperatorModel]:
    if quick:
        dcfg = D.DataConfig(n_gamma=10, n_nu=20)
        tcfg = TrainConfig(epochs=3, batch_size=100)
    else:
        dcfg = D.DataConfig()
        tcfg = TrainConfig()
    t0 = time.perf_counter()
    data = D.generate(dcfg)
    t_data = time.perf_counter() - t0
    # Thread count: on this 2-core machine, shared with other engineers, a 2-thread OpenMP
    # pool stalls whenever the other core is busy (each small matmul waits for the
    # descheduled thread): measured 2.25 s vs 0.71 s per epoch, and 16 s vs 3 s under
    # heavy load.  So train on 1 thread; a 1-epoch trial on each count is reported.
    per_epoch = {}
    for threads in (1, 2):
        torch.set_num_threads(threads)
        trial = train(paper_config(), data, TrainConfig(epochs=1), progress=False)
        per_epoch[threads] = trial.seconds
    best = 1
    torch.set_num_threads(best)
    res = train(paper_config(), data, tcfg, out_dir=None if quick else MODEL_DIR)
    h = res.history
    lines = [
        f"training (paper configuration{' — QUICK: 200 samples, 3 epochs' if quick else ''}; torch threads = {best})",
        "",
        "| quantity | this machine (2 shared CPU cores) | paper (RTX 3090) |",
        "|---|---|---|",
        f"| parameters | {count_parameters(res.model.net):,} | 282,625 |",
        f"| samples (train/test) | {len(data) - round(0.1 * len(data))}/{round(0.1 * len(data))} | 18,000/2,000 |",
        f"| data generation (solver targets, cached after the first run) | {t_data:.1f} s | — |",
        f"| training time | {res.seconds:.1f} s ({res.epochs} epochs) | ≈200 s |",
        f"| time per epoch | {res.seconds / max(1, res.epochs - res.resumed_from):.2f} s | 0.40 s |",
        f"| time per epoch, 1-epoch trial on 1 / 2 threads | {per_epoch[1]:.2f} s / {per_epoch[2]:.2f} s | — |",
        f"| final train MSE (k) | {h['train_loss'][-1]:.3e} | 1.96e-3 (notebook targets) |",
        f"| final test MSE (k) | {h['test_mse_k'][-1]:.3e} | 2.04e-3 (notebook targets) |",
        f"| test MSE k_ν / k_x / k_xν (not trained) | {h['test_mse_k_nu'][-1]:.3e} / {h['test_mse_k_x'][-1]:.3e} / {h['test_mse_k_xnu'][-1]:.3e} | — |",
    ]
    first = next((i for i, v in enumerate(h["test_mse_k"]) if v <= 2.04e-3), None)
    lines.append(f"| first epoch with test MSE ≤ 2.04e-3 | {'never' if first is None else first + 1} | — |")
    return "\n".join(lines), res.model


def _prediction(model: OperatorModel, quick: bool, threads: int) -> str:
    plant = plants.chebyshev(5.0)
    nu = 0.0
    ns = (100, 1000) if quick else (100, 1000, 2000, 10_000)
    sensors = plant.samples(model.grid, [nu])["beta"]
    nus = np.array([nu])
    rows = ["| n | NO (trunk at n points) | NO (cached trunk) | FFT solver | direct O(n²) | notebook recursion, vectorised | notebook loop as published | speedup FFT / NO cached | speedup published loop / NO cached |",
            "|---|---|---|---|---|---|---|---|---|"]
    for n in ns:
        x = np.arange(1, n + 1) / n
        beta_n = plant.samples(np.arange(n + 1) / n, nus)["beta"]
        reps = 20 if n <= 2000 else 5
        t_no = _median_time(lambda: model.predict_at(sensors, nus, x), reps)
        net = model.net64()
        with torch.no_grad():
            feats = net.trunk_features(torch.from_numpy(model.trunk_points(x)).reshape(-1, 1))
        u = torch.from_numpy(np.concatenate([sensors[:, :99], nus[:, None], sensors[:, 99:]], axis=1))

        def cached():
            with torch.no_grad():
                return (net.branch(u) @ feats.T + net.b).numpy()

        t_cached = _median_time(cached, reps)
        t_fft = _median_time(lambda: kernels.kernel_from_samples(beta_n, 1.0 / n), reps)
        t_direct = _median_time(lambda: kernels.solve_kernel_direct(beta_n, 1.0 / n), 3 if n >= 2000 else reps)
        t_nb = _median_time(lambda: kernels.notebook_kernel(beta_n[:, 1:], 1.0 / n), 3 if n >= 2000 else reps)
        if threads == 1:  # one run: O(n²) Python-level additions (seconds at n = 10⁴)
            t0 = time.perf_counter()
            notebook_loop(beta_n[0, 1:], 1.0 / n)
            t_lit = time.perf_counter() - t0
            lit, sp = f"{t_lit * 1e3:.1f} ms", f"{t_lit / t_cached:.0f}x"
        else:
            lit, sp = "—", "—"
        rows.append(
            f"| {n} | {t_no * 1e3:.3f} ms | {t_cached * 1e3:.3f} ms | {t_fft * 1e3:.3f} ms | {t_direct * 1e3:.1f} ms | "
            f"{t_nb * 1e3:.1f} ms | {lit} | {t_fft / t_cached:.2f}x | {sp} |"
        )
    head = (f"time per kernel prediction on {threads} torch thread(s) (one ν, float64, median; the paper's Table: analytical 0.043 / 2.6 / 10 / 245 s "
            "and NO 0.028 / 0.029 / 0.030 / 0.057 s at dx = 1e-2 / 1e-3 / 5e-4 / 1e-4)")
    return head + "\n\n" + "\n".join(rows)


def run(quick: bool) -> str:
    before = torch.get_num_threads()
    try:
        table1, model = _training(quick)
        parts = [table1]
        for threads in (1, 2):
            torch.set_num_threads(threads)
            parts.append(_prediction(model, quick, threads))
    finally:
        torch.set_num_threads(before)
    parts.append("Timings on this machine's 2 CPU cores, shared with other work: pessimistic.")
    return "\n\n".join(parts)
