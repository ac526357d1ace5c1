"""The fast non-rigorous path: the DeepONet's Taylor recursion in plain float64 on a tensor grid.

It proves nothing: it is for dense sampling of lower-bound candidates (every lower bound the
certifier reports is re-evaluated with enclosures), and for the timing table.
"""

from __future__ import annotations

import time

import numpy as np

from ...arith.intervals import Enclosure
from .activations import _critical_table
from .activations import check_order
from .mlp import Layer, cell_center, layers_of
from .deeponet import (
    net_and_config,
    branch_input_derivs,
    branch_taylor,
    kernel_enclosures,
    trunk_taylor,
)


FLOAT_PATH_MAX_ORDER = 3  # the float recursion's highest order (the rigorous jets go to 4 for tanh)


def _act_points_float(act: str, y: np.ndarray, M: int) -> list[np.ndarray]:
    if act == "relu":
        return [np.maximum(y, 0.0), (y > 0).astype(np.float64)][: M + 1]
    if act == "tanh":
        t = np.tanh(y)
        q = 1.0 - t * t
        return [t, q, -2.0 * t * q, q * (4.0 - 6.0 * q)][: M + 1]
    from scipy.special import expit

    s = expit(y)
    c = expit(-y)
    sc = s * c
    return [y * s, s * (1.0 + y * c), sc * (2.0 + y * (c - s)), sc * (3.0 * (c - s) + y * (1.0 - 6.0 * sc))][: M + 1]


def _act_taylor_float(act: str, Y: list) -> list:
    M = len(Y) - 1
    D = _act_points_float(act, Y[0], M)
    out = [D[0]]
    if M >= 1:
        out.append(D[1] * Y[1])
    if M >= 2:
        out.append(D[2] * Y[1] ** 2 + D[1] * Y[2])
    if M >= 3:
        out.append(D[3] * Y[1] ** 3 + 3.0 * D[2] * Y[1] * Y[2] + D[1] * Y[3])
    return out


def _taylor_layers_float(layers: list[Layer], act: str, Z: list) -> list:
    for i, layer in enumerate(layers):
        Y = [z @ layer.Wt for z in Z]
        Y[0] = Y[0] + layer.b
        Z = _act_taylor_float(act, Y) if i < len(layers) - 1 else Y
    return Z


def kernel_derivatives_points(model, beta_derivs_at_nu, nus, xs, max_x_order: int | None = None) -> dict:
    """Float64 ∂_x^a ∂_ν^b k̂(x_j, ν_i) on the tensor grid nus × xs (not rigorous).

    ``beta_derivs_at_nu``: sequence (length B + 1 ≤ 4) of arrays (n_nu, G): ∂_ν^m β(s_j, ν_i).
    ``max_x_order`` (default 3, 1 for ReLU).  Exact forward-mode (Taylor) arithmetic in
    float64.  Returns {(a, b): array (n_nu, n_x)} for a ≤ max_x_order, b ≤ B.
    """
    net, config = net_and_config(model)
    act = config.activation
    B = len(beta_derivs_at_nu) - 1
    A = (1 if act == "relu" else FLOAT_PATH_MAX_ORDER) if max_x_order is None else max_x_order
    check_order(B, act)
    check_order(A, act)
    nus = np.asarray(nus, dtype=np.float64).reshape(-1)
    xs = np.asarray(xs, dtype=np.float64).reshape(-1)
    idx = config.nu_index
    U_ = []
    for m in range(B + 1):
        beta = np.asarray(beta_derivs_at_nu[m], dtype=np.float64)
        if beta.shape != (nus.size, len(config.grid)):
            raise ValueError(f"beta_derivs_at_nu[{m}] must have shape ({nus.size}, {len(config.grid)}), got {beta.shape}")
        ins = nus if m == 0 else np.full_like(nus, 1.0 if m == 1 else 0.0)
        U_.append(np.concatenate([beta[:, :idx], ins[:, None], beta[:, idx:]], axis=1))
    g = _taylor_layers_float(layers_of(net.branch), act, U_)
    if config.output_reversed:
        c = config.grid[0] + config.grid[-1]
        t, dt = c - xs, -1.0
    else:
        t, dt = xs, 1.0
    T = [t[:, None]] + [np.full((xs.size, 1), dt if m == 1 else 0.0) for m in range(1, A + 1)]
    phi = _act_taylor_float(act, _taylor_layers_float(layers_of(net.trunk), act, T))
    bias = float(net.b.detach().cpu().double())
    out = {}
    for a in range(A + 1):
        for b in range(B + 1):
            k = g[b] @ phi[a].T
            out[(a, b)] = k + bias if a == b == 0 else k
    return out


