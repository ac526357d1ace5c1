"""The rounding error of the network as it is run: float32 or float64 inference, bounded.

A certificate bounds |k̂ − k| (and its derivatives) for the *real-arithmetic* network k̂ with the
stored weights.  A user runs it in torch's float32 (or float64).  This module bounds, for each
quantity q ∈ {k̂, ∂_ν k̂, ∂_x k̂, ∂_x∂_ν k̂}, the difference between q as the workbench evaluates it
in that format and the exact q, uniformly over x ∈ [0, 1], |ν| ≤ W (and a parameter box):

    |fl(q̂)(x, ν) − q̂(x, ν)| ≤ E_q        for every such (x, ν),

so that the deployed error obeys sup |fl(q̂) − q| ≤ sup |q̂ − q| + E_q (:func:`deployed_bounds`).

The evaluation covered (:data:`EVALUATION`)
-------------------------------------------
``workbench.operator.model.derivatives_from_samples`` (and ``OperatorModel.predict``, whose k̂ is
the same operations) with the model cast to the format: the branch input u(ν) (β at the sensors,
ν inserted) and its ν-tangent rounded to the format, the trunk point t(x) likewise; every Linear
layer ``x W^T + b`` and tangent ``dx W^T``; tanh (or ReLU) with slope ``1 − a·a`` (ReLU:
``z > 0``) and tangent ``slope · dz``; the trunk's extra σ; the products ``g φ^T + b``,
``g_ν φ^T``, ``g φ'^T``, ``g_ν φ'^T``.  Forward-mode tangents, not autograd (whose order of
operations differs).

Forward error analysis (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed. 2002)
--------------------------------------------------------------------------------------------
u is the format's unit roundoff (2^-24, 2^-53), η its smallest subnormal (underflow, per
operation), γ_n = n u / (1 − n u).  For each layer, with x̂ = x + e_x the computed input
(|e_x| ≤ E_x elementwise) and weights exactly representable in the format:

* a dot product of n terms plus a bias, in *any* order, with or without FMA (Higham Thm 3.1,
  which is why the bound does not depend on how MKL/OpenBLAS block the sum):
      |ẑ − z| ≤ |W| E_x + γ_{n+1} (|W| |x̂| + |b|) + (n + 1) η;
  a weight that is not a number of the format (a float64 network run in float32) is rounded
  first, one more u |W| |x̂|.
* tanh: |â − a| ≤ L E_z + T u min(1, |ẑ|) + T η, where L = sup tanh' on z's enclosure widened by
  E_z and T = 2 × :data:`TANH_ULPS` (an error of k ulp is ≤ 2 k u |y|); the slope
  ŝ = fl(1 − fl(â²)): |ŝ − s| ≤ E_a (2|a| + E_a) + u (|a| + E_a)² + u.  ReLU is exact
  (|â − a| ≤ E_z); its slope is exact where z's enclosure widened by E_z has one sign, else
  off by at most 1.
* a product ŝ·dẑ: |fl(ŝ dẑ) − s dz| ≤ |ŝ − s| |dẑ| + |s| |dẑ − dz| + u |ŝ| |dẑ| + η.
* the output, p terms: |fl(ĝ·φ̂) − g·φ| ≤ |g| E_φ + E_g (|φ| + E_φ) + γ_p |ĝ| |φ̂| + p η, and for
  k̂ one more rounding for + b.

The exact values' magnitudes |x|, |z|, |a|, … come from rigorous interval enclosures
(:class:`..arith.intervals.Enclosure`) of every layer over slabs of ν (the branch; the branch
input from :func:`.enclose.beta_taylor.beta_nu_taylor`, parameter boxes included) and of x (the
trunk); the separable form k̂ = g(u(ν))·φ(x) + b makes E_q an (ν-slab × x-slab) table, of which
the maximum is returned.  The error recursion itself runs in float64 on non-negative numbers,
with :func:`..arith.floats.mm_upper` for the products and :func:`..arith.floats.up_sum` per
layer (assumption A4).

What it assumes: IEEE-754 arithmetic in the format with round to nearest (no TF32, bfloat16 or
"fast math" flush of normal numbers); torch's tanh in float32 within :data:`TANH_ULPS` ulp
(measured ≤ 0.52 ulp on this build, tests/test_float_error.py; SLEEF documents 1 ulp, glibc
2 ulp); |fl(tanh)| ≤ 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .arith.floats import mm_upper, next_up, up_sum
from .arith.intervals import Enclosure

EVALUATION = ("workbench.operator.model.derivatives_from_samples (forward-mode tangents) and "
              "OperatorModel.predict, the model cast to the format, inputs rounded to it")
TANH_ULPS = 4.0  # assumed accuracy of torch's tanh in the format (measured ≤ 0.52 ulp in float32)
QUANTITIES = {"k": (0, 0), "k_nu": (0, 1), "k_x": (1, 0), "k_xnu": (1, 1)}
EXACT = "exact"


@dataclass(frozen=True)
class FloatFormat:
    """A floating-point format the network is run in: unit roundoff u, smallest subnormal η."""

    name: str
    unit_roundoff: float
    eta: float
    dtype_name: str  # the torch dtype's name

    def gamma(self, n: int) -> float:
        """An upper bound of γ_n = n u / (1 − n u) (n u ≤ 1/4)."""
        nu = n * self.unit_roundoff
        if nu > 0.25:
            raise InputError(f"a dot product of {n} terms is too long for the {self.name} error bound (n u > 1/4)")
        return float(next_up(next_up(nu / (1.0 - nu))))


FORMATS = {"float32": FloatFormat("float32", 2.0**-24, 2.0**-149, "float32"),
           "float64": FloatFormat("float64", 2.0**-53, 2.0**-1074, "float64")}
ARITHMETICS = (EXACT, *FORMATS)


def float_format(name: str) -> FloatFormat:
    if name not in FORMATS:
        raise InputError(f"arithmetic must be one of {', '.join(ARITHMETICS)}, got {name!r}")
    return FORMATS[name]


@dataclass(frozen=True)
class RoundingAllowance:
    """E_q per quantity (see the module docstring): |fl(q̂) − q̂| ≤ ``allowance[q]`` uniformly."""

    arithmetic: str
    unit_roundoff: float
    allowance: dict  # quantity → E_q (float)
    slabs: tuple  # (n_nu, n_x)
    weights_in_format: bool
    evaluation: str = EVALUATION
    tanh_ulps: float = TANH_ULPS

    def to_json(self) -> dict:
        return {"arithmetic": self.arithmetic, "unit_roundoff": self.unit_roundoff, "allowance": dict(self.allowance),
                "slabs": list(self.slabs), "weights_in_format": self.weights_in_format,
                "evaluation": self.evaluation, "tanh_ulps": self.tanh_ulps}


# --------------------------------------------------------------------------- one layer


@dataclass(frozen=True)
class _Track:
    """Exact values (enclosures) of a layer's input and its tangent, with the error bounds of
    their computed values (non-negative arrays of the same shape)."""

    x: Enclosure
    ex: np.ndarray
    dx: Enclosure
    edx: np.ndarray


def _linear(t: _Track, W: np.ndarray, b: np.ndarray, fmt: FloatFormat, weights_exact: bool) -> _Track:
    """z = x Wᵀ + b and dz = dx Wᵀ, exact enclosures and the computed values' error bounds."""
    n = W.shape[1]
    aW = np.abs(W).T
    u = fmt.unit_roundoff
    z = t.x @ W.T + b
    dz = t.dx @ W.T
    xh = t.x.mag() + t.ex
    dxh = t.dx.mag() + t.edx
    g1, g0 = fmt.gamma(n + 1), fmt.gamma(n)
    if not weights_exact:  # the weight's own rounding to the format: one more u per product
        g1, g0 = g1 + u, g0 + u
    ez = mm_upper(t.ex, aW) + g1 * (mm_upper(xh, aW) + np.abs(b)) + (n + 1) * fmt.eta
    edz = mm_upper(t.edx, aW) + g0 * mm_upper(dxh, aW) + n * fmt.eta
    return _Track(z, up_sum(ez), dz, up_sum(edz))


