"""Taylor-mode enclosures through an MLP, as intervals and as affine forms in the cell offset.

Taylor mode.  Along a scalar parameter s (s = x for the trunk, s = ν for the branch) the
derivatives z, z', … of every layer (order ≤ 4 for tanh, 3 for SiLU, 1 for ReLU) are propagated
as intervals: linear layers map every order exactly (y^{(m)} = W z^{(m)}, the bias only on order
0), activations by Faà di Bruno, (σ∘z)' = σ'z', (σ∘z)'' = σ''z'² + σ'z'', (σ∘z)''' = σ'''z'³ +
3σ''z'z'' + σ'z''', (σ∘z)⁗ = σ⁗z'⁴ + 6σ'''z'²z'' + σ''(3z''² + 4z'z''') + σ'z⁗, where
σ^{(j)} is enclosed over the whole pre-activation interval (range over an
interval = hull of the endpoint values and of the values at the critical points inside,
see :func:`activation_range`).  Because each factor encloses the corresponding function
over the whole cell, the products enclose the derivative at every point of it (the
inclusion property of interval extensions, the "fundamental theorem of interval
arithmetic"; Moore, Kearfott & Cloud, *Introduction to Interval Analysis*, SIAM 2009).
ReLU: orders 0 and 1 only, σ' enclosed by the Clarke generalised derivative ({1}, {0},
or [0, 1] on an interval that meets 0); then the order-1 enclosure contains Clarke's
generalised derivative of the composite (chain rule and generalised Jacobian, Clarke,
*Optimization and Nonsmooth Analysis*, Wiley 1983, §2.6), hence every classical
derivative where it exists and, by Lebourg's mean-value theorem (ibid. §2.3), every
difference quotient over the cell.  Order ≥ 2 with ReLU raises ``ValueError``.  Where a
branch neuron switches inside a ν-cell, ∂_ν k̂ jumps, and [0, 1] per neuron turns the p
branch derivatives into independent intervals (a box); :func:`.deeponet.branch_pattern_hull`
replaces that by the hull over the 2^m activation patterns of the m uncertain neurons.

Affine mode (the default for the trunk; for the branch when ``u_center`` is given).
Plain intervals forget that all inputs of a cell move with one scalar, so the width
grows like the |W|-norm of every layer (the wrapping effect): on the paper-size net
≈ 170× the true variation of k̂ over a cell.  In affine mode each Taylor coefficient is
also carried as c + s·δ + [−e, e] in the cell offset δ (|δ| ≤ r): linear layers map c
and s exactly, σ^{(j)} is linearised about c with remainder (σ^{(j+1)}(ξ) − σ^{(j+1)}(c))·
(y − c) (σ^{(j+1)} enclosed as above, hence order-5 ranges for the order-4 jet), ReLU by
its chord relaxation, and the kernel sum Σ_q g_q φ_q multiplies the affine forms before
taking the range, so the cancellations of the p-term sum survive.  The width then tends
to 2 r_ν |∂_ν k̂| + 2 r_x |∂_x k̂| (the true variation) with an O(r²) excess; every
returned enclosure is the intersection of the interval and affine ones.  Rounding in
affine mode: see the comment block before :func:`..arith.floats.affine_radius`.

What it assumes: the arithmetic of :mod:`...arith.intervals` and :mod:`...arith.floats` (A1–A4).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ...arith.floats import (
    ETA,
    affine_radius,
    fadd,
    fcube,
    fmul,
    fscale,
    fsq,
    gamma_up,
    midrad,
    mm_upper,
    next_down,
    next_up,
    spacing_abs,
)
from ...arith.intervals import Enclosure, matmul_exact_right, rad_stack
from .activations import act_points, act_range, check_order, relu_slope


class Layer:
    """One linear layer y = z Wᵀ + b as exact float64 arrays, with |Wᵀ| stacks precomputed."""

    __slots__ = ("Wt", "b", "rad", "rad3")

    def __init__(self, W: np.ndarray, b: np.ndarray):
        self.Wt = np.ascontiguousarray(np.asarray(W, dtype=np.float64).T)
        self.b = np.asarray(b, dtype=np.float64)
        k = self.Wt.shape[0]
        self.rad = rad_stack(self.Wt)  # [|W|; ↑γ_k|W|]
        self.rad3 = np.concatenate([self.rad, self.rad[k:]], axis=0)  # [|W|; ↑γ_k|W|; ↑γ_k|W|]


def layers_of(mlp) -> list[Layer]:
    """Exact float64 copies of an MLP's layers (module with ``linears``, or (W, b) pairs)."""
    if hasattr(mlp, "linears"):
        pairs = []
        for lin in mlp.linears:
            W = lin.weight.detach().cpu()
            b = lin.bias.detach().cpu()
            if not (W.is_floating_point() and b.is_floating_point()):
                raise ValueError("MLP weights must be floating point")
            pairs.append((W.double().numpy(), b.double().numpy()))
    else:
        pairs = list(mlp)
    return [Layer(W, b) for W, b in pairs]


