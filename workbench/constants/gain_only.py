r"""Gain-only approach: the constants of Theorem 5 (Lemmas 7, 8, 9, 10), as sympy; c ≥ 1.

Transcribed from Section "A Gain-Only Approach to Approximate Gain Scheduling":

    k̄     = B_β e^{B_β}                                             eq:bar_k_def
    l̄     = k̄ e^{k̄},   l̄_ν = k̄_ν (1 + l̄) e^{k̄}                      eq:regular_lbar_def, eq:regular_lbar_nu_def
    α, k̄_ν, k̄_xν as in Lemma 4                                     eq:def_alpha, eq:k_nu_lyap
    Ω̄ = k̄_ν(1+l̄),  Ω̄_x1 = k̄_ν l̄ + k̄_xν(1+l̄),  Γ̄ = 1+l̄,  Γ̄₁ = 1 + l̄ + l̄_ν + Ω̄(1+l̄)
    R₁ = c e^{-c} / (32 Ω̄²)
    ε₁ = e^{-c/2} √(c/2 - 8Ω̄² e^c R₁) / Γ̄
    ε₂ = min(ε₁, e^{-c/2} √(c / (32 R₁ (2 + Ω̄²))))
    R₂ = min(R₁, c e^{-c} / (32 (k̄_ν² + Ω̄_x1²)))
    ε* = min(ε₂, e^{-c/2} √(c/2 - 8 e^c R₂ (k̄_ν² + Ω̄_x1²)) / (2Γ̄))    eq:epsilon_start_pbc
    R₀ = min(R₂, B_ν²/8)                                             eq:R0_pbc_def
    Ψ₀ = 2 e^{-c} R₀ / c                                             proof of Lemma 9
    k̄_x = B_βx(1 + k̄) + B_β k̄,  l̄_x = k̄_x + l̄ k̄ + k̄_x l̄            Lemma 10
    δ = 6 + 4k̄² + 4k̄_x²,  ρ = 6 + 4l̄² + 4l̄²  (printed; valid)       Lemma 10
    Ω₀ = min(B_ν², Ψ₀/δ),  M = ρ δ c e^c  (printed)                   proof of Theorem 5

Variants
--------
``printed``: as typeset.  ``corrected`` (see ``errata``):

* ρ is kept as printed, 6 + 4l̄² + 4l̄² (Lemma 10, `lemma:equiv_norm_target_base_pbc`): it is
  valid, since u_x = w_x + l(x)w(0) + ∫₀ˣ l(x-y)w_x(y)dy and the gain-only Ψ contains w(0)²,
  so Ω(u) ≤ (3 + 3l̄²)Ψ(w); l̄_x, defined there, is not needed (an earlier reading replaced
  ρ by 6 + 4l̄² + 4l̄_x², valid but 8.9 decades looser on the paper's plant; see ``errata``);
* M = 4 ρ δ c e^c (Lemma 9 gives Ψ(t) ≤ 4ce^c Ψ(0) e^{-ct/2}; the printed M drops the 4);
* ε₂ from the w_x(0,t)² bracket re-derived: bounding w_x(1,t)² from
  |w_x(1)| ≤ εΓ̄‖w_x‖ + εΓ̄₁|w_x(0)|‖w‖ + Ω̄|w_x(0)|‖w‖ gives in eq. `I21_bound_pbc` the
  term 4ε²Γ̄₁² w_x²(0)V₁ (printed without Γ̄₁²), so the bracket of eq.
  `wx0_pbc_final_bound` is c/16 - e^c V (4ε²Γ̄₁² + 2Ω̄²), not c/16 - 2e^cε²V(2+Ω̄²).
  With V ≤ R₂ it is ≥ 0 iff ε ≤ √[(c/16 - 2e^cΩ̄²R₂) / (4e^cΓ̄₁²R₂)], so the corrected
  ε₂ := min(ε₁, that) is computed after R₂ (it needs c/16 - 2e^cΩ̄²R₂ > 0, i.e. R₂ < R₁).

``tightened``: the corrected chain with the exact identities l = -β (so l̄ = B_β,
l̄_ν = B_βν, l̄_x = B_βx instead of Lemma 7's k̄e^{k̄}, ...), Lemma 1's α_ν = max(B_β, B_βν)
for k̄_ν, and, given a plant, min(a-priori, measured sup) for every kernel bound.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from ..errors import InputError
from .chain import SUP, Chain, Step, B_beta, B_beta_nu, B_beta_x, B_beta_xnu, B_nu, c, sym
from .full_kernel import _k_nu_formula, _k_xnu_formula

E = sp.exp

k_bar = sym(r"\bar{k}")
l_bar = sym(r"\bar{l}")
alpha = sym(r"\alpha")
alpha_nu = sym(r"\alpha_{\nu}")
k_nu_bar = sym(r"\bar{k}_{\nu}")
l_nu_bar = sym(r"\bar{l}_{\nu}")
k_xnu_bar = sym(r"\bar{k}_{x\nu}")
Om = sym(r"\bar{\Omega}")
Om_x1 = sym(r"\bar{\Omega}_{x1}")
Gam = sym(r"\bar{\Gamma}")
Gam1 = sym(r"\bar{\Gamma}_{1}")
R1 = sym(r"R_{1}")
eps1 = sym(r"\epsilon_{1}")
eps2 = sym(r"\epsilon_{2}")
R2 = sym(r"R_{2}")
eps_star = sym(r"\epsilon^{*}")
R0 = sym(r"R_{0}")
Psi0 = sym(r"\Psi_{0}")
k_x_bar = sym(r"\bar{k}_{x}")
l_x_bar = sym(r"\bar{l}_{x}")
delta = sym(r"\delta")
rho = sym(r"\rho")
Omega0 = sym(r"\Omega_{0}")
M = sym(r"M")

APPROACH = "gain-only"
LEMMA8 = "lemma:lyap_loc_estimate_pbc"


@lru_cache(maxsize=None)
def chain(variant: str, with_sups: bool = False) -> Chain:
    """The ordered steps of Theorem 5's constants for ``variant`` (see module docstring)."""
    if variant not in ("printed", "corrected", "tightened"):
        raise InputError(f"variant must be printed, corrected or tightened, got {variant!r}")
    tight = variant == "tightened"
    fixed = variant in ("corrected", "tightened")
    if with_sups and not tight:
        raise InputError("measured sups are only used by the 'tightened' variant")
    S = SUP

    def m(expr, name):
        return sp.Min(expr, S[name]) if with_sups else expr

    steps: list[Step] = []
    add = steps.append
    add(Step("k_bar", k_bar, m(B_beta * E(B_beta), "k"), "eq:bar_k_def", "k̄ = B_β e^{B_β} (Lemma 1, eq:k_bound at x = 1)"))
    if tight:
        add(Step("l_bar", l_bar, m(B_beta, "l"), "eq:regular_lbar_def", "tightened: l = -β exactly, so sup|l| ≤ B_β"))
    else:
        add(Step("l_bar", l_bar, k_bar * E(k_bar), "eq:regular_lbar_def", "l̄ = k̄ e^{k̄} (Lemma 7 `lemma_l_bound`)"))
    add(Step("alpha", alpha, sp.Max(B_beta, B_beta_x, B_beta_nu, B_beta_xnu), "eq:def_alpha", "α = max of the four β-bounds"))
    if tight:
        add(Step("alpha_nu", alpha_nu, sp.Max(B_beta, B_beta_nu), "eq:knu_bound_1", "α_ν = max(B_β, B_βν) (Lemma 1)"))
        add(Step("k_nu_bar", k_nu_bar, m(_k_nu_formula(alpha_nu), "k_nu"), "eq:knu_bound_1",
                 "sup|k_ν| ≤ α_ν e^{α_ν}(1+α_ν)" + (" or the measured sup" if with_sups else "")))
        add(Step("l_nu_bar", l_nu_bar, m(B_beta_nu, "l_nu"), "eq:regular_lbar_nu_def",
                 "tightened: l_ν = -β_ν exactly, so sup|l_ν| ≤ B_βν"))
    else:
        add(Step("k_nu_bar", k_nu_bar, _k_nu_formula(alpha), "eq:k_nu_lyap", "k̄_ν = α e^α (1+α)"))
        add(Step("l_nu_bar", l_nu_bar, k_nu_bar * (1 + l_bar) * E(k_bar), "eq:regular_lbar_nu_def",
                 "l̄_ν = k̄_ν (1+l̄) e^{k̄} (Lemma 7 `lemma_l_bound`)"))
    add(Step("k_xnu_bar", k_xnu_bar, m(_k_xnu_formula(alpha), "k_xnu"), "eq:k_nu_x_bound",
             "k̄_xν = α e^α (1+2α) + α² e^α (α+1)"))
    add(Step("Omega_bar", Om, k_nu_bar * (1 + l_bar), "eq:omega_pbc_bound", "Ω̄ = k̄_ν (1+l̄)"))
    add(Step("Omega_x1_bar", Om_x1, k_nu_bar * l_bar + k_xnu_bar * (1 + l_bar), "eq:omegax_pbc_bound",
             "Ω̄_x1 = k̄_ν l̄ + k̄_xν (1+l̄)"))
    add(Step("Gamma_bar", Gam, 1 + l_bar, "eq:gamma_bound", "Γ̄ = 1 + l̄"))
    add(Step("Gamma1_bar", Gam1, 1 + l_bar + l_nu_bar + Om * (1 + l_bar), "eq:gammat_bound",
             "Γ̄₁ = 1 + l̄ + l̄_ν + Ω̄(1+l̄)"))
    add(Step("R1", R1, c * E(-c) / (32 * Om**2), LEMMA8, "R₁ = c e^{-c}/(32Ω̄²) (for eq:V1_pbc_final_bound)"))
    num1 = c / 2 - 8 * Om**2 * E(c) * R1
    add(Step("eps1", eps1, E(-c / 2) / Gam * sp.sqrt(num1), LEMMA8,
             "ε₁: makes the V₁ bracket of eq:V1_pbc_final_bound ≥ c/2",
             requires=((num1, "c/2 - 8 Ω̄² e^c R₁ > 0 (radicand of ε₁)"),)))
    r2 = sp.Min(R1, c * E(-c) / (32 * (k_nu_bar**2 + Om_x1**2)))
    r2_step = Step("R2", R2, r2, LEMMA8, "R₂ = min(R₁, c e^{-c}/(32(k̄_ν²+Ω̄_x1²)))")
    if fixed:
        add(r2_step)
        num = c / 16 - 2 * E(c) * Om**2 * R2
        add(Step("eps2", eps2, sp.Min(eps1, sp.sqrt(num / (4 * E(c) * Gam1**2 * R2))), "eq:wx0_pbc_final_bound",
                 "corrected ε₂: makes c/16 - e^c V(4ε²Γ̄₁² + 2Ω̄²) ≥ 0 for V ≤ R₂ (errata: eq:I21_bound_pbc)",
                 requires=((num, "c/16 - 2 e^c Ω̄² R₂ > 0 (corrected w_x(0)² bracket, needs R₂ < R₁)"),)))
    else:
        add(Step("eps2", eps2, sp.Min(eps1, E(-c / 2) * sp.sqrt(c / (32 * R1 * (2 + Om**2)))), LEMMA8,
                 "ε₂: makes the printed w_x(0)² bracket of eq:wx0_pbc_final_bound ≥ 0"))
        add(r2_step)
    num3 = c / 2 - 8 * E(c) * R2 * (k_nu_bar**2 + Om_x1**2)
    add(Step("eps_star", eps_star, sp.Min(eps2, E(-c / 2) / (2 * Gam) * sp.sqrt(num3)), "eq:epsilon_start_pbc",
             "ε*: makes the V₂ bracket of eq:V2_pbc_final_bound ≥ c/2",
             requires=((num3, "c/2 - 8 e^c R₂ (k̄_ν²+Ω̄_x1²) > 0 (radicand of eq:epsilon_start_pbc)"),)))
    add(Step("R0", R0, sp.Min(R2, B_nu**2 / 8), "eq:R0_pbc_def", "R₀ = min(R₂, B_ν²/8)"))
    add(Step("Psi0", Psi0, 2 * E(-c) * R0 / c, "lemma:loc_exp_stability_target_pbc", "Ψ₀ = 2 e^{-c} R₀ / c (proof of Lemma 9)"))
    add(Step("k_x_bar", k_x_bar, m(B_beta_x * (1 + k_bar) + B_beta * k_bar, "k_x"), "lemma:equiv_norm_target_base_pbc",
             "k̄_x = B_βx(1+k̄) + B_β k̄ (Lemma 10 `lemma:equiv_norm_target_base_pbc`)"))
    if tight:
        add(Step("l_x_bar", l_x_bar, B_beta_x, "lemma:equiv_norm_target_base_pbc", "tightened: l_x = -β_x exactly, so sup|l_x| ≤ B_βx"))
    else:
        add(Step("l_x_bar", l_x_bar, k_x_bar + l_bar * k_bar + k_x_bar * l_bar, "lemma:equiv_norm_target_base_pbc",
                 "l̄_x = k̄_x + l̄ k̄ + k̄_x l̄ (Lemma 10 `lemma:equiv_norm_target_base_pbc`)"))
    add(Step("delta", delta, 6 + 4 * k_bar**2 + 4 * k_x_bar**2, "lemma:equiv_norm_target_base_pbc", "δ = 6 + 4k̄² + 4k̄_x²"))
    # ρ is valid as printed in every variant: u_x = w_x + l(x)w(0) + ∫₀ˣ l(x-y)w_x(y)dy and the
    # gain-only Ψ contains w(0)², so Ω(u) ≤ (3 + 3l̄²)Ψ(w) ≤ (6 + 8l̄²)Ψ(w); no l̄_x is needed
    # (errata: the former corrected 6 + 4l̄² + 4l̄_x² was valid but 8.9 decades looser; checked
    # on states by proofs_numeric.lemma6_10_norms).
    add(Step("rho", rho, 6 + 4 * l_bar**2 + 4 * l_bar**2, "lemma:equiv_norm_target_base_pbc",
             "ρ = 6 + 4l̄² + 4l̄² (as printed, valid: Ω(u) ≤ (3+3l̄²)Ψ(w) via u_x = w_x + l(x)w(0) + l∗w_x)"))
    add(Step("Omega0", Omega0, sp.Min(B_nu**2, Psi0 / delta), "theorem:loc_stability_base_exact_k",
             "Ω₀ = min(B_ν², Ψ₀/δ) (proof of Theorem 5)"))
    mm = 4 * rho * delta * c * E(c) if fixed else rho * delta * c * E(c)
    add(Step("M", M, mm, "theorem:loc_stability_base_exact_k",
             "M = 4ρδce^c (corrected)" if fixed else "M = ρδce^c (as printed)"))
    notes = ("requires c ≥ 1 (Lemma 8 `lemma:lyap_loc_estimate_pbc`)",)
    return Chain(APPROACH, variant, with_sups, tuple(steps), notes)
