"""Rounding-safe linear relaxation of an MLP and of its tangent (CROWN-style back-substitution),
and k̂, k̂_ν, k̂_x, k̂_xν on cells in one pass.

What it proves
--------------
:func:`mlp_jet_bounds` returns, for every input cell and every weight vector λ given for it,
floats U ≥ max and L ≤ min over the cell of λᵀy(δ) (order 0) or of λᵀy'(δ) (order 1) in
*real* arithmetic, where y = MLP(u) with the MLP's exact float64 weights and y' = J_MLP(u) u'
is its forward-mode tangent along the input path u(δ) ∈ u_c + u_s δ + [−u_e, u_e],
u'(δ) ∈ u'_c + u'_s δ + [−u'_e, u'_e] (|δ| ≤ r, componentwise), in spite of floating-point
rounding.  For the branch, u' = u_ν (so λᵀy' = λᵀ∂_ν g); for the trunk, u' = dt/dx = ±1
(λᵀ∂_x φ).

How
---
The tangent recursion (:mod:`workbench.operator.model`): z_i = W_i h_{i−1} + b_i,
z'_i = W_i h'_{i−1}, h_i = σ(z_i), h'_i = σ'(z_i) z'_i, from h_0 = u, h'_0 = u'; the output is
y' = z'_n (or h'_n with a final activation, the trunk).  λᵀy' is bounded by back-substitution
over the pair (h_i, h'_i) of every layer (Zhang et al., NeurIPS 2018, do it for (h_i) alone;
bounding a Jacobian by bound propagation: Shi et al., "Efficiently computing local Lipschitz
constants of neural networks via bound propagation", NeurIPS 2022):

* boxes z_i ∈ [l, u], z'_i ∈ [l', u'] per neuron and cell come from a forward pass of order 1
  in intervals and in affine forms (:mod:`.mlp`, Faà di Bruno), intersected layer by layer
  (order 0 alone: :func:`.linear.forward_bounds`);
* h = σ(z): one slope a ≈ σ'(m) at the float centre m of [l, u] and a proved intercept range:
  by Taylor's theorem, σ(z) − az = σ(m) − am + (σ'(m) − a) Z + ½σ''(ξ) Z², Z = z − m,
  ξ ∈ [l, u], evaluated in intervals (σ, σ' enclosed at m, σ'' over [l, u] by
  :func:`.activations.act_range`) as [b − ρ, b + ρ] (:func:`relax_layer`);
* h' = q(z, z') = σ'(z) z': one pair of slopes per neuron, α ≈ σ''(m) ȳ and β ≈ σ'(m) (the
  linearisation at the box centre (m, ȳ), any floats), and a *proved* intercept range
  q − αz − βz' ∈ [c − ρ', c + ρ'] on the box.  With Y = z' − ȳ, Taylor's theorem gives
  σ'(z) = σ'(m) + σ''(m) Z + ½σ'''(ξ) Z², hence the exact identity

      q − αZ − βY = σ'(m) ȳ + (σ'(m) − β) Y + (σ''(m) ȳ − α) Z + σ''(m) Z Y + ½σ'''(ξ) Z² z',

  whose interval evaluation over Z ∈ [l − m, u − m], Y ∈ [l' − ȳ, u' − ȳ], z' ∈ [l', u']
  (σ''' over [l, u]) contains q − αZ − βY; then subtract αm + βȳ, rounded outward.  Like
  McCormick's planes for a bilinear term, the excess is second order in the box (σ''ZY and
  σ'''Z²z'), while the first-order dependence on (z, z') is carried exactly by α, β;
* back-substitution for an upper bound of Λᵀh_i + Γᵀh'_i (Λ, Γ floats): Λ_j(σ(z_j) − a_j z_j)
  ≤ Λ_j b_j + |Λ_j| ρ_j and the same for Γ_j, so the form is ≤ μᵀz_i + νᵀz'_i + const with
  μ = Λ∘a + Γ∘α, ν = Γ∘β; then μᵀz_i + νᵀz'_i = (W_iᵀμ)ᵀh_{i−1} + μᵀb_i + (W_iᵀν)ᵀh'_{i−1}
  exactly.  The output weights λ (the other network's centre features) enter at the top
  *before* any absolute value is taken, so the cancellation between large output weights
  survives;
* rounding (A1, A2): the computed μ̃, ν̃ are any floats, the exact identity is μ̃ᵀz + (μ − μ̃)ᵀz
  with |μ − μ̃| ≤ 2⁻⁵¹(|Λ||a| + |Γ||α|) + 2⁻¹⁰⁷² and |ν − ν̃| ≤ 2⁻⁵³|Γ||β| + 2⁻¹⁰⁷² (fl(x) =
  x(1 + δ), |δ| ≤ u, plus the underflow term, for the at most three operations per entry),
  weighted by max |z_j| (|z'_j|) of the forward boxes; |W_iᵀμ − fl(W_iᵀμ)| ≤ γ_k|W_i|ᵀ|μ| + kη
  weighted by max |h_{i−1}| (|h'_{i−1}|); every dot product with biases and intercepts carries
  γ_k|·|ᵀ|·| + kη.  These terms are gathered into per-neuron vectors before the products with
  |Λ|, |Γ|, |μ|, |ν| (one batched product each), and all of it is added to the constant,
  rounded up;
* at the input, λ_0ᵀu + γ_0ᵀu' ≤ λ_0ᵀu_c + γ_0ᵀu'_c + |λ_0ᵀu_s + γ_0ᵀu'_s| r + |λ_0|ᵀu_e +
  |γ_0|ᵀu'_e (one concatenated dot product each, so the two slopes cancel before |·|).
  A lower bound is −(upper bound for −λ).

:func:`kernel_linear` encloses ∂_x^a ∂_ν^b k̂ = Σ_q g_q^{(b)}(ν) φ_q^{(a)}(x) (+ b for a = b = 0),
a, b ≤ 1, over (ν-cell, x-cell) pairs by the exact identity Gᵀ P = wᵀG + vᵀP − wᵀv +
(P − w)ᵀ(G − v), G = g^{(b)}, P = φ^{(a)}, with w, v the float centres of the affine forms of P
over the x-cell and of G over the ν-cell (as :func:`.linear.kernel_order0` does for k̂): wᵀG
over the ν-cell and vᵀP over the x-cell by :func:`mlp_jet_bounds` (one forward pass and one set
of relaxations per network for all the orders asked), the cross term by the product of the
two centred affine forms (second order in the cell size).

Activation: tanh only (``ValueError`` otherwise: ReLU has no σ'', and the order-0 forward pass
borrowed from :mod:`.linear` is exercised here for tanh only).

What it assumes: A1, A2, A3 of :mod:`...arith.floats` (through :mod:`.activations`).
"""