def _tanh_bounds(lo, hi):
    """A rigorous enclosure of tanh over [lo, hi] (monotone; libm within 2^-40 relative), in [-1, 1]."""
    a_lo, a_hi = np.tanh(lo), np.tanh(hi)
    slack = 2.0**-40
    a_lo = np.maximum(a_lo - np.abs(a_lo) * slack - 2.0**-1000, -1.0)
    a_hi = np.minimum(a_hi + np.abs(a_hi) * slack + 2.0**-1000, 1.0)
    return a_lo, a_hi


def _activation(t: _Track, act: str, fmt: FloatFormat) -> _Track:
    """a = σ(z), s = σ'(z), da = s dz: enclosures and error bounds (module docstring)."""
    u, eta = fmt.unit_roundoff, fmt.eta
    z, ez, dz, edz = t.x, t.ex, t.dx, t.edx
    wlo, whi = z.lo - ez, z.hi + ez  # every computed ẑ lies in here (rounded below by up_sum's slack)
    wlo, whi = np.nextafter(wlo, -np.inf), np.nextafter(whi, np.inf)
    wide_mig = np.where((wlo <= 0) & (whi >= 0), 0.0, np.minimum(np.abs(wlo), np.abs(whi)))
    wide_mag = np.maximum(np.abs(wlo), np.abs(whi))
    if act == "tanh":
        a = Enclosure(*_tanh_bounds(z.lo, z.hi))
        tm = np.tanh(wide_mig) * (1.0 - 2.0**-40)  # ≤ tanh(mig): sup tanh' = 1 − tanh(mig)² on the widened range
        L = np.minimum(1.0, 1.0 - tm * tm + 2.0**-50)
        T = 2.0 * TANH_ULPS
        ea = L * ez + T * u * np.minimum(1.0, wide_mag) + T * eta
        am = a.mag()
        s = 1.0 - a.sq()
        s = Enclosure(np.maximum(s.lo, 0.0), np.minimum(s.hi, 1.0))
        es = ea * (2.0 * am + ea) + u * np.minimum(1.0, am + ea) ** 2 + u
    elif act == "relu":
        a = Enclosure(np.maximum(z.lo, 0.0), np.maximum(z.hi, 0.0))
        ea = ez
        pos, neg = wlo > 0, whi <= 0
        s = Enclosure(np.where(pos, 1.0, 0.0), np.where(neg, 0.0, 1.0))
        es = np.where(pos | neg, 0.0, 1.0)
    else:
        raise InputError(f"the rounding analysis covers tanh and ReLU networks, not {act!r}")
    sm = s.mag()
    dzh = dz.mag() + edz
    sh = np.minimum(sm + es, 1.0 + 4.0 * u)
    da = s * dz
    eda = es * dzh + sm * edz + u * sh * dzh + eta
    return _Track(a, up_sum(ea), da, up_sum(eda))


