"""Report `operator`: the neural operator — targets, accuracy per term, Sobolev losses.

Writes ``operator.md`` and figures:

* how far the paper notebook's training targets (first-order recursion) are from the
  kernel of eq. `kernel`, in the paper's metric (MSE), next to its reported 2.04e-3;
* a model's learned vs exact kernels (γ = 3, ν = 0.38 and γ = 5, ν = 0.04: the paper's
  Fig. `gainScheduleKernel` cases) and its errors per term k, k_ν, k_x, k_xν;
* test-MSE curves of the loss variants mse / naive Sobolev / normalised Sobolev.

* the committed paper-configuration networks (``models/paper_notebook``: the notebook's
  targets, to reproduce the paper; ``models/paper_solver``: the true kernel): their
  training runs (from the sidecars), test MSE against the paper's 2.04e-3, errors on fresh
  samples, and why the MSE differs (``models/paper_notebook/mse_investigation.json``);
* ``speedup.md`` / ``speedup.json``: the paper's Table I side by side and the closed-loop
  timing (:mod:`workbench.bench.speedup`, computed there; drawn here).

Which model for the per-term accuracy: the committed ``models/paper_solver`` when present,
else a small one trained here (1,000 samples, 40 epochs; quick: 200 samples, 6 epochs).
Set ``WORKBENCH_OPERATOR_MODEL`` to a checkpoint directory to report on that one instead;
the Sobolev study always uses the small configuration.
"""

from __future__ import annotations

import json
import os
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..atomic_write import save_figure, write_text  # noqa: E402
from .. import plants  # noqa: E402
from ..operator import data as D  # noqa: E402
from ..operator.evaluate import default_eval_config, evaluate  # noqa: E402
from ..studies.operator import PAPER_TEST_MSE, notebook_target_gap, sobolev_study  # noqa: E402
from ..operator.io import load_model  # noqa: E402
from ..operator.model import derivatives, paper_config  # noqa: E402

CASES = ((3.0, 0.38), (5.0, 0.04))
ENV = "WORKBENCH_OPERATOR_MODEL"
MODELS = pathlib.Path(__file__).resolve().parents[2] / "models"
COMMITTED = {"notebook": MODELS / "paper_notebook", "solver": MODELS / "paper_solver"}
# the notebook's printed training log (epoch, train loss, test loss), gainScheduling.ipynb
NOTEBOOK_LOG = ((0, 263.42, 35.896), (50, 0.21678, 0.13211), (100, 0.027845, 0.060922), (150, 0.01115, 0.0069378),
                (200, 0.0032688, 0.0031304), (250, 0.0032271, 0.0027508), (300, 0.0023419, 0.0024126),
                (350, 0.0021637, 0.0021923), (400, 0.0020675, 0.0020883), (450, 0.002013, 0.0020407))


def _committed(quick: bool) -> dict:
    """The committed networks that exist, each with fresh-sample evaluations."""
    out = {}
    for name, path in COMMITTED.items():
        if not (path / "weights.safetensors").exists():
            continue
        model = load_model(path)
        n_g, n_n = (3, 5) if quick else (10, 20)
        evs = {"solver": evaluate(model, default_eval_config(model, n_gamma=n_g, n_nu=n_n))}
        if name == "notebook":
            evs["notebook"] = evaluate(model, default_eval_config(model, n_gamma=n_g, n_nu=n_n, targets="notebook"))
        inv = path / "mse_investigation.json"
        readme = path / "README.md"
        out[name] = {"model": model, "path": path, "evals": evs,
                     "investigation": json.loads(inv.read_text()) if inv.exists() else None,
                     "command": _command_from(readme)}
    return out


def _command_from(readme: pathlib.Path) -> str | None:
    if not readme.exists():
        return None
    for line in readme.read_text().splitlines():
        if line.strip().startswith("workbench train"):
            return line.strip()
    return None


