r"""Lemma S (docs/sharp_roa.md): the sharp region of attraction, checked on real objects.

Claims (evaluated "new lemma": the project's lemma, not the paper's):

* ``S1`` (proof step): the identity dV/dt = −Ap² + Bp + C along gs-exact runs
  (:mod:`.sharp_identity`): measured = relative disagreement on the fine grid, error = its change
  from the coarse grid, bound 1 %.
* ``S-Q``, ``S-Omega1`` (proof steps): on random states w (w(1) = 0, |w(0)| ≤ B_ν), |Q(w)| ≤ V·P(t)
  and Ω(1)² ≤ V·ℓ(t)² at the state's own direction t (:func:`workbench.studies.sharp_checks.state_bounds`).
* ``S-kappa`` (proof step, Lemma S-κ): V(w) ≤ κ Ω(u) on random plant states.
* ``S-decay`` (conclusion): runs of the gs-exact loop started *on* the certified level V(w₀) = r
  (random shapes and the worst direction of |Q|/V) keep V(t) ≤ V(0)e^{−ηct} for t ≥ 0.1 and
  |u(0, t)| ≤ B_ν (:func:`workbench.studies.sharp_checks.boundary_runs`).

The certified regions are the gain-only ones at ε = 0 (the same loop as full-kernel at ε = 0).
"""

from __future__ import annotations

from workbench import plants
from workbench.certify.sharp import kernel_cells, sharp_region

from . import PAPER_PLANT, Claim, decide_le, grouped
from .sharp_identity import identity_agreement
from workbench.studies.sharp_checks import boundary_runs, state_bounds

LEMMA = "Lemma S (docs/sharp_roa.md)"
HYP = ("β C¹ with β_xν continuous on [0,1]×[−B_ν,B_ν], classical compatible solutions (w(1) = 0), "
       "|u(0)| ≤ B_ν = 0.1, exact kernel (ε = 0): satisfied by the sampled states and the runs")
QUADRATURE = 1e-3  # trapezoid / difference error allowance of the float checks (n = 400, smooth states)


def _gammas(quick: bool):
    return (3.0,) if quick else (3.0, 5.0, 8.0)


def _name(gamma: float) -> str:
    return PAPER_PLANT if gamma == 3.0 else f"chebyshev γ={gamma:g}"


def check(quick: bool = False) -> list[Claim]:
    out: list[Claim] = []
    ident = identity_agreement(3.0, n=100 if quick else 200)
    d = decide_le(ident["rel_disagreement"], abs(ident["rel_disagreement_coarse"] - ident["rel_disagreement"]), 1e-2)
    out += grouped("S1", LEMMA, "dV/dt = −A p² + B p + C along gs-exact runs (relative disagreement < 1 %)",
                   [(d, {"plant": PAPER_PLANT, "fine": ident["rel_disagreement"],
                         "coarse": ident["rel_disagreement_coarse"]}, 2)],
                   evaluated="new lemma", role="proof step", hypotheses=HYP)
    bounds, runs = [], []
    for gamma in _gammas(quick):
        plant = plants.chebyshev(gamma)
        cells = kernel_cells(plant, 0.1, n_x=64, nu_width=0.02) if quick else kernel_cells(plant, 0.1)
        region = sharp_region(plant, 0.1, "gain-only", cells=cells)
        where = {"plant": _name(gamma), "b": region.b, "c": region.c, "Omega0": region.Omega0.value}
        sb = state_bounds(plant, region, count=10 if quick else 30)
        bounds.append((sb, where))
        br = boundary_runs(plant, region, count=2 if quick else 4, T=4.0)
        runs.append((br, where))
    n_states = 10 if quick else 30
    for key, label, statement in (("Q", "S-Q", "|Q(w)| ≤ V P(t) on random states"),
                                  ("Omega1", "S-Omega1", "Ω(1)² ≤ V ℓ(t)² on random states"),
                                  ("kappa", "S-kappa", "V(w) ≤ κ Ω(u) on random plant states (Lemma S-κ)")):
        decs = [(decide_le(sb[key], QUADRATURE, 1.0), w, n_states) for sb, w in bounds]
        out += grouped(label, LEMMA, statement, decs, evaluated="new lemma", role="proof step", hypotheses=HYP)
    decs = []
    for br, w in runs:
        decs.append((decide_le(br["decay_ratio_after"], QUADRATURE, 1.0), w | {"what": "V(t)e^{ηct}/V(0), t ≥ 0.1"},
                     br["runs"]))
        decs.append((decide_le(br["u0_over_B"], QUADRATURE, 1.0), w | {"what": "|u(0,t)|/B_ν"}, br["runs"]))
    out += grouped("S-decay", LEMMA, "runs started on the certified level V = r decay at rate ηc and keep |u(0)| ≤ B_ν",
                   decs, evaluated="new lemma", role="conclusion", hypotheses=HYP)
    return out