def _mlp(t: _Track, layers, act: str, fmt: FloatFormat, final_act: bool, weights_exact: bool) -> _Track:
    for i, (W, b) in enumerate(layers):
        t = _linear(t, W, b, fmt, weights_exact)
        if i < len(layers) - 1 or final_act:
            t = _activation(t, act, fmt)
    return t


def _rounded_input(v: Enclosure, fmt: FloatFormat, extra_rel: float = 0.0) -> np.ndarray:
    """The error of rounding the exact values in ``v`` to the format (plus ``extra_rel`` relative)."""
    return up_sum(v.mag() * (fmt.unit_roundoff + extra_rel) + fmt.eta)


# --------------------------------------------------------------------------- the network


def _layers(mlp):
    from .enclose.network.mlp import layers_of

    return [(L.Wt.T, L.b) for L in layers_of(mlp)]


def _in_format(layers, fmt: FloatFormat) -> bool:
    if fmt.name == "float64":
        return True
    return all(np.array_equal(W, W.astype(np.float32)) and np.array_equal(b, b.astype(np.float32)) for W, b in layers)


def allowance(model, family: str, params, W: float, arithmetic: str = "float32", *, n_nu: int = 32,
              n_x: int = 128, quantities=tuple(QUANTITIES)) -> RoundingAllowance:
    """E_q for ``model`` run in ``arithmetic`` over x ∈ [0, 1], |ν| ≤ ``W``, β of ``family`` with
    ``params`` (:func:`.enclose.plant_forms.beta_family`; interval parameters: a box).

    ``n_nu`` × ``n_x`` slabs carry the exact values' enclosures (finer: tighter magnitudes)."""
    from .enclose.beta_taylor import beta_nu_taylor
    from .enclose.network.deeponet import branch_input_derivs, net_and_config

    fmt = float_format(arithmetic)
    if not (math.isfinite(W) and W > 0):
        raise InputError(f"W (the ν half-range) must be positive and finite, got {W!r}")
    if int(n_nu) < 1 or int(n_x) < 1:
        raise InputError(f"n_nu and n_x must be >= 1, got {n_nu!r}, {n_x!r}")
    net, config = net_and_config(model)
    act = config.activation
    if act not in ("tanh", "relu"):
        raise InputError(f"--arithmetic {arithmetic}: the rounding analysis covers tanh and ReLU networks, "
                         f"not {act!r}")
    bl, tl = _layers(net.branch), _layers(net.trunk)
    exact_w = _in_format(bl + tl, fmt)
    bias = float(net.b.detach().double())

    # the branch over ν-slabs: u(ν) and its tangent, then the MLP
    edges = np.linspace(-W, W, int(n_nu) + 1)
    nu_lo, nu_hi = edges[:-1], edges[1:]
    grid = np.asarray(config.grid, dtype=float)
    bt = beta_nu_taylor(family, params, grid, nu_lo, nu_hi, order=1)
    u, du = branch_input_derivs([bt[0], bt[1]], nu_lo, nu_hi, config.nu_index)
    br = _mlp(_Track(u, _rounded_input(u, fmt), du, _rounded_input(du, fmt)), bl, act, fmt, False, exact_w)

    # the trunk over x-slabs: t(x) (float64 c − x for a reversed model, then rounded) and dt = 1
    xe = np.linspace(0.0, 1.0, int(n_x) + 1)
    if config.output_reversed:
        c = config.grid[0] + config.grid[-1]
        t = Enclosure(np.nextafter(c - xe[1:], -np.inf), np.nextafter(c - xe[:-1], np.inf))
        et = _rounded_input(t, fmt, extra_rel=2.0**-52)
    else:
        t = Enclosure(xe[:-1], xe[1:])
        et = _rounded_input(t, fmt)
    n_t = t.lo.size
    start = _Track(Enclosure(t.lo[:, None], t.hi[:, None]), et[:, None], Enclosure.point(np.ones((n_t, 1))),
                   np.zeros((n_t, 1)))
    tr = _mlp(start, tl, act, fmt, True, exact_w)

    p = br.x.shape[1]
    gp = fmt.gamma(p)
    G = {0: (br.x.mag(), br.ex), 1: (br.dx.mag(), br.edx)}  # ν-order → (|g|, E_g)
    F = {0: (tr.x.mag(), tr.ex), 1: (tr.dx.mag(), tr.edx)}  # x-order → (|φ|, E_φ)
    out = {}
    for q in quantities:
        a, b = QUANTITIES[q]
        gm, eg = G[b]
        fm, ef = F[a]
        E = (mm_upper(gm, ef.T) + mm_upper(eg, (fm + ef).T) + gp * mm_upper(gm + eg, (fm + ef).T) + p * fmt.eta)
        if q == "k":  # one more rounding: + b
            E = E + fmt.unit_roundoff * (mm_upper(gm + eg, (fm + ef).T) + E + abs(bias)) + fmt.eta
        out[q] = float(np.max(up_sum(E)))
        if not math.isfinite(out[q]):
            raise InputError(f"the rounding bound of {q} in {arithmetic} overflowed: the network's values leave "
                             "the format's range")
    return RoundingAllowance(arithmetic, fmt.unit_roundoff, out, (int(n_nu), int(n_x)), exact_w)


