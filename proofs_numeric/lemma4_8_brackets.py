r"""Lemmas 4 (`lemma:V_bound`) and 8 (`lemma:lyap_loc_estimate_pbc`): the brackets of the
final V̇ estimate have the sign the proof needs, at the computed constants, for every
V ∈ [0, R₀] and ε ∈ (0, ε*) (the lemmas' open interval).

This checks the algebra that turns the brackets into R₁, ε₁, …, ε*, R₀: the constants come
from the engine (Arb balls, ``workbench.constants``) and each bracket is evaluated in Arb
at 256 bits.  Every bracket is decreasing in V and in ε (the subtracted terms are
increasing), so a grid V ∈ R₀·{0, ¼, ½, ¾, 1}, ε ∈ ε*·{10⁻³, ½, 0.9, 1 - 2⁻³⁰} decides the
whole box; ``worst_at`` also gives the slack at the closed corner ε = ε*, where a bracket
whose branch defines ε* is met with *equality* by construction (there no numerical check
can separate ≥ from <; the open interval is what the lemmas state).

Full-kernel (Lemma 4; Ω̄, Ω̄_x1, Ω̄_x2 at ε = 1 as the paper does; ‖w‖² ≤ 2V):

    eq:w0_bound         1/8 - ε²/4 - (ε²e^c/2)(1 + (1+B_β+√(2V)Ω̄)²)       ≥ 0
    eq:wx0_bound        1/8 - e^c V Ω̄² (1 + (1+B_β+√(2V)Ω̄)²)              ≥ 0
    eq:V1_final_bound   c - 8ε²Ω̄²e^cV - 4ε²(1+B_β)²(e^c-1)/c - 8e^cΩ̄²V     ≥ c/2
    eq:V2_final_bound   c - 16e^c(Ω̄_x1²+Ω̄_x2²)V - 4ε²(1+B_β+B_βx)²(e^c-1)/c ≥ c/2

Gain-only (Lemma 8), printed brackets at the printed constants:

    eq:wx0_pbc_final_bound  c/16 - 2e^cε²V(2 + Ω̄²)                     ≥ 0
    eq:V1_pbc_final_bound   c - ε²Γ̄²e^c - 8Ω̄²e^cV                       ≥ c/2
    eq:V2_pbc_final_bound   c - 4e^c(ε²Γ̄² + 2V(k̄_ν² + Ω̄²))              ≥ c/2
    eq:V3_pbc_final_bound   2c                                          ≥ c/2

and the re-derived brackets (``errata``: Γ̄₁² in eq:I21_bound_pbc, Ω̄_x1² from
eq:I22_bound_pbc) at the printed constants and at the ``corrected`` constants:

    eq:wx0_pbc_final_bound  c/16 - e^cV(4ε²Γ̄₁² + 2Ω̄²)                  ≥ 0
    eq:V2_pbc_final_bound   c - 4e^c(ε²Γ̄² + 2V(k̄_ν² + Ω̄_x1²))           ≥ c/2

Measured = the subtracted terms ("used"), bound = what the bracket may lose ("allowed",
1/8, c/2 or c/16); tightness = used/allowed.  Objects: the seeded plants' B̆ and two abstract
bound vectors (the brackets depend only on c, B̆, B_ν), e.g. B̆ = (0.1, 0.1, 0.1, 0.1), B_ν = 100,
where R₀ = R₂ and the printed gain-only ε* does not make the re-derived w_x(0)² bracket ≥ 0.

What a failure there means.  Every point checked satisfies the lemmas' hypotheses (c > 0 for
Lemma 4, c ≥ 1 for Lemma 8; V ≤ R₀, ε ∈ (0, ε*) at the given B̆, B_ν), and every bracket is
a *step of the proof*: a negative bracket says the printed choice of ε* (or R₀) does not make
the proof go through at that point, not that V(t) ≤ V(0)e^{-ct/2} fails (no trajectory is
involved).  Such claims are reported as "step fails", never as "violated".

For the w_x(0)² bracket of Lemma 8 the module also gives, per object (:func:`wx0_diagnostics`):
the printed bracket and each of the two corrections alone at V = R₀, ε → ε* (the Γ̄₁² dropped
in eq:I21_bound_pbc; the ε² misplaced onto the Ω̄² term in eq:V2_dot_pbc_bound), the ε and V
below which the re-derived bracket still holds, and the repaired ε* = min(ε*, ε_w) with ε_w the
largest ε for which it holds at V = R₀ (:func:`repaired_eps_star`, in Arb: the constants leave
double range on the paper's plant).
"""