from __future__ import annotations

import numpy as np

from ...arith.floats import (
    ETA,
    affine_radius,
    fadd,
    fmul,
    fscale,
    fsq,
    fsub,
    gamma_up,
    midrad,
    mm_upper,
    next_down,
    next_up,
    spacing_abs,
)
from ...arith.intervals import matmul_exact_right, matmul_intervals
from .activations import act_points, act_range
from .linear import _bmv_upper, _bmv_upper_nonneg, forward_bounds
from .mlp import Layer, _a_linear, a_act_taylor, a_kernel, a_range, act_taylor, cell_center, layers_of


def _check_act(act: str) -> None:
    if act != "tanh":
        raise ValueError(f"linear tangent bounds are proved for tanh networks only, not {act!r}")


# ----------------------------------------------------------------------------- relaxations
def _mr(iv):
    """(mid, rad) floats with [lo, hi] ⊂ [mid − rad, mid + rad]."""
    return midrad(*iv)


def relax_layer(act: str, lo, hi, dlo=None, dhi=None):
    """The per-neuron planes of the module docstring on the boxes z ∈ [lo, hi] (and z' ∈
    [dlo, dhi]), elementwise, as a dict of floats:

    * ``a``, ``bm``, ``br``: σ(z) − a z ∈ [bm − br, bm + br] on [lo, hi], a ≈ σ'(m) (Taylor:
      σ(z) − a z = σ(m) − a m + (σ'(m) − a) Z + ½σ''(ξ) Z², Z = z − m);
    * with the z'-box: ``al``, ``be``, ``cm``, ``cr``: σ'(z) z' − al z − be z' ∈ [cm − cr, cm + cr]
      (the identity of the module docstring).
    """
    _check_act(act)
    tangent = dlo is not None
    m = np.minimum(np.maximum(0.5 * lo + 0.5 * hi, lo), hi)
    P = act_points(act, m, 2)  # σ, σ', σ'' at the float m
    R = act_range(act, lo, hi, 3 if tangent else 2)  # σ^{(j)} over [lo, hi] (holds ξ)
    Z = (next_down(lo - m), next_up(hi - m))
    Z2 = fsq(Z)
    M = (m, m)
    a = 0.5 * P[1][0] + 0.5 * P[1][1]
    A = (a, a)
    psi = fadd(fadd(fsub(P[0], fmul(A, M)), fmul(fsub(P[1], A), Z)), fmul(fscale(0.5, R[2]), Z2))
    bm, br = _mr(psi)
    out = {"a": a, "bm": bm, "br": br, "zmag": np.maximum(np.abs(lo), np.abs(hi))}
    if tangent:
        y = np.minimum(np.maximum(0.5 * dlo + 0.5 * dhi, dlo), dhi)
        S0, S1 = P[1], P[2]
        beta = 0.5 * S0[0] + 0.5 * S0[1]
        alpha = (0.5 * S1[0] + 0.5 * S1[1]) * y
        Y = (next_down(dlo - y), next_up(dhi - y))
        Al, B, yy = (alpha, alpha), (beta, beta), (y, y)
        t0 = fmul(S0, yy)
        t1 = fmul(fsub(S0, B), Y)
        t2 = fmul(fsub(fmul(S1, yy), Al), Z)
        t3 = fmul(S1, fmul(Z, Y))
        t4 = fmul(fmul(fscale(0.5, R[3]), Z2), (dlo, dhi))
        chat = fadd(fadd(fadd(t0, t1), fadd(t2, t3)), t4)
        cm, cr = _mr(fsub(chat, fadd(fmul(Al, M), fmul(B, yy))))
        out.update(al=alpha, be=beta, cm=cm, cr=cr, dmag=np.maximum(np.abs(dlo), np.abs(dhi)))
    return out