# --------------------------------------------------------------------------- the deployed error


LOWER_GRID = (65, 17)  # (x, ν) points of the deployed lower bound's grid, besides the exact bounds' argmax


def lower_grid(B_nu: float, extra_points=()) -> tuple[np.ndarray, np.ndarray]:
    """(xs, νs) of :func:`deployed_lower`'s evaluation: one batched call on this tensor grid (the
    float results depend on the batch's shape, through the order in which BLAS sums)."""
    nx, nn = LOWER_GRID
    xs = np.clip(np.unique(np.r_[np.linspace(0.0, 1.0, nx), [float(x) for x, _ in extra_points]]), 0.0, 1.0)
    nus = np.unique(np.clip(np.r_[np.linspace(-B_nu, B_nu, nn), [float(v) for _, v in extra_points]], -B_nu, B_nu))
    return xs, nus


def deployed_lower(model, plant, kernel, B_nu: float, arithmetic: str, extra_points=(), terms=tuple(QUANTITIES),
                   sums=None) -> dict:
    """Lower bounds of the *deployed* error sups from real evaluations in ``arithmetic``.

    The network is run in the format (:func:`workbench.operator.model.derivatives_from_samples`,
    ``dtype``) for ``plant`` in one batched call on a tensor grid of x ∈ [0, 1] × |ν| ≤ B_ν
    (:func:`lower_grid`), and compared with ``kernel``'s rigorous point enclosures of
    the true kernel: |k − fl(q̂)| ≥ mig(K − fl(q̂)) at each point (a plant of a parameter box: its
    centre, whose kernel the box's enclosure contains).  A float evaluation depends on how it is
    batched (BLAS sums in a shape-dependent order): this is the error of *this* evaluation, a real
    one in the format; another batching may err less, and the allowance covers every order.  Returns {quantity: (lower, (x, ν))} for the
    terms and for each sum of ``sums`` ({name: terms}), the sum's lower at one point."""
    from ..operator.model import derivatives_from_samples
    from .arith.floats import fsub, mig

    float_format(arithmetic)
    xs, nus = lower_grid(B_nu, extra_points)
    smp = plant.samples(model.grid, nus)
    ev = derivatives_from_samples(model, smp["beta"], smp["beta_nu"], nus, xs, dtype=arithmetic)
    kp = kernel.points(xs, nus, sorted({QUANTITIES[q] for q in terms}))
    low = {q: mig(fsub(kp[QUANTITIES[q]], (ev[q], ev[q]))) for q in terms}
    out = {}

    def best(v):
        j, i = np.unravel_index(int(np.argmax(v)), v.shape)
        return float(v[j, i]), (float(xs[i]), float(nus[j]))

    for q in terms:
        out[q] = best(low[q])
    for name, ts in (sums or {}).items():
        out[name] = best(sum(low[t] for t in ts))
    return out


