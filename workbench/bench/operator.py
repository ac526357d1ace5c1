"""``workbench bench operator``: training speed (epochs/s, time to the paper's MSE) and time per prediction.

Part 1 — training speed of the paper's DeepONet (branch [101, 512, 256, 256], trunk
[1, 128, 256], ReLU, 282,625 parameters, batch 100, 180 batches per epoch) on this CPU,
one variant at a time on the same batches: Adam as torch runs it on CPU by default (a
Python loop over the 12 parameter tensors), ``foreach`` (multi-tensor) and ``fused`` (one
kernel); batches gathered by fancy indexing vs one gather per epoch (contiguous slices,
what :func:`workbench.operator.train.train` does); 1 vs 2 torch threads; and (full size
only) ``torch.compile`` of the loss, with its compile time.  Each variant runs a slice of
an epoch twice (interleaved), the faster repeat is scaled to a whole epoch.

Part 2 — the paper's run: 500 epochs on the notebook's targets with the project's
defaults (fused Adam, contiguous batches, 1 thread), test MSE per epoch, and the time to
the first epoch at or below the paper's 2.04e-3 (the paper: ≈200 s on an RTX 3090, 0.40
s/epoch).  ``--quick`` trains 3 epochs on 200 samples and reads the full run from the
committed network's sidecar (``models/paper_notebook/model.json``) instead.

Part 3 — time one kernel computation at n = 100 … 10⁴ grid points (the paper's Table
`tab:nopspeedups`): the network (β at its 100 sensors, trunk at the n points; and with
the trunk features cached for a fixed grid, which is what a simulator does) against the
project's FFT solver, its O(n²) direct substitution and the notebook's recursion.  The
side-by-side Table I with errors is ``workbench bench speedup``.

Timings are on this machine's shared CPU cores, with the load average printed: pessimistic.
"""

from __future__ import annotations

import pathlib
import time

import numpy as np
import torch

from .. import kernels, plants
from ..kernels import notebook_loop  # the published loop, built-in sum
from ..timing import median_time as _median_time
from ..operator import data as D
from ..operator.model import DeepONet, OperatorModel, count_parameters, paper_config
from ..operator.train import TrainConfig, train

MODEL_DIR = pathlib.Path(".workbench-cache") / "operator" / "paper-model"
PAPER_S_PER_EPOCH = 0.40
PAPER_TEST_MSE = 2.04e-3
COMMITTED = pathlib.Path(__file__).resolve().parents[2] / "models" / "paper_notebook"


