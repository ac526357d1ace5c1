r"""Agmon's inequality as used in eq:u0_bound_lyap (Lemma 4, `lemma:V_bound`):

    |u(0,t)|² = |w(0,t)|² ≤ 2‖w‖ ‖w_x‖ ≤ 2V,    w(1) = 0,  V = ½∫₀¹ e^{cx}(w² + w_x²) dx

(from w(0)² = -∫₀¹ (w²)_x dx and Cauchy–Schwarz; 2‖w‖‖w_x‖ ≤ ‖w‖² + ‖w_x‖² ≤ 2V).  The
first inequality is sharp only in a limit (w = e^{-λx} - e^{-λ}, λ → ∞, ratio → 1), so
every state is a strict ``holds`` with tightness approaching 1.  States (all with w(1) = 0,
seeded): boundary-layer exponentials e^{-λx} - e^{-λ}, λ ∈ [0.1, 8] (closed-form norms;
the gap to equality is ~2λe^{-2λ}, so beyond λ ≈ 15 doubles cannot decide it); sines
sin(jπ(1-x)/2)·(1-x)-free combinations; random smooth cosine series shifted to w(1) = 0.
Other integrals by Gauss–Legendre with 200 and 400 nodes (error = 4 × their difference + rounding).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import Claim, cite, decide_le, grouped
from ._common import SEED

L4 = cite("lemma:V_bound")


def _states(rng, count):
    out = []
    for lam in np.geomspace(0.1, 8, count):
        lam = float(f"{lam:.3g}")  # the λ in the name is the λ used
        out.append((f"exp λ={lam!r}", lambda x, lam=lam: np.exp(-lam * x) - np.exp(-lam),
                    lambda x, lam=lam: -lam * np.exp(-lam * x)))
    for j in range(1, count // 2 + 1):
        out.append((f"sin j={j}", lambda x, j=j: np.sin(j * np.pi * (1 - x) / 2),
                    lambda x, j=j: -j * np.pi / 2 * np.cos(j * np.pi * (1 - x) / 2)))
    for r in range(count):
        c = rng.normal(size=6) / np.arange(1, 7) ** 1.2
        jj = np.arange(1, 7)

        def f(x, c=c):
            return np.cos(np.pi * np.outer(x, jj)) @ c - np.cos(np.pi * jj) @ c

        def fx(x, c=c):
            return -(np.sin(np.pi * np.outer(x, jj)) * (np.pi * jj)) @ c

        out.append((f"random #{r}", f, fx))
    return out


@lru_cache(maxsize=None)
def _nodes(nodes):
    return np.polynomial.legendre.leggauss(nodes)


def _exact_norms(lam):
    """‖w‖², ‖w_x‖² in closed form for w = e^{-λx} - e^{-λ}."""
    e1, e2 = np.exp(-lam), np.exp(-2 * lam)
    return (-np.expm1(-2 * lam) / (2 * lam) - 2 * e1 * (-np.expm1(-lam)) / lam + e2, lam * (-np.expm1(-2 * lam)) / 2)


def _integrals(f, fx, c, nodes):
    t, wts = _nodes(nodes)
    x, wts = (t + 1) / 2, wts / 2
    w, wx = f(x), fx(x)
    return (float(np.sum(wts * w**2)), float(np.sum(wts * wx**2)),
            float(0.5 * np.sum(wts * np.exp(c * x) * (w**2 + wx**2))))


def check(quick: bool = False) -> list[Claim]:
    rng = np.random.default_rng(SEED + 5)
    states = _states(rng, 10 if quick else 40)
    d1, d2 = [], []
    for c in (0.5, 1.0, 3.0):
        for name, f, fx in states:
            a = _integrals(f, fx, c, 200)
            b = _integrals(f, fx, c, 400)
            w0 = float(f(np.array([0.0]))[0]) ** 2
            if name.startswith("exp"):  # closed form: only rounding
                n2, nx2 = _exact_norms(float(name.split("=")[1]))
                agm, agm_err = 2 * np.sqrt(n2 * nx2), 0.0
            else:  # quadrature: 4 × the change from 200 to 400 nodes
                agm = 2 * np.sqrt(b[0] * b[1])
                agm_err = 4 * abs(agm - 2 * np.sqrt(a[0] * a[1]))
            agm_err += 1e-14 * agm
            where = {"plant": "states (no plant)", "state": name, "c": c}
            d1.append((decide_le(w0, agm_err + 1e-15 * w0, agm), where, 1))
            V = b[2]
            d2.append((decide_le(agm, agm_err + 4 * abs(a[2] - b[2]) + 1e-14 * V, 2 * V), dict(where), 1))
    out = grouped("eq:u0_bound_lyap", L4, "w(0)² ≤ 2‖w‖‖w_x‖ (Agmon, w(1) = 0)", d1,
                  "sharp only as λ → ∞ for e^{-λx} - e^{-λ}; Gauss–Legendre 200/400 nodes", id="eq:u0_bound_lyap:agmon",
                  evaluated="printed", role="proof step", hypotheses="w smooth with w(1) = 0 (the target boundary condition), any c > 0: satisfied")
    out += grouped("eq:u0_bound_lyap", L4, "2‖w‖‖w_x‖ ≤ 2V, V = ½∫e^{cx}(w² + w_x²)", d2,
                   "c ∈ {0.5, 1, 3}; Gauss–Legendre 200/400 nodes", id="eq:u0_bound_lyap:V",
                   evaluated="printed", role="proof step", hypotheses="w smooth with w(1) = 0 (the target boundary condition), any c > 0: satisfied")
    for cl in out:
        object.__setattr__(cl, "plants", "seeded states with w(1) = 0")
    return out