def act_taylor(act: str, Y: list, pattern=None) -> list:
    """Faà di Bruno: enclosures of (σ∘y)^{(m)}, m ≤ len(Y) − 1, from enclosures of y^{(m)}."""
    M = len(Y) - 1
    D = act_range(act, Y[0][0], Y[0][1], M, pattern)
    out = [D[0]]
    if M >= 1:
        out.append(fmul(D[1], Y[1]))
    if M >= 2:
        out.append(fadd(fmul(D[2], fsq(Y[1])), fmul(D[1], Y[2])))
    if M >= 3:
        t3 = fmul(D[3], fcube(Y[1]))
        t2 = fscale(3.0, fmul(D[2], fmul(Y[1], Y[2])))
        out.append(fadd(fadd(t3, t2), fmul(D[1], Y[3])))
    if M >= 4:  # σ⁗ y'⁴ + 6 σ‴ y'² y'' + σ''(3 y''² + 4 y' y‴) + σ' y⁗
        Y1s = fsq(Y[1])
        t4 = fmul(D[4], fsq(Y1s))
        t3 = fscale(6.0, fmul(D[3], fmul(Y1s, Y[2])))
        t2 = fmul(D[2], fadd(fscale(3.0, fsq(Y[2])), fscale(4.0, fmul(Y[1], Y[3]))))
        out.append(fadd(fadd(fadd(t4, t3), t2), fmul(D[1], Y[4])))
    return out


def taylor_layers(layers: list[Layer], act: str, Z: list, patterns=None) -> list:
    """Propagate interval Taylor coefficients through Linear → σ → … → Linear
    (``patterns``: a :class:`ReluPatterns`, one entry per hidden layer)."""
    M = len(Z) - 1
    n = Z[0][0].shape[0]
    for i, layer in enumerate(layers):
        lo = np.concatenate([z[0] for z in Z], axis=0) if M else Z[0][0]
        hi = np.concatenate([z[1] for z in Z], axis=0) if M else Z[0][1]
        ylo, yhi = matmul_exact_right(lo, hi, layer.Wt, layer.rad)
        Y = [(ylo[m * n : (m + 1) * n], yhi[m * n : (m + 1) * n]) for m in range(M + 1)]
        Y[0] = fadd(Y[0], (layer.b, layer.b))
        Z = act_taylor(act, Y, patterns.layer(i) if patterns is not None else None) if i < len(layers) - 1 else Y
    return Z


def as_derivs(z_derivs, n_expected=None) -> list:
    encs = [Enclosure.coerce(e) for e in z_derivs]
    if not encs:
        raise ValueError("need at least the order-0 enclosure")
    shape = encs[0].shape
    if len(shape) != 2:
        raise ValueError(f"enclosures must be 2-D (n_cells, features), got shape {shape}")
    for e in encs:
        if e.shape != shape:
            raise ValueError("all derivative enclosures must have the same shape")
    if n_expected is not None and shape[1] != n_expected:
        raise ValueError(f"input width must be {n_expected}, got {shape[1]}")
    return [e._pair() for e in encs]


@dataclass(frozen=True, eq=False)
class Jet:
    """Enclosures of a vector function and its derivatives d^m/ds^m, m = 0..order, over cells.

    ``derivs[m]`` is an :class:`Enclosure` of shape (n_cells, width).  ``bias`` carries the
    DeepONet output bias b (set by :func:`branch_taylor`, 0 for a trunk jet).  When the jet
    was computed in affine mode, ``affine[m]`` = (c, s, e) are arrays (n_cells, width) with
    d^m/ds^m ∈ c + s·δ + [−e, e] for every s = centre + δ of the cell, |δ| ≤ ``radius``
    (n_cells, 1); :func:`kernel_derivative` then multiplies the affine forms, which keeps
    the cancellations of the sum over the p features.
    """

    derivs: tuple
    bias: float = 0.0
    affine: tuple | None = None
    radius: np.ndarray | None = None

    def __getitem__(self, m: int) -> Enclosure:
        return self.derivs[m]

    def __len__(self) -> int:
        return len(self.derivs)

    @property
    def order(self) -> int:
        return len(self.derivs) - 1