def tangent_relaxation(act: str, lo, hi, dlo, dhi):
    """(α, β, c^L, c^U) with c^L ≤ σ'(z) z' − αz − βz' ≤ c^U for every real (z, z') in
    [lo, hi] × [dlo, dhi] (elementwise; the identity of the module docstring)."""
    lo, hi, dlo, dhi = (np.asarray(v, dtype=np.float64) for v in (lo, hi, dlo, dhi))
    with np.errstate(over="ignore", invalid="ignore"):
        q = relax_layer(act, lo, hi, dlo, dhi)
    return q["al"], q["be"], next_down(q["cm"] - q["cr"]), next_up(q["cm"] + q["cr"])


# ----------------------------------------------------------------------------- forward boxes
def _meet(a, b):
    return np.maximum(a[0], b[0]), np.minimum(a[1], b[1])


def _absmax(iv):
    return np.maximum(np.abs(iv[0]), np.abs(iv[1]))


def tangent_forward(layers: list[Layer], act: str, iv, aff, r, final_act: bool):
    """Boxes [(z-box, z'-box)] of every layer with an activation after it, and (|h|, |h'|)
    bounds of every layer's input, per cell (order-1 intervals ∩ affine forms).

    ``iv``: ((lo, hi) of u, (lo, hi) of u'), each (n, d); ``aff``: their affine forms
    ((c, s, e), (c, s, e)) in δ, |δ| ≤ r (n, 1).
    """
    Z = list(iv)
    A = list(aff)
    n = Z[0][0].shape[0]
    rr = np.concatenate([r, r], axis=0)
    pre, mags = [], []
    n_act = len(layers) if final_act else len(layers) - 1
    for i, layer in enumerate(layers):
        mags.append((_absmax(Z[0]), _absmax(Z[1])))
        y0 = fadd(matmul_exact_right(*Z[0], layer.Wt, layer.rad), (layer.b, layer.b))
        y1 = matmul_exact_right(*Z[1], layer.Wt, layer.rad)
        C, S, E = _a_linear(*(np.concatenate([A[0][q], A[1][q]], axis=0) for q in range(3)), layer, rr)
        C0 = C[:n] + layer.b
        B0 = (C0, S[:n], affine_radius(E[:n] + spacing_abs(C0)))
        B1 = (C[n:], S[n:], E[n:])
        y0, y1 = _meet(y0, a_range(B0, r)), _meet(y1, a_range(B1, r))
        if i < n_act:
            pre.append((y0, y1))
            T = act_taylor(act, [y0, y1])
            A = a_act_taylor(act, [B0, B1], r)
            Z = [_meet(T[0], a_range(A[0], r)), _meet(T[1], a_range(A[1], r))]
    return pre, mags


