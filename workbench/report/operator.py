"""Report `operator`: the neural operator — targets, accuracy per term, Sobolev losses.

Writes ``operator.md`` and figures:

* how far the paper notebook's training targets (first-order recursion) are from the
  kernel of eq. `kernel`, in the paper's metric (MSE), next to its reported 2.04e-3;
* a model's learned vs exact kernels (γ = 3, ν = 0.38 and γ = 5, ν = 0.04: the paper's
  Fig. `gainScheduleKernel` cases) and its errors per term k, k_ν, k_x, k_xν;
* test-MSE curves of the loss variants mse / naive Sobolev / normalised Sobolev.

Which model: by default a small one trained here on the paper's architecture (1,000
samples of the paper's distribution, 40 epochs, quick: 200 samples, 6 epochs), so the
report runs in well under a minute on 2 CPU cores.  Set ``WORKBENCH_OPERATOR_MODEL`` to a
checkpoint directory (e.g. the one ``workbench bench operator`` writes,
``.workbench-cache/operator/paper-model``) to report on that model instead; the Sobolev
study always uses the small configuration.
"""

from __future__ import annotations

import os
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .. import plants  # noqa: E402
from ..operator import data as D  # noqa: E402
from ..operator.evaluate import default_eval_config, evaluate  # noqa: E402
from ..studies.operator import PAPER_TEST_MSE, notebook_target_gap, sobolev_study  # noqa: E402
from ..operator.io import load_model  # noqa: E402
from ..operator.model import derivatives, paper_config  # noqa: E402

CASES = ((3.0, 0.38), (5.0, 0.04))
ENV = "WORKBENCH_OPERATOR_MODEL"


def compute(quick: bool) -> dict:
    gap = notebook_target_gap(n_gamma=5 if quick else 20, n_nu=10 if quick else 50)
    cfg = D.DataConfig(n_gamma=4 if quick else 20, n_nu=50, seed=1)
    data = D.generate(cfg, cache_dir=None, progress=False)
    epochs = 6 if quick else 40
    study = sobolev_study(data, paper_config(), epochs=epochs, terms="full", progress=True)
    path = os.environ.get(ENV)
    if path:
        model, source = load_model(path), f"checkpoint `{path}` ({ENV})"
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
    return {"gap": gap, "study": study, "eval": ev, "source": source, "cases": cases, "epochs": epochs}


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
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_study(study, path) -> None:
    fig, axes = plt.subplots(1, 4, figsize=(17, 3.8))
    for i, q in enumerate(("k", "k_nu", "k_x", "k_xnu")):
        ax = axes[i]
        for name, res in study.results.items():
            ax.semilogy(np.arange(1, len(res.history[f"test_mse_{q}"]) + 1), res.history[f"test_mse_{q}"], label=name)
        ax.set_title(f"test MSE of {q}")
        ax.set_xlabel("epoch")
        ax.grid(alpha=0.3)
        if i == 0:
            ax.axhline(PAPER_TEST_MSE, color="k", lw=0.8, ls=":", label="paper 2.04e-3")
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write(out_dir: pathlib.Path, quick: bool) -> list[pathlib.Path]:
    out_dir = pathlib.Path(out_dir)
    r = compute(quick)
    f_cases = out_dir / "operator_kernels.png"
    f_study = out_dir / "operator_sobolev.png"
    _plot_cases(r["cases"], f_cases)
    _plot_study(r["study"], f_study)
    gap, study, ev = r["gap"], r["study"], r["eval"]

    L = ["# Neural operator (DeepONet) for the gain kernel", ""]
    L += ["Regenerate: `workbench report operator` (set `WORKBENCH_OPERATOR_MODEL=DIR` to report on a trained "
          "checkpoint). Train the paper's network: `workbench train --out MODEL` (defaults = the paper's settings); "
          "timings: `workbench bench operator`.", ""]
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
    md.write_text("\n".join(L) + "\n", encoding="utf-8")
    return [md, f_cases, f_study]
