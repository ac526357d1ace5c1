"""One DeepONet fitted for every plant of a family range: a shift range (issue 22), or any other
parameter's (issue 40, item 1).

Shift ranges
------------
The reduction is :mod:`workbench.operator.family`'s: for β = A cos((γ + ν) arccos x) and a
branch that ignores its ν entry, the box γ ∈ [a, b] on |ν| ≤ B_ν is the single plant at the
centre γ₀ on |ν'| ≤ B_ν + h.  So the fit is the single-plant recipe there, with the branch's ν
column held at 0.

How wide a range one network carries is a matter of the branch's features in s = γ + ν:

* a unit range (``--gamma 3:4`` … ``7:8``: s over 1.2): the default recipe (branch and trunk
  64 × 64, p = 64, DeepXDE's Glorot branch), dense four-term error 7e-6 … 9e-5;
* the paper's whole range ``--gamma 3:8`` (s over [2.9, 8.1]): the Glorot first layer saturates
  the tanh (pre-activations of standard deviation ~3.7; four-term error 29.9).  Scaled down
  (``--branch-scale 0.1``) the 64 features are too collinear for the float32 solve (2.9e-2,
  coefficients ~1e8); 128 × 128 branch features at scale 0.5 with a 64 × 64 trunk and p = 40
  (``--widths 128 128 --trunk-widths 64 64 --p 40 --branch-scale 0.5``: (128 + 1) × 40 output
  unknowns, 979 s) give 1.6e-4 over the range (4.4e-5 / 7.3e-5 / 1.6e-4 at γ = 3 / 5.5 / 8),
  below the smallest box ε* (6.0e-4 at γ = 8) — ``models/chebyshev_family_g3-8``.
  The span of each feature set was measured first: the targets' distance from the span of the
  branch features, with singular values below 1e-9 of the largest dropped, is 1.4e-3 (64 wide,
  best scale 0.2) and 7e-5 … 2e-4 (128 wide, scale 0.3 or 0.5).

Any other parameter
-------------------
``--amplitude LO:HI``, the exponential family's ``--a0`` … ``--lam1``, a ``--beta`` formula's
``--beta-param NAME=LO:HI``: there is no reduction, so the network is the paper's — the branch
reads [β(sensors, ν), ν] — and it is trained on the plants themselves: the training rows are
(plant, ν) pairs, ``n_param`` Chebyshev–Lobatto values of the parameter × the ν nodes, targets from
the reference kernel solver; the least squares is the single-plant one with more branch rows (the
branch × trunk product structure holds for any rows, and the reduced problem has (H+1)(p+1) rows
per term however many plants there are, so the fit costs what a single plant of the same widths
costs, plus the targets).  The validation rows are the plants midway between the nodes.  The
dense check is on every plant's own grid: the ends and the centre (257 × 257) and a sweep of
4(n_param − 1) + 1 values over the range (129 × 129 each), whose worst is the fit's dense error.

Measured (seed 0, |ν| ≤ 0.1, one thread; the 2-core machine shared with another job, load 1.5–3.5):

* amplitude ∈ [4.5, 5.5] at γ = 3 with the default recipe (64 × 64, p = 64, 9 nodes, 96 ν,
  branch scale 0.2): dense four-term error 3.0e-6 / 3.9e-6 / 5.2e-6 at A = 4.5 / 5 / 5.5, the
  sweep's worst 5.2e-6 (at 5.5), training grid 5.2e-6 and validation (between the nodes) 5.1e-6 —
  the features, not the nodes, set the error; 10.4 min (603 s of it the final solve), peak memory
  3.9 GiB.  The box ε* there is ~3e-3 (``certify --quick``: 3.1e-3 on [4.5, 5], 2.9e-3 on [5, 5.5]);
* a·(1 + 0.5 sin(2x + ν)), a ∈ [1, 2], the same recipe: 9.3e-6 / 1.4e-5 / 8.9e-5 at a = 1 /
  1.5 / 2, the sweep's worst 8.9e-5 (at 2; the training grid's 8.9e-5 too); 7.0 min.  ε* of the
  single plants (printed constants, optimal c): 0.044 at a = 1, 0.026 at a = 2.

The branch scale matters as on a wide shift range: DeepXDE's Glorot first layer on β samples
of size ~5 gives pre-activations of standard deviation ~4, and the tanh features vary little
across the family.  Amplitude range, 9 nodes: 32 wide, scale 1 / 0.5 / 0.3 / 0.1: 5.1e-3 /
1.0e-3 / 3.9e-4 / 9.8e-5; 48 wide, scale 1 / 0.3: 7.7e-4 / 9.1e-6.  The expression range: 32
wide, scale 1 / 0.3 / 0.1: 5.5e-2 / 1.0e-3 / 6.3e-4; 48 wide, scale 0.3 / 0.15: 2.1e-4 / 8.4e-5.
Hence the default scale 0.2 for these ranges (1 stays the default of a shift range).  More nodes
do not help once the features are the limit (amplitude, 32 wide: 5 / 9 nodes 5.2e-3 / 5.1e-3 at
scale 1, 9 / 13 nodes 3.9e-4 / 3.8e-4 at scale 0.3), but the plants of the range are needed: the
test's small network (16 wide, 5 nodes), off by 0.05 at A = 4.8, is off by 16 there when trained
on the centre plant alone (tests/test_fit_param_family.py).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import InputError
from .family import FamilyRange, nu_blind

DEFAULT_N_PARAM = 9  # parameter nodes of a non-shift range (module docstring)
DEFAULT_BRANCH_SCALE = 0.2  # a non-shift range's branch first layer, × its Glorot draw (module docstring)
SWEEP_GRID = 129  # the parameter sweep's dense grid (x = i/128, 129 ν), at most eval_n


def parameter_nodes(fam: FamilyRange, n: int) -> np.ndarray:
    """n Chebyshev–Lobatto values of the family's parameter on [lo, hi], increasing, both ends exact."""
    if not (isinstance(n, (int, np.integer)) and not isinstance(n, bool) and 2 <= n <= 1000):
        raise InputError(f"--n-param must be an integer in [2, 1000], got {n!r}")
    v = fam.lo + (fam.hi - fam.lo) * 0.5 * (1.0 - np.cos(np.pi * np.arange(n) / (n - 1)))
    v[0], v[-1] = fam.lo, fam.hi
    return v


