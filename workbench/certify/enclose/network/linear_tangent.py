"""Rounding-safe linear relaxation of an MLP and of its tangents (CROWN-style back-substitution),
and the jet ∂_x^a ∂_ν^b k̂, a, b ≤ 4, on cells in one pass.

What it proves
--------------
:func:`mlp_jet_bounds` returns, for every input cell and every weight vector λ given for it,
floats U ≥ max and L ≤ min over the cell of λᵀy^{(m)}(δ), m ≤ 4, in *real* arithmetic, where
y = MLP(u) with the MLP's exact float64 weights and y^{(m)} is its m-th forward-mode tangent
along the input path, given by its jet u^{(k)}(δ) ∈ c_k + s_k δ + [−e_k, e_k] (|δ| ≤ r,
componentwise), in spite of floating-point rounding.  For the branch, u^{(k)} = ∂_ν^k u (so
λᵀy^{(m)} = λᵀ∂_ν^m g); for the trunk, t' = dt/dx = ±1 and t'' = t''' = 0 (λᵀ∂_x^m φ).

How
---
The jet recursion (:mod:`workbench.operator.model`, Faà di Bruno): z_i^{(k)} = W_i h_{i−1}^{(k)}
(+ b_i for k = 0), h = σ(z), h' = σ'(z) z', h'' = σ''(z) z'² + σ'(z) z'', h''' = σ'''(z) z'³ +
3σ''(z) z'z'' + σ'(z) z''', h⁗ = σ⁗z'⁴ + 6σ'''z'²z'' + σ''(3z''² + 4z'z''') + σ'z⁗, from
h_0^{(k)} = u^{(k)};
the output is z_n^{(m)} (or h_n^{(m)} with a final activation, the trunk).  λᵀy^{(m)} is
bounded by back-substitution over the jet (h, h', h'', h''') of every layer (Zhang et al., NeurIPS
2018, do it for h alone; bounding a Jacobian by bound propagation: Shi et al., "Efficiently
computing local Lipschitz constants of neural networks via bound propagation", NeurIPS 2022):

* boxes z^{(k)} ∈ [l_k, u_k] per neuron and cell come from a forward pass of order m in
  intervals and in affine forms (:mod:`.mlp`), intersected layer by layer;
* each h^{(j)} gets one plane per neuron, h^{(j)} − Σ_k α_jk z^{(k)} ∈ [c_j − ρ_j, c_j + ρ_j]:
  the slopes α_jk are floats ≈ the partial derivatives at the float centre (m, ȳ, w̄) of the
  boxes (any floats would do), the intercept range is *proved* by Taylor's theorem about that
  centre, evaluated in intervals (σ^{(k)} enclosed at m, σ^{(k)}(ξ) over [l, u] by
  :func:`.activations.act_range`; the identities are in :func:`relax_layer`).  E.g. for
  q = σ'(z) z', with Z = z − m, Y = z' − ȳ, σ'(z) = σ'(m) + σ''(m) Z + ½σ'''(ξ) Z² gives the exact

      q − αZ − βY = σ'(m) ȳ + (σ''(m) ȳ − α) Z + (σ'(m) − β) Y + σ''(m) Z Y + ½σ'''(ξ) Z² z'.

  Like McCormick's planes for a bilinear term, the excess is second order in the box (Z Y,
  Z² z', …), while the first-order dependence on the jet is carried exactly by the slopes;
* back-substitution for an upper bound of Σ_j Λ_jᵀh^{(j)} (floats Λ_j): Λ_j(h^{(j)} − Σ_k α_jk
  z^{(k)}) ≤ Λ_j c_j + |Λ_j| ρ_j, so the form is ≤ Σ_k μ_kᵀz^{(k)} + const with μ_k = Σ_j
  Λ_j∘α_jk; then Σ_k μ_kᵀz^{(k)} = Σ_k (W_iᵀμ_k)ᵀh_{i−1}^{(k)} + μ_0ᵀb_i exactly.  The output
  weights λ (the other network's centre features) enter at the top *before* any absolute
  value is taken, so the cancellation between large output weights survives;
* rounding (A1, A2): the computed μ̃_k are any floats, the exact identity is μ̃_kᵀz + (μ_k −
  μ̃_k)ᵀz; μ_k is a sum of t ≤ M + 1 products, so |μ_k − μ̃_k| ≤ t 2⁻⁵² Σ_j |Λ_j||α_jk| + 2⁻¹⁰⁷²
  (2⁻¹⁰⁷¹ for M = 4) (fl(x) = x(1 + δ), |δ| ≤ u, for each of the 2t − 1 operations, plus
  underflow), weighted by
  max |z^{(k)}| of the forward boxes; |W_iᵀμ − fl(W_iᵀμ)| ≤ γ_k|W_i|ᵀ|μ| + kη weighted by
  max |h_{i−1}^{(k)}|; every dot product with biases and intercepts carries γ_k|·|ᵀ|·| + kη.
  These terms are gathered into per-neuron vectors before the products with |Λ_j|, |μ_k| (one
  batched product each), and all of it is added to the constant, rounded up;
* the input: Σ_k λ_kᵀv_k ≤ Σ_k λ_kᵀc_k + |Σ_k λ_kᵀs_k| r + Σ_k |λ_k|ᵀe_k (one concatenated dot
  product each, so the slopes cancel before |·|), with v_k the input jet — or, when the
  first layer is narrower than the input (the branch: 101 → 31), the first layer's
  pre-activation jet z_1^{(k)} and its affine forms from the forward pass (rounding of W_1 u
  included there), which spares the widest products.  A lower bound is −(upper bound for −λ).

:func:`kernel_linear` encloses ∂_x^a ∂_ν^b k̂ = Σ_q g_q^{(b)}(ν) φ_q^{(a)}(x) (+ b for a = b = 0),
a, b ≤ 4, over (ν-cell, x-cell) pairs by the exact identity Gᵀ P = wᵀG + vᵀP − wᵀv +
(P − w)ᵀ(G − v), G = g^{(b)}, P = φ^{(a)}, with w, v the float centres of the affine forms of P
over the x-cell and of G over the ν-cell (as :func:`.linear.kernel_order0` does for k̂): wᵀG
over the ν-cell and vᵀP over the x-cell by :func:`mlp_jet_bounds` (one forward pass and one set
of relaxations per network for all the orders asked), the cross term by the product of the
two centred affine forms (second order in the cell size).  A point is a cell of radius 0:
there the width is the rounding allowance alone.  With ``cross_slopes`` the cross term is also
bounded through the slope vectors, back-substituted (:func:`_cross_by_slopes`): on coarse cells,
where the large cancelling output coefficients make the product of affine forms 92–97 % of the
width, this keeps their cancellation.

Activation: tanh (orders ≤ 4, the single Taylor plane of :func:`relax_layer`) and ReLU (orders
≤ 1, the two-sided planes of :func:`relax_relu`: one back-substitution chain per side); SiLU
raises ``ValueError``.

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
from .linear import _bmv_upper_nonneg, trunk_input_jet
from .mlp import Layer, _a_linear, a_act_taylor, a_kernel, a_range, act_taylor, cell_center, layers_of


MAX_JET = 4  # orders of the jets bounded here: y, y', y'', y''', y⁗


def _check_act(act: str, order: int = MAX_JET) -> None:
    if act == "relu" and order <= 1:
        return
    if act != "tanh":
        raise ValueError(f"linear tangent bounds are proved for tanh networks (orders ≤ {MAX_JET}) and ReLU "
                         f"networks (orders ≤ 1) only, not {act!r} at order {order}")


# ----------------------------------------------------------------------------- relaxations
def _pt(v):
    return (v, v)


def _mid(iv):
    return 0.5 * iv[0] + 0.5 * iv[1]


def _sum(*ivs):
    out = ivs[0]
    for v in ivs[1:]:
        out = fadd(out, v)
    return out


def _poly_mul(A: dict, B: dict) -> dict:
    """Product of polynomials in the offsets with interval coefficients {exponents: (lo, hi)}."""
    out = {}
    for ea, ca in A.items():
        for eb, cb in B.items():
            e = tuple(x + y for x, y in zip(ea, eb))
            p = fmul(ca, cb)
            out[e] = fadd(out[e], p) if e in out else p
    return out


def _poly_add(A: dict, B: dict) -> dict:
    out = dict(A)
    for e, c in B.items():
        out[e] = fadd(out[e], c) if e in out else c
    return out


def _ipow(D, p: int):
    """An enclosure of {d^p : d ∈ D} (p ≥ 1; even powers ≥ 0)."""
    if p == 1:
        return D
    half = _ipow(D, p // 2)
    sq = fsq(half)
    return sq if p % 2 == 0 else fmul(sq, D)


# h^{(j)} = Σ_k coefficient · σ^{(k)}(z) · Π z^{(i)} (Faà di Bruno, j ≤ 4): [(coefficient, k, (i, …))]
_BELL = [
    [(1.0, 0, ())],
    [(1.0, 1, (1,))],
    [(1.0, 2, (1, 1)), (1.0, 1, (2,))],
    [(1.0, 3, (1, 1, 1)), (3.0, 2, (1, 2)), (1.0, 1, (3,))],
    [(1.0, 4, (1, 1, 1, 1)), (6.0, 3, (1, 1, 2)), (3.0, 2, (2, 2)), (4.0, 2, (1, 3)), (1.0, 1, (4,))],
]


def relax_layer(act: str, boxes: list) -> list:
    """The planes of the module docstring for every neuron (elementwise) on the boxes
    z^{(k)} ∈ ``boxes[k]`` = (lo, hi), k = 0..M (M ≤ 4): for each order j ≤ M a dict with
    ``slopes`` {k: float array} and ``mid``, ``rad`` (float arrays) such that

        h^{(j)} − Σ_k slopes[k] z^{(k)} ∈ [mid − rad, mid + rad]

    for every real point of the boxes, h^{(j)} = (σ∘z)^{(j)} = Σ σ^{(k)}(z) B_{jk}(z', z'', …)
    (Faà di Bruno: h = σ, h' = σ'z', h'' = σ''z'² + σ'z'', h''' = σ'''z'³ + 3σ''z'z'' + σ'z''').

    Proof.  With the offsets Δ_0 = z − m, Δ_i = z^{(i)} − ȳ_i from the float centre of the
    boxes, Taylor's theorem gives σ^{(k)}(z) = σ^{(k)}(m) + σ^{(k+1)}(m) Δ_0 + ½σ^{(k+2)}(ξ) Δ_0²
    (ξ ∈ [l, u]; for k + 2 > 4, the mean-value form σ^{(k)}(m) + σ^{(k+1)}(ξ) Δ_0), so at every
    point of the boxes h^{(j)} is a polynomial in Δ whose coefficients lie in the intervals got
    by expanding the products above with σ^{(k)}(m) enclosed at the float m and σ^{(k)}(ξ)
    over [l, u] (:func:`.activations.act_range`).  The slopes are the float midpoints of the
    coefficients of Δ_k (≈ the partial derivatives at the centre); h^{(j)} − Σ_k α_k Δ_k is then
    enclosed by the constant term + Σ_k (coefficient − α_k)·Δ_k + every term of degree ≥ 2
    evaluated over the offset boxes (second order in the box: the McCormick-like excess), and
    the constant is shifted by −Σ_k α_k ȳ_k, rounded outward.  E.g. for j = 1:
    σ'(z)z' − αΔ_0 − βΔ_1 = σ'(m)ȳ + (σ''(m)ȳ − α)Δ_0 + (σ'(m) − β)Δ_1 + σ''(m)Δ_0Δ_1 +
    ½σ'''(ξ)Δ_0²(ȳ + Δ_1).
    """
    _check_act(act)
    M = len(boxes) - 1
    if M > MAX_JET:
        raise ValueError(f"planes for orders ≤ {MAX_JET}, not {M}")
    lo, hi = boxes[0]
    ctr = [np.minimum(np.maximum(_mid(b), b[0]), b[1]) for b in boxes]
    m = ctr[0]
    # σ^{(k)}(ξ) is ranged over [l, u] for k ≤ top (activations.act_range): 4 up to M = 3 (the
    # planes certificates made before M = 4 existed were bounded with), 5 for M = 4 (σ⁗ needs σ⁽⁵⁾)
    top = 4 if M <= 3 else 5
    P = act_points(act, m, min(M + 1, top))  # σ^{(k)}(m)
    R = act_range(act, lo, hi, min(M + 2, top))  # σ^{(k)} over [lo, hi] (holds ξ)
    D = [(next_down(b[0] - c), next_up(b[1] - c)) for b, c in zip(boxes, ctr)]
    zero = (0,) * (M + 1)

    def unit(i, p=1):
        return tuple(p if q == i else 0 for q in range(M + 1))

    def sigma(k):
        if k + 2 <= top:
            return {zero: P[k], unit(0): P[k + 1], unit(0, 2): fscale(0.5, R[k + 2])}
        return {zero: P[k], unit(0): R[k + 1]}

    var = [None] + [{zero: _pt(ctr[i]), unit(i): _pt(np.ones_like(ctr[i]))} for i in range(1, M + 1)]
    out = []
    for j in range(M + 1):
        F = {}
        for coef, k, factors in _BELL[j]:
            t = sigma(k)
            for i in factors:
                t = _poly_mul(t, var[i])
            if coef != 1.0:
                t = {e: fscale(coef, c) for e, c in t.items()}
            F = _poly_add(F, t)
        slopes = {}
        T = F[zero]
        shift = (np.zeros_like(m), np.zeros_like(m))
        for e, c in F.items():
            deg = sum(e)
            if deg == 0:
                continue
            if deg == 1:
                i = e.index(1)
                a = _mid(c)
                slopes[i] = a
                T = fadd(T, fmul(fsub(c, _pt(a)), D[i]))
                shift = fadd(shift, fmul(_pt(a), _pt(ctr[i])))
            else:
                mono = None
                for i, p in enumerate(e):
                    if p:
                        v = _ipow(D[i], p)
                        mono = v if mono is None else fmul(mono, v)
                T = fadd(T, fmul(c, mono))
        mid, rad = midrad(*fsub(T, shift))
        out.append({"slopes": slopes, "mid": mid, "rad": rad})
    return out


def _relu_chord(lo, hi):
    """(α, c) with relu(z) − αz ≤ c on [lo, hi] (lo < 0 < hi elementwise where used): α the chord's
    float slope fl(hi/(hi − lo)) clipped to [0, 1], c ≥ max(−α lo, (1 − α) hi) rounded up (ψ = relu − αz
    is convex and piecewise linear, so its max on [lo, hi] is at an end; any float α ∈ [0, 1] is proved)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.clip(np.where(hi > lo, hi / (hi - lo), 0.5), 0.0, 1.0)
    a = np.where(np.isfinite(a), a, 0.5)
    left = next_up(a * -lo)  # −α lo ≥ 0 here
    right = next_up(hi - next_down(a * hi))  # (1 − α) hi ≤ hi − ↓(α hi)
    return a, np.maximum(left, right)


def relax_relu(boxes: list) -> list:
    """Two-sided planes for ReLU, orders j ≤ 1, on the boxes z ∈ ``boxes[0]``, z' ∈ ``boxes[1]``:
    for each j a dict with ``upper`` = (slopes {k: α^U}, c^U) and ``lower`` = (slopes {k: α^L}, c^L)
    such that, at every real point of the boxes and for every Clarke derivative s ∈ σ'(z),

        h^{(j)} − Σ_k α^U_k z^{(k)} ≤ c^U,        h^{(j)} − Σ_k α^L_k z^{(k)} ≥ c^L,

    with h = relu(z), h' = s z' (s = 1 on z > 0, 0 on z < 0, any s ∈ [0, 1] where the box meets 0).
    A back-substitution takes the upper plane where a neuron's coefficient is positive and the
    lower one where it is negative (CROWN: Zhang et al., NeurIPS 2018; for the tangent, bound
    propagation through the Jacobian: Shi et al., NeurIPS 2022), so the two sides may have
    different slopes — the single plane of :func:`relax_layer` cannot.  ``slopes`` (the keys of
    either side) and ``mid`` = ``rad`` = None mark the plane as two-sided.

    Proof, j = 0.  On lo ≥ 0, h = z (α = 1, c = 0); on hi ≤ 0, h = 0 (α = 0, c = 0); otherwise the
    upper plane is the chord (:func:`_relu_chord`) and the lower one is α^L ∈ {0, 1} (1 where
    hi ≥ −lo, CROWN's choice) with c^L = 0: relu(z) − αz ≥ 0 for every z and α ∈ [0, 1].
    Proof, j = 1.  On lo > 0, h' = z'; on hi < 0, h' = 0 (both sides exact).  Otherwise s ∈ [0, 1]
    gives h' ∈ [min(0, z'), max(0, z')]: with z' ≥ 0 on its box, 0 ≤ h' ≤ z' (α^U = 1, α^L = 0,
    c = 0); with z' ≤ 0, z' ≤ h' ≤ 0 (α^U = 0, α^L = 1); otherwise h' ≤ relu(z') ≤ α z' + c by the
    chord of relu on [z'_lo, z'_hi], and h' ≥ min(0, z') = −relu(−z') ≥ −(α' (−z') + c') by the chord
    of relu on [−z'_hi, −z'_lo]: the lower plane has slope α' and intercept −c'.  Every slope is a
    float, every intercept an exact 0 or rounded outward.
    """
    lo, hi = (np.asarray(v, dtype=np.float64) for v in boxes[0])
    M = len(boxes) - 1
    if M > 1:
        raise ValueError(f"ReLU planes for orders ≤ 1, not {M} (ReLU has no second derivative)")
    zero, one = np.zeros_like(lo), np.ones_like(lo)
    pos, neg = lo >= 0, hi <= 0
    a, c = _relu_chord(lo, hi)
    up_a = np.where(pos, 1.0, np.where(neg, 0.0, a))
    up_c = np.where(pos | neg, 0.0, c)
    lo_a = np.where(pos, 1.0, np.where(neg, 0.0, np.where(hi >= -lo, 1.0, 0.0)))
    out = [{"slopes": {0: up_a}, "mid": None, "rad": None, "upper": ({0: up_a}, up_c), "lower": ({0: lo_a}, zero)}]
    if M == 1:
        dlo, dhi = (np.asarray(v, dtype=np.float64) for v in boxes[1])
        on, off = lo > 0, hi < 0
        dpos, dneg = dlo >= 0, dhi <= 0
        au, cu = _relu_chord(dlo, dhi)  # relu(z') ≤ au z' + cu
        al, cl = _relu_chord(-dhi, -dlo)  # relu(−z') ≤ al (−z') + cl, i.e. min(0, z') ≥ al z' − cl
        s_up = np.where(on, one, np.where(off, zero, np.where(dpos, one, np.where(dneg, zero, au))))
        c_up = np.where(on | off | dpos | dneg, 0.0, cu)
        s_lo = np.where(on, one, np.where(off, zero, np.where(dpos, zero, np.where(dneg, one, al))))
        c_lo = np.where(on | off | dpos | dneg, 0.0, -cl)
        out.append({"slopes": {1: s_up}, "mid": None, "rad": None, "upper": ({1: s_up}, c_up),
                    "lower": ({1: s_lo}, c_lo)})
    return out


def tangent_relaxation(act: str, lo, hi, dlo, dhi):
    """(α, β, c^L, c^U) with c^L ≤ σ'(z) z' − αz − βz' ≤ c^U for every real (z, z') in
    [lo, hi] × [dlo, dhi] (elementwise; :func:`relax_layer`)."""
    boxes = [tuple(np.asarray(v, dtype=np.float64) for v in b) for b in ((lo, hi), (dlo, dhi))]
    with np.errstate(over="ignore", invalid="ignore"):
        q = relax_layer(act, boxes)[1]
    return q["slopes"][0], q["slopes"][1], next_down(q["mid"] - q["rad"]), next_up(q["mid"] + q["rad"])


# ----------------------------------------------------------------------------- forward boxes
def _meet(a, b):
    return np.maximum(a[0], b[0]), np.minimum(a[1], b[1])


def _absmax(iv):
    return np.maximum(np.abs(iv[0]), np.abs(iv[1]))


def jet_forward(layers: list[Layer], act: str, iv, aff, r, final_act: bool):
    """(pre, mags, first): the boxes [z^{(k)}-box for k ≤ M] of every layer with an activation
    after it; the bounds [|h^{(k)}|] of every layer's input; the affine forms [(c, s, e)] of the
    first layer's z^{(k)} — per cell, from order-M intervals ∩ affine forms (Faà di Bruno).

    ``iv``: [(lo, hi) of u^{(k)}], each (n, d); ``aff``: their affine forms (c, s, e) in δ,
    |δ| ≤ r (n, 1).
    """
    Z = list(iv)
    A = list(aff)
    M = len(Z) - 1
    n = Z[0][0].shape[0]
    rr = np.concatenate([r] * (M + 1), axis=0)
    pre, mags, first = [], [], None
    n_act = len(layers) if final_act else len(layers) - 1
    for i, layer in enumerate(layers):
        mags.append([_absmax(z) for z in Z])
        ys = [matmul_exact_right(*z, layer.Wt, layer.rad) for z in Z]
        ys[0] = fadd(ys[0], (layer.b, layer.b))
        C, S, E = _a_linear(*(np.concatenate([a[q] for a in A], axis=0) for q in range(3)), layer, rr)
        B = [(C[k * n:(k + 1) * n], S[k * n:(k + 1) * n], E[k * n:(k + 1) * n]) for k in range(M + 1)]
        C0 = B[0][0] + layer.b
        B[0] = (C0, B[0][1], affine_radius(B[0][2] + spacing_abs(C0)))
        ys = [_meet(y, a_range(b, r)) for y, b in zip(ys, B)]
        if i == 0:
            first = B
        if i < n_act:
            pre.append(ys)
            T = act_taylor(act, ys)
            A = a_act_taylor(act, B, r)
            Z = [_meet(t, a_range(a, r)) for t, a in zip(T, A)]
    return pre, mags, first


# ----------------------------------------------------------------------------- back-substitution
TINY_ABS = 2.0**-1072  # ≥ the absolute (underflow) error of ≤ 7 correctly rounded operations (7 · 2⁻¹⁰⁷⁵)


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


def _dot_split(M, absM, mid, rad):
    """(d, e): the float d = fl(M·mid) and e ≥ 0 with Σ_j M_j ψ_j ∈ [d − e, d + e] for every
    ψ_j ∈ [mid_j − rad_j, mid_j + rad_j] (exact floats M, mid; ``absM`` = |M|):
    e = ↑(|M|·(rad + γ_k|mid|)) + kη (A2)."""
    k = M.shape[-1]
    v = _up(rad + _up(gamma_up(k) * np.abs(mid)))
    return _bmv(M, mid), _up(_bmv_upper_nonneg(absM, v) + k * ETA)


def _input_split(coefs, forms, r):
    """(d, e) with Σ_k coef_kᵀ v_k ∈ [d − e, d + e] over |δ| ≤ r for v_k ∈ c_k + s_k δ + [−e_k,
    e_k]: one concatenated dot product each for the centres, the slopes (which cancel before
    |·|) and the radii."""
    if len(forms) < len(coefs):
        raise ValueError(f"the input jet has {len(forms)} orders, the coefficients {len(coefs)}")
    parts = [(c, f) for c, f in zip(coefs, forms) if c is not None]
    L0 = np.concatenate([p[0] for p in parts], axis=-1)
    C, S, E = (np.concatenate([p[1][q] for p in parts], axis=-1) for q in range(3))
    abs0 = np.abs(L0)
    d, ec = _dot_split(L0, abs0, C, np.zeros_like(C))
    s, es = _dot_split(L0, abs0, S, np.zeros_like(S))
    slope = _up(_up(np.abs(s) + es) * r)  # ≥ |Σ coefᵀ s_exact| r
    return d, _up(_up(ec + slope) + _bmv_upper_nonneg(abs0, E))


class _Acc:
    """A bound Σ_i d_i ± Σ_i e_i kept as an interval [lo, hi] ∋ Σ d_i (the float sum of the
    signed parts, rounded outward) and ↑Σ e_i (the non-negative parts): the same for λ and −λ,
    whose chains are the exact negatives of each other (negation is exact in floats)."""

    def __init__(self, shape):
        self.lo, self.hi, self.e = np.zeros(shape), np.zeros(shape), np.zeros(shape)

    def add(self, d=None, e=None):
        if d is not None:
            self.lo, self.hi = next_down(self.lo + d), next_up(self.hi + d)
        if e is not None:
            self.e = _up(self.e + e)

    def bounds(self):
        return next_down(self.lo - self.e), next_up(self.hi + self.e)


def _two_sided(acc, coef, q, terms, zmag, new):
    """One two-sided plane (:func:`relax_relu`) in the upper-bound chain of :func:`_back`."""
    # Σ_j C_j h_j ≤ Σ_j C_j (Σ_k α^{s_j}_jk z^{(k)}_j + c^{s_j}_j), s_j = upper where C_j > 0, lower
    # where C_j < 0: the new coefficients C∘α^s (floats, each within 2⁻⁵³|C α|, charged as above)
    # and the signed constant Σ_j C_j c^{s_j}_j, its float sum within γ_w Σ|C||c| + wη (A2)
    pos = coef > 0
    (su, cu), (sl, cl) = q["upper"], q["lower"]
    rad = np.zeros_like(cu)
    for k in su:
        s = np.where(pos, su[k][:, None, :], sl[k][:, None, :])
        p = coef * s
        new[k] = p if new[k] is None else new[k] + p
        big = np.maximum(np.abs(su[k]), np.abs(sl[k]))
        rad = _up(rad + _up(terms[k] * 2.0**-52 * _up(big * zmag[k])))
    psi = np.where(pos, cu[:, None, :], cl[:, None, :])
    w = coef.shape[-1]
    absC = np.abs(coef)
    v = _up(rad[:, None, :] + _up(gamma_up(w) * np.abs(psi)))
    # ≥ the exact Σ_j |C_j| v_j (non-negative floats, as _bmv_upper_nonneg) plus the sum's underflow wη
    e = _up(_up(_up(np.sum(absC * v, axis=-1) + w * ETA) * (1.0 + (w + 1) * 2.0**-51)) + w * ETA)
    acc.add(d=np.sum(coef * psi, axis=-1), e=e)


def _back(layers, rel, pre, mags, first, lam, order: int, inp, r, final_act):
    """(L, U) over each cell of λᵀy^{(order)}: ``lam`` (n, S, width_out) → (n, S) each.
    ``rel``: :func:`relax_layer` of every activated layer; ``pre``, ``mags``, ``first``: of
    :func:`jet_forward`; ``inp``: the input's affine forms.

    One chain serves both bounds: every term of the upper bound is either signed (it changes
    sign with λ: the dot products with the intercepts' midpoints, the biases and the input
    centres) or non-negative and the same for ±λ (radii, rounding allowances, |slope|·r), and
    the chain for −λ computes exactly the negated coefficients, so U = ↑(Σ d + Σ e) and
    L = ↓(Σ d − Σ e) (:class:`_Acc`).

    The state is one coefficient array per order k (None where it is 0).  The rounding terms
    are gathered into per-neuron vectors before the (n, S, width) products: the new coefficient
    of z^{(k)} is a sum of t ≤ M + 1 products coef_j∘slope_jk, computed with ≤ 2t − 1 correctly
    rounded operations, so its error is ≤ t·2⁻⁵²·Σ_j |coef_j||slope_jk| + 2⁻¹⁰⁷² (2⁻¹⁰⁷¹ for
    M = 4) (A1); it is
    weighted by max |z^{(k)}| and charged to |coef_j| with the intercept radius of order j."""
    n_layers = len(layers)
    acc = _Acc(lam.shape[:2])

    def act_step(coefs, i):
        planes = rel[i]
        zmag = [_absmax(b) for b in pre[i]]
        K = len(zmag)
        terms = [sum(1 for j, c in enumerate(coefs) if c is not None and k in planes[j]["slopes"]) for k in range(K)]
        new = [None] * K
        tiny = np.zeros(lam.shape[0])
        for j, coef in enumerate(coefs):
            if coef is None:
                continue
            q = planes[j]
            if "upper" in q:  # a two-sided plane (relax_relu): this chain bounds from above only
                _two_sided(acc, coef, q, terms, zmag, new)
                continue
            rad = q["rad"]
            for k, s in q["slopes"].items():
                p = coef * s[:, None, :]
                new[k] = p if new[k] is None else new[k] + p
                rad = _up(rad + _up(terms[k] * 2.0**-52 * _up(np.abs(s) * zmag[k])))
            acc.add(*_dot_split(coef, np.abs(coef), q["mid"], rad))
        for k in range(K):
            if new[k] is not None:
                tiny = _up(tiny + np.sum(zmag[k], axis=-1))
        # t ≤ K products: 2K − 1 ≤ 7 operations for K ≤ 4, ≤ 9 < 16 for K = 5 (2 TINY_ABS = 16 · 2⁻¹⁰⁷⁵)
        tiny_abs = TINY_ABS if K <= 4 else 2.0 * TINY_ABS
        acc.add(e=_up(tiny_abs * _up(tiny * (1.0 + 2.0**-40) + 1.0))[:, None])
        return new

    def linear_step(coefs, i):
        # Σ_k coef_kᵀ z^{(k)} = Σ_k (Wᵀcoef_k)ᵀh^{(k)} + coef_0ᵀb, rounding γ_k|coef|ᵀ(|W|ᵀ|h|) + kη Σ|h|
        layer = layers[i]
        k = layer.Wt.shape[1]
        absW = np.abs(layer.Wt)
        g = gamma_up(k)
        new = []
        for order_k, coef in enumerate(coefs):
            if coef is None:
                new.append(None)
                continue
            hm = mags[i][order_k]
            new.append(_times_w(coef, layer.Wt))
            v = _up(g * mm_upper(hm, absW))
            nterms = 1.0
            if order_k == 0:
                v = _up(v + _up(g * np.abs(layer.b)))
                acc.add(d=coef @ layer.b)
                nterms = 2.0
            eta = _up(k * ETA * _up(np.sum(hm, axis=-1) * (1.0 + 2.0**-40) + nterms))[:, None]
            acc.add(e=_up(_bmv_upper_nonneg(np.abs(coef), v) + eta))
        return new

    coefs = [None] * order + [lam]
    if final_act:
        coefs = act_step(coefs, n_layers - 1)
    # the input step at the first layer's z^{(k)} (its affine forms) when that is narrower than u
    at_z1 = layers[0].Wt.shape[0] > layers[0].Wt.shape[1]
    for i in range(n_layers - 1, 0 if at_z1 else -1, -1):
        coefs = linear_step(coefs, i)
        if i > 0:
            coefs = act_step(coefs, i - 1)
    acc.add(*_input_split(coefs, first if at_z1 else inp, r))
    return acc.bounds()


def mlp_jet_bounds(layers, act: str, iv, aff, r, lams: dict, final_act: bool = False) -> dict:
    """{m: (L, U)}, each (n, S_m): bounds over each of the n cells of λ_sᵀ y^{(m)}(δ) — the
    MLP's value (m = 0) or its m-th tangent along the input path (m ≤ 4) — for the S_m weight
    vectors ``lams[m]`` (n or 1, S_m, width_out) of that cell (exact floats), from one forward
    pass and one set of relaxations.  ``iv`` = [(lo, hi) of u^{(k)}] over the cells, each
    (n, d), k ≤ max m; ``aff`` = their affine forms (c, s, e) in δ, |δ| ≤ r (n, 1).  The MLP
    is Linear → σ → … → Linear (→ σ if ``final_act``)."""
    M = max(lams)
    if M > MAX_JET or min(lams) < 0:
        raise ValueError(f"jet orders 0..{MAX_JET}, not {sorted(lams)}")
    _check_act(act, M)
    if len(iv) <= M or len(aff) <= M:
        raise ValueError(f"order {M} needs the input jet to order {M} (intervals and affine forms)")
    r = np.asarray(r, dtype=np.float64).reshape(-1, 1)
    n = iv[0][0].shape[0]
    out = {}
    with np.errstate(over="ignore", invalid="ignore"):
        pre, mags, first = jet_forward(layers, act, list(iv[:M + 1]), list(aff[:M + 1]), r, final_act)
        relax = relax_relu if act == "relu" else (lambda boxes: relax_layer(act, boxes))
        rel = [relax(boxes) for boxes in pre]
        for m_, lam in sorted(lams.items()):
            lam = np.ascontiguousarray(np.broadcast_to(lam, (n,) + lam.shape[1:]))
            if act == "relu":  # two-sided planes: one chain per side, L = −(upper bound for −λ)
                hi = _back(layers, rel, pre, mags, first, lam, m_, aff, r, final_act)[1]
                lo = -_back(layers, rel, pre, mags, first, -lam, m_, aff, r, final_act)[1]
            else:
                lo, hi = _back(layers, rel, pre, mags, first, lam, m_, aff, r, final_act)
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


def diagonal_blocks(M, blocks: int):
    """The ``blocks`` diagonal blocks (L, n/L, m/L) of an (n, m) array M (block l: rows and
    columns l·n/L … (l+1)·n/L − 1 and l·m/L … (l+1)·m/L − 1)."""
    L = int(blocks)
    n, m = M.shape
    idx = np.arange(L)
    return M.reshape(L, n // L, L, m // L)[idx, :, idx, :]


def _dev(iv, c, aff_s, aff_e, r):
    """≥ max |f − c| over a cell, f ∈ ``iv`` and f ∈ c + s δ + [−e, e] (|δ| ≤ r): the smaller."""
    by_iv = np.maximum(next_up(iv[1] - c), next_up(c - iv[0]))
    by_aff = affine_radius(np.abs(aff_s) * r + aff_e)
    return np.minimum(by_iv, by_aff)


def _cross_by_slopes(cross, B2, T2, G, G_iv, rn, P, P_iv, rx):
    """The cross term C = (P − w)ᵀ(G − v) over each (ν-cell, x-cell) pair, bounded two more ways
    and intersected with ``cross`` (the product of the centred affine forms, :func:`.mlp.a_kernel`):

        C = δx · psᵀ(G(ν) − v) + ε_Pᵀ(G(ν) − v),   P(x) − w = ps δx + ε_P, |δx| ≤ r_x, |ε_P| ≤ pe,

    so |C| ≤ r_x · max |psᵀG(ν) − psᵀv| + Σ_q pe_q |G_q − v_q|, where psᵀG(ν) over the ν-cell is
    bounded by the back-substitution through the branch (``B2``, λ = ps: the cancellation of the
    large output coefficients kept), and likewise with the roles of the networks exchanged
    (``T2``: gsᵀP(x) over the x-cell, λ = gs); the smaller of the two bounds of |C| is taken.
    ``B2`` (n_ν, n_x), ``T2`` (n_x, n_ν): a whole grid's pairs (not blocks)."""
    gc, gs, ge = G
    pc, ps, pe = P
    dg = _dev(G_iv, gc, gs, ge, rn)  # (n_ν, p) ≥ |G_q − v_q|
    dp = _dev(P_iv, pc, ps, pe, rx)  # (n_x, p)
    sv = matmul_intervals((gc, gc), (ps.T, ps.T))  # psᵀv, (n_ν, n_x)
    sw = matmul_intervals((gs, gs), (pc.T, pc.T))  # gsᵀw, (n_ν, n_x)
    rest_a = mm_upper(dg, pe.T)  # Σ_q pe_q |ΔG_q|
    rest_b = mm_upper(ge, dp.T)  # Σ_q ge_q |ΔP_q|
    rxt, rnt = rx.reshape(1, -1), rn.reshape(-1, 1)
    T2 = tuple(v.T for v in T2)
    ca = next_up(next_up(rxt * np.maximum(next_up(B2[1] - sv[0]), next_up(sv[1] - B2[0]))) + rest_a)
    cb = next_up(next_up(rnt * np.maximum(next_up(T2[1] - sw[0]), next_up(sw[1] - T2[0]))) + rest_b)
    c = np.minimum(ca, cb)
    c = np.where(np.isfinite(c), c, np.inf)
    return np.maximum(cross[0], -c), np.minimum(cross[1], c)


def kernel_linear(model, u_cells, u_center, nu_r, x_lo, x_hi, branch_jet, trunk_jet, orders,
                  blocks: int | None = None, cross_slopes: bool = False) -> dict:
    """{(a, b): enclosure (lo, hi), shape (n_nu, n_x)} of ∂_x^a ∂_ν^b k̂ over every (ν-cell,
    x-cell) pair for (a, b) ∈ ``orders`` ⊆ {0, …, 4}², by the identity of the module docstring
    (plus the output bias for (0, 0)), every network pass shared between the orders.
    ``u_cells``: (lo, hi) of ∂_ν^m u over the ν-cells, m ≤ max b + 1; ``u_center``: at the
    centres of :func:`.mlp.cell_center`, m ≤ max b; ``branch_jet`` / ``trunk_jet``: the
    affine-mode jets (orders ≥ max b, ≥ max a) on the same cells.

    ``blocks`` = L: the cells are L blocks (a block: n_nu/L consecutive ν-cells and n_x/L
    consecutive x-cells), and only the pairs inside a block are wanted (the leaves of the
    branch and bound, evaluated together): each ν-cell's back-substitution carries the
    weight vectors of its own block's x-cells only (and each x-cell's those of its block's
    ν-cells), which spares L − 1 of every L of the costliest work; the result has shape
    (L, n_nu/L, n_x/L), each pair's bound computed as it is without ``blocks``."""
    from .deeponet import net_and_config

    orders = sorted(set(orders))
    if not orders or any(not (0 <= a <= MAX_JET and 0 <= b <= MAX_JET) for a, b in orders):
        raise ValueError(f"kernel_linear covers orders in {{0, …, {MAX_JET}}}², not {orders}")
    if cross_slopes and blocks is not None:
        raise ValueError("cross_slopes bounds a whole grid's cross terms, not blocks' (NetworkProvider._cross_applies)")
    net, config = net_and_config(model)
    act = config.activation
    _check_act(act, max(max(o) for o in orders))
    blayers, tlayers = layers_of(net.branch), layers_of(net.trunk)
    rn = np.asarray(nu_r, dtype=np.float64).reshape(-1, 1)
    rx = trunk_jet.radius
    G = {b: branch_jet.affine[b] for b in {b for _, b in orders}}  # (gc, gs, ge) of g^{(b)}
    P = {a: trunk_jet.affine[a] for a in {a for a, _ in orders}}  # (pc, ps, pe) of φ^{(a)}
    # wᵀg^{(b)}(ν) over each ν-cell, w = pc of each x-cell: one branch pass for all orders
    mb = max(G)
    b_iv = [tuple(u_cells[m]) for m in range(mb + 1)]
    b_aff = [branch_input_affine_m(u_cells, u_center, rn, m) for m in range(mb + 1)]
    n_nu, n_x = rn.shape[0], rx.shape[0]
    L = 1 if blocks is None else int(blocks)
    if n_nu % L or n_x % L:
        raise ValueError(f"blocks = {L} does not divide the {n_nu} ν-cells and {n_x} x-cells")
    sn, sx = n_nu // L, n_x // L

    def per_cell(W, own: int, other: int):
        """Weight vectors (rows of W: the other network's cells, in blocks of ``other``) for
        each cell of this network (in blocks of ``own``): all of them (1, ·, ·), or with
        ``blocks`` the rows of the cell's own block (L·own, ·, ·)."""
        if blocks is None:
            return W[None]
        Wb = W.reshape(L, other, W.shape[-1])
        return np.ascontiguousarray(np.broadcast_to(Wb[:, None], (L, own) + Wb.shape[1:])).reshape(
            L * own, other, W.shape[-1])

    # with cross_slopes, each ν-cell also carries the partner x-cells' slope vectors ps (and each
    # x-cell the ν-cells' gs), after the centres: the cross term's back-substituted part (below)
    parts = (0, 1) if cross_slopes else (0,)
    blam = {b: np.concatenate([per_cell(P[a][k], sn, sx) for k in parts for a, bb in orders if bb == b], axis=1)
            for b in G}
    Bb = mlp_jet_bounds(blayers, act, b_iv, b_aff, rn, blam)
    # vᵀφ^{(a)}(x) over each x-cell, v = gc of each ν-cell
    t_iv, t_aff = trunk_input_jet(config, x_lo, x_hi, MAX_JET)
    tlam = {a: np.concatenate([per_cell(G[b][k], sx, sn) for k in parts for aa, b in orders if aa == a], axis=1)
            for a in P}
    ma = max(P)
    Tb = mlp_jet_bounds(tlayers, act, t_iv[:ma + 1], t_aff[:ma + 1], rx, tlam, final_act=True)
    out = {}
    bias = float(net.b.detach().cpu().double())
    w_x, w_nu = (n_x, n_nu) if blocks is None else (sx, sn)  # weight vectors per cell and order
    for a, b in orders:
        gc, gs, ge = G[b]
        pc, ps, pe = P[a]
        jb = [o for o in orders if o[1] == b].index((a, b))
        ja = [o for o in orders if o[0] == a].index((a, b))
        B = tuple(v[:, jb * w_x:(jb + 1) * w_x] for v in Bb[b])
        T = tuple(v[:, ja * w_nu:(ja + 1) * w_nu] for v in Tb[a])
        # − wᵀv (exact floats) and the cross term (P − w)ᵀ(G − v)
        wv = matmul_intervals((gc, gc), (pc.T, pc.T))
        cross = a_kernel((np.zeros_like(gc), gs, ge), rn, (np.zeros_like(pc), ps, pe), rx)
        if blocks is None:
            T = tuple(v.T for v in T)
        else:  # (L·sn, sx) and (L·sx, sn) → (L, sn, sx); the pairs across blocks are dropped
            B = tuple(v.reshape(L, sn, sx) for v in B)
            T = tuple(v.reshape(L, sx, sn).transpose(0, 2, 1) for v in T)
            wv = tuple(diagonal_blocks(v, L) for v in wv)
            cross = tuple(diagonal_blocks(v, L) for v in cross)
        if cross_slopes:
            nb_, na_ = sum(1 for o in orders if o[1] == b), sum(1 for o in orders if o[0] == a)
            B2 = tuple(v[:, (nb_ + jb) * w_x:(nb_ + jb + 1) * w_x] for v in Bb[b])
            T2 = tuple(v[:, (na_ + ja) * w_nu:(na_ + ja + 1) * w_nu] for v in Tb[a])
            cross = _cross_by_slopes(cross, B2, T2, (gc, gs, ge), branch_jet.derivs[b]._pair(), rn,
                                     (pc, ps, pe), trunk_jet.derivs[a]._pair(), rx)
        e = fadd(fsub(fadd(B, T), wv), cross)
        out[(a, b)] = fadd(e, (bias, bias)) if (a, b) == (0, 0) else e
    return out