def compute(quick: bool) -> dict:
    gap = notebook_target_gap(n_gamma=5 if quick else 20, n_nu=10 if quick else 50)
    cfg = D.DataConfig(n_gamma=4 if quick else 20, n_nu=50, seed=1)
    data = D.generate(cfg, cache_dir=None, progress=False)
    epochs = 6 if quick else 40
    study = sobolev_study(data, paper_config(), epochs=epochs, terms="full", progress=True)
    path = os.environ.get(ENV)
    committed = _committed(quick)
    if path:
        model, source = load_model(path), f"checkpoint `{path}` ({ENV})"
    elif "solver" in committed:
        model, source = committed["solver"]["model"], "the committed `models/paper_solver` (paper size, true-kernel targets)"
    else:
        model = study.results["mse"].model
        source = f"the small MSE-trained model of the Sobolev study ({len(data)} samples, {epochs} epochs)"
    ev = evaluate(model, default_eval_config(model, n_gamma=3 if quick else 10, n_nu=5 if quick else 20))
    cases = []
    for g, nu in CASES:
        plant = plants.chebyshev(g)
        exact, _ = D.solver_targets(plant, np.array([nu]), model.grid)
        cases.append({"gamma": g, "nu": nu, "x": model.grid, "net": derivatives(model, plant, [nu]),
                      "exact": {q: v[0] for q, v in exact.items()}})
    from ..studies import speedup

    sp = speedup.compute(quick, loop_T=0.004 if quick else None)
    return {"gap": gap, "study": study, "eval": ev, "source": source, "cases": cases, "epochs": epochs,
            "committed": committed, "speedup": sp}


def _plot_training(committed, path) -> None:
    """Test MSE of k per epoch of the committed runs, with the notebook's printed log."""
    fig, ax = plt.subplots(figsize=(7.5, 4.4))
    for name, c in committed.items():
        h = c["model"].metadata.get("history")
        if h:
            ax.semilogy(np.arange(1, len(h["test_mse_k"]) + 1), h["test_mse_k"], label=f"{c['path'].name}: test MSE (k)")
    e, tr, te = (np.array(v) for v in zip(*NOTEBOOK_LOG))
    ax.semilogy(e + 1, te, "ko", ms=4, label="paper notebook: test loss (printed every 50 epochs)")
    ax.axhline(PAPER_TEST_MSE, color="k", lw=0.8, ls=":", label="paper's final 2.04e-3")
    ax.set_xlabel("epoch")
    ax.set_ylabel("test MSE of k (own targets)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    ax.set_title("paper-configuration DeepONet, 500 epochs, StepLR 50 / 0.5")
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=110)
    plt.close(fig)