# ----------------------------------------------------------------------------- back-substitution
U1 = 2.0**-53  # unit roundoff
TINY_ABS = 2.0**-1072  # ≥ the absolute (underflow) error of three correctly rounded operations


def _up(x):
    return next_up(x)


def _bmv(M, v):
    """Σ_j M[n, s, j] v[n, j] → (n, s)."""
    return (M @ v[:, :, None])[..., 0]


def _times_w(M, Wt):
    """fl(M Wᵀ) for M (n, S, out), Wt (in, out): one BLAS product (numpy's stacked matmul of a
    3-D by a 2-D array can take a loop far slower than dgemm)."""
    n, S, k = M.shape
    return (np.ascontiguousarray(M).reshape(n * S, k) @ Wt.T).reshape(n, S, Wt.shape[0])


def _dot_up(M, absM, mid, rad):
    """≥ the exact Σ_j M_j ψ_j for every ψ_j ∈ [mid_j − rad_j, mid_j + rad_j] (exact floats M, mid;
    ``absM`` = |M|): fl(M·mid) + ↑(|M|·(rad + γ_k|mid|)) + kη (A2)."""
    k = M.shape[-1]
    v = _up(rad + _up(gamma_up(k) * np.abs(mid)))
    return _up(_bmv(M, mid) + _up(_bmv_upper_nonneg(absM, v) + k * ETA))


