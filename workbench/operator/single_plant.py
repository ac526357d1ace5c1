"""A small full-kernel DeepONet for ONE plant, accurate enough for Theorem 3 (full-kernel).

Theorem `loc_stability_base` (full-kernel approach) needs, on the whole box
(x, ν) ∈ [0, 1] × [-B_ν, B_ν],

    sup |k̃| + |k̃_ν| + |k̃_x| + |k̃_xν| < ε*,        k̃ = k − k̂,

with ε* ≈ 3.7e-3 at c ≈ 1.6 for the paper's plant β = 5 cos((3+ν) arccos x), B_ν = 0.1,
where sup |k_xν| ≈ 151: a relative accuracy of ~1e-5 in the worst term.  Adam on a
(Sobolev) MSE does not get there.  This module builds one DeepONet of the paper's form
(:class:`workbench.operator.model.DeepONet`, DeepXDE's forward pass) for one plant:

    k̂(x, ν) = Σ_q g_q(u(ν)) φ_q(x) + b,   g = W h(u) + c,   φ = σ(f(x)),

u(ν) = the β samples on the model grid with ν inserted at ``nu_index``, h the input of
the branch's last Linear layer, σ applied once more on the trunk output.

Recipe
------
1. **Features.**  Seeded initialisation; the trunk's first layer gets *smooth* random
   ramps tanh(a (x − x0)), |a| ∈ ``trunk_slope``·[0.5, 1.5] (default 1.5), random sign,
   x0 ~ U[0, 1]; everything else is DeepXDE's Glorot-normal default.  (The Glorot trunk,
   |a| ≈ 0.25, is far too flat: its features are numerically low-degree polynomials and
   the solve below misses by O(10); |a| ≈ 3 already costs two orders of accuracy.)
   ``branch_scale`` multiplies the branch's Glorot first layer (default 1).  On one plant's
   short ν-interval the default is right; on a family's widened range (γ ∈ [3, 8]: s = γ + ν
   over [2.9, 8.1]) its pre-activations (standard deviation ~3.7) saturate the tanh and the
   features are near-steps in s: the dense four-term error of the 64-wide family fit is 29.9
   with scale 1 and 2.9e-2 with scale 0.1 (:mod:`workbench.operator.family_fit`).
   Optionally ``epochs`` steps of full-batch Adam on the *normalised* Sobolev loss
   Σ_q mean((q̂ − q)²)/mean(q²), q ∈ {k, k_ν, k_x, k_xν}, with the exact solve of step 2
   every ``ls_every`` steps (the prototype recipe).  For one plant on a short ν-interval
   the kernel is analytic and of numerical rank ~10 in (x, ν); the random smooth
   features span it to ~1e-8 (float64 solve) and Adam does not improve them (Chebyshev
   γ = 3, seed 0, dense four-term sup: no Adam 3.3e-7; 2000 steps at lr 1e-4 3.0e-7;
   300 steps at lr 1e-3 5.2e-7; 2000 steps at lr 1e-3 9.1 — the features' span is
   destroyed).  Default ``epochs=0``.
2. **Exact linear least squares for the branch's last Linear layer** (W, c) and the
   output bias b, the other weights fixed.  With h, its ν-tangent h_ν and φ, φ' fixed,

       k = [h 1] M Φᵀ + b,  k_ν = [h_ν 0] M Φᵀ,  k_x = [h 1] M Φ'ᵀ,  k_xν = [h_ν 0] M Φ'ᵀ,

   M = [Wᵀ; cᵀ]: each term is a Kronecker product (Φ ⊗ A) vec M, and with the thin QR
   factors of A and Φ the (n_ν n_x)-row problem reduces *exactly* to (p+1)(H+1) rows per
   term (:class:`OutputLayerLS`).  The features are strongly collinear, so the stacked
   system is solved in float64 through its SVD with a Tikhonov filter s/(s² + λ),
   λ = ``ridge`` · s_max² (a spectral filter: no normal equations, no ill-conditioned QR).
3. **float32 storage.**  The project's checkpoints store float32 weights.  All layers
   but the output layer are rounded to float32 *before* step 2 (so the solve sees the
   stored features), and the solved output layer is rounded to float32 by Babai's
   nearest-plane method: with the QR factor R of the ridge-augmented system, the
   coordinates are fixed one at a time by back substitution, each rounded to float32
   after absorbing the rounding errors of those fixed before it (:func:`babai_round`).
   Naive rounding of a solution with coefficients ~1e3–1e4 costs 1e-4–1e-3 in the
   four-term sup; Babai's costs nothing measurable down to a ridge of ~1e-26.
4. **Selection.**  The term weighting of step 2 (``plain``: absolute errors, the
   theorem's sum; ``normalised``) and the ridge are chosen by the four-term sup on a
   held-out validation grid (ν and x between the training points), *after* rounding.

The model returned is exactly the one :func:`save` stores (float32 weights, evaluated in
float64 by :meth:`OperatorModel.predict` / :func:`derivatives`).  *Evaluate it in
float64*: the output layer's coefficients (~1e3) cancel, and a float32 forward pass of
the Chebyshev artefact is off by ~2e-2 in the four-term sum (the float64 one by 3e-7).  The dense-grid
evaluation (default 257 × 257, x = i/256, ν uniform on [-B_ν, B_ν], not the training
points) uses the project's :func:`workbench.operator.model.derivatives`, cross-checked
against this module's own forward mode, and against a plant's closed-form kernel where
it has one.

Reproduce the artefacts::

    python -m workbench.operator.single_plant --plant chebyshev --gamma 3 --B-nu 0.1 \\
        --out models/chebyshev_g3_fullkernel --seed 0
    python -m workbench.operator.single_plant --plant exponential --B-nu 0.1 \\
        --out models/exponential_fullkernel --seed 0
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import pathlib
import sys
import time
from contextlib import contextmanager

import numpy as np
import scipy.linalg as sla
import torch

from .. import plants as _plants
from ..kernels import solve_kernel
from . import io
from .model import DeepONet, ModelConfig, OperatorModel, branch_input, count_parameters, derivatives, paper_grid

TERMS = ("k", "k_nu", "k_x", "k_xnu")
WEIGHT_MODES = ("plain", "normalised")
DEFAULT_RIDGES = (1e-30, 1e-29, 1e-28, 1e-27, 1e-26, 1e-25, 1e-24, 1e-23, 1e-22, 1e-20)
_DTYPE = torch.float64


# ---------------------------------------------------------------------------
# Targets
# ---------------------------------------------------------------------------


def chebyshev_lobatto(B: float, n: int) -> np.ndarray:
    """n Chebyshev–Lobatto points on [-B, B], increasing, both end points included."""
    if n < 2:
        raise ValueError("n_nu must be >= 2")
    v = -B * np.cos(np.pi * np.arange(n) / (n - 1))
    v[0], v[-1] = -B, B
    return v


def kernel_targets(plant, nus, n_x: int, tol: float = 1e-11) -> dict:
    """k, k_ν, k_x, k_xν from the reference (Romberg) solver on x_i = i/n_x.

    Arrays of shape (len(nus), n_x + 1), plus ``x``, ``nu`` and the solver's
    ``error_estimate`` (sup error per quantity).
    """
    nus = np.asarray(nus, float)
    sol = solve_kernel(plant, nus, n=int(n_x), method="reference", tol=tol, quantities=TERMS)
    out = {q: np.ascontiguousarray(getattr(sol, q), dtype=float) for q in TERMS}
    out["x"] = np.asarray(sol.x, float).copy()
    out["nu"] = nus.copy()
    out["error_estimate"] = {q: float(v) for q, v in sol.error_estimate.items()}
    return out


def _midpoints(v: np.ndarray) -> np.ndarray:
    return 0.5 * (v[1:] + v[:-1])


# ---------------------------------------------------------------------------
# Features of a DeepONet in float64 (forward mode by hand; differentiable)
# ---------------------------------------------------------------------------


def _act_slope(name: str, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    if name == "tanh":
        a = torch.tanh(z)
        return a, 1.0 - a * a
    if name == "silu":
        s = torch.sigmoid(z)
        return z * s, s * (1.0 + z * (1.0 - s))
    if name == "relu":
        return torch.relu(z), (z > 0).to(z.dtype)
    raise ValueError(f"unknown activation {name!r}")


def branch_hidden(net: DeepONet, u: torch.Tensor, du: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """h(u), the input of the branch's last Linear layer, and its tangent J_h(u) du."""
    act = net.config.activation
    x, dx = u, du
    for lin in net.branch.linears[:-1]:
        z = lin(x)
        dz = dx @ lin.weight.T
        x, s = _act_slope(act, z)
        dx = s * dz
    return x, dx