def _committed_md(committed, f_train) -> list[str]:
    if not committed:
        return ["## The committed paper networks", "", "None found under `models/` (see the README to train them).", ""]
    L = ["## The committed paper networks", "",
         "Paper configuration (ReLU, branch [101, 512, 256, 256], trunk [1, 128, 256], 282,625 parameters), paper "
         "settings (Adam 1e-3, weight decay 1e-4, StepLR 50 / 0.5, batch 100, 500 epochs, random 90/10 split of "
         "100 γ × 200 ν), trained on CPU by `workbench train` (fused Adam, 1 thread). Test MSE is on the model's "
         "own 2,000-pair test split and its own targets, as the paper's; the fresh-sample columns use new γ and ν "
         "draws (γ values the network never saw).", "",
         "| model | targets | epochs | train time | s / epoch | train loss | test MSE (k) | paper | fresh: MSE vs own targets "
         "| fresh: MSE vs true k | first epoch ≤ 2.04e-3 | first epoch ≤ 2.14e-3 (paper + 5 %) |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, c in committed.items():
        m = c["model"].metadata
        r = m.get("result", {})
        h = m.get("history", {})
        first = next((i + 1 for i, v in enumerate(h.get("test_mse_k", [])) if v <= PAPER_TEST_MSE), None)
        near = next((i + 1 for i, v in enumerate(h.get("test_mse_k", [])) if v <= 1.05 * PAPER_TEST_MSE), None)
        per = r.get("seconds", 0) / max(1, r.get("epochs", 1))
        own = c["evals"].get("notebook", c["evals"]["solver"]).terms["k"].mse
        true = c["evals"]["solver"].terms["k"].mse
        ep = r.get("epochs", 0)
        L.append(f"| `{c['path'].relative_to(MODELS.parent)}` | {name} | {ep} | {r.get('seconds', float('nan')):.0f} s "
                 f"| {r.get('seconds', 0) / max(1, ep):.2f} | {r.get('final_train_loss', float('nan')):.3e} "
                 f"| {r.get('test_mse_k', float('nan')):.3e} | 2.04e-3 | {own:.3e} | {true:.4g} "
                 f"| {_epoch_time(first, per)} | {_epoch_time(near, per)} |")
    L += [""] + [f"Reproduce `{c['path'].name}`: `{c['command']}`" for c in committed.values() if c["command"]] + [""]
    L += [f"![training curves]({f_train.name})", ""]
    inv = next((c["investigation"] for c in committed.values() if c["investigation"]), None)
    if inv:
        L += ["## Why the test MSE differs from the paper's 2.04e-3", "", inv.get("summary", ""), ""]
        rows = inv.get("runs", [])
        if rows:
            L += ["| run | targets | output order | data seed | init/split seed | epochs | test MSE (k) | mean k² of the data | note |",
                  "|---|---|---|---|---|---|---|---|---|"]
            for x in rows:
                L.append(f"| {x.get('name', '')} | {x.get('targets', '')} | {x.get('order', '')} | {x.get('data_seed', '')} "
                         f"| {x.get('seed', '')} | {x.get('epochs', '')} | {_g(x.get('test_mse_k'), '.3e')} "
                         f"| {_g(x.get('mean_k2'), '.4g')} | {x.get('note', '')} |")
            L.append("")
        for f in inv.get("findings", []):
            L.append(f"- {f}")
        L.append("")
    return L


def _epoch_time(epoch, per: float) -> str:
    return "never" if epoch is None else f"{epoch} ({epoch * per:.0f} s)"


def _g(v, fmt: str) -> str:
    return "—" if v is None else format(v, fmt)


def _t(v) -> str:
    if v is None:
        return "—"
    return f"{v * 1e3:.3g} ms" if v < 1 else f"{v:.3g} s"


SPEEDUP_METHODS = (("notebook", "notebook loop (paper's analytical)", "C3", "o", "-"),
                   ("fft", "FFT solver", "C0", "s", "--"),
                   ("operator", "network, trunk at n points", "C2", "^", "-."),
                   ("operator_cached", "network, cached trunk", "C2", "v", ":"),
                   ("table", "gs-table lookup", "C1", "D", (0, (5, 1, 1, 1, 1, 1))))
DX_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def _plot_speedup(sp: dict, path) -> None:
    """Left: kernel time against dx per method (the paper's two columns as crosses).
    Right: error against time — the equal-accuracy view (lower left wins).  Each method has
    its own colour, marker and line style; on the right the marker says dx (its own legend),
    so points that crowd together (the gs-table's) need no overlapping text labels."""
    from matplotlib.lines import Line2D

    rows = sp["rows"]
    dx = np.array([r["dx"] for r in rows])
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(16, 4.9), gridspec_kw={"width_ratios": [1, 1, 0.55]})
    for key, label, color, marker, ls in SPEEDUP_METHODS:
        a1.loglog(dx, [r[f"{key}_s"] for r in rows], color=color, marker=marker, ls=ls, ms=6,
                  mfc="none" if key == "operator_cached" else color, label=label)
    a1.loglog(dx, [r["paper_analytical_s"] for r in rows], "x--", color="C3", ms=8, lw=1, label="paper: analytical")
    a1.loglog(dx, [r["paper_operator_s"] for r in rows], "+--", color="C2", ms=10, lw=1,
              label="paper: neural operator (GPU)")
    a1.set_xlabel("dx")
    a1.set_ylabel("time for one kernel (s)")
    a1.invert_xaxis()
    a1.grid(alpha=0.3, which="both")
    a1.legend(fontsize=7)
    a1.set_title("kernel time per dx (this CPU vs the paper)")
    method_handles = []
    for key, label, color, _, ls in SPEEDUP_METHODS:
        if key == "operator_cached":
            continue
        ts = [r[f"{key}_s"] for r in rows]
        es = [r[f"{key}_err"] for r in rows]
        a2.loglog(ts, es, color=color, ls=ls, lw=1.3)
        for j, (t_, e_) in enumerate(zip(ts, es)):
            a2.loglog([t_], [e_], color=color, ls="none", marker=DX_MARKERS[j % len(DX_MARKERS)], ms=7, mfc="none",
                      mew=1.4)
        method_handles.append(Line2D([], [], color=color, ls=ls, lw=1.3, label=label))
    a2.axhline(1e-3, color="k", lw=0.8, ls=(0, (1, 2)))
    method_handles.append(Line2D([], [], color="k", lw=0.8, ls=(0, (1, 2)), label="error 1e-3"))
    dx_handles = [Line2D([], [], color="0.2", ls="none", marker=DX_MARKERS[j % len(DX_MARKERS)], ms=7, mfc="none",
                         mew=1.4, label=f"dx = {r['dx']:g}") for j, r in enumerate(rows)]
    a2.set_xlabel("time for one kernel (s)")
    a2.set_ylabel("max error against the converged kernel")
    a2.grid(alpha=0.3, which="both")
    leg = a2.legend(handles=method_handles, fontsize=7, loc="lower right", title="method", title_fontsize=7)
    a2.add_artist(leg)
    a2.legend(handles=dx_handles, fontsize=7, loc="upper right", title="marker: dx", title_fontsize=7)
    # the gs-table's points crowd within a factor ~2 in time: a third panel draws them apart, on linear axes
    ts = np.array([r["table_s"] for r in rows]) * 1e6
    es = np.array([r["table_err"] for r in rows])
    a3.plot(ts, es, color="C1", ls=SPEEDUP_METHODS[-1][4], lw=1)
    for j, (t_, e_, r) in enumerate(zip(ts, es, rows)):
        a3.plot([t_], [e_], color="C1", ls="none", marker=DX_MARKERS[j % len(DX_MARKERS)], ms=7, mfc="none", mew=1.4)
        a3.annotate(f"dx = {r['dx']:g}", (t_, e_), fontsize=7, xytext=(5, 6 if j % 2 == 0 else -12),
                    textcoords="offset points")  # alternately above and below: neighbours never share a line
    a3.margins(0.2)
    a3.set_xlabel("time for one kernel (µs)")
    a3.set_ylabel("max error")
    a3.grid(alpha=0.3)
    a3.set_title("gs-table lookup, zoomed (linear axes)", fontsize=10)
    a2.set_title("error vs time (marker: dx); lower left wins")
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=110)
    plt.close(fig)


