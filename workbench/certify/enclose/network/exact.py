"""The DeepONet and its first derivatives at points, in Arb ball arithmetic (for lower bounds).

The float enclosures of :mod:`.deeponet` carry an a-priori rounding allowance
(γ_k |W||z| per product) which, for a network with large cancelling output weights, can
exceed the network's actual error — then no lower bound of sup |k − k̂| comes out of them.
Here the same forward pass (DeepXDE's: activation after every hidden layer, once more on the
trunk output; k̂ = Σ_q g_q(u(ν)) φ_q(t(x)) + b) runs in Arb at ``prec`` bits with the weights
taken exactly, together with one tangent (d/dx through the trunk, d/dν through the branch
input u_ν = [β_ν(s_j, ν), 1 at ``nu_index``]).  Every result is a ball containing the exact
real value, so its magnitude gap to the true kernel is a rigorous lower bound.  ReLU at a
ball containing 0: value in [0, max], slope in [0, 1] (Clarke).
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np
from flint import arb, arb_mat, ctx

from ....balls import arb_precision
from ...arith.arb_float import float_down, float_up
from ..beta import family_functions


def _exact(v: float) -> arb:
    return arb(float(v))


def _mat(W: np.ndarray) -> arb_mat:
    rows, cols = W.shape
    M = arb_mat(rows, cols)
    for i in range(rows):
        for j in range(cols):
            M[i, j] = _exact(W[i, j])
    return M


def _act(name: str, z: arb) -> tuple[arb, arb]:
    """σ(z) and σ'(z) on a ball."""
    if name == "tanh":
        t = z.tanh()
        return t, 1 - t * t
    if name == "silu":
        s = 1 / (1 + (-z).exp())
        return z * s, s + z * s * (1 - s)
    if z > 0:
        return z, arb(1)
    if z < 0:
        return arb(0), arb(0)
    hi = z.upper()
    return arb(0).union(hi), arb(0).union(arb(1))


# the branch's and the trunk's Arb passes kept per input (ν or x, and the working precision): a
# ``--tight`` search asks for the same leaf-centre ν again and again (73 % of the branch passes and
# 85 % of the trunk passes repeat an earlier input in 120 s of it on the shipped γ = 3 network);
# the least recently used ones are dropped beyond this many (a pass is two columns of balls)
PASS_CACHE_SIZE = 4096


class ArbNetwork:
    """Exact-weight Arb copy of an OperatorModel's DeepONet (value and first derivatives).

    The branch's and the trunk's passes are kept per input value and precision
    (:data:`PASS_CACHE_SIZE`, least recently used dropped): the same computation on the same
    input gives the same balls, so the cache changes no result."""

    def __init__(self, model, family: str, params, prec: int = 128):
        net, cfg = model.net, model.config
        self.cfg = cfg
        self.prec = prec
        self.act = cfg.activation

        def layers(mlp):
            return [(lin.weight.detach().cpu().double().numpy(), lin.bias.detach().cpu().double().numpy())
                    for lin in mlp.linears]

        with arb_precision(prec):
            self.trunk = [(_mat(W), _mat(b[:, None])) for W, b in layers(net.trunk)]
            self.branch = [(_mat(W), _mat(b[:, None])) for W, b in layers(net.branch)]
            self.bias = _exact(float(net.b.detach().cpu().double()))
        self.grid = [float(v) for v in cfg.grid]
        self.beta = family_functions(family, params, max_nu_order=1)
        self._passes: OrderedDict = OrderedDict()

    def _kept(self, key, compute):
        """``compute()``, kept under ``key`` and the working precision (the results are not changed by
        the callers: :meth:`points` only reads them)."""
        key = key + (ctx.prec,)
        hit = self._passes.get(key)
        if hit is not None:
            self._passes.move_to_end(key)
            return hit
        value = self._passes[key] = compute()
        if len(self._passes) > PASS_CACHE_SIZE:
            self._passes.popitem(last=False)
        return value

    def _mlp(self, layers, z: arb_mat, dz: arb_mat, final_act: bool):
        n = len(layers)
        for k, (W, b) in enumerate(layers):
            z = W * z + b
            dz = W * dz
            if k < n - 1 or final_act:
                rows = z.nrows()
                z2, dz2 = arb_mat(rows, 1), arb_mat(rows, 1)
                for i in range(rows):
                    s, ds = _act(self.act, z[i, 0])
                    z2[i, 0], dz2[i, 0] = s, ds * dz[i, 0]
                z, dz = z2, dz2
        return z, dz

    def _trunk(self, x: float):
        if self.cfg.output_reversed:
            c = self.grid[0] + self.grid[-1]  # the float constant OperatorModel.trunk_points uses
            t, dt = _exact(c) - _exact(x), arb(-1)
        else:
            t, dt = _exact(x), arb(1)
        return self._mlp(self.trunk, arb_mat([[t]]), arb_mat([[dt]]), final_act=True)

    def _branch(self, nu: float):
        nub = _exact(nu)
        u = [self.beta["beta"](_exact(s), nub) for s in self.grid]
        du = [self.beta["beta_nu"](_exact(s), nub) for s in self.grid]
        i = self.cfg.nu_index
        u.insert(i, nub)
        du.insert(i, arb(1))
        return self._mlp(self.branch, arb_mat([[v] for v in u]), arb_mat([[v] for v in du]), final_act=False)

    def points(self, xs, nus, orders) -> dict:
        """{(a, b): (lo, hi)} float enclosures, shape (len(nus), len(xs)), for a, b ≤ 1."""
        bad = [o for o in orders if max(o) > 1]
        if bad:
            raise ValueError(f"ArbNetwork gives derivatives up to (1, 1), not {bad}")
        out = {o: (np.empty((len(nus), len(xs))), np.empty((len(nus), len(xs)))) for o in orders}
        with arb_precision(self.prec):
            trunks = [self._kept(("trunk", float(x)), lambda x=float(x): self._trunk(x)) for x in xs]
            for j, nu in enumerate(nus):
                g, dg = self._kept(("branch", float(nu)), lambda nu=float(nu): self._branch(nu))
                for i, (phi, dphi) in enumerate(trunks):
                    for (a, b) in orders:
                        left = dg if b else g
                        right = dphi if a else phi
                        v = sum((left[q, 0] * right[q, 0] for q in range(left.nrows())), arb(0))
                        if a == 0 and b == 0:
                            v += self.bias
                        lo, hi = out[(a, b)]
                        lo[j, i], hi[j, i] = float_down(v), float_up(v)
        return out