from __future__ import annotations

import flint

from workbench.balls import arb_precision, log10_of, quantity_json

from . import Claim, Decision, cite, grouped
from ._common import bounds_of, cases, constants_of
from workbench.verdict import Verdict

L4 = cite("lemma:V_bound")
L8 = cite("lemma:lyap_loc_estimate_pbc")
L4_HYP = "Lemma 4: c > 0, V ≤ R₀, ε ∈ (0, ε*), β-bounds B̆ on [-B_ν, B_ν] (those of the object)"
L8_HYP = "Lemma 8: c ≥ 1, V ≤ R₀, ε ∈ (0, ε*), β-bounds B̆ on [-B_ν, B_ν] (those of the object)"
V_FRACTIONS = (0, 1, 2, 3, 4)  # quarters of R₀
EPS_FRACTIONS = ("0.001", "0.5", "0.9", "open")


def _full(C, Bb, Bbx, c):
    Om, Ox1, Ox2 = C["Omega_bar"], C["Omega_x1_bar"], C["Omega_x2_bar"]
    ec = c.exp()
    E1 = (ec - 1) / c

    def sq(V):
        return (2 * V).sqrt() if V > 0 else flint.arb(0)

    return {
        "eq:w0_bound": (flint.arb(1) / 8,
                        lambda V, e: e**2 / 4 + e**2 * ec / 2 * (1 + (1 + Bb + sq(V) * Om) ** 2)),
        "eq:wx0_bound": (flint.arb(1) / 8, lambda V, e: ec * V * Om**2 * (1 + (1 + Bb + sq(V) * Om) ** 2)),
        "eq:V1_final_bound": (c / 2, lambda V, e: 8 * e**2 * Om**2 * ec * V + 4 * e**2 * (1 + Bb) ** 2 * E1
                              + 8 * ec * Om**2 * V),
        "eq:V2_final_bound": (c / 2, lambda V, e: 16 * ec * (Ox1**2 + Ox2**2) * V + 4 * e**2 * (1 + Bb + Bbx) ** 2 * E1),
    }


def _gain(C, c, derived: bool):
    Om, Ox1, knu, G, G1 = (C[n] for n in ("Omega_bar", "Omega_x1_bar", "k_nu_bar", "Gamma_bar", "Gamma1_bar"))
    ec = c.exp()
    out = {
        "eq:V1_pbc_final_bound": (c / 2, lambda V, e: e**2 * G**2 * ec + 8 * Om**2 * ec * V),
        "eq:V3_pbc_final_bound": (c * 3 / 2, lambda V, e: c * 0),  # -2cV₃ ≤ -(c/2)V₃: 2c - c/2 to spare
    }
    if derived:
        out["eq:wx0_pbc_final_bound"] = (c / 16, lambda V, e: ec * V * (4 * e**2 * G1**2 + 2 * Om**2))
        out["eq:V2_pbc_final_bound"] = (c / 2, lambda V, e: 4 * ec * (e**2 * G**2 + 2 * V * (knu**2 + Ox1**2)))
    else:
        out["eq:wx0_pbc_final_bound"] = (c / 16, lambda V, e: 2 * ec * e**2 * V * (2 + Om**2))
        out["eq:V2_pbc_final_bound"] = (c / 2, lambda V, e: 4 * ec * (e**2 * G**2 + 2 * V * (knu**2 + Om**2)))
    return out


def wx0_corrected(C, c):
    """The re-derived w_x(0)² bracket of Lemma 8, ``slack(V, ε) = c/16 - e^c V(4ε²Γ̄₁² + 2Ω̄²)``
    (Arb; ≥ 0 is what the proof needs)."""
    Om, G1 = C["Omega_bar"], C["Gamma1_bar"]
    ec = c.exp()
    return lambda V, e: c / 16 - ec * V * (4 * e**2 * G1**2 + 2 * Om**2)