def _speedup_md(sp: dict, fig_name: str) -> list[str]:
    L = ["# Speedup: the paper's Table I side by side", "",
         "Regenerate: `workbench report operator` (writes this file too) or `workbench bench speedup [--quick] [--json]`. "
         f"{'**QUICK size**: dx = 0.01, 0.001, 0.0005 and a 400-step closed loop. ' if sp['quick'] else ''}"
         "The paper's \"analytical\" column is its notebook's first-order Python loop; its network column timed a "
         "freshly built, untrained network per dx on a GPU. Here every number is measured in one run on this "
         "machine's CPU (1 torch thread), errors against a converged reference (Romberg at n = "
         f"{sp['reference_n']}), maximised over the cases (γ, ν) = "
         + ", ".join(f"({g:g}, {v:g})" for g, v in sp["cases"]) + f". Network: {sp['model']}.", "",
         "**Sensitive to the machine:** every time (load average at the end; ratios within one run are steadier); "
         "the errors are deterministic to ~1e-12.", "",
         "| dx | paper: analytical | paper: NO | paper speedup | notebook loop | FFT solver | network | network, cached trunk "
         "| gs-table | notebook err | FFT err | network err | table err | network / notebook | fastest |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sp["rows"]:
        L.append(f"| {r['dx']:g} | {r['paper_analytical_s']:g} s | {r['paper_operator_s']:g} s | {r['paper_speedup']:g}× "
                 f"| {_t(r['notebook_s'])} | {_t(r['fft_s'])} | {_t(r['operator_s'])} | {_t(r['operator_cached_s'])} "
                 f"| {_t(r['table_s'])} | {r['notebook_err']:.2e} | {r['fft_err']:.2e} | {r['operator_err']:.2e} "
                 f"| {r['table_err']:.2e} | {r['speedup_operator_vs_notebook']:.3g}× | {r['fastest']} |")
    eq = sp["equal_accuracy"]
    L += ["", "## Equal accuracy: one kernel with max error ≤ 1e-3", "", "| method | n | time | error | how |",
          "|---|---|---|---|---|"]
    for m in ("notebook", "fft", "table", "operator"):
        e = eq[m]
        extra = (f" (ν-step {e['nu_step']:g}: {e['table_rows_for_nu_in_[-5,5]']} rows of n + 1 values for ν ∈ [−5, 5], "
                 "built once per plant)") if m == "table" else ""
        L.append(f"| {m} | {e['n'] if e['n'] is not None else '—'} | {_t(e['s'])} | {e['err']:.2e} | {e['how']}{extra} |")
    rows = sp["rows"]
    L += ["", "**Who wins.** " + "; ".join(f"dx = {r['dx']:g}: fastest {r['fastest']}, most accurate {r['most_accurate']}"
                                           for r in rows) + ". "
          f"At equal accuracy (1e-3) the fastest is {eq['fastest']} ({_t(eq[eq['fastest']]['s'])}); the FFT solver needs "
          f"{_t(eq['fft']['s'])} with nothing precomputed, the notebook loop would need {_t(eq['notebook']['s'])}, and the "
          f"network never gets there (error floor {eq['operator']['err']:.2g}, its training error). The paper's "
          "speedups compare the network with a first-order Python loop; against the project's solver the network is "
          f"{rows[-1]['operator_s'] / rows[-1]['fft_s']:.3g}× the FFT time at dx = {rows[-1]['dx']:g} "
          f"({rows[-1]['operator_cached_s'] / rows[-1]['fft_s']:.3g}× with its trunk cached) and "
          f"{rows[-1]['operator_err'] / max(rows[-1]['fft_err'], 1e-300):.2g}× its error.", "",
          f"![time and error per method]({fig_name})", ""]
    cl = sp["closed_loop"]
    L += ["## The closed loop, timed like the paper's run", "",
          f"Paper scheme, 100 nodes, dt = {cl['dt']:g}, γ = 3, u₀ = 0.37; each run scaled to 400,000 steps (T = 4); "
          f"network {cl['model']}.", "",
          "| controller | engine | run to T | wall time (400k steps) | wall − open-loop wall | one kernel call × 400k "
          "| notebook's kernel time | max abs(u − u_gs-exact) at T |", "|---|---|---|---|---|---|---|---|"]
    for name, r in cl["runs"].items():
        L.append(f"| {name} | {r['engine']} | {r['T']:g} | {r['wall_s_scaled']:.3g} s | {r['kernel_share_s_scaled']:.3g} s "
                 f"| {r['kernel_s_scaled']:.3g} s | {'≈%g s' % r['paper_kernel_s'] if r['paper_kernel_s'] else '—'} "
                 f"| {r.get('max_abs_diff_vs_gs_exact_at_T', 0.0):.2e} |")
    L.append(f"| notebook loop (one solve × 400k) | python | — | — | — | {cl['notebook_loop_kernel_s_scaled']:.3g} s | ≈177 s | — |")
    m = sp["machine"]
    L += ["", "'wall − open-loop wall': the kernel's share of the run (the same loop with U = 0 subtracted); 'one kernel "
          "call × 400k': the per-step kernel call alone, in numpy (gs-exact: the vectorised recursion — the compiled loop "
          "runs it faster, inside the step). gs-operator runs on the numpy loop, so its run is cut to T = "
          f"{cl['runs'].get('gs-operator', {}).get('T', 0):g} and scaled.", "",
          f"Measured in {m['seconds']:.0f} s on {m['cpus']} shared CPU cores, load average {m['loadavg_start']} → "
          f"{m['loadavg_end']} (1 / 5 / 15 min)."]
    return L


def _write_speedup(sp: dict, out_dir: pathlib.Path) -> list[pathlib.Path]:
    fig = out_dir / "speedup_time_error.png"
    _plot_speedup(sp, fig)
    md = out_dir / "speedup.md"
    write_text(md, "\n".join(_speedup_md(sp, fig.name)) + "\n", "report")
    js = out_dir / "speedup.json"
    write_text(js, json.dumps({"version": 1} | sp, allow_nan=False) + "\n", "report")
    return [md, fig, js]


def _plot_cases(cases, path) -> None:
    fig, axes = plt.subplots(2, len(cases), figsize=(5.2 * len(cases), 6.4), squeeze=False)
    for j, c in enumerate(cases):
        ax = axes[0, j]
        ax.plot(c["x"], c["exact"]["k"], label="k (solver)")
        ax.plot(c["x"], c["net"]["k"][0], "--", label="k̂ (network)")
        ax.set_title(f"γ = {c['gamma']:g}, ν = {c['nu']:g}")
        ax.set_xlabel("x")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        ax = axes[1, j]
        for q in ("k", "k_nu", "k_x", "k_xnu"):
            err = np.abs(c["net"][q][0] - c["exact"][q])
            ax.semilogy(c["x"], np.maximum(err, 1e-16), label=f"abs error of {q}")
        ax.set_xlabel("x")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=110)
    plt.close(fig)