def _back(layers, rel, mags, lam, tangent: bool, inp, r, final_act):
    """Upper bounds over each cell of λᵀy (``tangent`` False) or λᵀy' (True): ``lam`` (n, S,
    width_out) → (n, S).  ``rel``: :func:`relax_layer` of every activated layer; ``mags``: the
    (|h|, |h'|) bounds of every layer's input; ``inp``: the input's affine forms.

    The rounding terms are gathered into per-neuron vectors before the (n, S, width) products:
    with p1 = fl(Λ∘a), p2 = fl(Γ∘α), μ̃ = fl(p1 + p2), |μ − μ̃| ≤ u|Λ||a| + u|Γ||α| + u|p1 + p2| +
    3·2⁻¹⁰⁷⁵ ≤ 2⁻⁵¹(|Λ||a| + |Γ||α|) + 2⁻¹⁰⁷² (A1: fl(x) = x(1 + δ), |δ| ≤ u, plus the underflow
    term), and |ν − ν̃| ≤ 2⁻⁵³|Γ||β| + 2⁻¹⁰⁷²; each is weighted by max |z_j| (|z'_j|)."""
    n_layers = len(layers)

    def act_step(Lam, Gam, i):
        q = rel[i]
        zmag = q["zmag"]
        c = np.zeros((Gam if Gam is not None else Lam).shape[:2])
        tiny = np.sum(zmag, axis=-1)
        mu = nu = None
        if Lam is not None:
            mu = Lam * q["a"][:, None, :]
            rad = _up(q["br"] + _up(2.0**-51 * _up(np.abs(q["a"]) * zmag)))
            c = _up(c + _dot_up(Lam, np.abs(Lam), q["bm"], rad))
        if Gam is not None:
            dmag = q["dmag"]
            p2 = Gam * q["al"][:, None, :]
            nu = Gam * q["be"][:, None, :]
            mu = p2 if mu is None else mu + p2
            rad = _up(q["cr"] + _up(_up(2.0**-51 * _up(np.abs(q["al"]) * zmag))
                                    + _up(U1 * _up(np.abs(q["be"]) * dmag))))
            c = _up(c + _dot_up(Gam, np.abs(Gam), q["cm"], rad))
            tiny = _up(tiny + np.sum(dmag, axis=-1))
        return mu, nu, _up(c + _up(TINY_ABS * _up(tiny * (1.0 + 2.0**-40) + 1.0))[:, None])

    def linear_step(mu, nu, i):
        # μᵀz + νᵀz' = (Wᵀμ)ᵀh + μᵀb + (Wᵀν)ᵀh', rounding: γ_k|coef|ᵀ(|W|ᵀ|h|) + kη Σ|h| per product
        layer = layers[i]
        k = layer.Wt.shape[1]
        hm, hpm = mags[i]
        absW = np.abs(layer.Wt)
        g = gamma_up(k)

        def eta(h, terms):  # kη (Σ|h| + terms): the underflow allowance of ``terms`` + 1 products
            return _up(k * ETA * _up(np.sum(h, axis=-1) * (1.0 + 2.0**-40) + terms))[:, None]

        const = 0.0
        newL = newG = None
        if mu is not None:
            newL = _times_w(mu, layer.Wt)
            v = _up(_up(g * mm_upper(hm, absW)) + _up(g * np.abs(layer.b)))
            const = _up(mu @ layer.b + _up(_bmv_upper_nonneg(np.abs(mu), v) + eta(hm, 2.0)))
        if nu is not None:
            newG = _times_w(nu, layer.Wt)
            v = _up(g * mm_upper(hpm, absW))
            const = _up(const + _up(_bmv_upper_nonneg(np.abs(nu), v) + eta(hpm, 1.0)))
        return newL, newG, const

    const = np.zeros(lam.shape[:2])
    mu, nu = (None, lam) if tangent else (lam, None)
    if final_act:
        mu, nu, c = act_step(mu, nu, n_layers - 1)
        const = _up(const + c)
    for i in range(n_layers - 1, -1, -1):
        Lam, Gam, c = linear_step(mu, nu, i)
        const = _up(const + c)
        if i > 0:
            mu, nu, c = act_step(Lam, Gam, i - 1)
            const = _up(const + c)
    # the input: λ0ᵀu + γ0ᵀu' ≤ (λ0ᵀu_c + γ0ᵀu'_c) + |λ0ᵀu_s + γ0ᵀu'_s| r + |λ0|ᵀu_e + |γ0|ᵀu'_e
    parts = [(Lam, inp[0])] if Lam is not None else []
    if Gam is not None:
        parts.append((Gam, inp[1]))
    L0 = np.concatenate([p[0] for p in parts], axis=-1)
    C, S, E = (np.concatenate([p[1][q] for p in parts], axis=-1) for q in range(3))
    abs0 = np.abs(L0)
    cu = _bmv_upper(L0, C, abs0)
    su = _bmv_upper(L0, S, abs0)
    sl = -_bmv_upper(-L0, S, abs0)
    smag = np.maximum(np.abs(sl), np.abs(su))
    eu = _bmv_upper_nonneg(abs0, E)
    tot = _up(_up(cu + _up(smag * r)) + eu)
    return _up(tot + const)