def mlp_taylor(mlp, z_derivs: Sequence, order: int | None = None, activation: str | None = None,
               patterns=None) -> Jet:
    """Enclosures of y = MLP(z(s)) and its derivatives y', y'', … over parameter intervals.

    ``mlp``: a :class:`workbench.operator.model.MLP` (or a list of (W, b) with ``activation``).
    ``z_derivs``: enclosures (Enclosure or (lo, hi), shape (n_cells, n_in)) of z, z', …
    over each parameter interval; ``order`` (default len(z_derivs) − 1) ≤ 4 (tanh), 3 (SiLU), 1 (ReLU).
    The output is after the last linear layer (no activation).  Plain interval mode.
    """
    act = activation or getattr(mlp, "activation", None)
    if order is None:
        order = len(z_derivs) - 1
    check_order(order, act)
    if len(z_derivs) < order + 1:
        raise ValueError(f"order {order} needs {order + 1} input enclosures, got {len(z_derivs)}")
    layers = layers_of(mlp)
    Z = as_derivs(z_derivs[: order + 1], layers[0].Wt.shape[0])
    with np.errstate(over="ignore", invalid="ignore"):
        out = taylor_layers(layers, act, Z, patterns)
    return Jet(tuple(Enclosure(*p) for p in out))


# ---------------------------------------------------------------------------
# Affine mode: first-order forms c + s·δ + [−e, e] in the cell parameter δ
# ---------------------------------------------------------------------------
#
# Plain interval propagation forgets that all inputs of a cell move together with one
# scalar (x or ν): through layers of width 512 the widths then grow like |W|·width per
# layer (the wrapping effect), ~100× the true variation for the paper net.  Affine forms
# keep the linear dependence on δ exactly (linear layers map c and s by W) and collect
# only the nonlinear remainders in e: the linearisation of σ^{(j)} about c leaves
# (σ^{(j+1)}(ξ) − σ^{(j+1)}(c))(y − c), second order in the cell size; ReLU uses the
# chord relaxation (λ = u/(u − l)).  Rounding: c and s are plain floats; the error of
# every float operation producing v is at most |spacing(v)| (correct rounding, also for
# subnormals) and is added to e; radius expressions (non-negative, < 1000 operations)
# are computed in round-to-nearest and inflated by (1 + 2^-40) and 2^-1000, which
# dominates their own γ_n (Higham, Lemma 3.1); matrix products as in :func:`mm_upper`.


def _a_point(pair):
    m, rad = midrad(*pair)
    return m, np.zeros_like(m), rad


def a_range(A, r):
    c, s, e = A
    w = affine_radius(np.abs(s) * r + e)
    return next_down(c - w), next_up(c + w)


def _a_add(A, B, r):
    c = A[0] + B[0]
    s = A[1] + B[1]
    return c, s, affine_radius(A[2] + B[2] + spacing_abs(c) + spacing_abs(s) * r)


def _a_scale(k: float, A, r):
    c = k * A[0]
    s = k * A[1]
    return c, s, affine_radius(abs(k) * A[2] + spacing_abs(c) + spacing_abs(s) * r)


def _a_mul(A, B, r):
    ac, as_, ae = A
    bc, bs, be = B
    c = ac * bc
    s1 = ac * bs
    s2 = as_ * bc
    s = s1 + s2
    aa = np.abs(ac) + np.abs(as_) * r
    ba = np.abs(bc) + np.abs(bs) * r
    e = np.abs(as_ * bs) * (r * r) + ae * (ba + be) + be * aa + spacing_abs(c) + (spacing_abs(s1) + spacing_abs(s2) + spacing_abs(s)) * r
    return c, s, affine_radius(e)


def _a_linear(c, s, e, layer: Layer, r):
    """(c W, s W, e') for the exact float W; rounding of both products goes into e'."""
    k = layer.Wt.shape[0]
    C = c @ layer.Wt
    S = s @ layer.Wt
    E = mm_upper(np.concatenate([e, np.abs(c), next_up(np.abs(s) * r)], axis=-1), layer.rad3)
    return C, S, affine_radius(E + k * ETA * (1.0 + r))


def _a_act_derivs(act: str, Y0, r, M: int, pattern=None) -> list:
    """Affine forms of σ^{(j)}(y(δ)), j = 0..M, for y(δ) ∈ Y0."""
    c, s, e = Y0
    lo, hi = a_range(Y0, r)
    if act == "relu":
        strad = (lo < 0) & (hi > 0)
        lam = np.where(strad, hi / np.where(strad, hi - lo, 1.0), np.where(lo >= 0, 1.0, 0.0))
        lam = np.clip(lam, 0.0, 1.0)
        # relu(y) − λy ∈ [0, m] on [lo, hi] for any λ ∈ [0, 1] when lo < 0 < hi (convex, piecewise linear)
        m = np.where(strad, np.maximum(next_up(-lam * lo), next_up(next_up(1.0 - lam) * hi)), 0.0)
        h = 0.5 * m
        p = lam * c
        c0 = p + h
        s0 = lam * s
        out = [(c0, s0, affine_radius(lam * e + h + spacing_abs(p) + spacing_abs(c0) + spacing_abs(s0) * r))]
        if M >= 1:
            out.append(_a_point(relu_slope(lo, hi, pattern)))
        return out
    P = act_points(act, c, M + 1)
    R = act_range(act, lo, hi, M + 1)
    w = affine_radius(np.abs(s) * r + e)
    out = []
    for j in range(M + 1):
        cj, ej0 = midrad(*P[j])
        dm = midrad(*P[j + 1])[0]
        sj = dm * s
        dev = np.maximum(next_up(R[j + 1][1] - dm), next_up(dm - R[j + 1][0]))
        out.append((cj, sj, affine_radius(ej0 + np.abs(dm) * e + dev * w + spacing_abs(sj) * r)))
    return out