def _plot_study(study, path) -> None:
    fig, axes = plt.subplots(1, 4, figsize=(17, 3.8))
    for i, q in enumerate(("k", "k_nu", "k_x", "k_xnu")):
        ax = axes[i]
        for name, res in study.results.items():
            ys = res.history[f"test_mse_{q}"]
            per_epoch = len(ys) == len(res.history["test_mse_k"])
            xs = np.arange(1, len(ys) + 1) if per_epoch else np.asarray(res.history["full_eval_epoch"])
            ax.semilogy(xs, ys, "-" if per_epoch else "o-", ms=3, label=name)
        ax.set_title(f"test MSE of {q}")
        ax.set_xlabel("epoch")
        ax.grid(alpha=0.3)
        if i == 0:
            ax.axhline(PAPER_TEST_MSE, color="k", lw=0.8, ls=":", label="paper 2.04e-3")
            ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=110)
    plt.close(fig)


def write(out_dir: pathlib.Path, quick: bool) -> list[pathlib.Path]:
    out_dir = pathlib.Path(out_dir)
    r = compute(quick)
    f_cases = out_dir / "operator_kernels.png"
    f_study = out_dir / "operator_sobolev.png"
    f_train = out_dir / "operator_training.png"
    _plot_cases(r["cases"], f_cases)
    _plot_study(r["study"], f_study)
    _plot_training(r["committed"], f_train)
    gap, study, ev = r["gap"], r["study"], r["eval"]

    L = ["# Neural operator (DeepONet) for the gain kernel", ""]
    L += ["Regenerate: `workbench report operator` (set `WORKBENCH_OPERATOR_MODEL=DIR` to report on a trained "
          "checkpoint). Train the paper's network: `workbench train --out MODEL` (defaults = the paper's settings); "
          "timings: `workbench bench operator`; Table I: [speedup.md](speedup.md).", "",
          "**Sensitive to rounding and threads:** every trained number (test MSEs, the Sobolev table) depends on the "
          "float32 summation order, which changes with the BLAS build and the torch thread count; regenerated on "
          "another machine the normalised-Sobolev test MSE of k moved 38.69 → 37.91 (2%), and small runs like the "
          "Sobolev study can move by several %. The committed networks' numbers are read from their sidecars (fixed). "
          "The target-gap table below is float64 and stable to ~1e-12.", ""]
    L += _committed_md(r["committed"], f_train)
    L += ["## The notebook's training targets are not the kernel of eq. `kernel`", ""]
    L += [
        f"Over {gap.n_samples} draws of the paper's distribution (γ ~ U(3, 8), ν ~ U(−5, 5)) on the notebook grid "
        "x = 0.01 … 1, the notebook's recursion κ_i = h Σ_{m=1}^{i−1} κ_{i−m} β_m − β_i (first order, drops the "
        "m = 0 term, shifted one cell) differs from the solver's kernel (Romberg, ~1e-11) by:",
        "",
        "| MSE | rel. L2 | max abs | mean k² | sup abs k | γ+ν of the worst sample |",
        "|---|---|---|---|---|---|",
        f"| {gap.mse:.4g} | {gap.rel_l2:.3g} | {gap.max_abs:.4g} | {gap.mean_square_k:.4g} | {gap.sup_k:.4g} | "
        f"{gap.worst_gamma_plus_nu:.3g} |",
        "",
        "| band of abs(γ+ν) | MSE(κ − k) | samples |",
        "|---|---|---|",
        *[f"| [{lo:g}, {hi:g}) | {m:.4g} | {c} |" for lo, hi, m, c in gap.mse_by_band],
        "",
        f"**Finding.** The paper's test MSE {PAPER_TEST_MSE:g} measures the fit to these targets; the targets "
        f"themselves sit at MSE {gap.mse:.3g} from the true kernel, {gap.mse / PAPER_TEST_MSE:.3g}× larger. "
        "The error is largest near γ+ν = 0, where β ≈ 5 is nearly constant and k(1) ≈ −5e⁵ ≈ −742. "
        f"Relative to mean k² = {gap.mean_square_k:.4g}, the paper's MSE is {PAPER_TEST_MSE / gap.mean_square_k:.2g} "
        f"and the target gap {gap.mse / gap.mean_square_k:.2g}: the published network approximates the "
        "recursion, not k, and its error against k is bounded below by roughly the target gap.",
        "",
        "## Accuracy per term",
        "",
        f"Model: {r['source']}. {ev.n_samples} fresh samples from its training ranges; targets from the solver; "
        "network derivatives exact in float64 (forward-mode tangents, ∂_ν through β_ν and ν).",
        "",
        "| term | MSE | rel. L2 | max abs | sup abs target |",
        "|---|---|---|---|---|",
        *[f"| {q} | {e.mse:.4g} | {e.rel_l2:.3g} | {e.max_abs:.4g} | {e.sup_target:.4g} |" for q, e in ev.terms.items()],
        "",
        "With ReLU, ∂_x k̂ is piecewise constant in x and ∂_x of the trunk is a step function, so k_x and k_xν "
        "are fitted only as well as a staircase can: the smoothness Theorems 2 and 4 assume needs tanh/SiLU "
        "(`--activation tanh`).",
        "",
        f"![learned vs exact kernels]({f_cases.name})",
        "",
        "## Sobolev losses: does normalisation stop the derivatives swamping k?",
        "",
        f"Same data ({len(study.data)} samples), initialisation and schedule (Adam 1e-3, StepLR every "
        f"{max(1, r['epochs'] // 4)} epochs), {r['epochs']} epochs, full-kernel terms (k, k_ν, k_x, k_xν). "
        "Naive: Σ_q MSE(q); normalised: Σ_q (mean k² / mean q²) MSE(q).",
        "",
        "| variant | test MSE k | k_ν | k_x | k_xν | weights w_k_ν, w_k_x, w_k_xν |",
        "|---|---|---|---|---|---|",
    ]
    for name, res in study.results.items():
        f = study.final(name)
        w = res.weights
        ws = ", ".join(f"{w[q]:.3g}" for q in ("k_nu", "k_x", "k_xnu")) if "k_nu" in w else "—"
        L.append(f"| {name} | {f['k']:.4g} | {f['k_nu']:.4g} | {f['k_x']:.4g} | {f['k_xnu']:.4g} | {ws} |")
    fm, fn, fz = (study.final(v)["k"] for v in ("mse", "sobolev-naive", "sobolev-normalised"))
    if fn <= 1.1 * fm:
        verdict = "Here the naive sum does not swamp k (within 10% of MSE-only training)."
    elif fz <= 1.1 * fm:
        verdict = "The naive sum swamps k; normalisation removes that (k within 10% of MSE-only training)."
    elif fz < fn:
        verdict = f"The naive sum swamps k; normalisation helps but k stays {fz / fm:.3g}× worse than MSE-only."
    else:
        verdict = "The naive sum swamps k and normalisation does not help."
    if fz < 0.9 * fm:
        verdict += f" The normalised Sobolev loss even improves k over MSE-only training ({fz / fm:.3g}×)."
    L += [
        "",
        f"**Measured.** Test MSE of k: mse {fm:.4g}, naive Sobolev {fn:.4g} ({fn / fm:.3g}× mse), normalised "
        f"Sobolev {fz:.4g} ({fz / fm:.3g}× mse). {verdict} (Small configuration; the paper's statement is about "
        "its full-size run.)",
        "",
        f"![Sobolev loss curves]({f_study.name})",
        "",
    ]
    md = out_dir / "operator.md"
    write_text(md, "\n".join(L) + "\n", "report")
    summary = {"version": 1, "committed": {name: {"path": str(c["path"].relative_to(MODELS.parent)),
                                    "test_mse_k": c["model"].metadata.get("result", {}).get("test_mse_k"),
                                    "fresh_mse_true_k": c["evals"]["solver"].terms["k"].mse}
                             for name, c in r["committed"].items()},
               "paper_test_mse": PAPER_TEST_MSE, "target_gap_mse": gap.mse}
    js = out_dir / "operator_summary.json"
    write_text(js, json.dumps(summary, allow_nan=False) + "\n", "report")
    return [md, f_cases, f_study, f_train, js, *_write_speedup(r["speedup"], out_dir)]