def mlp_jet_bounds(layers, act: str, iv, aff, r, lams: dict, final_act: bool = False) -> dict:
    """{m: (L, U)}, each (n, S_m): bounds over each of the n cells of λ_sᵀ y^{(m)}(δ) — the
    MLP's value (m = 0) or its tangent (m = 1) — for the S_m weight vectors ``lams[m]`` (n or
    1, S_m, width_out) of that cell (exact floats), from one forward pass and one set of
    relaxations.  ``iv`` = [(lo, hi) of u, (lo, hi) of u'] over the cells, each (n, d) (u'
    only where m = 1 is asked); ``aff`` = their affine forms (c, s, e) in δ, |δ| ≤ r (n, 1).
    The MLP is Linear → σ → … → Linear (→ σ if ``final_act``)."""
    _check_act(act)
    r = np.asarray(r, dtype=np.float64).reshape(-1, 1)
    n = iv[0][0].shape[0]
    out = {}
    with np.errstate(over="ignore", invalid="ignore"):
        if 1 in lams:
            pre, mags = tangent_forward(layers, act, iv[:2], aff[:2], r, final_act)
            rel = [relax_layer(act, *z, *zp) for z, zp in pre]
        else:
            pre0, hm = forward_bounds(layers, act, iv[0], aff[0], r, final_act)
            mags = [(h, None) for h in hm]
            rel = [relax_layer(act, *z) for z in pre0]
        for m_, lam in sorted(lams.items()):
            lam = np.broadcast_to(lam, (n,) + lam.shape[1:])
            S = lam.shape[1]
            both = np.concatenate([lam, -lam], axis=1)
            U = _back(layers, rel, mags, both, m_ == 1, aff, r, final_act)
            lo, hi = -U[:, S:], U[:, :S]
            bad = ~(np.isfinite(lo) & np.isfinite(hi))
            out[m_] = (np.where(bad, -np.inf, lo), np.where(bad, np.inf, hi))
    return out


def mlp_tangent_bounds(layers, act: str, iv, aff, r, lam, final_act: bool = False):
    """(L, U), each (n, S): bounds over each of the n cells of λ_sᵀ y'(δ) (the MLP's tangent)
    for the S weight vectors ``lam`` (n or 1, S, width_out); arguments as :func:`mlp_jet_bounds`."""
    return mlp_jet_bounds(layers, act, iv, aff, r, {1: lam}, final_act)[1]


# ----------------------------------------------------------------------------- k̂ derivatives on cells
def branch_input_affine_m(u_cells, u_center, r, m: int):
    """Affine form (c, s, e) of ∂_ν^m u over ν-cells: ∂^m u(ν) ∈ ∂^m u(ν_c) + ∂^{m+1} u(cell)·δ."""
    c, e0 = midrad(*u_center[m])
    lam, rho = midrad(*u_cells[m + 1])
    return c, lam, affine_radius(e0 + rho * r)


