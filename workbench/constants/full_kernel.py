r"""Full-kernel approach: the constants of Theorem 3 (Lemmas 1, 3, 4, 5, 6), as sympy.

Transcribed from Section "H_1 Lyapunov Analysis of Perturbed Target System" and
Section "Local Stability in Original Plant Variable".  As the paper does (after
eq. `V2_final_bound`), ε is restricted to (0, 1] and every ε-dependent bound
(δ̄, δ̄_x, l̄, Ω̄, Ω̄_x1, Ω̄_x2, k̄, k̄_x, δ, ρ) is evaluated at ε = 1.

    α      = max(B_β, B_βx, B_βν, B_βxν)                           eq:def_alpha
    k̄_ν    = α e^α (1 + α)                                          eq:k_nu_lyap
    k̄_xν   = α e^α (1 + 2α) + α² e^α (α + 1)                        eq:k_nu_x_bound (x = 1)
    δ̄      = ε(1 + B_β),  δ̄_x = ε(1 + B_β + B_βx)                  eq:delta_bound, eq:delta_x_bound
    l̄      = (B_β + δ̄) e^{δ̄}                                       eq:knux_lyap
    Ω̄      = (k̄_ν + ε)(l̄ + 1),  Ω̄_x1 = l̄(k̄_ν+ε) + (1+l̄)(k̄_xν+ε),  Ω̄_x2 = k̄_ν + ε
    β₂(V)  = e^c Ω̄² V + e^c V Ω̄² (1 + B_β + √(2V) Ω̄)²               eq:beta_2_def
    R₁     = β₂⁻¹(1/8)
    ε₁     = min(1, [2 + 4e^c(1 + (1 + B_β + √(2R₁)Ω̄)²)]^{-1/2})     eq:eps_1
    R₂     = min(R₁, c e^{-c} / (32 Ω̄²))
    ε₂     = min(ε₁, √[(c/2 - 8e^cΩ̄²R₂) / (8Ω̄²e^cR₂ + 4(1+B_β)²(e^c-1)/c)])   eq:eps_2
    R₃     = min(R₂, c e^{-c} / (64 (Ω̄_x1² + Ω̄_x2²)))
    ε*     = min(ε₂, √[(c²/2 - 16 c e^c (Ω̄_x1²+Ω̄_x2²) R₃)/(e^c - 1)] / (2(1+B_β+B_βx)))  eq:eps_star
    R₀     = min(R₃, B_ν²/2)                                        eq:R0_def
    Ψ₀     = 2 e^{-c} R₀                                            eq:Psi_0_def
    k̄      = ε + B_β e^{B_β},  k̄_x = ε + B_βx + B_β² e^{B_β} + B_βx B_β e^{B_β}   eq:khat_bound, eq:khat_x_bound
    δ      = 6 + 4k̄² + 4k̄_x²                                        Lemma 6 (lemma:equiv_norm_target_base)
    l̄_x    = k̄_x + k̄ l̄ + k̄_x l̄                                     eq:lhat_x_bound
    ρ      = 7 + 4 l̄² + 4 l̄_x²                                      eq:rho_def
    Ω₀     = min(Ψ₀/δ, B_ν²),   M = ρ e^c δ                         proof of Theorem 3

R₁: with y := √(2V) Ω̄ and a := 1 + B_β, β₂(V) = 1/8 is y²(1 + (a+y)²) = e^{-c}/4, whose
unique positive root is the fixed point of the decreasing contraction
F(y) = e^{-c/2} / (2√(1 + (a+y)²)) (|F'| ≤ e^{-c/2}/2 < 1), bracketed by
hi = e^{-c/2}/(2√(1+a²)) and lo = F(hi); then R₁ = y²/(2Ω̄²).  ``beta2_R1`` evaluates
β₂(R₁), which must enclose 1/8 (a built-in check of the root).

Variants
--------
``printed``: as typeset.  ``corrected``: identical values — no value-changing slip was
found in this chain (the typesetting slips are listed in ``errata``).  ``tightened``:
the same chain with each a-priori kernel bound replaced by a sharper valid one:
k̄_ν from Lemma 1's own α_ν = max(B_β, B_βν) (eq. `knu_bound_1`) instead of α; the
inverse-kernel bound l̂_x from eq. `lhat_delta` (l̂ = -β + δ + δ∗l̂ ⇒
|l̂_x| ≤ B_βx + δ̄_x + δ̄ l̄ + δ̄_x l̄) when smaller than eq. `lhat_x_bound`; and, given a
plant, min(a-priori, measured sup) for sup|k|, sup|k_ν|, sup|k_x|, sup|k_xν|, sup|l| (= B_β).
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from ..errors import InputError
from .chain import SUP, Chain, Step, B_beta, B_beta_nu, B_beta_x, B_beta_xnu, B_nu, c, sym

E = sp.exp
ONE = sp.Integer(1)
eps = ONE  # the paper evaluates every ε-dependent bound at ε = 1

alpha = sym(r"\alpha")
alpha_nu = sym(r"\alpha_{\nu}")
k_nu_bar = sym(r"\bar{k}_{\nu}")
k_xnu_bar = sym(r"\bar{k}_{x\nu}")
delta_bar = sym(r"\bar{\delta}")
delta_x_bar = sym(r"\bar{\delta}_{x}")
l_bar = sym(r"\bar{l}")
Om = sym(r"\bar{\Omega}")
Om_x1 = sym(r"\bar{\Omega}_{x1}")
Om_x2 = sym(r"\bar{\Omega}_{x2}")
y1 = sym(r"y_{1}")
R1 = sym(r"R_{1}")
beta2_R1 = sym(r"\beta_{2}(R_{1})")
eps1 = sym(r"\epsilon_{1}")
R2 = sym(r"R_{2}")
eps2 = sym(r"\epsilon_{2}")
R3 = sym(r"R_{3}")
eps_star = sym(r"\epsilon^{*}")
R0 = sym(r"R_{0}")
Psi0 = sym(r"\Psi_{0}")
k_bar = sym(r"\bar{k}")
k_x_bar = sym(r"\bar{k}_{x}")
delta = sym(r"\delta")
l_x_bar = sym(r"\bar{l}_{x}")
rho = sym(r"\rho")
Omega0 = sym(r"\Omega_{0}")
M = sym(r"M")

APPROACH = "full-kernel"


def _k_nu_formula(a):
    return a * E(a) * (1 + a)


def _k_xnu_formula(a):
    return a * E(a) * (1 + 2 * a) + a**2 * E(a) * (a + 1)


@lru_cache(maxsize=None)
def chain(variant: str, with_sups: bool = False) -> Chain:
    """The ordered steps of Theorem 3's constants for ``variant``.

    ``with_sups`` (tightened only): the chain also reads the measured sups S_k, S_kν, ...
    """
    if variant not in ("printed", "corrected", "tightened"):
        raise InputError(f"variant must be printed, corrected or tightened, got {variant!r}")
    tight = variant == "tightened"
    if with_sups and not tight:
        raise InputError("measured sups are only used by the 'tightened' variant")
    S = SUP
    steps: list[Step] = []
    add = steps.append

    add(Step("alpha", alpha, sp.Max(B_beta, B_beta_x, B_beta_nu, B_beta_xnu), "eq:def_alpha",
             "α = max of the four β-bounds (Lemma 4 `lemma:V_bound`)"))
    if tight:
        add(Step("alpha_nu", alpha_nu, sp.Max(B_beta, B_beta_nu), "eq:knu_bound_1",
                 "α_ν = max(B_β, B_βν): Lemma 1's own constant for the k_ν bound"))
        knu = _k_nu_formula(alpha_nu)
        kxnu = _k_xnu_formula(alpha)
        if with_sups:
            knu, kxnu = sp.Min(knu, S["k_nu"]), sp.Min(kxnu, S["k_xnu"])
        add(Step("k_nu_bar", k_nu_bar, knu, "eq:knu_bound_1",
                 "sup|k_ν| ≤ α_ν e^{α_ν}(1+α_ν) (Lemma 1 at x = 1)" + (", or the measured sup" if with_sups else "")))
        add(Step("k_xnu_bar", k_xnu_bar, kxnu, "eq:k_nu_x_bound",
                 "sup|k_xν| (Lemma 1 at x = 1)" + (", or the measured sup" if with_sups else "")))
    else:
        add(Step("k_nu_bar", k_nu_bar, _k_nu_formula(alpha), "eq:k_nu_lyap", "k̄_ν = α e^α (1+α)"))
        add(Step("k_xnu_bar", k_xnu_bar, _k_xnu_formula(alpha), "eq:k_nu_x_bound",
                 "k̄_xν = α e^α (1+2α) + α² e^α (α+1) (line after eq:k_nu_lyap; Lemma 1 at x = 1)"))
    add(Step("delta_bar", delta_bar, eps * (1 + B_beta), "eq:delta_bound", "δ̄ = ε(1+B_β) at ε = 1"))
    add(Step("delta_x_bar", delta_x_bar, eps * (1 + B_beta + B_beta_x), "eq:delta_x_bound",
             "δ̄_x = ε(1+B_β+B_βx) at ε = 1"))
    sup_l = sp.Min(B_beta, S["l"]) if with_sups else B_beta
    add(Step("l_bar", l_bar, (sup_l + delta_bar) * E(delta_bar), "eq:knux_lyap",
             "l̄ = (B_β + δ̄) e^{δ̄} (Lemma 3 `lemma:inverse_kernel_bound` at x = 1, ε = 1)"))
    add(Step("Omega_bar", Om, (k_nu_bar + eps) * (l_bar + 1), "eq:omega_bound", "Ω̄ = (k̄_ν+ε)(l̄+1)"))
    add(Step("Omega_x1_bar", Om_x1, l_bar * (k_nu_bar + eps) + (1 + l_bar) * (k_xnu_bar + eps),
             "eq:omega_x_bound", "Ω̄_x1 = l̄(k̄_ν+ε) + (1+l̄)(k̄_xν+ε)"))
    add(Step("Omega_x2_bar", Om_x2, k_nu_bar + eps, "eq:omega_x_bound", "Ω̄_x2 = k̄_ν + ε"))

    a = 1 + B_beta
    F = E(-c / 2) / (2 * sp.sqrt(1 + (a + y1) ** 2))
    hi = E(-c / 2) / (2 * sp.sqrt(1 + a**2))
    lo = F.subs(y1, hi)
    add(Step("y1", y1, F, "eq:beta_2_def",
             "y₁ = √(2R₁) Ω̄: the positive root of y²(1+(1+B_β+y)²) = e^{-c}/4, i.e. β₂(R₁) = 1/8",
             kind="fixed_point", bracket=(lo, hi), var=y1))
    add(Step("R1", R1, y1**2 / (2 * Om**2), "eq:beta_2_def", "R₁ = β₂⁻¹(1/8) = y₁²/(2Ω̄²)"))
    beta2 = E(c) * Om**2 * R1 + E(c) * R1 * Om**2 * (1 + B_beta + sp.sqrt(2 * R1) * Om) ** 2
    add(Step("beta2_R1", beta2_R1, beta2, "eq:beta_2_def", "β₂(R₁): must equal 1/8 (check of the root)"))
    add(Step("eps1", eps1, sp.Min(1, 1 / sp.sqrt(2 + 4 * E(c) * (1 + (1 + B_beta + sp.sqrt(2 * R1) * Om) ** 2))),
             "eq:eps_1", "ε₁: makes the w(0,t)² bracket of eq:w0_bound negative"))
    add(Step("R2", R2, sp.Min(R1, c * E(-c) / (32 * Om**2)), "eq:eps_2", "R₂ = min(R₁, c e^{-c}/(32Ω̄²))"))
    num2 = c / 2 - 8 * E(c) * Om**2 * R2
    add(Step("eps2", eps2,
             sp.Min(eps1, sp.sqrt(num2 / (8 * Om**2 * E(c) * R2 + 4 * (1 + B_beta) ** 2 * (E(c) - 1) / c))),
             "eq:eps_2", "ε₂: makes the V₁ bracket of eq:V1_final_bound ≥ c/2",
             requires=((num2, "c/2 - 8 e^c Ω̄² R₂ > 0 (radicand of eq:eps_2)"),)))
    add(Step("R3", R3, sp.Min(R2, c * E(-c) / (64 * (Om_x1**2 + Om_x2**2))), "eq:eps_star",
             "R₃ = min(R₂, c e^{-c}/(64(Ω̄_x1²+Ω̄_x2²)))"))
    num3 = c**2 / 2 - 16 * c * E(c) * (Om_x1**2 + Om_x2**2) * R3
    add(Step("eps_star", eps_star,
             sp.Min(eps2, sp.sqrt(num3 / (E(c) - 1)) / (2 * (1 + B_beta + B_beta_x))),
             "eq:eps_star", "ε*: makes the V₂ bracket of eq:V2_final_bound ≥ c/2",
             requires=((num3, "c²/2 - 16 c e^c (Ω̄_x1²+Ω̄_x2²) R₃ > 0 (radicand of eq:eps_star)"),)))
    add(Step("R0", R0, sp.Min(R3, B_nu**2 / 2), "eq:R0_def", "R₀ = min(R₃, B_ν²/2)"))
    add(Step("Psi0", Psi0, 2 * E(-c) * R0, "eq:Psi_0_def", "Ψ₀ = 2 e^{-c} R₀ (Lemma 5 `lemma:local_stability_target`)"))
    kb = B_beta * E(B_beta)
    kxb = B_beta_x + B_beta**2 * E(B_beta) + B_beta_x * B_beta * E(B_beta)
    if with_sups:
        kb, kxb = sp.Min(kb, S["k"]), sp.Min(kxb, S["k_x"])
    add(Step("k_bar", k_bar, eps + kb, "eq:khat_bound", "k̄ = ε + B_β e^{B_β} at ε = 1"))
    add(Step("k_x_bar", k_x_bar, eps + kxb, "eq:khat_x_bound",
             "k̄_x = ε + B_βx + B_β² e^{B_β} + B_βx B_β e^{B_β} at ε = 1"))
    add(Step("delta", delta, 6 + 4 * k_bar**2 + 4 * k_x_bar**2, "lemma:equiv_norm_target_base",
             "δ = 6 + 4k̄² + 4k̄_x² (Ψ(w) ≤ δ Ω(u), Lemma 6 `lemma:equiv_norm_target_base`)"))
    lx = k_x_bar + k_bar * l_bar + k_x_bar * l_bar
    if tight:
        lx = sp.Min(lx, B_beta_x + delta_x_bar + delta_bar * l_bar + delta_x_bar * l_bar)
    add(Step("l_x_bar", l_x_bar, lx, "eq:lhat_x_bound", "l̄_x = k̄_x + k̄ l̄ + k̄_x l̄"
             + (" (or, tightened, B_βx + δ̄_x + δ̄ l̄ + δ̄_x l̄ from eq:lhat_delta)" if tight else "")))
    add(Step("rho", rho, 7 + 4 * l_bar**2 + 4 * l_x_bar**2, "eq:rho_def", "ρ = 7 + 4 l̄² + 4 l̄_x² (Ω(u) ≤ ρ Ψ(w))"))
    add(Step("Omega0", Omega0, sp.Min(Psi0 / delta, B_nu**2), "theorem:loc_stability_base",
             "Ω₀ = min(Ψ₀/δ, B_ν²) (proof of Theorem 3)"))
    add(Step("M", M, rho * E(c) * delta, "theorem:loc_stability_base", "M = ρ e^c δ (proof of Theorem 3)"))
    notes = ("every ε-dependent bound is evaluated at ε = 1, as the paper does",)
    return Chain(APPROACH, variant, with_sups, tuple(steps), notes)
