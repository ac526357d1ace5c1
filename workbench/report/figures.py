"""Shared matplotlib helpers (Agg backend). Plotting only: inputs are computed results."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..atomic_write import save_figure  # noqa: E402


def plot_kernel_family(sol, path, title: str = "") -> None:
    """k(x, ν) as a surface over (x, ν) and as curves, like the paper's kernel figures."""
    X, NU = np.meshgrid(sol.x, sol.nus)
    fig = plt.figure(figsize=(11, 4.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(X, NU, sol.k, cmap="viridis", linewidth=0, antialiased=True)
    ax.set_xlabel("x")
    ax.set_ylabel("ν")
    ax.set_zlabel("k(x, ν)")
    ax2 = fig.add_subplot(1, 2, 2)
    idx = np.unique(np.linspace(0, len(sol.nus) - 1, 6).astype(int))
    for i in idx:
        ax2.plot(sol.x, sol.k[i], label=f"ν = {sol.nus[i]:.3g}")
    ax2.set_xlabel("x")
    ax2.set_ylabel("k(x, ν)")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=110)
    plt.close(fig)


CONV_STYLE = (("o", "-"), ("s", "--"), ("^", "-."), ("v", ":"), ("D", (0, (5, 1, 1, 1))), ("P", (0, (3, 1))))


def plot_convergence(ns, errors: dict, path, title: str = "") -> None:
    """log-log error against n for each quantity, with an h² guide; below, error × n² on a linear
    axis (flat = second order), which separates curves that coincide on the log axes (k_ν, k_xν).

    Each quantity has its own marker and line style, not only its own colour."""
    fig, (ax, axc) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True, gridspec_kw={"height_ratios": [2.2, 1]})
    ns = np.asarray(ns, dtype=float)
    for i, (name, err) in enumerate(errors.items()):
        marker, ls = CONV_STYLE[i % len(CONV_STYLE)]
        kw = dict(color=f"C{i}", marker=marker, ls=ls, ms=7 - i % 3, mfc="none" if i % 2 else f"C{i}", mew=1.3)
        ax.loglog(ns, err, label=name, **kw)
        err = np.asarray(err, dtype=float)
        if err.max() > 1e-12:  # at rounding level the error does not scale with h²
            axc.semilogx(ns, err * ns ** 2, label=name, **kw)
    ref = max(max(e) for e in errors.values())
    ax.loglog(ns, ref * (ns[0] / ns) ** 2, "k--", lw=1, label="O(h²)")
    ax.set_ylabel("sup error")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    axc.set_xlabel("n (grid x_i = i/n)")
    axc.set_ylabel("sup error × n²", fontsize=9)
    axc.set_ylim(bottom=0)
    axc.grid(alpha=0.3, which="both")
    axc.legend(fontsize=7, ncol=2, loc="center right")
    axc.set_title("error constant: flat = second order (quantities at rounding level omitted)", fontsize=8)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    save_figure(fig, path, "report", dpi=110)
    plt.close(fig)