def a_act_taylor(act: str, Y: list, r, pattern=None) -> list:
    """Faà di Bruno on affine forms."""
    M = len(Y) - 1
    D = _a_act_derivs(act, Y[0], r, M, pattern)
    out = [D[0]]
    if M >= 1:
        out.append(_a_mul(D[1], Y[1], r))
    if M >= 2:
        Y11 = _a_mul(Y[1], Y[1], r)
        out.append(_a_add(_a_mul(D[2], Y11, r), _a_mul(D[1], Y[2], r), r))
    if M >= 3:
        t3 = _a_mul(D[3], _a_mul(Y11, Y[1], r), r)
        t2 = _a_scale(3.0, _a_mul(D[2], _a_mul(Y[1], Y[2], r), r), r)
        out.append(_a_add(_a_add(t3, t2, r), _a_mul(D[1], Y[3], r), r))
    if M >= 4:
        t4 = _a_mul(D[4], _a_mul(Y11, Y11, r), r)
        t3 = _a_scale(6.0, _a_mul(D[3], _a_mul(Y11, Y[2], r), r), r)
        inner = _a_add(_a_scale(3.0, _a_mul(Y[2], Y[2], r), r), _a_scale(4.0, _a_mul(Y[1], Y[3], r), r), r)
        out.append(_a_add(_a_add(_a_add(t4, t3, r), _a_mul(D[2], inner, r), r), _a_mul(D[1], Y[4], r), r))
    return out


def a_taylor_layers(layers: list[Layer], act: str, Z: list, r, patterns=None) -> list:
    M = len(Z) - 1
    n = Z[0][0].shape[0]
    rr = np.concatenate([r] * (M + 1), axis=0)
    for i, layer in enumerate(layers):
        C, S, E = _a_linear(*(np.concatenate([z[q] for z in Z], axis=0) for q in range(3)), layer, rr)
        Y = [(C[m * n : (m + 1) * n], S[m * n : (m + 1) * n], E[m * n : (m + 1) * n]) for m in range(M + 1)]
        C0 = Y[0][0] + layer.b
        Y[0] = (C0, Y[0][1], affine_radius(Y[0][2] + spacing_abs(C0)))
        Z = a_act_taylor(act, Y, r, patterns.layer(i) if patterns is not None else None) if i < len(layers) - 1 else Y
    return Z


def a_kernel(G, rn, P, rx):
    """Enclosure (lo, hi) of Σ_q G_q(δν) P_q(δx) over |δν| ≤ rn (n_nu, 1), |δx| ≤ rx (n_x, 1)."""
    gc, gs, ge = G
    pc, ps, pe = P
    p = gc.shape[-1]
    M1 = gc @ pc.T
    M2 = gs @ pc.T
    M3 = gc @ ps.T
    M4 = gs @ ps.T
    ga = next_up(np.abs(gc) + next_up(np.abs(gs) * rn))
    pa = next_up(np.abs(pc) + next_up(np.abs(ps) * rx))
    rows = rx.T  # (1, n_x)
    # rounding of the four products (each weighted by its δ powers) ≤ γ_p ga paᵀ + p η (1 + rν)(1 + rx)
    err = mm_upper(ga, next_up(gamma_up(p) * pa).T)
    # remainders: ε_g (P_c + P_s δx + ε_p) + (G_c + G_s δν) ε_p
    rem = mm_upper(np.concatenate([ge, ga], axis=-1), np.concatenate([next_up(pa + pe), pe], axis=-1).T)
    rad = np.abs(M2) * rn + np.abs(M3) * rows + np.abs(M4) * (rn * rows) + err + rem
    rad = affine_radius(rad + 2 * p * ETA * (1.0 + rn) * (1.0 + rows))
    return next_down(M1 - rad), next_up(M1 + rad)


def cell_center(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """(centre, radius) of cells [lo, hi] as used by the affine mode: centre = lo/2 + hi/2 in
    float64, radius an upper bound of max(centre − lo, hi − centre).  Evaluate the
    branch-input derivatives at exactly these centres for ``branch_taylor(u_center=…)``."""
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    return midrad(lo, hi)