def trunk_features(net: DeepONet, t: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """φ = σ(f(t)) and dφ/dt for trunk points t of shape (N, 1)."""
    act = net.config.activation
    x, dx = t, torch.ones_like(t)
    for lin in net.trunk.linears:
        z = lin(x)
        dz = dx @ lin.weight.T
        x, s = _act_slope(act, z)
        dx = s * dz
    return x, dx


def outputs(net: DeepONet, u, du, t) -> dict[str, torch.Tensor]:
    """k̂, k̂_ν, k̂_x, k̂_xν (each (B, N)) for branch inputs u, ν-tangents du, trunk points t."""
    h, hn = branch_hidden(net, u, du)
    last = net.branch.linears[-1]
    g = last(h)
    gn = hn @ last.weight.T
    f, ft = trunk_features(net, t)
    return {"k": g @ f.T + net.b, "k_nu": gn @ f.T, "k_x": g @ ft.T, "k_xnu": gn @ ft.T}


# ---------------------------------------------------------------------------
# Exact least squares for the branch's last layer (and the output bias b)
# ---------------------------------------------------------------------------


class OutputLayerLS:
    """The exactly reduced least-squares problem for (W, c, b) given fixed features.

    ``h``, ``hn``: the branch's last hidden features and their ν-tangents (n_ν × H);
    ``phi``, ``phit``: the trunk features and their x-derivatives (n_x × p); ``targets``:
    k, k_ν, k_x, k_xν on that (ν, x) grid; ``weights``: the weight of each term's sum of
    squares.  With A = [h 1] (k, k_x), [h_ν 0] (k_ν, k_xν), B = [φ 1] (k, k_ν), [φ' 0]
    (k_x, k_xν) and X = [M | b e_H], term t's residual is ‖A X Bᵀ − T‖_F²; with thin QR
    A = Q R, B = Q' R' it equals ‖(R' ⊗ R) vec X − vec(Qᵀ T Q')‖² + const exactly.  The
    weighted reduced blocks are stacked in ``D``, ``r`` (unknowns vec M column-major,
    then b; the b column is zero outside the k block); ``const`` is the part of the
    targets outside the feature space, so ``loss(m)`` is the exact weighted sum of
    squares over the whole grid.
    """

    def __init__(self, h, hn, phi, phit, targets: dict, weights: dict[str, float]):
        h, hn, phi, phit = (np.asarray(a, dtype=np.float64) for a in (h, hn, phi, phit))
        n_nu, H = h.shape
        n_x, p = phi.shape
        A = {"k": np.hstack([h, np.ones((n_nu, 1))]), "k_nu": np.hstack([hn, np.zeros((n_nu, 1))])}
        Bm = {"k": np.hstack([phi, np.ones((n_x, 1))]), "k_x": np.hstack([phit, np.zeros((n_x, 1))])}
        qa = {key: np.linalg.qr(A[key]) for key in A}
        qb = {key: np.linalg.qr(Bm[key]) for key in Bm}
        a_of = {"k": "k", "k_nu": "k_nu", "k_x": "k", "k_xnu": "k_nu"}
        b_of = {"k": "k", "k_nu": "k", "k_x": "k_x", "k_xnu": "k_x"}
        H1 = H + 1
        # vec(X) (column-major) has (H+1)(p+1) entries: keep vec M (the first (H+1)p) and b (entry (H, p))
        keep = np.r_[np.arange(p * H1), p * H1 + H]
        blocks, rhs, const = [], [], 0.0
        for q in TERMS:
            Qa, Ra = qa[a_of[q]]
            Qb, Rb = qb[b_of[q]]
            T = np.asarray(targets[q], dtype=np.float64)
            proj = Qa.T @ T @ Qb
            D = np.kron(Rb, Ra)[:, keep]
            if q != "k":
                D[:, -1] = 0.0
            w = math.sqrt(float(weights[q]))
            blocks.append(w * D)
            rhs.append(w * proj.reshape(-1, order="F"))
            outside = T - Qa @ proj @ Qb.T  # the part of the target no output layer can fit
            const += float(weights[q]) * float(np.sum(outside * outside))
        self.D = np.vstack(blocks)
        self.r = np.concatenate(rhs)
        self.const = const
        self.H, self.p = H, p
        self._qr = None
        self._svd = None

    @property
    def n_unknowns(self) -> int:
        return self.D.shape[1]

    def qr(self) -> tuple[np.ndarray, np.ndarray]:
        """(R0, c0) with D = Q0 R0, c0 = Q0ᵀ r (the problem is ‖R0 m − c0‖² + const')."""
        if self._qr is None:
            Q0, R0 = np.linalg.qr(self.D)
            self._qr = (R0, Q0.T @ self.r)
        return self._qr

    def svd(self):
        """SVD of R0 (hence of D): R0 = U diag(s) Vᵀ, and Uᵀ c0."""
        if self._svd is None:
            R0, c0 = self.qr()
            U, s, Vt = np.linalg.svd(R0)
            self._svd = (U, s, Vt, U.T @ c0)
        return self._svd

    def solve(self, ridge: float = 0.0, rcond: float | None = None) -> np.ndarray:
        """Tikhonov-filtered (λ = ridge·s_max²) and/or truncated (s > rcond·s_max) SVD solution."""
        U, s, Vt, Uc = self.svd()
        lam = float(ridge) * s[0] ** 2
        filt = s / (s * s + lam) if lam > 0 else np.where(s > 0, 1.0 / np.where(s > 0, s, 1.0), 0.0)
        if rcond is not None:
            filt = np.where(s > rcond * s[0], filt, 0.0)
        elif lam == 0.0:
            filt = np.where(s > 1e-15 * s[0], filt, 0.0)
        return Vt.T @ (filt * Uc)

    def loss(self, m: np.ndarray) -> float:
        """The exact weighted sum of squared errors over the grid for the solution vector m."""
        res = self.D @ m - self.r
        return float(res @ res) + self.const

    def unpack(self, m: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """(W (p, H), c (p,), b) from a solution vector."""
        H, p = self.H, self.p
        M = np.asarray(m[:-1]).reshape(H + 1, p, order="F")
        return M[:H].T.copy(), M[H].copy(), float(m[-1])

    def pack(self, W, c, b) -> np.ndarray:
        M = np.vstack([np.asarray(W, float).T, np.asarray(c, float)[None, :]])
        return np.r_[M.reshape(-1, order="F"), float(b)]


def babai_round(ls: OutputLayerLS, m_ref: np.ndarray, ridge: float) -> np.ndarray:
    """Round a solution to float32 by Babai's nearest plane on the ridge-augmented system.

    Minimises ‖R0 m − c0‖² + λ‖m‖² over float32 m greedily: columns ordered by
    |m_ref_i|·‖column i‖ ascending (the coordinates fixed last, whose rounding nobody
    compensates, are the small ones), QR of the augmented matrix, back substitution in
    which each coordinate is rounded to float32 after absorbing the rounding errors of
    the coordinates fixed before it.  ``ridge`` > 0 keeps every pivot ≥ √λ.
    """
    R0, c0 = ls.qr()
    n = R0.shape[1]
    U, s, _, _ = ls.svd()
    lam = float(ridge) * s[0] ** 2
    if not lam > 0:
        raise ValueError("babai_round needs ridge > 0")
    score = np.abs(m_ref) * np.linalg.norm(R0, axis=0)
    perm = np.argsort(score, kind="stable")
    A = np.zeros((2 * n, n + 1))
    A[:n, :n] = R0[:, perm]
    A[:n, n] = c0
    A[n:, :n] = math.sqrt(lam) * np.eye(n)
    R = sla.qr(A, mode="r")[0][: n + 1]
    c, R = R[:n, n].copy(), R[:n, :n]
    z = np.zeros(n)
    for i in range(n - 1, -1, -1):
        v = (c[i] - R[i, i + 1 :] @ z[i + 1 :]) / R[i, i]
        z[i] = float(np.float32(v))
    m = np.empty(n)
    m[perm] = z
    return m


def _set_last_layer(net: DeepONet, W, c, b) -> None:
    last = net.branch.linears[-1]
    with torch.no_grad():
        last.weight.copy_(torch.as_tensor(np.asarray(W), dtype=last.weight.dtype))
        last.bias.copy_(torch.as_tensor(np.asarray(c), dtype=last.bias.dtype))
        net.b.copy_(torch.as_tensor(float(b), dtype=net.b.dtype))


def _features_np(net: DeepONet, u, du, t):
    with torch.no_grad():
        h, hn = branch_hidden(net, u, du)
        f, ft = trunk_features(net, t)
    return h.numpy(), hn.numpy(), f.numpy(), ft.numpy()


def output_layer_problem(net: DeepONet, u, du, t, targets: dict, weights: dict[str, float]) -> OutputLayerLS:
    """The :class:`OutputLayerLS` of ``net`` (float64) on branch inputs u, tangents du, points t."""
    return OutputLayerLS(*_features_np(net, u, du, t), targets, weights)


def fit_output_layer(
    net: DeepONet, u, du, t, targets: dict, weights: dict[str, float] | None = None, *, ridge: float = 0.0,
    rcond: float | None = None, round_float32: bool = False,
) -> dict:
    """Solve for the branch's last Linear layer and b in place; returns the losses before and after.

    ``net`` must be float64; ``targets`` maps each of k, k_nu, k_x, k_xnu to an array of
    shape (len(u), len(t)); ``weights`` default to 1 (absolute errors).  With
    ``round_float32`` the solution is rounded by :func:`babai_round` (needs ridge > 0).
    """
    weights = weights or {q: 1.0 for q in TERMS}
    ls = output_layer_problem(net, u, du, t, targets, weights)
    last = net.branch.linears[-1]
    before = ls.loss(ls.pack(last.weight.detach().numpy(), last.bias.detach().numpy(), float(net.b.detach())))
    m = ls.solve(ridge=ridge, rcond=rcond)
    if round_float32:
        m = babai_round(ls, m, ridge)
    _set_last_layer(net, *ls.unpack(m))
    return {"loss_before": before, "loss_after": ls.loss(m), "problem": ls, "solution": m}


# ---------------------------------------------------------------------------
# Grids as tensors
# ---------------------------------------------------------------------------


class _Grid:
    """Branch inputs u, their ν-tangents, trunk points and targets of one tensor grid.

    The rows are (plant, ν) pairs — every ν of ``tgs[0]`` for ``plants[0]``, then the next plant's
    (one plant: the rows are its ν) — and the columns the points x, which every plant shares:
    the branch × trunk product structure :class:`OutputLayerLS` reduces holds for any rows."""

    def __init__(self, plants, config: ModelConfig, tgs):
        x = tgs[0]["x"]
        if any(not np.array_equal(tg["x"], x) for tg in tgs):
            raise ValueError("every plant of a grid needs the same points x")
        s = [p.samples(config.grid_array, tg["nu"]) for p, tg in zip(plants, tgs, strict=True)]
        nu = np.concatenate([tg["nu"] for tg in tgs])
        beta, beta_nu = (np.concatenate([si[key] for si in s]) for key in ("beta", "beta_nu"))
        self.u = torch.from_numpy(branch_input(beta, nu, config.nu_index))
        self.du = torch.from_numpy(branch_input(beta_nu, np.ones_like(nu), config.nu_index))
        self.t = torch.from_numpy(x.reshape(-1, 1).copy())
        self.np = {q: np.concatenate([tg[q] for tg in tgs]) for q in TERMS}
        self.y = {q: torch.from_numpy(self.np[q]) for q in TERMS}
        self.x, self.nu = x, nu
        self.error_estimate = {q: max(tg["error_estimate"][q] for tg in tgs) for q in tgs[0]["error_estimate"]}


def sup_errors(pred: dict, ref: dict) -> dict[str, float]:
    """Per-term sup |q̂ − q| and the four-term and two-term (k, k_ν) sums' sups."""
    e = {q: np.abs(np.asarray(pred[q], float) - np.asarray(ref[q], float)) for q in TERMS}
    out = {q: float(e[q].max()) for q in TERMS}
    out["four_term"] = float((e["k"] + e["k_nu"] + e["k_x"] + e["k_xnu"]).max())
    out["two_term"] = float((e["k"] + e["k_nu"]).max())
    return out


def _grid_sup(net: DeepONet, G: _Grid) -> dict[str, float]:
    with torch.no_grad():
        out = outputs(net, G.u, G.du, G.t)
    return sup_errors({q: out[q].numpy() for q in TERMS}, G.np)


def _grid_sup_float32(net: DeepONet, G: _Grid) -> dict[str, float]:
    """As :func:`_grid_sup` with the network and its inputs in float32 (the deployed evaluation)."""
    n32 = copy.deepcopy(net).to(torch.float32)
    with torch.no_grad():
        out = outputs(n32, G.u.float(), G.du.float(), G.t.float())
    return sup_errors({q: out[q].double().numpy() for q in TERMS}, G.np)


DEPLOYS = ("float64", "float32")
FLOAT32_TOLERANCE = 1.1  # deploy float32: candidates within this factor of the best float32 error count as best


def select_candidate(candidates: list[dict], deploy: str) -> int:
    """The index of the final solve's candidate to keep (step 4 of the module docstring).

    ``float64``: the smallest validation four-term sup evaluated in float64 (after float32 rounding of
    the weights: the network as stored).  ``float32``: among the candidates whose four-term sup
    *evaluated in float32* is within :data:`FLOAT32_TOLERANCE` of the best, the smallest float64 one —
    larger ridges trade float64 accuracy for smaller, less cancelling output coefficients, and the
    float32 error has a floor (docs/float_arithmetic.md), so the float64 accuracy decides among the
    candidates at that floor."""
    if deploy not in DEPLOYS:
        raise ValueError(f"deploy must be one of {DEPLOYS}, got {deploy!r}")
    if deploy == "float64":
        return min(range(len(candidates)), key=lambda i: candidates[i]["validation_four_term_float32"])
    best32 = min(c["validation_four_term_float32_eval"] for c in candidates)
    near = [i for i, c in enumerate(candidates) if c["validation_four_term_float32_eval"] <= FLOAT32_TOLERANCE * best32]
    return min(near, key=lambda i: candidates[i]["validation_four_term_float32"])


def _term_weights(G: _Grid, mode: str) -> dict[str, float]:
    if mode == "normalised":
        return {q: 1.0 / float(np.mean(G.np[q] ** 2)) for q in TERMS}
    if mode == "plain":
        return {q: 1.0 for q in TERMS}
    raise ValueError(f"weights must be one of {WEIGHT_MODES}, got {mode!r}")


# ---------------------------------------------------------------------------
# Training
# ---------------------------------------------------------------------------


def _openblas_controls() -> list[tuple]:
    """(get, set) pairs of every OpenBLAS loaded in this process (numpy's and scipy's); [] if none found."""
    import ctypes

    found, seen = [], set()
    try:
        with open("/proc/self/maps", encoding="utf-8") as f:
            paths = [ln.split()[-1] for ln in f if "openblas" in ln.lower() and len(ln.split()) >= 6]
    except OSError:
        return found
    for path in paths:
        if path in seen:
            continue
        seen.add(path)
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix in ("scipy_openblas", "openblas"):
            for suffix in ("64_", ""):
                get = getattr(lib, f"{prefix}_get_num_threads{suffix}", None)
                put = getattr(lib, f"{prefix}_set_num_threads{suffix}", None)
                if get is not None and put is not None:
                    found.append((get, put))
                    break
            else:
                continue
            break
    return found


@contextmanager
def _threads(n: int | None):
    """torch and OpenBLAS thread counts set to n for the block (on a shared CPU a 2-thread BLAS spins)."""
    old = torch.get_num_threads()
    blas = _openblas_controls() if n else []
    old_blas = [get() for get, _ in blas]
    if n:
        torch.set_num_threads(int(n))
        for _, put in blas:
            put(int(n))
    try:
        yield
    finally:
        torch.set_num_threads(old)
        for (_, put), v in zip(blas, old_blas):
            put(int(v))


def _init_trunk(net: DeepONet, gen: torch.Generator, slope: float) -> None:
    """First trunk layer: ramps tanh(a(x − x0)), |a| ∈ slope·[0.5, 1.5], random sign, x0 ~ U[0, 1]."""
    first = net.trunk.linears[0]
    n = first.weight.shape[0]
    dt = first.weight.dtype
    with torch.no_grad():
        a = slope * (0.5 + torch.rand(n, 1, generator=gen, dtype=dt))
        a = a * torch.where(torch.rand(n, 1, generator=gen, dtype=dt) < 0.5, -1.0, 1.0)
        centre = torch.rand(n, generator=gen, dtype=dt)
        first.weight.copy_(a)
        first.bias.copy_(-a[:, 0] * centre)


def scale_branch_first_layer(net: DeepONet, scale: float) -> None:
    """Multiply the branch's first Linear layer (weights and bias) by ``scale`` (in place).

    DeepXDE's Glorot-normal first layer on 100 β samples of size ~5 gives pre-activations of
    standard deviation ~3.7 over the Chebyshev family's s = γ + ν ∈ [2.9, 8.1]: the tanh
    saturates and the hidden features are near-steps in s, whose span misses the kernel's
    s-derivatives (projection residual of k_xν onto the 64 features: 27, against 1e-5 with
    ``scale`` 0.1 — pre-activation spread ~0.4 — on the same draw).
    """
    with torch.no_grad():
        first = net.branch.linears[0]
        first.weight.mul_(float(scale))
        first.bias.mul_(float(scale))


def zero_nu_column(net: DeepONet, nu_index: int) -> None:
    """Set the branch's first-layer weights on the ν entry to 0 (in place).

    Then k̂ depends on ν only through the β samples: k̂(x, ν) = F(x, β(s_1, ν), …, β(s_G, ν)),
    the operator form β(·, ν) ↦ k(·, ν) itself (the Volterra equation eq. `kernel` at a fixed ν
    needs nothing but the function β(·, ν)).  For a family β = A cos((γ + ν) arccos x) the
    network is then a function of (x, γ + ν) alone, which is what family certification uses
    (:mod:`workbench.certify.family`).
    """
    with torch.no_grad():
        net.branch.linears[0].weight[:, nu_index] = 0.0


def _round_hidden_to_float32(net: DeepONet) -> None:
    """Round every parameter except the branch's last layer and b to float32 values (in place)."""
    last = net.branch.linears[-1]
    keep = {id(last.weight), id(last.bias), id(net.b)}
    with torch.no_grad():
        for prm in net.parameters():
            if id(prm) not in keep:
                prm.copy_(prm.to(torch.float32).to(prm.dtype))


def _adam(net: DeepONet, G: _Grid, kw: dict, say) -> tuple[int, list, float]:
    """The prototype recipe: full-batch Adam on the normalised Sobolev loss, exact LS every ls_every steps."""
    epochs, lr0, lr1 = int(kw["epochs"]), float(kw["lr"]), float(kw["lr_final"])
    ls_every = int(kw["ls_every"])
    w = _term_weights(G, "normalised")
    w_t = {q: torch.tensor(w[q], dtype=_DTYPE) for q in TERMS}
    opt = torch.optim.Adam(list(net.parameters()), lr=lr0)
    last = net.branch.linears[-1]
    history = []
    t0 = time.perf_counter()
    steps = 0
    for step in range(epochs):
        if kw["seconds"] is not None and time.perf_counter() - t0 > float(kw["seconds"]):
            break
        if ls_every and step % ls_every == 0:
            fit = fit_output_layer(net, G.u, G.du, G.t, G.np, w, rcond=1e-12)
            n_pts = len(TERMS) * G.u.shape[0] * G.t.shape[0]
            history.append({"step": step, "least_squares_loss": fit["loss_after"] / n_pts})
            for prm in (last.weight, last.bias, net.b):  # solved weights: stale Adam moments
                opt.state.pop(prm, None)
        frac = step / max(1, epochs - 1)
        for grp in opt.param_groups:
            grp["lr"] = lr1 + 0.5 * (lr0 - lr1) * (1 + math.cos(math.pi * frac))
        opt.zero_grad(set_to_none=True)
        out = outputs(net, G.u, G.du, G.t)
        loss = sum(w_t[q] * torch.mean((out[q] - G.y[q]) ** 2) for q in TERMS) / len(TERMS)
        loss.backward()
        opt.step()
        steps += 1
        if step % 200 == 0 or step == epochs - 1:
            history.append({"step": step, "loss": float(loss.detach())})
            say(f"adam step {step:6d}  normalised Sobolev loss {float(loss.detach()):.3e}")
    return steps, history, time.perf_counter() - t0


def train_single_plant(
    plant,
    B_nu: float,
    *,
    widths: tuple[int, ...] = (31, 31),
    trunk_widths: tuple[int, ...] | None = None,
    p: int = 32,
    activation: str = "tanh",
    epochs: int = 0,
    seconds: float | None = None,
    lr: float = 1e-3,
    lr_final: float = 1e-5,
    ls_every: int = 100,
    seed: int = 0,
    n_x: int = 300,
    n_nu: int = 96,
    grid=None,
    nu_index: int | None = None,
    trunk_slope: float = 1.5,
    branch_scale: float = 1.0,
    weights: tuple[str, ...] = WEIGHT_MODES,
    ridges: tuple[float, ...] = DEFAULT_RIDGES,
    eval_n: int = 257,
    threads: int | None = 1,
    nu_input: bool = True,
    deploy: str = "float64",
    log=None,
    training_plants=None,
    validation_plants=None,
) -> tuple[OperatorModel, dict]:
    """Train a full-kernel DeepONet for one plant on ν ∈ [-B_ν, B_ν] (see the module docstring).

    ``widths``: hidden widths of the branch (and of the trunk unless ``trunk_widths``);
    ``p``: number of basis functions.  The branch reads β on ``grid`` (default the paper
    grid linspace(0.01, 1, 100)) with ν inserted at ``nu_index`` (default len(grid) − 1,
    the notebook's layout).  Training points: x = i/n_x (0 and 1 included) × n_nu
    Chebyshev–Lobatto ν (±B_ν included).  ``epochs`` full-batch Adam steps on the
    normalised Sobolev loss (cosine learning rate ``lr`` → ``lr_final``, exact output-
    layer solve every ``ls_every`` steps) before the final solve; ``seconds`` caps the
    Adam phase (then the run is not step-for-step reproducible; leave it None).
    ``branch_scale``: the branch's first Linear layer (weights and bias) is multiplied by it
    after the Glorot initialisation (1: DeepXDE's default; see the module docstring, step 1).
    ``weights`` × ``ridges``: the candidates of the final solve, chosen on the validation
    grid after float32 rounding, for the arithmetic the network will be run in (``deploy``,
    :func:`select_candidate`).  Deterministic for a seed (float64; ``threads`` torch
    threads during the call).

    ``training_plants`` (default ``(plant,)``): the plants whose (ν, x) grids are stacked as
    the training rows — (plant, ν) pairs, the same least squares with more branch rows (a
    family over a parameter that is not a shift: :mod:`workbench.operator.family_fit`);
    ``validation_plants`` (default ``(plant,)``) likewise for the validation grid.  The dense
    check of the report is on ``plant``.

    Returns the model (float32 weights: exactly what :func:`save` stores) and a JSON-
    ready report; ``report["dense"]`` holds the dense-grid sup errors of each term and of
    the four- and two-term sums.
    """
    if not (np.isfinite(B_nu) and B_nu > 0):
        raise ValueError(f"B_nu must be a positive number, got {B_nu!r}")
    if not weights or any(w not in WEIGHT_MODES for w in weights):
        raise ValueError(f"weights must be a non-empty subset of {WEIGHT_MODES}, got {weights!r}")
    if not (np.isfinite(branch_scale) and branch_scale > 0):
        raise ValueError(f"branch_scale must be a positive number, got {branch_scale!r}")
    if not ridges or any(not (np.isfinite(r) and r > 0) for r in ridges):
        raise ValueError(f"ridges must be positive numbers, got {ridges!r}")
    if int(n_x) < 4 or int(n_nu) < 3:
        raise ValueError("n_x must be >= 4 and n_nu >= 3")
    if deploy not in DEPLOYS:
        raise ValueError(f"deploy must be one of {DEPLOYS}, got {deploy!r}")
    if not nu_input and int(epochs) > 0:
        raise ValueError("nu_input=False keeps the branch's ν column at zero: it takes no Adam steps (epochs=0)")
    g = paper_grid() if grid is None else np.asarray(grid, float)
    idx = g.size - 1 if nu_index is None else int(nu_index)
    tw = tuple(widths) if trunk_widths is None else tuple(trunk_widths)
    config = ModelConfig(
        branch=(g.size + 1, *[int(w) for w in widths], int(p)),
        trunk=(1, *[int(w) for w in tw], int(p)),
        activation=activation,
        grid=tuple(g.tolist()),
        nu_index=idx,
    )
    kw = dict(
        widths=list(widths), trunk_widths=list(tw), p=int(p), activation=activation, epochs=int(epochs),
        seconds=seconds, lr=float(lr), lr_final=float(lr_final), ls_every=int(ls_every), seed=int(seed),
        n_x=int(n_x), n_nu=int(n_nu), nu_index=idx, trunk_slope=float(trunk_slope),
        branch_scale=float(branch_scale), weights=list(weights),
        ridges=[float(r) for r in ridges], eval_n=int(eval_n), threads=threads, nu_input=bool(nu_input),
        deploy=deploy,
    )
    say = log or (lambda *a: None)
    with _threads(threads):
        return _train(plant, float(B_nu), config, kw, say, training_plants, validation_plants)


def _validation_targets(plant, nus_train, n_x: int) -> dict:
    """The validation targets of one plant: ν between the training ν, x between the training x
    (and both ends)."""
    tv = kernel_targets(plant, _midpoints(nus_train), 2 * n_x)
    xv = np.r_[0, np.arange(1, 2 * n_x, 2), 2 * n_x]
    for q in TERMS:
        tv[q] = np.ascontiguousarray(tv[q][:, xv])
    tv["x"] = tv["x"][xv]
    return tv


def _train(plant, B_nu: float, config: ModelConfig, kw: dict, say, training=None, validation=None):
    """The recipe; the training rows are ``training`` × the ν nodes (default the one ``plant``),
    validated on ``validation`` (default ``plant``); the dense check is on ``plant``."""
    training = (plant,) if training is None else tuple(training)
    validation = (plant,) if validation is None else tuple(validation)
    t_start = time.perf_counter()
    seed = kw["seed"]
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    net = DeepONet(config).to(_DTYPE)
    if kw["trunk_slope"] > 0:
        _init_trunk(net, gen, kw["trunk_slope"])
    if kw.get("branch_scale", 1.0) != 1.0:
        scale_branch_first_layer(net, kw["branch_scale"])
    if not kw.get("nu_input", True):
        zero_nu_column(net, config.nu_index)

    n_x = kw["n_x"]
    nus_train = chebyshev_lobatto(B_nu, kw["n_nu"])
    G = _Grid(training, config, [kernel_targets(p, nus_train, n_x) for p in training])
    V = _Grid(validation, config, [_validation_targets(p, nus_train, n_x) for p in validation])
    t_data = time.perf_counter() - t_start
    plants_note = "" if len(training) == len(validation) == 1 else \
        f" ({len(training)} training plants, {len(validation)} validation plants)"
    say(f"targets: {len(nus_train)} x {len(G.x)} training, {len(nus_train) - 1} x {len(V.x)} validation "
        f"({t_data:.1f} s){plants_note}")

    steps, history, t_adam = 0, [], 0.0
    if kw["epochs"] > 0:
        steps, history, t_adam = _adam(net, G, kw, say)

    # final solve on float32 hidden layers; candidates (weighting, ridge) judged after rounding
    t_ls0 = time.perf_counter()
    _round_hidden_to_float32(net)
    feats = _features_np(net, G.u, G.du, G.t)
    candidates, solved = [], []
    for wmode in kw["weights"]:
        ls = OutputLayerLS(*feats, G.np, _term_weights(G, wmode))
        for ridge in kw["ridges"]:
            m64 = ls.solve(ridge=ridge)
            _set_last_layer(net, *ls.unpack(m64))
            val64 = _grid_sup(net, V)["four_term"]
            m32 = babai_round(ls, m64, ridge)
            _set_last_layer(net, *ls.unpack(m32))
            val32 = _grid_sup(net, V)["four_term"]
            ev32 = _grid_sup_float32(net, V)
            cand = {"weights": wmode, "ridge": ridge, "validation_four_term_float64": val64,
                    "validation_four_term_float32": val32, "validation_four_term_float32_eval": ev32["four_term"],
                    "validation_k_float32_eval": ev32["k"], "max_abs_coefficient": float(np.abs(m32).max())}
            candidates.append(cand)
            solved.append((ls, m32))
            say(f"solve weights={wmode:10s} ridge={ridge:.0e}: validation four-term sup {val64:.3e} (float64), "
                f"{val32:.3e} (float32 weights, Babai), {ev32['four_term']:.3e} (run in float32); "
                f"max |coef| {cand['max_abs_coefficient']:.1e}")
    i_best = select_candidate(candidates, kw.get("deploy", "float64"))
    chosen = candidates[i_best]
    ls, m32 = solved[i_best]
    _set_last_layer(net, *ls.unpack(m32))
    t_ls = time.perf_counter() - t_ls0

    net32 = DeepONet(config)
    net32.load_state_dict({k: v.to(torch.float32) for k, v in net.state_dict().items()})
    net32.eval()
    for name, a in net32.state_dict().items():  # every weight is a float32 number already
        if not torch.equal(a.to(_DTYPE), net.state_dict()[name]):
            raise AssertionError(f"{name} changed when cast to float32")

    model = OperatorModel(config, net32, _metadata(plant, B_nu, config, kw))
    t_ev0 = time.perf_counter()
    dense = dense_sup_errors(model, plant, B_nu, kw["eval_n"])
    # a finer check between the dense points: x = i/2048 and random ν (seeded)
    nus_fine = np.sort(np.random.default_rng([seed, 2048]).uniform(-B_nu, B_nu, 64))
    fine = dense_sup_errors(model, plant, B_nu, n_x=2048, nus=nus_fine)
    t_eval = time.perf_counter() - t_ev0
    W = net32.branch.linears[-1].weight.detach().double().numpy()
    report = {
        "plant": _plant_info(plant),
        "B_nu": B_nu,
        "seed": seed,
        "architecture": config.to_json() | {"parameters": count_parameters(net32)},
        "settings": kw,
        "adam_steps": steps,
        "adam_history": history,
        "final_solve": chosen | {"candidates": candidates, "max_abs_output_weight": float(np.abs(W).max())},
        "train_grid_sup": _grid_sup(net, G),
        "validation_grid_sup": _grid_sup(net, V),
        "dense": dense,
        "fine": {k: v for k, v in fine.items() if k != "reference_error_estimate"},
        "target_error_estimate": G.error_estimate,
        "kernel_sup": {q: float(np.abs(G.np[q]).max()) for q in TERMS},
        "seconds": {"targets": t_data, "adam": t_adam, "final_solve": t_ls, "dense_eval": t_eval,
                    "total": time.perf_counter() - t_start},
    }
    model.metadata["result"] = {
        **{f"dense_{k}": dense[k] for k in (*TERMS, "four_term", "two_term")},
        "fine_four_term": fine["four_term"],
        "validation_four_term_float32_eval": chosen["validation_four_term_float32_eval"],
        "validation_k_float32_eval": chosen["validation_k_float32_eval"],
        "seconds": report["seconds"]["total"],
    }
    for name, d in (("dense", dense), ("fine", fine)):
        say(f"{name} {d['n_x']}x{d['n_nu']}: four-term sup {d['four_term']:.3e}, two-term {d['two_term']:.3e} "
            f"(k {d['k']:.1e}, k_nu {d['k_nu']:.1e}, k_x {d['k_x']:.1e}, k_xnu {d['k_xnu']:.1e})")
    return model, report


def _plant_info(plant) -> dict:
    info = dict(plant.describe())
    to_spec = getattr(_plants, "to_spec", None)
    if to_spec is not None:
        try:
            info["spec"] = to_spec(plant)
        except Exception:  # a plant outside the registry: no spec
            pass
    return info


def _metadata(plant, B_nu: float, config: ModelConfig, kw: dict) -> dict:
    """Sidecar provenance in the fields the project's sidecar schema knows (see io.validate_sidecar)."""
    info = _plant_info(plant)
    meta = {
        "input_layout": {
            "name": "paper-notebook-unflipped" if config.nu_index == len(config.grid) - 1 else "custom",
            "nu_index": config.nu_index,
            "output_reversed": False,
        },
        "training_ranges": {"nu": [-B_nu, B_nu]},
        "seed": int(kw["seed"]),
        "plant": info,
        "train": {"method": "single_plant_fullkernel", "B_nu": B_nu, **kw},
    }
    if "spec" in info:
        meta["plant_family"] = info["spec"]
    if plant.name == "chebyshev":
        g = float(dict(plant.params)["gamma"])
        meta["training_ranges"]["gamma"] = [g, g]
    return meta


# ---------------------------------------------------------------------------
# Dense-grid evaluation
# ---------------------------------------------------------------------------


def dense_sup_errors(model: OperatorModel, plant, B_nu: float, n: int = 257, *, n_x: int | None = None,
                     nus=None) -> dict:
    """Sup errors of ``model`` on the n × n grid x = i/(n−1), ν = linspace(−B_ν, B_ν, n).

    ``n_x`` (x = i/n_x) and ``nus`` override the x points and the ν values.

    Per term and for the four-term (|k̃|+|k̃_ν|+|k̃_x|+|k̃_xν|) and two-term (|k̃|+|k̃_ν|,
    gain-only) sums.  The network's derivatives come from the project's
    :func:`derivatives`; ``crosscheck_max_diff`` is their largest difference to this
    module's forward mode.  The reference is the Romberg solver; for a plant with a
    closed-form kernel ``closed_form`` repeats the sups against it.
    """
    nus = np.linspace(-B_nu, B_nu, int(n)) if nus is None else np.asarray(nus, float)
    ref = kernel_targets(plant, nus, int(n) - 1 if n_x is None else int(n_x))
    x = ref["x"]
    pred = derivatives(model, plant, nus, x)
    out = sup_errors(pred, ref)
    net = model.net64()
    s = plant.samples(model.grid, nus)
    u = torch.from_numpy(branch_input(s["beta"], nus, model.config.nu_index))
    du = torch.from_numpy(branch_input(s["beta_nu"], np.ones_like(nus), model.config.nu_index))
    with torch.no_grad():
        own = outputs(net, u, du, torch.from_numpy(x.reshape(-1, 1).copy()))
    diff = max(float(np.abs(own[q].numpy() - pred[q]).max()) for q in TERMS)
    e4 = sum(np.abs(pred[q] - ref[q]) for q in TERMS)
    i, j = np.unravel_index(int(np.argmax(e4)), e4.shape)
    out.update({
        "n_x": int(x.size),
        "n_nu": int(nus.size),
        "argmax_four_term": {"x": float(x[j]), "nu": float(nus[i])},
        "crosscheck_max_diff": diff,
        "reference_error_estimate": ref["error_estimate"],
    })
    cf = getattr(plant, "closed_form_kernel", None)
    if cf is not None:
        exact = dict(zip(TERMS, cf(x[None, :], nus[:, None])))
        out["closed_form"] = sup_errors(pred, {q: np.broadcast_to(exact[q], pred[q].shape) for q in TERMS})
        out["reference_vs_closed_form"] = max(float(np.abs(ref[q] - exact[q]).max()) for q in TERMS)
    return out


# ---------------------------------------------------------------------------
# Saving and the command line
# ---------------------------------------------------------------------------


def save(model: OperatorModel, report: dict, out, command: list[str] | None = None) -> pathlib.Path:
    """Save through :func:`io.save_model`; the training report goes into the sidecar."""
    rep = dict(report)
    if command is not None:
        rep["command"] = command
    return io.save_model(model, out, extra={"single_plant_report": rep})


def fit_single_plant(plant, B_nu: float, out, *, seed: int = 0, widths=(31, 31), trunk_widths=None,
                     p: int = 32, activation: str = "tanh", n_x: int = 300, n_nu: int = 96, eval_n: int = 257,
                     branch_scale: float = 1.0, progress: bool = False,
                     command: list[str] | None = None, deploy: str = "float64") -> dict:
    """Train (:func:`train_single_plant`) and :func:`save` a full-kernel DeepONet for ``plant`` (any family).

    The checkpoint at ``out`` is what ``certify`` takes as it is.  ``progress``: a tqdm bar on
    stderr over the stages (targets, each candidate solve, the dense check).  Returns a JSON-ready
    summary: ``out``, ``dense`` (sup errors of each term, ``four_term``, ``two_term``), ``seconds``.
    """
    from tqdm import tqdm

    if not (np.isfinite(B_nu) and B_nu > 0):
        raise ValueError(f"B_nu must be a positive number, got {B_nu!r}")
    stages = 1 + len(WEIGHT_MODES) * len(DEFAULT_RIDGES) + 1
    with tqdm(total=stages, disable=not progress, file=sys.stderr, desc="fit", unit="stage") as bar:
        def log(msg: str) -> None:
            if msg.startswith(("targets:", "solve ")):
                bar.update(1)
            elif " four-term sup " in msg and bar.n < stages:
                bar.update(stages - bar.n)

        model, report = train_single_plant(plant, float(B_nu), widths=tuple(widths),
                                           trunk_widths=None if trunk_widths is None else tuple(trunk_widths),
                                           p=int(p), activation=activation,
                                           seed=int(seed), n_x=int(n_x), n_nu=int(n_nu), eval_n=int(eval_n),
                                           branch_scale=float(branch_scale), deploy=deploy, log=log)
        bar.update(stages - bar.n)
    d = save(model, report, out, command)
    dn = report["dense"]
    return {"out": str(d), "plant": plant.describe() if hasattr(plant, "describe") else str(plant),
            "B_nu": float(B_nu), "dense": {k: dn[k] for k in (*TERMS, "four_term", "two_term")},
            "final_solve": {k: report["final_solve"][k] for k in ("weights", "ridge", "validation_four_term_float32_eval",
                                                                 "validation_k_float32_eval", "max_abs_coefficient")},
            "deploy": deploy, "seconds": report["seconds"]}


def make_plant(args):
    if args.plant == "chebyshev":
        return _plants.chebyshev(args.gamma, amplitude=args.amplitude)
    if args.plant == "exponential":
        return _plants.exponential(args.a0, args.a1, args.lam0, args.lam1)
    raise ValueError(f"unknown plant {args.plant!r}")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m workbench.operator.single_plant",
        description="Train a small full-kernel DeepONet for one plant (smooth random features, exact "
        "output-layer least squares, float32 rounding by Babai's nearest plane).",
    )
    ap.add_argument("--plant", choices=("chebyshev", "exponential"), required=True)
    ap.add_argument("--gamma", type=float, default=3.0, help="chebyshev: γ (default 3)")
    ap.add_argument("--amplitude", type=float, default=5.0, help="chebyshev: A (default 5)")
    ap.add_argument("--a0", type=float, default=1.0)
    ap.add_argument("--a1", type=float, default=0.5)
    ap.add_argument("--lam0", type=float, default=-1.0)
    ap.add_argument("--lam1", type=float, default=1.0)
    ap.add_argument("--B-nu", dest="B_nu", type=float, default=0.1)
    ap.add_argument("--out", required=True, help="checkpoint directory to write")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--widths", type=int, nargs="+", default=[31, 31], help="hidden widths (branch and trunk)")
    ap.add_argument("--p", type=int, default=32, help="number of basis functions")
    ap.add_argument("--activation", default="tanh", choices=("tanh", "silu"))
    ap.add_argument("--epochs", type=int, default=0, help="Adam steps before the final solve (default 0)")
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--ls-every", type=int, default=100)
    ap.add_argument("--trunk-slope", type=float, default=1.5)
    ap.add_argument("--n-x", type=int, default=300)
    ap.add_argument("--n-nu", type=int, default=96)
    ap.add_argument("--quiet", action="store_true")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    torch.set_num_threads(1)
    plant = make_plant(args)
    log = None if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    model, report = train_single_plant(
        plant, args.B_nu, widths=tuple(args.widths), p=args.p, activation=args.activation, epochs=args.epochs,
        lr=args.lr, ls_every=args.ls_every, seed=args.seed, n_x=args.n_x, n_nu=args.n_nu,
        trunk_slope=args.trunk_slope, log=log,
    )
    cmd = ["python", "-m", "workbench.operator.single_plant", *(sys.argv[1:] if argv is None else argv)]
    d = save(model, report, args.out, cmd)
    dn = report["dense"]
    print(json.dumps({"out": str(d), "dense": {k: dn[k] for k in (*TERMS, "four_term", "two_term")},
                      "final_solve": {k: report["final_solve"][k] for k in ("weights", "ridge")},
                      "seconds": report["seconds"]}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