def kernel_linear(model, u_cells, u_center, nu_r, x_lo, x_hi, branch_jet, trunk_jet, orders) -> dict:
    """{(a, b): enclosure (lo, hi), shape (n_nu, n_x)} of ∂_x^a ∂_ν^b k̂ over every (ν-cell,
    x-cell) pair for (a, b) ∈ ``orders`` ⊆ {0, 1}², by the identity of the module docstring
    (plus the output bias for (0, 0)), every network pass shared between the orders.
    ``u_cells``: (lo, hi) of ∂_ν^m u over the ν-cells, m ≤ max b + 1; ``u_center``: at the
    centres of :func:`.mlp.cell_center`, m ≤ max b; ``branch_jet`` / ``trunk_jet``: the
    affine-mode jets (orders ≥ max b, ≥ max a) on the same cells."""
    from .deeponet import _trunk_coordinate, net_and_config

    orders = sorted(set(orders))
    if not orders or any(a not in (0, 1) or b not in (0, 1) for a, b in orders):
        raise ValueError(f"kernel_linear covers orders in {{0, 1}}², not {orders}")
    net, config = net_and_config(model)
    act = config.activation
    _check_act(act)
    blayers, tlayers = layers_of(net.branch), layers_of(net.trunk)
    rn = np.asarray(nu_r, dtype=np.float64).reshape(-1, 1)
    rx = trunk_jet.radius
    G = {b: branch_jet.affine[b] for b in {b for _, b in orders}}  # (gc, gs, ge) of g^{(b)}
    P = {a: trunk_jet.affine[a] for a in {a for a, _ in orders}}  # (pc, ps, pe) of φ^{(a)}
    # wᵀg^{(b)}(ν) over each ν-cell, w = pc of each x-cell: one branch pass for all orders
    b_iv = [tuple(u_cells[m]) for m in range(max(b for _, b in orders) + 1)]
    b_aff = [branch_input_affine_m(u_cells, u_center, rn, m) for m in range(len(b_iv))]
    blam = {b: np.concatenate([P[a][0] for a, bb in orders if bb == b], axis=0)[None] for b in G}
    Bb = mlp_jet_bounds(blayers, act, b_iv, b_aff, rn, blam)
    # vᵀφ^{(a)}(x) over each x-cell, v = gc of each ν-cell; t(x) affine in δx, t' = dt exactly
    (t_lo, t_hi), dt = _trunk_coordinate(config, x_lo, x_hi)
    xc, _ = cell_center(x_lo, x_hi)
    xc = xc[:, None]
    if config.output_reversed:
        g = config.grid
        tc = (g[0] + g[-1]) - xc
        t_aff = (tc, np.full_like(xc, -1.0), spacing_abs(tc))
    else:
        t_aff = (xc, np.ones_like(xc), np.zeros_like(xc))
    d, z = np.full_like(xc, dt), np.zeros_like(xc)
    t_iv = [(t_lo[:, None], t_hi[:, None]), (d, d)]
    t_aff = [t_aff, (d, z, z)]
    tlam = {a: np.concatenate([G[b][0] for aa, b in orders if aa == a], axis=0)[None] for a in P}
    Tb = mlp_jet_bounds(tlayers, act, t_iv[:max(P) + 1], t_aff[:max(P) + 1], rx, tlam, final_act=True)
    out = {}
    bias = float(net.b.detach().cpu().double())
    n_nu, n_x = rn.shape[0], rx.shape[0]
    for a, b in orders:
        gc, gs, ge = G[b]
        pc, ps, pe = P[a]
        jb = [o for o in orders if o[1] == b].index((a, b))
        ja = [o for o in orders if o[0] == a].index((a, b))
        B = tuple(v[:, jb * n_x:(jb + 1) * n_x] for v in Bb[b])
        T = tuple(v[:, ja * n_nu:(ja + 1) * n_nu].T for v in Tb[a])
        # − wᵀv (exact floats) and the cross term (P − w)ᵀ(G − v)
        wv = matmul_intervals((gc, gc), (pc.T, pc.T))
        cross = a_kernel((np.zeros_like(gc), gs, ge), rn, (np.zeros_like(pc), ps, pe), rx)
        e = fadd(fsub(fadd(B, T), wv), cross)
        out[(a, b)] = fadd(e, (bias, bias)) if (a, b) == (0, 0) else e
    return out