def _speed_variants(data, quick: bool) -> list[tuple[str, float, str]]:
    """(variant, seconds per 180-batch epoch, note) on the same batches of ``data``."""
    from ..operator.train import _Tensors

    cfg = paper_config()
    tr, _ = data.split(0.1, 0)
    T = _Tensors(data, tr, cfg.nu_index)
    t = torch.from_numpy(data.grid.astype(np.float32)).reshape(-1, 1)
    nb = min(len(T) // 100, 8 if quick else 45)
    perm = torch.from_numpy(np.random.default_rng(0).permutation(len(T)))

    def one(impl: dict, contiguous: bool, threads: int, compiled: bool = False) -> tuple[float, float]:
        torch.set_num_threads(threads)
        torch.manual_seed(0)
        net = DeepONet(cfg)
        opt = torch.optim.Adam(net.parameters(), lr=1e-3, weight_decay=1e-4, **impl)

        def lossf(u, y):
            return torch.mean((net(u, t) - y) ** 2)

        lf = torch.compile(lossf) if compiled else lossf
        t0 = time.perf_counter()
        for w in range(2):  # warm-up (and compilation)
            opt.zero_grad(set_to_none=True)
            lf(T.u[perm[w * 100:(w + 1) * 100]], T.y["k"][perm[w * 100:(w + 1) * 100]]).backward()
            opt.step()
        warm = time.perf_counter() - t0
        t0 = time.perf_counter()
        if contiguous:  # once per epoch: counted once, not scaled with the batches
            U, Y = T.u[perm], T.y["k"][perm]
        gather = time.perf_counter() - t0
        t0 = time.perf_counter()
        for i in range(nb):
            if contiguous:
                u, y = U[i * 100:(i + 1) * 100], Y[i * 100:(i + 1) * 100]
            else:
                b = perm[i * 100:(i + 1) * 100]
                u, y = T.u[b], T.y["k"][b]
            opt.zero_grad(set_to_none=True)
            lf(u, y).backward()
            opt.step()
        return (time.perf_counter() - t0) / nb * 180 + gather, warm

    variants = [
        ("Adam, torch's CPU default (per-tensor loop), gathered batches, 1 thread", {"foreach": False}, False, 1, False),
        ("Adam foreach, gathered batches, 1 thread", {"foreach": True}, False, 1, False),
        ("Adam fused, gathered batches, 1 thread", {"fused": True}, False, 1, False),
        ("Adam fused, contiguous batches, 1 thread (train.py default)", {"fused": True}, True, 1, False),
        ("Adam fused, contiguous batches, 2 threads", {"fused": True}, True, 2, False),
    ]
    if not quick:
        variants.append(("Adam fused, contiguous, 1 thread, torch.compile(loss)", {"fused": True}, True, 1, True))
    best: dict[str, tuple[float, float]] = {}
    for _ in range(2):  # interleaved repeats: the load on a shared machine drifts
        for name, impl, contiguous, threads, compiled in variants:
            sec, warm = one(impl, contiguous, threads, compiled)
            if name not in best or sec < best[name][0]:
                best[name] = (sec, warm if name not in best else max(warm, best[name][1]))
    out = []
    for name, *_rest in variants:
        sec, warm = best[name]
        out.append((name, sec, f"compile {warm:.0f} s" if "compile" in name else ""))
    # the per-epoch test evaluation (2,000 pairs): all four terms (tangents) vs k alone
    from ..operator.data import TARGETS
    from ..operator.train import _evaluate_split

    torch.set_num_threads(1)
    _, te = data.split(0.1, 0)
    Te = _Tensors(data, te, cfg.nu_index)
    torch.manual_seed(0)
    net = DeepONet(cfg).eval()
    ones = {q: 1.0 for q in TARGETS}
    with torch.no_grad():
        t_all = _median_time(lambda: _evaluate_split(net, Te, t, ("k",), ones, want=TARGETS), 3)
        t_k = _median_time(lambda: _evaluate_split(net, Te, t, ("k",), ones, want=("k",)), 3)
    out.append(("per-epoch test evaluation, all four terms (before: every epoch)", t_all, "added to each epoch"))
    out.append(("per-epoch test evaluation, k only (now; all terms every 10 epochs)", t_k, "added to each epoch"))
    return out


def _committed_run() -> dict | None:
    from ..strict_json import loads

    path = COMMITTED / "model.json"
    if not path.exists():
        return None
    meta = loads(path.read_text(), str(path))
    return meta.get("metadata", meta)


def _secs(v) -> str:
    return "never" if v is None else f"{v:.0f} s"


def _run_summary(history: dict, seconds: float, epochs: int) -> dict:
    mse = history["test_mse_k"]
    first = next((i for i, v in enumerate(mse) if v <= PAPER_TEST_MSE), None)
    near = next((i for i, v in enumerate(mse) if v <= 1.05 * PAPER_TEST_MSE), None)
    per = seconds / max(1, epochs)
    return {"epochs": epochs, "seconds": seconds, "s_per_epoch": per, "final_test_mse": mse[-1],
            "final_train_loss": history["train_loss"][-1], "first_epoch_at_paper_mse": None if first is None else first + 1,
            "seconds_to_paper_mse": None if first is None else (first + 1) * per,
            "first_epoch_within_5pct": None if near is None else near + 1,
            "seconds_to_within_5pct": None if near is None else (near + 1) * per}


def _training(quick: bool) -> tuple[str, OperatorModel]:
    import os

    if quick:
        dcfg = D.DataConfig(n_gamma=10, n_nu=20, targets="notebook")
        tcfg = TrainConfig(epochs=3, batch_size=100)
    else:
        dcfg = D.DataConfig(targets="notebook")
        tcfg = TrainConfig()
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    data = D.generate(dcfg)
    t_data = time.perf_counter() - t0
    full_data = data if not quick else D.generate(D.DataConfig(targets="notebook"))
    speeds = _speed_variants(full_data, quick)
    torch.set_num_threads(1)
    res = train(paper_config(), data, tcfg, out_dir=None if quick else MODEL_DIR)
    h = res.history
    evals = [x for x in speeds if x[0].startswith("per-epoch test evaluation")]
    speeds = [x for x in speeds if x not in evals]
    base = speeds[0][1] + evals[0][1]  # torch's default Adam with the old every-epoch full evaluation
    speeds_best = min(((n, sec + evals[1][1]) for n, sec, _ in speeds), key=lambda v: v[1])
    lines = [f"training speed, paper configuration, one 180-batch epoch (batch 100) on the 20,000-pair data; "
             f"load average at start {tuple(round(v, 2) for v in load0)} on {os.cpu_count()} cores",
             "", "the optimisation steps of one epoch, per variant:", "",
             "| variant | s / epoch (steps) | epochs / s | vs torch default | 500 epochs | note |", "|---|---|---|---|---|---|"]
    for name, sec, note in speeds:
        lines.append(f"| {name} | {sec:.3f} | {1 / sec:.3g} | {speeds[0][1] / sec:.2f}× | {500 * sec / 60:.1f} min | {note} |")
    lines += ["", "plus the test evaluation each epoch:", "", "| evaluation | s / epoch |", "|---|---|"]
    lines += [f"| {name} | {sec:.3f} |" for name, sec, _ in evals]
    full_old, full_new = base, speeds_best[1]
    lines += ["", f"whole epoch, before (torch's default Adam, gathered batches, full evaluation every epoch): {full_old:.3f} s; "
              f"now (best variant + k-only evaluation): {full_new:.3f} s — {full_old / full_new:.2f}× faster, "
              f"500 epochs in {500 * full_new / 60:.1f} min"]
    lines += ["", f"the paper: {PAPER_S_PER_EPOCH} s/epoch on an RTX 3090 (≈200 s for 500 epochs)", ""]
    if quick:
        run = _committed_run()
        label = f"committed run ({COMMITTED.name}, read from its sidecar)"
        summ = None
        if run is not None and "history" in run:
            r = run["result"]
            summ = _run_summary(run["history"], r["seconds"], r["epochs"])
    else:
        label = "this run"
        summ = _run_summary(h, res.seconds, res.epochs)
    lines += [f"the paper's run: 500 epochs on the notebook's targets ({label}; this bench's own "
              f"{'3-epoch smoke run' if quick else 'run'}: {res.seconds:.1f} s, data {t_data:.1f} s)", "",
              "| quantity | this machine (2 shared CPU cores) | paper (RTX 3090) |", "|---|---|---|",
              f"| parameters | {count_parameters(res.model.net):,} | 282,625 |"]
    if summ is not None:
        lines += [
            f"| training time | {summ['seconds']:.0f} s ({summ['epochs']} epochs) | ≈200 s |",
            f"| time per epoch | {summ['s_per_epoch']:.2f} s | 0.40 s |",
            f"| epochs per second | {1 / summ['s_per_epoch']:.3g} | 2.5 |",
            f"| final train loss / test MSE (k) | {summ['final_train_loss']:.3e} / {summ['final_test_mse']:.3e} | 1.96e-3 / 2.04e-3 |",
            f"| first epoch with test MSE ≤ 2.04e-3 | {summ['first_epoch_at_paper_mse'] or 'never'} | ≈450 |",
            f"| time to the paper's MSE | {_secs(summ['seconds_to_paper_mse'])} | ≈180 s |",
            f"| first epoch / time to within 5 % of it (≤ 2.14e-3) | {summ['first_epoch_within_5pct'] or 'never'} / "
            f"{_secs(summ['seconds_to_within_5pct'])} | — |",
            f"| the same at this bench's fastest variant ({speeds_best[0]}: {speeds_best[1]:.3f} s/epoch) | "
            f"{_secs(None if summ['first_epoch_within_5pct'] is None else summ['first_epoch_within_5pct'] * speeds_best[1])} "
            f"(to within 5 %), {500 * speeds_best[1]:.0f} s for 500 epochs | ≈200 s |",
        ]
    else:
        lines.append("| (no committed run with a history found) | — | — |")
    lines.append(f"| test MSE k_ν / k_x / k_xν of this run (not trained) | {h['test_mse_k_nu'][-1]:.3e} / "
                 f"{h['test_mse_k_x'][-1]:.3e} / {h['test_mse_k_xnu'][-1]:.3e} | — |")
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
