"""Honest lower bounds on a parameter box: the error at real plants inside it (issue 40, item 3).

On an ``enclosed`` box (:class:`.recipe.PlantBox`) the kernel and the network are enclosed over
every plant of the box at once, so the mignitude of their difference — the certifier's lower
bound — is 0 as soon as the box is wider than the network's error: a network plainly wrong over
the box could never FAIL.  A real plant of the box gives a real lower bound instead: for each
plant P in the box and point (x, ν),

    sup over the box of |q − q̂|  ≥  |q_P(x, ν) − q̂_P(x, ν)|  ≥  mig(K_P(x, ν) − N_P(x, ν)),

with K_P and N_P the rigorous point enclosures of P's kernel and of the network fed P's β (or,
under a float arithmetic, the network's real evaluation in the format,
:func:`.float_error.deployed_lower`).  :func:`box_plants` are the centre and, per boxed
parameter, the box's two ends (the others at the centre), plus the all-low and all-high
corners: at least the centre and the ends, as the issue asks.  The search starts from these
lowers (so a FAIL is decided at once) and the certificate keeps the largest.
"""

from __future__ import annotations

import numpy as np

from ..plants import Plant
from .arith.floats import fsub, mig
from .search.cells import TERMS


def plant_with(plant: Plant, changes: dict) -> Plant:
    """``plant`` with the parameters ``changes`` {name: value} set (an expression keeps its formula)."""
    from .. import plants as _plants
    from ..plants.registry import family

    p = dict(plant.params)
    if plant.name == "expression":
        formula = p.pop("beta")
        return _plants.expression(formula, p | {k: float(v) for k, v in changes.items()})
    return family(plant.name).build(**(p | {k: float(v) for k, v in changes.items()}))


def box_plants(box) -> list[tuple[dict, Plant]]:
    """[(the parameters, the plant)] of the box's probe plants: the centre, each parameter's ends
    (the others at the centre), the all-low and all-high corners (no repeats)."""
    centre = dict(box.centre.params)
    probes = [{}]
    for name, lo, hi in box.intervals:
        probes += [{name: lo}, {name: hi}]
    if len(box.intervals) > 1:
        probes += [{n: lo for n, lo, _ in box.intervals}, {n: hi for n, _, hi in box.intervals}]
    out, seen = [], set()
    for ch in probes:
        key = tuple(sorted((k, float(v)) for k, v in ch.items() if float(v) != float(centre[k])))
        if key in seen:
            continue
        seen.add(key)
        out.append((dict(key), box.centre if not key else plant_with(box.centre, dict(key))))
    return out


def box_lowers(model, box, B_nu: float, recipe, terms, sums: dict, arithmetic: str = "exact") -> dict:
    """{quantity: (lower, (x, ν), parameters)} over the probe plants of ``box`` (terms and the sums
    ``sums`` {name: terms}): each the largest real error found at a plant of the box, on the
    tensor grid of :func:`.float_error.lower_grid` in |ν| ≤ B_ν."""
    from .enclose.kernel_provider import kernel_provider
    from .enclose.network.provider import NetworkProvider
    from .float_error import deployed_lower, lower_grid

    best: dict = {}
    xs, nus = lower_grid(B_nu)
    orders = sorted({TERMS[t] for t in terms})
    for params, plant in box_plants(box):
        kern = kernel_provider(plant, B_nu, anchor_spacing=recipe.kernel_anchor_spacing, x_order=recipe.kernel_x_order)
        if arithmetic != "exact":
            found = deployed_lower(model, plant, kern, B_nu, arithmetic, terms=terms, sums=sums)
        else:
            net = NetworkProvider(model, plant, linear_jet=recipe.linear_jet, linear_jet_order=recipe.linear_jet_order,
                                  cross_slopes=recipe.cross_slopes)
            kp, npt = kern.points(xs, nus, orders), net.points(xs, nus, orders)
            low = {t: mig(fsub(kp[TERMS[t]], npt[TERMS[t]])) for t in terms}
            for name, ts in sums.items():
                low[name] = sum(low[t] for t in ts)
            found = {}
            for q, v in low.items():
                j, i = np.unravel_index(int(np.argmax(v)), v.shape)
                found[q] = (float(v[j, i]), (float(xs[i]), float(nus[j])))
        for q, (v, at) in found.items():
            if q not in best or v > best[q][0]:
                best[q] = (v, at, params)
    return best
