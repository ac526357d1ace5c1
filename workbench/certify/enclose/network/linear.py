"""Rounding-safe linear relaxation through an MLP (CROWN-style back-substitution), and k̂ on cells.

What it proves
--------------
:func:`mlp_linear_bounds` returns, for every input cell and every output weight vector λ
given for it, floats U ≥ max and L ≤ min over the cell of λᵀ MLP(u(δ)) in *real*
arithmetic, with the MLP's exact float64 weights, u(δ) ∈ u_c + u_s δ + [−u_e, u_e]
(|δ| ≤ r, componentwise), in spite of floating-point rounding.

How (Zhang et al., "Efficient neural network robustness certification with general
activation functions", NeurIPS 2018: the back-substitution of CROWN; here every float step
carries its own error bound).  With z_i = W_i h_{i−1} + b_i, h_i = σ(z_i), h_0 = u:

* pre-activation bounds z_i ∈ [l_i, u_i] per cell come from a forward pass of intervals and
  affine forms (:mod:`.mlp`), intersected layer by layer;
* each neuron has two lines σ(z) ≤ a^U z + b^U and σ(z) ≥ a^L z + b^L on [l, u]: the slopes
  are any floats (CROWN's choice: chord / tangent at the midpoint), the intercepts are
  *proved* for those slopes (:func:`relaxation`): ψ = σ − a z is convex on z ≤ 0 and concave on
  z ≥ 0 for tanh (ψ'' = σ''), convex everywhere for ReLU; on a convex piece max ψ is at an end
  and min ψ ≥ the tangent of ψ at any point m (evaluated at the piece's ends); on a concave
  piece the reverse.  Every ψ, ψ' value is an interval enclosure at a float point;
* back-substitution for an upper bound of Λᵀh_i: per neuron the upper line where Λ_j ≥ 0,
  the lower where Λ_j < 0, so Λᵀh_i ≤ μᵀz_i + Λᵀb with μ = Λ∘a; then μᵀz_i = (W_iᵀμ)ᵀh_{i−1}
  + μᵀb_i.  The floats computed for μ and W_iᵀμ are *any* vectors: the exact identity is
  μ̃ᵀz + (μ − μ̃)ᵀz and |(μ − μ̃)_j| ≤ |spacing(μ̃_j)| (A1), |W_iᵀμ − fl(W_iᵀμ)| ≤ γ_k|W_i|ᵀ|μ|
  + kη (A2), each bounded against max |z_j|, max |h_j| of the forward bounds and added to the
  constant (rounded up).  Dot products with the biases and intercepts carry γ_k|·|ᵀ|·| + kη;
* at the input, λᵀu ≤ λᵀu_c + |λᵀu_s| r + |λ|ᵀu_e (each dot product bounded likewise).
  A lower bound is −(upper bound for −λ).

:func:`kernel_order0` encloses k̂ = φ(x)ᵀg(ν) + b over (ν-cell, x-cell) pairs by the exact
identity φᵀg = wᵀg + vᵀφ − wᵀv + (φ − w)ᵀ(g − v) with w, v the float centres of the trunk's
and the branch's affine forms: wᵀg over the ν-cell and vᵀφ over the x-cell by
back-substitution (λ = w is folded into the branch's large output weights *before* any
absolute value is taken: the cancellation between them survives), the cross term by the
product of the two centred affine forms (second order in the cell size).

What it assumes: A1, A2, A3 of :mod:`...arith.floats` (through :mod:`.activations`).
"""

from __future__ import annotations

import numpy as np