def repaired_eps_star(C, c):
    """``(ε_w, ε*_rep)`` at V = R₀, in Arb: ε_w = √[(c/16 - 2e^cΩ̄²R₀)/(4e^cΓ̄₁²R₀)], the largest ε
    for which the re-derived w_x(0)² bracket holds at V = R₀ (None if c/16 ≤ 2e^cΩ̄²R₀: then no
    ε > 0 does, and R₀ itself must shrink), and ε*_rep = min(ε*, ε_w), the ε* repaired for
    this bracket (the other brackets decrease in ε, so they still hold at it).  Both are
    returned as exact numbers just below the true value (lower end of the ball × (1 - 2⁻⁶⁰)),
    so that the bracket is ≥ 0 *at* them, not only in the limit."""
    Om, G1, R0, es = C["Omega_bar"], C["Gamma1_bar"], C["R0"], C["eps_star"]
    ec = c.exp()
    num = c / 16 - 2 * ec * Om**2 * R0
    if not num > 0:
        return None, None
    ew = (num / (4 * ec * G1**2 * R0)).sqrt()
    ew = ew.lower() * (1 - flint.arb(2) ** -60)
    rep = ew if ew < es.lower() else es.lower() * (1 - flint.arb(2) ** -60)
    return ew, rep


def wx0_diagnostics(C, c) -> dict:
    """The numbers behind the w_x(0)² finding of Lemma 8 at one object (see module docstring);
    slacks at V = R₀, ε = ε* (the closed corner; the bracket is continuous)."""
    Om, G1, R0, es = C["Omega_bar"], C["Gamma1_bar"], C["R0"], C["eps_star"]
    ec = c.exp()
    V, e = R0, es
    out = {
        "slack_printed": (c / 16 - 2 * ec * e**2 * V * (2 + Om**2)).str(5),
        "slack_rederived": wx0_corrected(C, c)(V, e).str(5),
        "slack_Gamma1_only": (c / 16 - ec * V * (4 * e**2 * G1**2 + 2 * e**2 * Om**2)).str(5),
        "slack_eps2_placement_only": (c / 16 - ec * V * (4 * e**2 + 2 * Om**2)).str(5),
        # the re-derived bracket at ε → ε* holds for V below this (it decreases in V)
        "V_max_over_R0": float(((c / 16) / (ec * (4 * e**2 * G1**2 + 2 * Om**2)) / R0).mid()),
    }
    ew, rep = repaired_eps_star(C, c)
    out["eps_w_over_eps_star"] = float((ew / es).mid()) if ew is not None else None
    out["repaired_eps_star"] = rep.str(15, radius=False) if rep is not None else None
    out["log10_repaired_eps_star"] = log10_of(rep) if rep is not None else None
    out["repair_needed"] = bool(rep is not None and rep < es.lower())
    return out


def _decide(allowed, used_fn, R0, eps_star, where):
    """Worst sample over the (V, ε) grid; PASS iff every slack ball is > 0."""
    worst, verdict, n = None, Verdict.PASS, 0
    for q in V_FRACTIONS:
        V = R0 * q / 4
        for f in EPS_FRACTIONS:
            e = eps_star * (1 - flint.arb(2) ** -30) if f == "open" else eps_star * flint.arb(f)
            used = used_fn(V, e)
            slack = allowed - used
            n += 1
            v = Verdict.PASS if slack > 0 else (Verdict.FAIL if slack < 0 else Verdict.UNDECIDED)
            lr = log10_of(used) - log10_of(allowed) if used > 0 else -1e300
            key = (v is Verdict.FAIL, v is Verdict.UNDECIDED, lr)
            if worst is None or key > worst[0]:
                worst = (key, V, e, used, slack, v)
            if v is Verdict.FAIL or (v is Verdict.UNDECIDED and verdict is Verdict.PASS):
                verdict = v
    _, V, e, used, slack, _ = worst
    corner = allowed - used_fn(R0, eps_star)
    w = dict(where)
    w.update(V_over_R0=float((V / R0).mid()) if R0 > 0 else 0.0, eps_over_eps_star=float((e / eps_star).mid()),
             slack=slack.str(5), slack_at_closed_corner=corner.str(5),
             R0=quantity_json(R0), eps_star=quantity_json(eps_star))
    if used > 0:
        lt = log10_of(used) - log10_of(allowed)
        tight = 10.0**lt if lt > -300 else 0.0
    else:
        lt, tight = None, 0.0
    d = Decision(verdict, tight, (), float(used.mid()) if used.is_finite() else float("inf"),
                 float(used.rad()), float(allowed.mid()), lt)
    return d, w, n


