r"""Lemmas 6 (`lemma:equiv_norm_target_base`) and 10 (`lemma:equiv_norm_target_base_pbc`):
the norm equivalences between plant and target states,

    Ψ(w) ≤ δ Ω(u)     eq:psi_bound,  eq:psi_bound_pbc
    Ω(u) ≤ ρ Ψ(w)     eq:omega_norm_bound, eq:omega_norm_bound_pbc

Lemma 6 (full-kernel): w = u - k̂∗u with k̂ = k + k̃, ‖k̃‖_∞, ‖k̃_x‖_∞ ≤ ε = 1 (the constants
are evaluated at ε = 1), Ψ = ‖w‖² + ‖w_x‖², and w(1) = 0 for the second inequality (the
target boundary condition the proof uses via w(0)² ≤ Ψ(w), eq:u2_0_bound).
Lemma 10 (gain-only): w = u - k∗u, u = w + l∗w with the exact kernels, Ψ = w(0)² + ‖w‖² + ‖w_x‖².

Measured: for each ν on a grid of [-B_ν, B_ν], the sup of the ratio over all states (top
generalized eigenvalue, ``_norms``; its eigenvector is an actual state with w(0) = ν after
scaling) and the ratios on seeded random smooth states; grids N and 2N, error = their
difference.  Bounds: δ, ρ of the constants engine (printed variant, Arb balls).

The disputed erratum (gain-only ρ).  Differentiating u = w + ∫₀ˣ l(s) w(x-s) ds gives

    u_x = w_x + l(x) w(0) + ∫₀ˣ l(x-y) w_x(y) dy,

so with |l| ≤ l̄, Cauchy–Schwarz and (a+b+c)² ≤ 3(a²+b²+c²):
‖u‖² ≤ 2(1+l̄²)‖w‖², ‖u_x‖² ≤ 3‖w_x‖² + 3l̄² w(0)² + 3l̄²‖w_x‖², u(0) = w(0), hence

    Ω(u) ≤ (3 + 3l̄²) Ψ(w)        (w(0)² is part of the gain-only Ψ; no l_x is needed)

and the printed ρ = 6 + 4l̄² + 4l̄² = 6 + 8l̄² ≥ 3 + 3l̄² is valid as printed.  Three
extra claims test this on states, with l̄ = sup|l| = B_β (l = -β exactly): the printed
formula, the derived 3 + 3l̄², and the `corrected` chain's former 6 + 4l̄² + 4l̄_x².
"""

from __future__ import annotations

import flint
import numpy as np

from workbench import kernels

from . import Claim, cite, decide_ball, grouped
from ._common import SEED, bounds_of, cases, constants_of
from ._norms import ratios, state_ratios

L6 = cite("lemma:equiv_norm_target_base")
L10 = cite("lemma:equiv_norm_target_base_pbc")
HYP_FULL = ("|u(0)| ≤ B_ν (every state has w(0) = u(0) = ν on a grid of [-B_ν,B_ν]), ‖k̃‖_∞, ‖k̃_x‖_∞ ≤ ε = 1 "
            "(δ, ρ taken at ε = 1 as the proof does), w(1) = 0 for ρ: satisfied")
HYP_PBC = ("|u(0)| ≤ B_ν (every state has w(0) = u(0) = ν on a grid of [-B_ν,B_ν]), exact kernels k, l: satisfied")


def _states(rng, N, nu, count, w1_zero):
    x = np.arange(N + 1) / N
    out = []
    for _ in range(count):
        j = np.arange(1, 7)
        c = rng.normal(size=6) / j**1.5
        s = np.cos(np.pi * np.outer(x, j)) @ c + rng.normal() * x
        if w1_zero:
            s = s - s[-1] * x
        if nu != 0.0 and abs(s[0]) > 1e-8:
            s = s * (nu / s[0])
        else:
            s = s - s[0] * (1 - x)
        out.append(s)
    return np.array(out)


def _perturbations(rng, count):
    """k̃(x) = ε a cos(ωx + φ) with ε = 1 and a = 1/max(1, ω): |k̃|, |k̃_x| ≤ 1."""
    out = [lambda x: 0.0 * x]
    for _ in range(count):
        om, ph = rng.uniform(0.5, 12), rng.uniform(0, 2 * np.pi)
        a = 1.0 / max(1.0, om)
        out.append(lambda x, om=om, ph=ph, a=a: a * np.cos(om * x + ph))
    return out


def _measure(case, quick, gain_only, rng):
    """Per ν: (delta ratio, rho ratio, errors, where) maxima over states and perturbations."""
    N = 64 if quick else 128
    nnu = 5 if quick else 11
    nus = np.linspace(-case.B_nu, case.B_nu, nnu)
    perts = [lambda x: 0.0 * x] if gain_only else _perturbations(rng, 1 if quick else 3)
    best = {"delta": (-1.0, 0.0, {}), "rho": (-1.0, 0.0, {})}
    count = 0
    for nu in nus:
        sols = {m: kernels.solve_kernel(case.plant, [nu], m, method="fft", quantities=("k",)).k[0] for m in (N, 2 * N)}
        for pi, pert in enumerate(perts):
            res = {}
            for m in (N, 2 * N):
                x = np.arange(m + 1) / m
                k = sols[m] + pert(x)
                d, r, _, _ = ratios(k, 1.0 / m, gain_only=gain_only)
                st = _states(np.random.default_rng(SEED + 7), m, float(nu), 4 if quick else 16, not gain_only)
                sd, sr = state_ratios(k, 1.0 / m, st, gain_only=gain_only)
                res[m] = (d, r, float(np.max(sd)), float(np.max(sr)))
                count += 1 + st.shape[0]
            for key, i in (("delta", 0), ("rho", 1)):
                val, err = res[2 * N][i], abs(res[2 * N][i] - res[N][i])
                if val > best[key][0]:
                    best[key] = (val, err, {"plant": case.name, "nu": float(nu),
                                            "perturbation": pi, "worst_random_state": res[2 * N][i + 2]})
    return best, count


