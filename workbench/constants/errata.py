"""Errata: typesetting and derivation slips found while transcribing the constants.

Each entry: equation label, approach, what is printed, what it should be, why, whether
it changes a constant's value (``affects``), and whether the ``corrected`` variant
applies it.  The report prints this table; ``corrected`` implements every entry with
``in_corrected=True``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Erratum:
    eq: str
    approach: str
    printed: str
    corrected: str
    reason: str
    affects: str  # constants whose value changes, or "none"
    in_corrected: bool

    def to_json(self) -> dict:
        return dict(self.__dict__)


# Lemmas are cited by the number the LaTeX gives (separate counters for lemmas and theorems:
# Lemma 1 lemma_k_knu … 4 lemma:V_bound, 5 local_stability_target, 6 equiv_norm_target_base,
# 7 lemma_l_bound, 8 lyap_loc_estimate_pbc, 9 loc_exp_stability_target_pbc, 10
# equiv_norm_target_base_pbc; Theorem 3 loc_stability_base, Theorem 5 loc_stability_base_exact_k).
ERRATA: tuple[Erratum, ...] = (
    Erratum("lemma:equiv_norm_target_base_pbc", "gain-only", "ρ := 6 + 4l̄² + 4l̄²  (l̄_x defined, unused)",
            "ρ := 6 + 4l̄² + 4l̄² — valid as printed (only the unsimplified 4l̄² + 4l̄² and the unused l̄_x are slips)",
            "not a value erratum (Lemma 10): u = w + ∫₀ˣ l(s)w(x-s)ds gives u_x = w_x + l(x)w(0) + ∫₀ˣ l(x-y)w_x(y)dy, "
            "and the gain-only Ψ contains w(0)², so ‖u_x‖² ≤ 3‖w_x‖² + 3l̄²w(0)² + 3l̄²‖w_x‖², ‖u‖² ≤ 2(1+l̄²)‖w‖² and "
            "Ω(u) ≤ (3 + 3l̄²)Ψ(w) ≤ ρΨ(w). An earlier reading (route via l_x, Lemma 6's proof) used 6 + 4l̄² + 4l̄_x²: "
            "valid but 8.9 decades looser in ρ and M on the paper's plant. proofs_numeric.lemma6_10_norms checks it on "
            "states: sup Ω(u)/Ψ(w) = 12.75 on the paper's plant, below 3 + 3B_β² = 78 and 6 + 8B_β² = 206 (l̄ = sup|l| = B_β)",
            "none", True),
    Erratum("theorem:loc_stability_base_exact_k", "gain-only", "M := ρ δ c e^c", "M := 4 ρ δ c e^c",
            "Lemma 9 (lemma:loc_exp_stability_target_pbc) gives Ψ(w(t)) ≤ 4ce^c Ψ(w₀) e^{-ct/2}, so Ω(u) ≤ ρ·4ce^c·δ Ω(u₀)e^{-ct/2}", "M", True),
    Erratum("eq:I21_bound_pbc", "gain-only", "4ε² w_x²(0,t) V₁(t)", "4ε² Γ̄₁² w_x²(0,t) V₁(t)",
            "from |w_x(1)| ≤ εΓ̄‖w_x‖ + εΓ̄₁|w_x(0)|‖w‖ + Ω̄|w_x(0)|‖w‖ (eq:gammat_bound); Γ̄₁ is defined and never used",
            "eps2, eps_star", True),
    Erratum("eq:wx0_pbc_final_bound", "gain-only", "c/16 - 2e^c ε² V (2 + Ω̄²)", "c/16 - e^c V (4ε²Γ̄₁² + 2Ω̄²)",
            "gathering eq:I21_bound_pbc (corrected) and eq:I22_bound_pbc; the printed ε² also multiplies Ω̄², which is ε-free. "
            "With R₁ = ce^{-c}/(32Ω̄²) the corrected bracket is never ≥ 0 at V = R₁ for ε > 0, so ε₂ is re-derived on V ≤ R₂",
            "eps2, eps_star", True),
    Erratum("eq:V2_dot_pbc_bound", "gain-only", "2V(t)(k̄_ν² + Ω̄²)", "2V(t)(k̄_ν² + Ω̄_x1²)",
            "eq:I22_bound_pbc has Ω̄_x1²; R₂ and ε* already use Ω̄_x1 (also in eq:V2_pbc_final_bound)", "none", True),
    Erratum("eq:epsilon_start_pbc", "gain-only", "sqrt{...}", "\\sqrt{...}", "missing backslash (LaTeX)", "none", True),
    Erratum("theorem:loc_stability_base_exact_k", "gain-only", "B̆ = (B_β, B_βνx, B_βx, B_βxν)", "B̆ = (B_β, B_βν, B_βx, B_βxν)",
            "second component is B_βν as in Theorem 3", "none", True),
    Erratum("lemma:lyap_loc_estimate_pbc", "gain-only", "if we choose ε ≤ ε₁, V(0) ≤ R₁ (after ε₂)", "ε ≤ ε₂",
            "the sentence after the definition of ε₂ repeats ε₁", "none", True),
    Erratum("lemma:lyap_loc_estimate_pbc", "gain-only", "l̄, l̄_ν defined in Lemma 3 (lemma:inverse_kernel_bound)",
            "defined in Lemma 7 (lemma_l_bound)", "wrong cross-reference (in the proof of Lemma 8)", "none", True),
    Erratum("lemma:loc_exp_stability_target_pbc", "gain-only", "We then use Lemma 9 (itself); R₀ defined in Lemma 9",
            "Lemma 8 (lemma:lyap_loc_estimate_pbc)",
            "the proof of Lemma 9 cites itself instead of Lemma 8, twice", "none", True),
    Erratum("eq:wt_def", "full-kernel", "k̃(0, w(0,t) Ω(x,t))", "k̃(0, w(0,t)) Ω(x,t)",
            "misplaced parenthesis: Ω multiplies k̃, as in eq:I_14 (also in the w_x equation after eq:V_1_bound)", "none", True),
    Erratum("eq:I_23", "full-kernel", "w_x(w, t)", "w_x(x, t)", "typo (also eq:I_24)", "none", True),
    Erratum("eq:I_13_bound", "full-kernel", "(e^c - 1)\\,. / c", "(e^c - 1)/c", "stray punctuation inside the fraction", "none", True),
    Erratum("eq:knux_lyap", "full-kernel", "(B_β+δ̄)e^{δ̄} := l̄", "=: l̄", "definition arrow reversed; the label names k_xν but the line defines l̄", "none", True),
    Erratum("eq:w_true_k_1", "full-kernel", "... dy\\,, )", "... dy", "stray parenthesis", "none", True),
    Erratum("lemma:V_bound", "full-kernel", "R₀ = O_{c→∞}(c e^{-c}); Ψ₀, Ω₀ = O(c e^{-2c})", "Θ(e^{-c}); Θ(e^{-2c})",
            "R₁ = β₂⁻¹(1/8) ~ e^{-c}/(8Ω̄²(1+(1+B_β)²)) becomes the active branch of R₃ beyond a bound-dependent c (≈ 563 for γ = 3, B_ν = 0.1); the stated orders hold as upper bounds but are not tight as c → ∞ (see the asymptotics table)",
            "none", False),
    Erratum("theorem:loc_stability_base", "full-kernel", "ε*(c, B̆, Ω₀)", "ε*(c, B̆)",
            "eq:eps_star defines ε* from c and B̆ only (Theorem 5 has the same ε*(c, B̆, Ω₀))", "none", True),
    Erratum("eq:k_nu_lyap", "both", "k̄_ν = α e^α(1+α) with α = max of all four bounds",
            "Lemma 1 (eq:knu_bound_1) allows α_ν = max(B_β, B_βν)", "valid but loose; used by 'tightened'", "k_nu_bar and everything after", False),
    Erratum("eq:regular_lbar_def", "gain-only", "l̄ = k̄ e^{k̄}", "l = -β exactly, so l̄ = B_β",
            "k = -β + β∗k gives l = -β (l = k + k∗l); Lemma 7's bound is valid but loose by ~k̄/ln10 decades; used by 'tightened'", "l_bar and everything after", False),
    Erratum("lemma:equiv_norm_target_base_pbc", "gain-only", "ρ := 6 + 8l̄²", "ρ := 3 + 3l̄² suffices",
            "the derivation above (three-term Young on u_x = w_x + l(x)w(0) + l∗w_x); valid but loose, applied by no variant",
            "rho, M", False),
)