def sweep_values(fam: FamilyRange, n_param: int) -> np.ndarray:
    """The dense check's parameter values: 4(n − 1) + 1 uniform over [lo, hi] (the ends, the centre,
    and three between each pair of nodes on average; the nodes are Chebyshev–Lobatto, so only the ends
    and the centre are among them)."""
    v = np.linspace(fam.lo, fam.hi, 4 * (int(n_param) - 1) + 1)
    v[0], v[-1] = fam.lo, fam.hi
    return v


def fit_family(fam: FamilyRange, B_nu: float, out, *, seed: int = 0, widths=(64, 64), trunk_widths=None,
               p: int = 64, activation: str = "tanh", n_x: int = 300, n_nu: int | None = None, eval_n: int = 257,
               branch_scale: float | None = None, n_param: int | None = None, progress: bool = False,
               command: list[str] | None = None, deploy: str = "float64") -> dict:
    """Fit one DeepONet for every plant of ``fam`` on |ν| ≤ B_ν and save it at ``out``.

    A shift range (``fam.is_shift``): the single-plant recipe
    (:func:`workbench.operator.single_plant.train_single_plant`) at the range's centre γ₀ on
    |ν'| ≤ B_ν + h with the branch's ν column held at 0; ``n_nu`` (default 192) Chebyshev–Lobatto
    ν over the widened range; the report adds the dense errors at the range's ends and centre,
    each on its own plant's grid (|ν| ≤ B_ν), which checks the reduction on the saved network.

    Any other range: the same recipe with the training rows (plant, ν) for ``n_param`` (default
    :data:`DEFAULT_N_PARAM`) Chebyshev–Lobatto values of the parameter × ``n_nu`` (default 96)
    Chebyshev–Lobatto ν on |ν| ≤ B_ν, validated on the plants midway between the nodes; the
    network reads ν (the paper's branch input [β(sensors, ν), ν]); ``branch_scale`` defaults to
    :data:`DEFAULT_BRANCH_SCALE` (1 for a shift range).  The report adds the dense
    errors at the ends and the centre (``eval_n`` grid) and over :func:`sweep_values`
    (:data:`SWEEP_GRID` grid); the summary's ``dense`` is the worst of them.

    The sidecar records ``family`` (the range and B_ν) and ``training_ranges`` {parameter:
    [lo, hi], ν: [−B_ν, B_ν]} (an expression's parameter as ``beta_param:NAME``).
    """
    import sys

    from tqdm import tqdm

    from .single_plant import (DEFAULT_RIDGES, TERMS, WEIGHT_MODES, _midpoints, dense_sup_errors, save,
                               train_single_plant)

    if not (math.isfinite(B_nu) and B_nu > 0):
        raise InputError(f"--B-nu must be a positive number, got {B_nu!r}")
    if fam.is_shift:
        if n_param is not None:
            raise InputError(f"--n-param with {fam.flag}: a shift range is fitted at its centre plant on a widened "
                             "ν-range, without parameter nodes (--n-param is for any other range, e.g. "
                             "--amplitude LO:HI or --beta-param NAME=LO:HI)")
        plant0, h = fam.box_plant(fam.lo, fam.hi)
        B_train, n_nu = float(B_nu) + h, 192 if n_nu is None else n_nu
        how, sweep = {"nu_input": False}, ()
        branch_scale = 1.0 if branch_scale is None else branch_scale
    else:
        n_param = DEFAULT_N_PARAM if n_param is None else n_param
        nodes = parameter_nodes(fam, n_param)
        plant0, B_train, n_nu = fam.plant_at(0.5 * (fam.lo + fam.hi)), float(B_nu), 96 if n_nu is None else n_nu
        how = {"training_plants": [fam.plant_at(v) for v in nodes],
               "validation_plants": [fam.plant_at(v) for v in _midpoints(nodes)]}
        sweep = sweep_values(fam, n_param)
        branch_scale = DEFAULT_BRANCH_SCALE if branch_scale is None else branch_scale
    stages = 1 + len(WEIGHT_MODES) * len(DEFAULT_RIDGES) + 1
    with tqdm(total=stages + len(sweep), disable=not progress, file=sys.stderr, desc=f"fit {fam.text}",
              unit="stage") as bar:
        def log(msg: str) -> None:
            if msg.startswith(("targets:", "solve ")):
                bar.update(1)

        model, report = train_single_plant(plant0, B_train, widths=tuple(widths),
                                           trunk_widths=None if trunk_widths is None else tuple(trunk_widths),
                                           p=int(p), activation=activation,
                                           seed=int(seed), n_x=int(n_x), n_nu=int(n_nu), eval_n=int(eval_n),
                                           branch_scale=float(branch_scale), deploy=deploy, log=log, **how)
        bar.update(stages - bar.n)
        if fam.is_shift and not nu_blind(model):
            raise AssertionError("the fitted branch reads ν: the family reduction does not hold")

        def dense_at(value: float, n: int) -> dict:
            d = dense_sup_errors(model, fam.plant_at(value), float(B_nu), n)
            return {k: d[k] for k in (*TERMS, "four_term", "two_term")}

        t0 = time.perf_counter()
        ends = (fam.lo, 0.5 * (fam.lo + fam.hi), fam.hi)
        per = {f"{g:g}": dense_at(g, 129 if fam.is_shift else int(eval_n)) for g in ends}
        swept = []
        for v in sweep:
            swept.append(dense_at(float(v), min(SWEEP_GRID, int(eval_n))))
            bar.update(1)
        seconds = dict(report["seconds"]) | {"dense_by_parameter": time.perf_counter() - t0}
    meta = model.metadata
    meta["training_ranges"] = {"nu": [-float(B_nu), float(B_nu)], fam.range_key: [fam.lo, fam.hi]}
    meta["family"] = fam.to_json() | {"B_nu": float(B_nu)}
    train = {"method": "family_fullkernel", "family": fam.text, "widened_B_nu": B_train,
             "centre_plant": plant0.describe()} if fam.is_shift else \
        {"method": "family_fullkernel_nodes", "family": fam.text, "centre_plant": plant0.describe(),
         "n_param": int(n_param), "parameter_nodes": nodes.tolist()}
    meta["train"] = dict(meta.get("train") or {}) | train
    meta.pop("plant_family", None)
    meta["plant"] = {"name": fam.plant, "params": dict(fam.fixed) | {fam.parameter: [fam.lo, fam.hi]}} \
        | ({"beta": fam.beta} if fam.beta is not None else {})
    meta["result"] = dict(meta.get("result") or {}) | {
        f"dense_four_term_{fam.parameter}_{k}": v["four_term"] for k, v in per.items()}
    dense = {k: report["dense"][k] for k in (*TERMS, "four_term", "two_term")}
    extra = {}
    if swept:
        i = int(np.argmax([d["four_term"] for d in swept]))
        extra["dense_sweep"] = {"grid": min(SWEEP_GRID, int(eval_n)), "values": sweep.tolist(),
                                "four_term": [d["four_term"] for d in swept],
                                "worst": {fam.parameter: float(sweep[i])} | swept[i]}
        meta["result"][f"dense_four_term_{fam.parameter}_sweep_worst"] = swept[i]["four_term"]
        # the worst of the ends, the centre (eval_n grid) and the sweep
        dense = max([{fam.parameter: g} | d for g, d in zip(ends, per.values())] + [extra["dense_sweep"]["worst"]],
                    key=lambda d: d["four_term"])
    report = dict(report) | {"family": fam.to_json() | {"B_nu": float(B_nu)}, "dense_by_parameter": per} | extra \
        | {"seconds": seconds}
    d = save(model, report, out, command)
    return {"out": str(d), "family": fam.to_json(), "B_nu": float(B_nu), "dense": dense, "dense_by_parameter": per,
            **extra,
            "final_solve": {k: report["final_solve"][k] for k in ("weights", "ridge", "validation_four_term_float32_eval",
                                                                 "validation_k_float32_eval", "max_abs_coefficient")},
            "deploy": deploy,
            "seconds": report["seconds"]}


__all__ = ["DEFAULT_BRANCH_SCALE", "DEFAULT_N_PARAM", "fit_family", "parameter_nodes", "sweep_values"]