from ...arith.floats import (
    ETA,
    affine_radius,
    fadd,
    fmul,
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
from .mlp import Layer, _a_act_derivs, _a_linear, a_kernel, a_range, cell_center, layers_of


# ----------------------------------------------------------------------------- rounding helpers
def _sum_upper_nonneg(v, axis=-1):
    """≥ the exact sum of non-negative floats ``v`` along ``axis`` (A2, as :func:`mm_upper`)."""
    k = v.shape[axis]
    s = np.sum(v, axis=axis)
    return next_up(next_up(s + k * ETA) * (1.0 + (k + 1) * 2.0**-51))


def _dot_bounds(x, y):
    """(lo, hi) of the exact Σ_j x_j y_j along the last axis (exact float operands, broadcast)."""
    k = np.broadcast_shapes(x.shape, y.shape)[-1]
    s = np.sum(x * y, axis=-1)
    a = _sum_upper_nonneg(next_up(np.abs(x) * np.abs(y)))
    err = next_up(next_up(gamma_up(k) * a) + k * ETA)
    return next_down(s - err), next_up(s + err)


# ----------------------------------------------------------------------------- relaxations
def _critical(a, lo, hi, sign):
    """A float near the point of [lo, hi] where tanh'(z) = a on the side ``sign`` (else the middle)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        z = sign * np.arccosh(1.0 / np.sqrt(np.clip(a, 1e-300, 1.0)))
    z = np.where(np.isfinite(z) & (a > 0) & (a <= 1), z, 0.5 * lo + 0.5 * hi)
    return np.minimum(np.maximum(z, lo), hi)


def _relaxation_flat(act: str, lo, hi):
    """:func:`relaxation` on 1-D arrays (two ``act_points`` calls in all)."""
    n = lo.size
    if act == "relu":
        strad = (lo < 0) & (hi > 0)
        chord = np.where(strad, hi / np.where(strad, hi - lo, 1.0), 0.0)
        aU = np.where(hi <= 0, 0.0, np.where(lo >= 0, 1.0, chord))
        aL = np.where(hi <= 0, 0.0, np.where(lo >= 0, 1.0, np.where(hi > -lo, 1.0, 0.0)))
        # ψ = relu − a z is convex: max at an end; min at an end or at the kink (ψ(0) = 0)
        P = act_points(act, np.concatenate([lo, hi]), 0)[0]
        ends = {}
        for name, a in (("U", aU), ("L", aL)):
            az_lo, az_hi = fmul((a, a), (lo, lo)), fmul((a, a), (hi, hi))
            ends[name] = (fsub((P[0][:n], P[1][:n]), az_lo), fsub((P[0][n:], P[1][n:]), az_hi))
        (pl, ph) = ends["U"]
        bU = np.maximum(pl[1], ph[1])
        (pl, ph) = ends["L"]
        bL = np.minimum(pl[0], ph[0])
        bL = np.where(strad, np.minimum(bL, 0.0), bL)
        return (aU, bU), (aL, bL)
    mid = 0.5 * lo + 0.5 * hi
    P = act_points(act, np.concatenate([lo, hi, mid]), 1)
    t = 0.5 * P[0][0] + 0.5 * P[0][1]
    dm = 0.5 * P[1][0][2 * n:] + 0.5 * P[1][1][2 * n:]
    w = hi - lo
    chord = np.where(w > 1e-9, (t[n:2 * n] - t[:n]) / np.where(w > 1e-9, w, 1.0), dm)
    chord = np.where(np.isfinite(chord), chord, dm)
    # convex (hi ≤ 0): chord above, tangent below; concave (lo ≥ 0): the reverse; mixed: the chord
    aU = np.where(hi <= 0, chord, np.where(lo >= 0, dm, chord))
    aL = np.where(hi <= 0, dm, chord)
    # tangent points: on the convex piece [lo, c1] (c1 = min(hi, 0)) and the concave [c0, hi]
    c1, c0 = np.minimum(hi, 0.0), np.maximum(lo, 0.0)
    A = np.concatenate([aU, aL])
    LO, HI, C1, C0 = (np.concatenate([v, v]) for v in (lo, hi, c1, c0))
    m1 = _critical(A, LO, C1, -1.0)
    m2 = _critical(A, C0, HI, 1.0)
    Q = act_points(act, np.concatenate([m1, m2]), 1)
    N = 2 * n
    sig_lo = (np.concatenate([P[0][0][:n]] * 2), np.concatenate([P[0][1][:n]] * 2))
    sig_hi = (np.concatenate([P[0][0][n:N]] * 2), np.concatenate([P[0][1][n:N]] * 2))
    AA = (A, A)
    psi_lo = fsub(sig_lo, fmul(AA, (LO, LO)))
    psi_hi = fsub(sig_hi, fmul(AA, (HI, HI)))
    mx = np.maximum(psi_lo[1], psi_hi[1])
    mn = np.minimum(psi_lo[0], psi_hi[0])
    inside0 = (LO < 0) & (HI > 0)  # ψ(0) = 0 exactly, the end of both pieces
    mx = np.where(inside0, np.maximum(mx, 0.0), mx)
    mn = np.where(inside0, np.minimum(mn, 0.0), mn)

    def tangent(m, sig, dsig, e):
        pv = fsub(sig, fmul(AA, (m, m)))
        pd = fsub(dsig, AA)
        return fadd(pv, fmul(pd, fsub((e, e), (m, m))))

    s1, d1 = (Q[0][0][:N], Q[0][1][:N]), (Q[1][0][:N], Q[1][1][:N])
    s2, d2 = (Q[0][0][N:], Q[0][1][N:]), (Q[1][0][N:], Q[1][1][N:])
    # convex piece: min ≥ the tangent at m1 (at the piece's ends); concave: max ≤ the tangent at m2
    cv = LO < 0
    low = np.minimum(tangent(m1, s1, d1, LO)[0], tangent(m1, s1, d1, C1)[0])
    mn = np.where(cv, np.minimum(mn, low), mn)
    cc = HI > 0
    high = np.maximum(tangent(m2, s2, d2, C0)[1], tangent(m2, s2, d2, HI)[1])
    mx = np.where(cc, np.maximum(mx, high), mx)
    return (aU, mx[:n]), (aL, mn[n:])


def relaxation(act: str, lo, hi):
    """Lines (aU, bU), (aL, bL) with aL z + bL ≤ σ(z) ≤ aU z + bU for every real z ∈ [lo, hi].

    The slopes are CROWN's (floats, any would do); the intercepts are proved for them: ψ =
    σ − a z is convex on z ≤ 0 and concave on z ≥ 0 for tanh (convex everywhere for ReLU);
    on a convex piece max ψ is at an end and min ψ ≥ its tangent at any point m; on a
    concave piece the reverse (each ψ, ψ' an enclosure at a float point).  Shapes as ``lo``.
    """
    if act not in ("tanh", "relu"):
        # the intercepts rest on tanh's convexity pattern (convex on z ≤ 0, concave on z ≥ 0) or
        # ReLU's convexity; SiLU is concave–convex–concave, so these lines would not be proved
        raise ValueError(f"linear relaxations are proved for tanh and relu only, not {act!r}")
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        (aU, bU), (aL, bL) = _relaxation_flat(act, lo.ravel(), hi.ravel())
    sh = lo.shape
    return (aU.reshape(sh), bU.reshape(sh)), (aL.reshape(sh), bL.reshape(sh))


# ----------------------------------------------------------------------------- forward bounds
def forward_bounds(layers: list[Layer], act: str, u_iv, u_aff, r, final_act: bool):
    """Pre-activation bounds [(l_i, u_i)] of every layer i with an activation after it, and
    the |h_i| bounds of every layer's input h_{i−1} (intervals ∩ affine forms, per cell).

    ``u_iv``: (lo, hi) of the input over each cell, shape (n, d); ``u_aff``: its affine form
    (c, s, e) in δ, |δ| ≤ r (n, 1).
    """
    pre, hmag = [], []
    Z = u_iv
    A = u_aff
    n_act = len(layers) if final_act else len(layers) - 1
    for i, layer in enumerate(layers):
        hmag.append(np.maximum(np.abs(Z[0]), np.abs(Z[1])))
        ylo, yhi = matmul_exact_right(Z[0], Z[1], layer.Wt, layer.rad)
        ylo, yhi = fadd((ylo, yhi), (layer.b, layer.b))
        C, S, E = _a_linear(*A, layer, r)
        C0 = C + layer.b
        A = (C0, S, affine_radius(E + spacing_abs(C0)))
        alo, ahi = a_range(A, r)
        ylo, yhi = np.maximum(ylo, alo), np.minimum(yhi, ahi)
        if i < n_act:
            pre.append((ylo, yhi))
            Z = act_range(act, ylo, yhi, 0)[0]
            A = _a_act_derivs(act, A, r, 0)[0]
            alo, ahi = a_range(A, r)
            Z = (np.maximum(Z[0], alo), np.minimum(Z[1], ahi))
    return pre, hmag


# ----------------------------------------------------------------------------- back-substitution
def _bmv(M, v):
    """Σ_j M[n, s, j] v[n, j] → (n, s) (a batched matrix–vector product, A2)."""
    return (M @ v[:, :, None])[..., 0]


def _bmv_upper_nonneg(M, v):
    """≥ the exact Σ_j M[n, s, j] v[n, j] for non-negative floats (as :func:`mm_upper`)."""
    k = M.shape[-1]
    return next_up(next_up(_bmv(M, v) + k * ETA) * (1.0 + (k + 1) * 2.0**-51))


def _bmv_upper(M, v, absM=None):
    """≥ the exact Σ_j M[n, s, j] v[n, j] (exact float operands): fl + γ_k |M||v| + kη."""
    k = M.shape[-1]
    absM = np.abs(M) if absM is None else absM
    err = next_up(gamma_up(k) * _bmv_upper_nonneg(absM, np.abs(v)))
    return next_up(_bmv(M, v) + next_up(err + k * ETA))


def _upper(layers, act, pre, hmag, lam, u_c, u_s, u_e, r, final_act):
    """Upper bounds of λᵀ MLP(u) over each cell: ``lam`` (n, S, width_out) → (n, S).

    The rounding terms are summed before any (n, S, width) array is formed: with
    E_j = γ_k Σ_o |μ_o||W_jo| + kη, Σ_j E_j |h_j| = γ_k Σ_o |μ_o| (|W|ᵀ|h|)_o + kη Σ_j |h_j|,
    and |μ_j − fl(μ_j)| ≤ 2⁻⁵³|fl(μ_j)| + 2⁻¹⁰⁷⁵ (A1).
    """
    n_layers = len(layers)
    widths = [p[0].shape[1] for p in pre]
    flat = relaxation(act, np.concatenate([p[0] for p in pre], axis=1), np.concatenate([p[1] for p in pre], axis=1))
    cuts = np.cumsum([0] + widths)
    rel = [tuple((a[:, c0:c1], b[:, c0:c1]) for a, b in flat) for c0, c1 in zip(cuts[:-1], cuts[1:])]

    def relax_step(lam, i):
        lo, hi = pre[i]
        (aU, bU), (aL, bL) = rel[i]
        pos = lam >= 0
        mu = lam * np.where(pos, aU[:, None, :], aL[:, None, :])
        lp, ln = np.where(pos, lam, 0.0), np.where(pos, 0.0, lam)
        zmag = np.maximum(np.abs(lo), np.abs(hi))
        absmu = np.abs(mu)
        k = lam.shape[-1]
        c = next_up(_bmv_upper(lp, bU) + _bmv_upper(ln, bL))
        err = next_up(next_up(2.0**-53 * _bmv_upper_nonneg(absmu, zmag)) + k * ETA * (1.0 + np.max(zmag)))
        return mu, absmu, next_up(c + err)

    mu, absmu = lam, np.abs(lam)
    const = np.zeros(lam.shape[:2])
    if final_act:
        mu, absmu, c = relax_step(lam, n_layers - 1)
        const = next_up(const + c)
    for i in range(n_layers - 1, -1, -1):
        layer = layers[i]
        k = layer.Wt.shape[1]
        b = np.broadcast_to(layer.b, (mu.shape[0], k))
        const = next_up(const + _bmv_upper(mu, b, absmu))
        new = mu @ layer.Wt.T
        # the rounding of fl(μ Wᵀ) against |h_{i−1}|: γ_k |μ|ᵀ(|W|ᵀ|h|) + kη Σ|h|
        q = mm_upper(hmag[i], np.abs(layer.Wt))  # (n, k) ≥ |h| |Wt|
        e1 = next_up(gamma_up(k) * _bmv_upper_nonneg(absmu, q))
        e2 = next_up(k * ETA * next_up(np.sum(hmag[i], axis=-1) * (1.0 + 2.0**-40) + 1.0))[:, None]
        const = next_up(const + next_up(e1 + e2))
        if i > 0:
            mu, absmu, c = relax_step(new, i - 1)
            const = next_up(const + c)
        else:
            lam0 = new
    # the input: λ0ᵀu ≤ λ0ᵀu_c + |λ0ᵀu_s| r + |λ0|ᵀu_e
    abs0 = np.abs(lam0)
    cu = _bmv_upper(lam0, u_c, abs0)
    su = _bmv_upper(lam0, u_s, abs0)
    sl = -_bmv_upper(-lam0, u_s, abs0)
    smag = np.maximum(np.abs(sl), np.abs(su))
    eu = _bmv_upper_nonneg(abs0, u_e)
    tot = next_up(next_up(cu + next_up(smag * r)) + eu)
    return next_up(tot + const)


def mlp_linear_bounds(layers, act: str, u_iv, u_aff, r, lam, final_act: bool = False):
    """(L, U), each (n, S): bounds over each of the n cells of λ_sᵀ MLP(u(δ)) for the S weight
    vectors ``lam`` (n or 1, S, width_out) of that cell (exact floats).  Inputs as in
    :func:`forward_bounds`; the MLP is Linear → σ → … → Linear (→ σ if ``final_act``)."""
    r = np.asarray(r, dtype=np.float64).reshape(-1, 1)
    with np.errstate(over="ignore", invalid="ignore"):
        pre, hmag = forward_bounds(layers, act, u_iv, u_aff, r, final_act)
        n = u_iv[0].shape[0]
        lam = np.broadcast_to(lam, (n,) + lam.shape[1:])
        S = lam.shape[1]
        both = np.concatenate([lam, -lam], axis=1)
        c, s, e = u_aff
        U = _upper(layers, act, pre, hmag, both, c, s, e, r, final_act)
    up, neg_low = U[:, :S], U[:, S:]
    lo, hi = -neg_low, up
    bad = ~(np.isfinite(lo) & np.isfinite(hi))
    return np.where(bad, -np.inf, lo), np.where(bad, np.inf, hi)


# ----------------------------------------------------------------------------- k̂ on cells
def branch_input_affine(u_cells, u_center, r):
    """Affine form (c, s, e) of the branch input over ν-cells from enclosures of u over the
    cells (``u_cells[0]``), of ∂_ν u over the cells (``u_cells[1]``) and of u at the centres
    (mean value: u(ν) ∈ u(ν_c) + ∂_ν u(cell)·δ)."""
    c, e0 = midrad(*u_center)
    lam, rho = midrad(*u_cells[1])
    return c, lam, affine_radius(e0 + rho * r)


def trunk_input_jet(config, x_lo, x_hi, order: int = 0):
    """The trunk's input jet over x-cells to ``order``, as intervals and affine forms in δx: t(x)
    (affine in δx; reversed, t = g₀ + g_end − x, where the output is reversed), t' = dt, and the
    higher orders 0."""
    from .deeponet import _trunk_coordinate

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
    t_iv = [(t_lo[:, None], t_hi[:, None]), (d, d)] + [(z, z)] * (order - 1)
    t_aff = [t_aff, (d, z, z)] + [(z, z, z)] * (order - 1)
    return t_iv[:order + 1], t_aff[:order + 1]


def kernel_order0(model, u_cells, u_center, nu_r, x_lo, x_hi, branch_jet, trunk_jet):
    """Enclosure (lo, hi), shape (n_nu, n_x), of k̂ over every (ν-cell, x-cell) pair by the
    identity of the module docstring.  ``branch_jet`` / ``trunk_jet``: the affine-mode jets
    of :func:`.deeponet.branch_taylor` / :func:`.deeponet.trunk_taylor` on the same cells
    (their order-0 affine forms give the centres w, v and the cross term)."""
    from .deeponet import net_and_config

    net, config = net_and_config(model)
    act = config.activation
    blayers, tlayers = layers_of(net.branch), layers_of(net.trunk)
    rn = np.asarray(nu_r, dtype=np.float64).reshape(-1, 1)
    gc, gs, ge = branch_jet.affine[0]
    pc, ps, pe = trunk_jet.affine[0]
    rx = trunk_jet.radius
    # wᵀg(ν) over each ν-cell, w = pc of each x-cell
    u_aff = branch_input_affine(u_cells, u_center, rn)
    B_lo, B_hi = mlp_linear_bounds(blayers, act, tuple(u_cells[0]), u_aff, rn, pc[None, :, :])
    # vᵀφ(x) over each x-cell, v = gc of each ν-cell; trunk input t(x) affine in δx
    (t_iv,), (t_aff,) = trunk_input_jet(config, x_lo, x_hi)
    T_lo, T_hi = mlp_linear_bounds(tlayers, act, t_iv, t_aff, rx, gc[None, :, :], final_act=True)
    # − wᵀv (exact floats) and the cross term (φ − w)ᵀ(g − v)
    wv = matmul_intervals((gc, gc), (pc.T, pc.T))
    cross = a_kernel((np.zeros_like(gc), gs, ge), rn, (np.zeros_like(pc), ps, pe), rx)
    bias = float(net.b.detach().cpu().double())
    out = fadd((B_lo, B_hi), (T_lo.T, T_hi.T))
    out = fsub(out, wv)
    out = fadd(out, cross)
    return fadd(out, (bias, bias))