def deployed_bounds(sb, allow, lowers: dict, sums: dict):
    """The :class:`..search.branch_bound.SupBounds` of the deployed network: every term's upper
    plus E_q (``allow``: a :class:`RoundingAllowance`, or a dict {quantity: E_q}, {} for exact
    arithmetic), every sum's plus Σ E_q; every lower the larger of the point lower ``lowers``
    {quantity: (value, (x, ν), ...)} (:func:`deployed_lower`, :func:`..box_lower.box_lowers`) and
    the exact network's lower minus the allowance (both are lower bounds of the deployed sup:
    |fl(q̂) − q| ≥ |q̂ − q| − E_q)."""
    from dataclasses import replace

    from .search.branch_bound import Bound

    E = dict(allow.allowance if isinstance(allow, RoundingAllowance) else (allow or {}))

    def one(b, e, low):
        lo_exact = max(0.0, float(b.lower) - e) if e else float(b.lower)
        lo, at = (low[0], tuple(low[1])) if low is not None and low[0] > lo_exact else (lo_exact, tuple(b.argmax))
        return Bound(lo, float(next_up(next_up(b.upper + e))) if e else float(b.upper), at)

    terms = {q: one(b, E.get(q, 0.0), lowers.get(q)) for q, b in sb.terms.items()}
    sums_b = {a: one(b, float(next_up(sum(E.get(t, 0.0) for t in sums[a]))), lowers.get(a))
              for a, b in sb.sums.items()}
    return replace(sb, terms=terms, sums=sums_b)
