"""Figures of simulation results (plotting only; inputs are computed ``SimResult`` objects)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from ..errors import InputError


def plot_trajectory(result, path, r: int = 0, title: str = "") -> None:
    """u(x, t) as a surface and the boundary input u(1, t) = U(t), as the paper's figures draw them."""
    if result.states is None:
        raise InputError("plot_trajectory needs a result simulated with record_state=True")
    st = result.states[r]
    ok = np.all(np.isfinite(st), axis=1)
    t = result.t[ok]
    st = st[ok]
    step_t = max(1, len(t) // 200)
    step_x = max(1, len(result.x) // 100)
    X, TT = np.meshgrid(result.x[::step_x], t[::step_t])
    fig = plt.figure(figsize=(11, 4.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(X, TT, st[::step_t, ::step_x], cmap="viridis", linewidth=0, antialiased=True)
    ax.set_xlabel("x")
    ax.set_ylabel("t")
    ax.set_zlabel("u(x, t)")
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.plot(t, result.control[r][ok], label="u(1, t) = U(t)")
    ax2.plot(t, result.u_boundary[r][ok], label="u(0, t)", alpha=0.7)
    if not np.isnan(result.blew_up_at[r]):
        ax2.axvline(result.blew_up_at[r], color="r", ls="--", label=f"blow-up t = {result.blew_up_at[r]:.3g}")
    ax2.set_xlabel("t")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    fig.suptitle(title or default_title(result, r))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def default_title(result, r: int = 0) -> str:
    """'chebyshev (gamma = 3, amplitude = 5): gs-exact, paper scheme, kernel notebook — converged'."""
    params = result.plant.get("params", {})
    items = params.items() if isinstance(params, dict) else params
    ptxt = ", ".join(f"{k} = {v:g}" if isinstance(v, (int, float)) else f"{k} = {v}" for k, v in items)
    kern = result.kernel_method if result.kernel_method not in ("none", None) else "no kernel"
    return (f"{result.plant.get('name', 'plant')} ({ptxt}): {result.controller['kind']}, {result.scheme} scheme, "
            f"kernel {kern} — {result.outcome(r).replace('_', ' ')}")


def plot_omega(curves, path, title: str = "", ylabel: str = "Ω(u(t))") -> None:
    """Ω(t) on a log scale; ``curves`` = [(label, t, omega)]."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for label, t, om in curves:
        om = np.array([np.nan if v is None else v for v in om], dtype=float)
        ax.semilogy(t, np.where(om > 0, om, np.nan), label=label)
    ax.set_xlabel("t")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
