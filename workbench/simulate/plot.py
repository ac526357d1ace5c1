"""Figures of simulation results (plotting only; inputs are computed ``SimResult`` objects).

The helpers draw and return matplotlib Axes; writing a file is the caller's business (the CLI
and the reports call :func:`save` on them).  This module leaves the backend to matplotlib (the
CLI and the reports choose Agg before they import it)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..errors import InputError


def plot_trajectory(result, r: int = 0, title: str = "", *, fig=None):
    """Draw u(x, t) as a surface and the boundary input u(1, t) = U(t), as the paper's figures do.

    Parameters
    ----------
    result : SimResult
        A result simulated with ``record_state=True``.
    r : int, optional
        The row (initial condition) of the batch to draw (default 0).
    title : str, optional
        The figure's title (default: :func:`default_title`).
    fig : matplotlib.figure.Figure, optional
        The figure to draw into (default: a new 11 × 4.2 in figure).

    Returns
    -------
    tuple of matplotlib.axes.Axes
        ``(surface_axes, boundary_axes)``: the 3-D u(x, t) and the 2-D U(t), u(0, t) panels.

    Raises
    ------
    InputError
        If ``result`` has no recorded states.
    """
    if result.states is None:
        raise InputError("plot_trajectory needs a result simulated with record_state=True")
    st = result.states[r]
    ok = np.all(np.isfinite(st), axis=1)
    t = result.t[ok]
    st = st[ok]
    step_t = max(1, len(t) // 200)
    step_x = max(1, len(result.x) // 100)
    X, TT = np.meshgrid(result.x[::step_x], t[::step_t])
    fig = fig if fig is not None else plt.figure(figsize=(11, 4.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(X, TT, st[::step_t, ::step_x], cmap="viridis", linewidth=0, antialiased=True)
    ax.set_xlabel("x")
    ax.set_ylabel("t")
    ax.set_zlabel("u(x, t)")
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.plot(t, result.control[r][ok], label="u(1, t) = U(t)")
    ax2.plot(t, result.u_boundary[r][ok], label="u(0, t)", ls="--", alpha=0.8)
    if not np.isnan(result.blew_up_at[r]):
        ax2.axvline(result.blew_up_at[r], color="r", ls=":", label=f"blow-up t = {result.blew_up_at[r]:.3g}")
    ax2.set_xlabel("t")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    fig.suptitle(title or default_title(result, r))
    fig.tight_layout()
    return ax, ax2


def default_title(result, r: int = 0) -> str:
    """'chebyshev (gamma = 3, amplitude = 5): gs-exact, paper scheme, kernel notebook — converged'."""
    params = result.plant.get("params", {})
    items = params.items() if isinstance(params, dict) else params
    ptxt = ", ".join(f"{k} = {v:g}" if isinstance(v, (int, float)) else f"{k} = {v}" for k, v in items)
    kern = result.kernel_method if result.kernel_method not in ("none", None) else "no kernel"
    return (f"{result.plant.get('name', 'plant')} ({ptxt}): {result.controller['kind']}, {result.scheme} scheme, "
            f"kernel {kern} — {result.outcome(r).replace('_', ' ')}")


def plot_omega(curves, title: str = "", ylabel: str = "Ω(u(t))", *, ax=None):
    """Draw Ω(t) on a log scale, one line per curve.

    Parameters
    ----------
    curves : iterable of (str, array_like, array_like)
        ``(label, t, omega)`` per line; ``None`` or non-positive values of ``omega`` are gaps.
    title, ylabel : str, optional
        The axes' title and y label.
    ax : matplotlib.axes.Axes, optional
        The axes to draw into (default: a new 6.4 × 4.2 in figure).

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.2))
    styles = ["-", "--", "-.", ":"]
    for i, (label, t, om) in enumerate(curves):
        om = np.array([np.nan if v is None else v for v in om], dtype=float)
        ax.semilogy(t, np.where(om > 0, om, np.nan), label=label, ls=styles[i % len(styles)])
    ax.set_xlabel("t")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    if title:
        ax.set_title(title, fontsize=9)
    ax.figure.tight_layout()
    return ax


def save(axes, path, dpi: int = 110) -> None:
    """Write the figure of ``axes`` (one Axes or a tuple of them) to ``path`` and close it."""
    ax = axes[0] if isinstance(axes, (tuple, list)) else axes
    from ..atomic_write import save_figure

    fig = ax.figure
    try:
        save_figure(fig, path, "--plot", dpi=dpi)
    finally:
        plt.close(fig)