# ---------------------------------------------------------------------------
# Timing table
# ---------------------------------------------------------------------------


def _timing_table(n: int = 256, seed: int = 0, repeats: int = 3) -> list[tuple[str, float, float]]:
    """Best-of-``repeats`` times on n x-cells × n ν-cells (paper ReLU net, small tanh net).

    Rows (label, seconds, median width of the (0, 0) enclosure or nan).  β(s_j, ν) =
    a_j ν + c_j ν² on ν ∈ [−1, 1], enclosed by interval Horner over each cell.
    """
    import torch

    from ....operator.model import ModelConfig, OperatorModel, paper_config

    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    rows = []
    for name, cfg, order in [
        ("paper relu [101,512,256,256]/[1,128,256]", paper_config("relu"), 1),
        (
            "small tanh [101,32,32,32]/[1,32,32,32]",
            ModelConfig(branch=(101, 32, 32, 32), trunk=(1, 32, 32, 32), activation="tanh"),
            3,
        ),
    ]:
        model = OperatorModel(cfg)
        G = len(cfg.grid)
        edges = np.linspace(-1.0, 1.0, n + 1)
        nu_lo, nu_hi = edges[:-1], edges[1:]
        nu_c, _ = cell_center(nu_lo, nu_hi)
        aj = rng.uniform(-2, 2, G)
        cj = rng.uniform(-2, 2, G)

        def beta(lo, hi):
            N = Enclosure(np.repeat(lo[:, None], G, 1), np.repeat(hi[:, None], G, 1))
            two_c = Enclosure.point(np.broadcast_to(2 * cj, (n, G)))
            return [N * (aj + N * cj), aj + N * (2 * cj), two_c, Enclosure.zeros((n, G)), Enclosure.zeros((n, G))]

        u_cell = branch_input_derivs(beta(nu_lo, nu_hi)[: order + 2], nu_lo, nu_hi, cfg.nu_index)
        u_cen = branch_input_derivs(beta(nu_c, nu_c)[: order + 1], nu_c, nu_c, cfg.nu_index)
        xe = np.linspace(0.0, 1.0, n + 1)
        best = [np.inf] * 6
        for _ in range(repeats):  # best of a few: the machine is shared
            t = [time.perf_counter()]
            tj = trunk_taylor(model, xe[:-1], xe[1:], order)
            t.append(time.perf_counter())
            bi = branch_taylor(model, u_cell[: order + 1], order)
            t.append(time.perf_counter())
            ba = branch_taylor(model, u_cell, order, u_center=u_cen, nu_lo=nu_lo, nu_hi=nu_hi)
            t.append(time.perf_counter())
            ki = kernel_enclosures(bi, trunk_taylor(model, xe[:-1], xe[1:], order, affine=False))
            t.append(time.perf_counter())
            ka = kernel_enclosures(ba, tj)
            t.append(time.perf_counter())
            beta_pts = [np.zeros((n, G))] * (order + 1)
            kernel_derivatives_points(model, beta_pts, np.linspace(-1, 1, n), np.linspace(0, 1, n), order)
            t.append(time.perf_counter())
            best = [min(b, t[i + 1] - t[i]) for i, b in enumerate(best)]
        nan = float("nan")
        rows.append((f"{name}: trunk (interval + affine), order {order}", best[0], nan))
        rows.append((f"{name}: branch, interval mode, order {order}", best[1], nan))
        rows.append((f"{name}: branch, affine mode, order {order}", best[2], nan))
        rows.append((f"{name}: kernel, interval mode, {len(ki)} terms", best[3], float(np.median(ki[(0, 0)].width()))))
        rows.append((f"{name}: kernel, affine mode, {len(ka)} terms", best[4], float(np.median(ka[(0, 0)].width()))))
        rows.append((f"{name}: float64 point path, {len(ka)} terms", best[5], nan))
    return rows


if __name__ == "__main__":  # pragma: no cover
    _critical_table("tanh"), _critical_table("silu")
    print(f"{'step (256 x-cells, 256 nu-cells)':<72s} {'time':>10s}  median width of (0,0)")
    for label, sec, w in _timing_table():
        print(f"{label:<72s} {sec * 1e3:8.1f} ms  {'' if w != w else f'{w:.3g}'}")
