"""One DeepONet fitted for every plant of a shift-invariant family (issue 22).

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
"""

from __future__ import annotations

import math

from ..errors import InputError
from .family import FamilyRange, nu_blind


def fit_family(fam: FamilyRange, B_nu: float, out, *, seed: int = 0, widths=(64, 64), trunk_widths=None,
               p: int = 64, activation: str = "tanh", n_x: int = 300, n_nu: int = 192, eval_n: int = 257,
               branch_scale: float = 1.0, progress: bool = False, command: list[str] | None = None,
               deploy: str = "float64") -> dict:
    """Fit one DeepONet for every plant of ``fam`` on |ν| ≤ B_ν and save it at ``out``.

    The single-plant recipe (:func:`workbench.operator.single_plant.train_single_plant`) at the
    range's centre γ₀ on |ν'| ≤ B_ν + h with the branch's ν column held at 0 (module docstring).
    The sidecar records ``family`` (the range and B_ν) and ``training_ranges`` {γ: [lo, hi],
    ν: [−B_ν, B_ν]}; the report adds the dense errors at the range's ends and centre, each on
    its own plant's grid (|ν| ≤ B_ν), which checks the reduction on the saved network.
    """
    import sys

    from tqdm import tqdm

    from .single_plant import DEFAULT_RIDGES, TERMS, WEIGHT_MODES, dense_sup_errors, save, train_single_plant

    if not (math.isfinite(B_nu) and B_nu > 0):
        raise InputError(f"--B-nu must be a positive number, got {B_nu!r}")
    if not fam.is_shift:
        raise InputError(f"fit --{fam.parameter} {fam.lo:g}:{fam.hi:g}: a family network is fitted over a shift "
                         f"parameter only (chebyshev --gamma: β depends on γ + ν), not {fam.plant} {fam.parameter}")
    plant0, h = fam.box_plant(fam.lo, fam.hi)
    wide = float(B_nu) + h
    stages = 1 + len(WEIGHT_MODES) * len(DEFAULT_RIDGES) + 1
    with tqdm(total=stages, disable=not progress, file=sys.stderr, desc=f"fit {fam.text}", unit="stage") as bar:
        def log(msg: str) -> None:
            if msg.startswith(("targets:", "solve ")):
                bar.update(1)

        model, report = train_single_plant(plant0, wide, widths=tuple(widths),
                                           trunk_widths=None if trunk_widths is None else tuple(trunk_widths),
                                           p=int(p), activation=activation,
                                           seed=int(seed), n_x=int(n_x), n_nu=int(n_nu), eval_n=int(eval_n),
                                           nu_input=False, branch_scale=float(branch_scale), deploy=deploy, log=log)
        bar.update(stages - bar.n)
    if not nu_blind(model):
        raise AssertionError("the fitted branch reads ν: the family reduction does not hold")
    per = {}
    for g in (fam.lo, 0.5 * (fam.lo + fam.hi), fam.hi):
        d = dense_sup_errors(model, fam.plant_at(g), float(B_nu), 129)
        per[f"{g:g}"] = {k: d[k] for k in (*TERMS, "four_term", "two_term")}
    meta = model.metadata
    meta["training_ranges"] = {"nu": [-float(B_nu), float(B_nu)], fam.parameter: [fam.lo, fam.hi]}
    meta["family"] = fam.to_json() | {"B_nu": float(B_nu)}
    meta["train"] = dict(meta.get("train") or {}) | {"method": "family_fullkernel", "family": fam.text,
                                                     "widened_B_nu": wide, "centre_plant": plant0.describe()}
    meta.pop("plant_family", None)
    meta["plant"] = {"name": fam.plant, "params": dict(fam.fixed) | {fam.parameter: [fam.lo, fam.hi]}}
    meta["result"] = dict(meta.get("result") or {}) | {
        f"dense_four_term_{fam.parameter}_{k}": v["four_term"] for k, v in per.items()}
    report = dict(report) | {"family": fam.to_json() | {"B_nu": float(B_nu)}, "dense_by_parameter": per}
    d = save(model, report, out, command)
    dn = report["dense"]
    return {"out": str(d), "family": fam.to_json(), "B_nu": float(B_nu),
            "dense": {k: dn[k] for k in (*TERMS, "four_term", "two_term")}, "dense_by_parameter": per,
            "final_solve": {k: report["final_solve"][k] for k in ("weights", "ridge", "validation_four_term_float32_eval",
                                                                 "validation_k_float32_eval", "max_abs_coefficient")},
            "deploy": deploy,
            "seconds": report["seconds"]}


__all__ = ["fit_family"]