# abstract bound vectors (B̆, B_ν) beside the plants: the brackets depend on nothing else
ABSTRACT = (("abstract B̆ = (0.1, 0.1, 0.1, 0.1), B_ν = 100", (0.1, 0.1, 0.1, 0.1), 100.0),
            ("abstract B̆ = (1, 1, 1, 1), B_ν = 10", (1.0, 1.0, 1.0, 1.0), 10.0))


def _objects(quick):
    from workbench.constants import constants

    for case in cases(quick):
        yield case.name, bounds_of(case, quick).upper, (lambda ap, v, c, case=case: constants_of(case, quick, ap, v, c))
    for name, b, B_nu in ABSTRACT:
        yield name, b, (lambda ap, v, c, b=b, B_nu=B_nu: constants(ap, c, b, B_nu, v))


def check(quick: bool = False) -> list[Claim]:
    cs = [1.0] if quick else [1.0, 3.0]
    groups: dict[tuple, list] = {}
    order = []
    with arb_precision(256):
        for name, bvec, engine in _objects(quick):
            Bb, _, Bbx, _ = (flint.arb(b) for b in bvec)
            for cval in cs:
                c = flint.arb(cval)
                runs = [("full-kernel", "printed", None), ("gain-only", "printed", False),
                        ("gain-only", "printed", True), ("gain-only", "corrected", True)]
                for approach, variant, derived in runs:
                    r = engine(approach, variant, cval)
                    if not r.ok:
                        continue
                    C = r.balls
                    brackets = _full(C, Bb, Bbx, c) if approach == "full-kernel" else _gain(C, c, derived)
                    for label, (allowed, fn) in brackets.items():
                        tag = ("brackets as printed" if not derived else "re-derived brackets (errata)")
                        key = (label, approach, variant, tag if approach == "gain-only" else "")
                        if key not in groups:
                            order.append(key)
                        where = {"plant": name, "c": cval, "constants": f"{approach} {variant}"}
                        if label == "eq:wx0_pbc_final_bound" and derived and variant == "printed":
                            where.update(wx0_diagnostics(C, c))
                        groups.setdefault(key, []).append(_decide(allowed, fn, C["R0"], C["eps_star"], where))
    out = []
    for key in order:
        label, approach, variant, tag = key
        lemma = L4 if approach == "full-kernel" else L8
        stmt = (f"bracket of {label} has the needed sign ∀ V ∈ [0,R₀], ε ∈ (0,ε*) at the {variant} constants"
                + (f" ({tag})" if tag else ""))
        evaluated = "corrected" if variant == "corrected" else ("re-derived" if "re-derived" in tag else "printed")
        hyp = ((L4_HYP if approach == "full-kernel" else L8_HYP)
               + f"; c ∈ {{{', '.join(f'{x:g}' for x in cs)}}}: satisfied at every grid point")
        out += grouped(label, lemma, stmt, groups[key],
                       "Arb at 256 bits; measured = subtracted terms, bound = what the bracket may lose; "
                       "grid V/R₀ ∈ {0,¼,½,¾,1} × ε/ε* ∈ {1e-3,½,0.9,1-2⁻³⁰} (brackets are monotone); a bracket "
                       "is a proof step: a negative one means the proof's choice of ε* / R₀ does not go through "
                       "there, not that the lemma's conclusion fails",
                       id=f"{label}:{approach}:{variant}" + (":derived" if "re-derived" in tag else ""),
                       evaluated=evaluated, role="proof step", hypotheses=hyp)
    return out