def _ball(case, quick, approach, name):
    r = constants_of(case, quick, approach)
    return r.ball(name) if name in r.balls else None


def check(quick: bool = False) -> list[Claim]:
    rng = np.random.default_rng(SEED + 6)
    groups: dict[str, list] = {}
    extra = {"printed_sharp": [], "derived": [], "former_corrected": []}
    for case in cases(quick):
        B, Bnu, Bx, Bxnu = bounds_of(case, quick).upper
        for approach, gain in (("full-kernel", False), ("gain-only", True)):
            best, count = _measure(case, quick, gain, rng)
            for key, label in (("delta", "eq:psi_bound"), ("rho", "eq:omega_norm_bound")):
                ball = _ball(case, quick, approach, key)
                if ball is None:
                    continue
                val, err, where = best[key]
                lab = label + ("_pbc" if gain else "")
                groups.setdefault(lab, []).append((decide_ball(val, err, ball), where, count))
            if gain:  # the disputed erratum: ρ with the exact l̄ = sup|l| = B_β
                val, err, where = best["rho"]
                lb = flint.arb(B)
                # k̄_x, l̄_x of Lemma 10 with k̄ = B_β e^{B_β}, l̄ = B_β (the former corrected ρ's l̄_x)
                kb = lb * lb.exp()
                kxb = flint.arb(Bx) * (1 + kb) + lb * kb
                lxb = kxb + lb * kb + kxb * lb
                for key, bound in (("printed_sharp", 6 + 8 * lb**2), ("derived", 3 + 3 * lb**2),
                                   ("former_corrected", 6 + 4 * lb**2 + 4 * lxb**2)):
                    extra[key].append((decide_ball(val, err, bound), dict(where), count))
    stmts = {
        "eq:psi_bound": (L6, "Ψ(w) ≤ δ Ω(u), w = u - k̂∗u, ‖k̃‖,‖k̃_x‖ ≤ 1 (δ = 6 + 4k̄² + 4k̄_x², printed)"),
        "eq:omega_norm_bound": (L6, "Ω(u) ≤ ρ Ψ(w) for w(1) = 0 (ρ = 7 + 4l̄² + 4l̄_x², printed)"),
        "eq:psi_bound_pbc": (L10, "Ψ(w) ≤ δ Ω(u), gain-only Ψ with w(0)² (δ = 6 + 4k̄² + 4k̄_x², printed)"),
        "eq:omega_norm_bound_pbc": (L10, "Ω(u) ≤ ρ Ψ(w), gain-only (ρ = 6 + 8l̄², l̄ = k̄e^{k̄}, printed)"),
    }
    note = ("sup over all states per ν (generalized eigenvalue; the maximiser is a state with w(0) = ν) and "
            "seeded random smooth states; grids N, 2N, error = their difference")
    out = []
    for lab, decs in groups.items():
        lemma, stmt = stmts[lab]
        out += grouped(lab, lemma, stmt, decs, note, id=lab + ":printed", evaluated="printed", role="conclusion",
                       hypotheses=HYP_PBC if lab.endswith("_pbc") else HYP_FULL)
    out += grouped("eq:omega_norm_bound_pbc", L10, "Ω(u) ≤ (6 + 8l̄²) Ψ(w) with the exact l̄ = sup|l| = B_β "
                   "(printed formula, sharpest l̄)", extra["printed_sharp"],
                   "erratum check: the printed ρ needs no l̄_x; " + note, id="eq:omega_norm_bound_pbc:printed-sharp-lbar",
                   evaluated="re-derived", role="conclusion", hypotheses=HYP_PBC)
    out += grouped("eq:omega_norm_bound_pbc", L10, "Ω(u) ≤ (3 + 3l̄²) Ψ(w), l̄ = B_β (derived: u_x = w_x + l(x)w(0) "
                   "+ l∗w_x)", extra["derived"], "derivation in the module docstring; the paper's own route (\"adapt the proof "
                   "of Lemma 6\") goes through l̄_x, which Lemma 10 defines and never uses: the printed ρ stands, but "
                   "the printed proof does not show it; this re-derivation does. " + note,
                   id="eq:omega_norm_bound_pbc:derived", evaluated="re-derived", role="proof step", hypotheses=HYP_PBC)
    out += grouped("eq:omega_norm_bound_pbc", L10, "Ω(u) ≤ (6 + 4l̄² + 4l̄_x²) Ψ(w), l̄ = B_β (the former "
                   "`corrected` ρ: valid, only looser)", extra["former_corrected"], note,
                   id="eq:omega_norm_bound_pbc:former-corrected", evaluated="re-derived", role="conclusion",
                   hypotheses=HYP_PBC)
    return out
