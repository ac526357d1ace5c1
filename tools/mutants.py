"""Soundness mutants of the certifier for ``make mutate`` (tools/mutate.py; issue 19).

Each mutant: ``id``, ``class`` (the kind of unsoundness it stands for), ``file``, ``find``
(an exact snippet that must occur exactly once, or ``count`` times), ``replace``, and
``tests``: the pytest selections expected to kill it (kept small: the whole run is minutes).
Every mutant here makes the certifier claim something it has not proved; each must be
killed.  When the code changes so that a snippet no longer matches, the run reports the
mutant NOT APPLICABLE and fails: update the snippet here, do not drop the mutant.
"""

T = "tests/certify/"
VERDICT = T + "test_verdict.py::test_sum_verdict_against_a_ball_with_exact_ends"
TIGHT = T + "test_verdict.py::test_tightened_chain_reads_upper_bounds"
ARITH = T + "test_arith_exact.py"
CELLS = T + "test_cells_exact.py"
KREM = T + "test_kernel_remainders.py"
LIBM = T + "test_network_bounds.py::test_libm_accuracy_assumption"

FLOATS = "workbench/certify/arith/floats.py"
INTERVALS = "workbench/certify/arith/intervals.py"
ARBF = "workbench/certify/arith/arb_float.py"
CERT = "workbench/certify/certificate.py"
CELLSF = "workbench/certify/search/cells.py"
KERNEL = "workbench/certify/enclose/kernel.py"
KBETA = "workbench/certify/enclose/kernel_beta.py"
SERIES = "workbench/certify/enclose/series.py"
BETA = "workbench/certify/enclose/beta.py"


def m(id, cls, file, find, replace, tests, count=1):
    return {"id": id, "class": cls, "file": file, "find": find, "replace": replace, "tests": list(tests),
            "count": count}


MUTANTS = [
    # --- the verdict -----------------------------------------------------------------------
    m("verdict-pass-on-lower", "verdict", CERT, "    if decide_less(up, eps) is True:",
      "    if decide_less(lo, eps) is True:", [VERDICT]),
    m("verdict-fail-on-upper", "verdict", CERT, "    elif decide_less(lo, eps) is False:",
      "    elif decide_less(up, eps) is False:", [VERDICT]),
    m("best-row-of-any-verdict", "verdict", CERT,
      "        rows = [p for p in mine if p.verdict is want and p.margin_decades is not None]\n",
      "        rows = [p for p in mine if p.margin_decades is not None]\n",
      [T + "test_verdict.py::test_best_row_of_an_undecided_approach_is_an_undecided_row"]),
    m("verdict-upper-times-0.9", "verdict", CERT, "    up = flint.arb(upper)\n", "    up = flint.arb(upper * 0.9)\n",
      [VERDICT]),
    m("verdict-pass-non-strict", "verdict", CERT, "    if decide_less(up, eps) is True:",
      "    if decide_less(up, eps) is not False:", [VERDICT]),
    m("tightened-l-reads-lower", "tightened chain", CERT, 'sups["l"] = rb.sups["beta"].upper',
      'sups["l"] = rb.sups["beta"].lower', [TIGHT]),
    m("tightened-l_nu-reads-lower", "tightened chain", CERT, 'sups["l_nu"] = rb.sups["beta_nu"].upper',
      'sups["l_nu"] = rb.sups["beta_nu"].lower', [TIGHT]),
    m("tightened-k-reads-lower", "tightened chain", CERT, "sups = {t: ks.terms[t].upper for t in TERMS}",
      "sups = {t: ks.terms[t].lower for t in TERMS}", [TIGHT]),
    # --- k − k̂ and the cell bounds ------------------------------------------------------
    m("cells-point-difference-nearest", "rounding: k − k̂", CELLSF, "    D = {o: fsub(kp[o], np_[o]) for o in pts}",
      "    D = {o: (kp[o][0] - np_[o][1], kp[o][1] - np_[o][0]) for o in pts}", [CELLS]),
    m("cells-cell-difference-nearest", "rounding: k − k̂", CELLSF, "    C = {o: fsub(kc[o], nc_[o]) for o in cel}",
      "    C = {o: (kc[o][0] - nc_[o][1], kc[o][1] - nc_[o][0]) for o in cel}", [CELLS]),
    m("cells-second-order-remainder-halved", "remainder scaled", CELLSF, "+ up_nonneg(0.5 * rem))",
      "+ up_nonneg(0.25 * rem))", [CELLS]),
    # --- arith/floats -------------------------------------------------------------------
    m("mig-max", "rounding: mig", FLOATS,
      "    m = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))",
      "    m = np.where((lo <= 0) & (hi >= 0), 0.0, np.maximum(np.abs(lo), np.abs(hi)))", [ARITH, CELLS]),
    m("enclosure-mig-max", "rounding: mig", INTERVALS, "        m = np.minimum(np.abs(self.lo), np.abs(self.hi))",
      "        m = np.maximum(np.abs(self.lo), np.abs(self.hi))", [ARITH]),
    m("fadd-nearest", "rounding: one ulp", FLOATS, "    return next_down(a[0] + b[0]), next_up(a[1] + b[1])",
      "    return a[0] + b[0], a[1] + b[1]", [ARITH]),
    m("fsub-nearest", "rounding: one ulp", FLOATS, "    return next_down(a[0] - b[1]), next_up(a[1] - b[0])",
      "    return a[0] - b[1], a[1] - b[0]", [ARITH]),
    m("fmul-hi-nearest", "rounding: one ulp", FLOATS, "    return next_down(lo), next_up(hi)\n", "    return next_down(lo), hi\n",
      [ARITH]),
    m("fscale-nearest", "rounding: one ulp", FLOATS, "        return next_down(c * a[0]), next_up(c * a[1])",
      "        return c * a[0], c * a[1]", [ARITH]),
    m("fsq-low-nearest", "rounding: one ulp", FLOATS, "np.maximum(next_down(np.minimum(l2, h2)), 0.0)",
      "np.maximum(np.minimum(l2, h2), 0.0)", [ARITH]),
    m("midrad-radius-nearest", "rounding: one ulp", FLOATS, "    rad = next_up(np.maximum(mid - lo, hi - mid))",
      "    rad = np.maximum(mid - lo, hi - mid)", [ARITH]),
    m("outward-nearest", "rounding: one ulp", FLOATS, "    lo = next_down(mid - rad)\n",
      "    lo = mid - rad\n", [ARITH]),
    m("scale-interval-nearest", "rounding: one ulp", FLOATS,
      "    return next_down(lo * c), next_up(hi * c)", "    return lo * c, hi * c", [ARITH]),
    m("succ-no-subnormal-eta", "rounding: one ulp", FLOATS, "        a += SUCC_ETA\n", "", [ARITH]),
    m("succ-phi-without-2u", "rounding: one ulp", FLOATS, "SUCC_PHI = 2.0**-53 + 2.0**-105", "SUCC_PHI = 2.0**-53", [ARITH]),
    m("succ-no-band-fallback", "rounding: one ulp", FLOATS, "        if np.any((a >= SUCC_EXACT_BELOW) & (a < SUCC_EXACT_ABOVE)):\n            return None\n", "", [ARITH]),
    m("gamma-up-halved", "rounding: matmul", FLOATS, "    return k * 2.0**-52", "    return k * 2.0**-53", [ARITH]),
    m("mm-upper-no-gamma-factor", "rounding: matmul", FLOATS,
      "    return next_up(P * (1.0 + (k + 1) * 2.0**-51))  # ≥ 1/(1 − γ_k), exactly representable",
      "    return next_up(P)", [ARITH]),
    m("mm-upper-no-underflow", "rounding: matmul", FLOATS, "    P = next_up(P + k * ETA)", "    P = next_up(P)", [ARITH]),
    m("matmul-exact-right-no-gamma", "rounding: matmul", INTERVALS,
      "    return np.concatenate([absW, next_up(gamma_up(W.shape[0]) * absW)], axis=0)",
      "    return np.concatenate([absW, 0.0 * absW], axis=0)", [ARITH]),
    m("matmul-intervals-no-gamma", "rounding: matmul", INTERVALS,
      "    right = np.concatenate([next_up(Br + next_up(g * aBm)), next_up(aBm + Br)], axis=0)",
      "    right = np.concatenate([next_up(Br), next_up(aBm + Br)], axis=0)", [ARITH]),
    m("affine-radius-no-underflow", "rounding: affine form", FLOATS, "    return e * AFFINE_FIN + AFFINE_TINY",
      "    return e * AFFINE_FIN", [ARITH]),
    m("up-sum-no-underflow", "rounding: A4 chains", FLOATS, "    return np.asarray(v, dtype=float) * SUM_SLACK + TINY",
      "    return np.asarray(v, dtype=float) * SUM_SLACK", [ARITH]),
    m("up-nonneg-no-ulp", "rounding: A4 chains", FLOATS,
      "    return next_up(np.asarray(x, dtype=float) * UP_NONNEG)",
      "    return np.asarray(x, dtype=float) * UP_NONNEG", [ARITH]),
    m("libm-rel-below-measurement", "libm assumption", FLOATS, "LIBM_REL = 2.0**-49", "LIBM_REL = 2.0**-53", [LIBM]),
    m("libm-trig-below-measurement", "libm assumption", FLOATS, "LIBM_TRIG_ABS = 2.0**-44", "LIBM_TRIG_ABS = 2.0**-56",
      [LIBM]),
    m("libm-exp-below-measurement", "libm assumption", FLOATS, "LIBM_EXP_REL = 2.0**-44", "LIBM_EXP_REL = 2.0**-54",
      [LIBM]),
    # --- arith/arb_float ----------------------------------------------------------------
    m("upper-round-to-nearest", "rounding: Arb → float", ARBF, "    return float(np.nextafter(f, np.inf))",
      "    return f", [ARITH]),
    m("float-up-no-correction-loop", "rounding: Arb → float", ARBF,
      "    while not exact_arb(f) >= u:  # both exact: the comparison is decisive", "    while False:", [ARITH]),
    m("float-down-no-correction-loop", "rounding: Arb → float", ARBF, "    while not exact_arb(f) <= lo:",
      "    while False:", [ARITH]),
    m("decimal-up-half-even", "rounding: decimals", ARBF, "Context(prec=digits, rounding=ROUND_CEILING)",
      "Context(prec=digits)", [ARITH]),
    m("decimal-down-half-even", "rounding: decimals", ARBF, "Context(prec=digits, rounding=ROUND_FLOOR)",
      "Context(prec=digits)", [ARITH]),
    m("interval-ball-min-radius", "rounding: Arb ball", ARBF, "    r = max(fm - Fraction(a), Fraction(b) - fm)",
      "    r = min(fm - Fraction(a), Fraction(b) - fm)", [ARITH]),
    # --- kernel enclosure ---------------------------------------------------------------
    m("kernel-x-third-order-halved", "remainder scaled", KERNEL, "M3 * (w * w * w / 6)", "M3 * (w * w * w / 12)",
      [KREM + "::test_wide_x_cell_taylor_remainders"]),
    m("kernel-x-second-order-halved", "remainder scaled", KERNEL, "(np.abs(v2) + r2) * (w * w / 2)",
      "(np.abs(v2) + r2) * (w * w / 4)", [KREM + "::test_wide_x_cell_taylor_remainders"]),
    m("kernel-nu-cell-remainder-halved", "remainder scaled", KERNEL,
      "rem_term = np.where(hM == 0.0, 0.0, float(math.comb(L, b)) * hM",
      "rem_term = np.where(hM == 0.0, 0.0, 0.5 * float(math.comb(L, b)) * hM", [KREM + "::test_nu_cell_remainder_dominates_at_L1"]),
    m("kernel-drop-second-nu-taylor-term", "remainder dropped", KERNEL, "        for j in range(2, L - b):",
      "        for j in range(3, L - b):", [KREM + "::test_nu_taylor_terms_at_L3"]),
    m("kernel-drop-first-nu-taylor-term", "remainder dropped", KERNEL, "            rad = rad + (b + 1) * h * loc",
      "            rad = rad + 0.0 * h * loc", [KREM + "::test_nu_taylor_terms_at_L3"]),
    m("kernel-cell-remainder-wrong-power", "remainder scaled", KERNEL, "upper(U[a] / arb(r) ** L))",
      "upper(U[a] / arb(r) ** (L + 1)))", [KREM + "::test_nu_cell_remainder_dominates_at_L1"]),
    m("gronwall-no-exponential", "remainder dropped", KERNEL, "    U = [(F[0] * S[0].exp()).upper()]",
      "    U = [F[0].upper()]", [KREM + "::test_lemma_g_is_the_closed_form_for_constant_beta",
                                  KREM + "::test_nu_cell_remainder_dominates_at_L1"]),
    m("gronwall-drop-beta0-terms", "remainder dropped", KERNEL, "            u += Z[i] * U[j - 1 - i]",
      "            u += 0 * U[j - 1 - i]", [KREM + "::test_lemma_g_is_the_closed_form_for_constant_beta"]),
    m("kernel-ignore-beta-polynomial-error", "remainder dropped", KERNEL,
      "                    E = [Ures[a] + Ud[a] for a in range(a_ker + 1)]", "                    E = list(Ures)",
      [KREM + "::test_polynomial_beta_error_dominates_the_point_enclosure"]),
    m("kernel-points-drop-kernel-error", "remainder dropped", KERNEL,
      '        rad = up_sum(err + _column(models, "conv", b, a) + _column(models, "ker", b, a))',
      '        rad = up_sum(err + _column(models, "conv", b, a))',
      [KREM + "::test_polynomial_beta_error_dominates_the_point_enclosure"]),
    m("exponential-beta-zero-tail", "series tail", KBETA,
      "            out.append((na * Lam**a * Lam**n0 / arb.fac_ui(n0) * Lam.exp()).upper())",
      "            out.append(arb(0))", [KREM + "::test_polynomial_beta_error_dominates_the_point_enclosure"]),
    m("chebyshev-beta-zero-tail", "series tail", KBETA, "            out.append((T / (1 - q)).upper())",
      "            out.append(arb(0))", [KREM + "::test_short_chebyshev_beta_tail_against_a_long_one"]),
    # --- Chebyshev helpers and the β series ----------------------------------------------
    m("round-cheb-drop-tail", "series tail", SERIES, "    for k in range(D + 1, n):\n        err += c[k].abs_upper()",
      "    for k in range(D + 1, n):\n        pass", [KREM + "::test_round_cheb_bounds_rounding_and_the_dropped_tail"]),
    m("round-cheb-drop-rounding", "rounding: Chebyshev", SERIES, "        err += (c[k] - arb(g[k])).abs_upper()",
      "        pass", [KREM + "::test_round_cheb_bounds_rounding_and_the_dropped_tail"]),
    m("clenshaw-no-argument-error", "remainder dropped", SERIES, "    if np.any(dl != 0.0):", "    if False:",
      [KREM + "::test_clenshaw_charges_the_argument_error_with_the_given_lipschitz_bound"]),
    m("clenshaw-rounding-halved", "remainder scaled", SERIES, "    err = up_sum(U * acc)", "    err = up_sum(U * acc / 8)",
      [KREM + "::test_clenshaw_error_bound_is_exact"]),
    m("cheb-abs-sum-float-midpoint", "rounding: Chebyshev", SERIES, "        s += v.abs_upper()\n    return s.upper()",
      "        s += v.abs_upper()\n    return arb(float(s.mid()))", [KREM + "::test_cheb_abs_sum_is_an_exact_upper_bound"]),
    m("beta-series-zero-tail", "series tail", BETA, "    return r + _TAIL_BALLS[kind]", "    return r",
      [KREM + "::test_beta_series_tail"]),
]

MUTANTS += [
    # --- constants/sups.py: the measured sups must not undercut the true sups ------------
    m("measured-sups-no-grid-margin", "measured sups", "workbench/constants/sups.py",
      "    out = {q: base[q] + h / 2 * d_x[q] + dnu / 2 * d_nu[q] for q in KERNEL_QUANTITIES}",
      "    out = {q: base[q] for q in KERNEL_QUANTITIES}", ["tests/test_measured_sups.py::test_the_reported_k_xnu_case"]),
]

CHECK = "workbench/certify/check.py"
INTEGRITY = T + "test_integrity.py"
MUTANTS += [
    # --- certify --check: a forged certificate must never reproduce (issue 18) ---------------
    m("check-float-tolerance-loose", "check: forgery", CHECK, "FLOAT_REL = 1e-12", "FLOAT_REL = 1e-5",
      [INTEGRITY + "::test_every_single_field_forgery_is_refused"]),
    m("check-extra-rows-ignored", "check: forgery", CHECK,
      '            yield f"{path}: {len(a)} entries recorded, {len(b)} re-derived"\n', "            pass\n",
      [INTEGRITY + "::test_structural_forgeries_are_refused"]),
    m("check-per-c-not-a-claim", "check: forgery", CHECK, 'NOT_CLAIMS = ("seconds", "versions")',
      'NOT_CLAIMS = ("seconds", "versions", "per_c")', [INTEGRITY + "::test_structural_forgeries_are_refused"]),
]

LTAN = "workbench/certify/enclose/network/linear_tangent.py"
LTT = T + "test_linear_tangent.py"
LTROUND = LTT + "::test_rounding_is_covered_where_the_float_error_exceeds_the_true_error"
LTCELLS = LTT + "::test_jet_bounds_contain_exact_values_on_random_cells"
LTPLANES = LTT + "::test_planes_hold_on_the_box"
MUTANTS += [
    # --- enclose/network/linear_tangent.py: linear bounds of k̂'s jet (issue 21) ----------------
    m("ltan-product-rounding-dropped", "rounding: linear jet", LTAN, "            v = _up(g * mm_upper(hm, absW))\n",
      "            v = 0.0 * mm_upper(hm, absW)\n", [LTROUND]),
    m("ltan-taylor-remainder-dropped", "remainder dropped", LTAN, "unit(0, 2): fscale(0.5, R[k + 2])}",
      "unit(0, 2): fscale(0.0, R[k + 2])}", [LTPLANES]),
    m("ltan-higher-terms-dropped", "remainder dropped", LTAN, "                T = fadd(T, fmul(c, mono))\n",
      "                T = T\n", [LTPLANES]),
    m("ltan-slope-error-dropped", "remainder dropped", LTAN,
      "                T = fadd(T, fmul(fsub(c, _pt(a)), D[i]))\n", "                T = T\n", [LTPLANES]),
    m("ltan-intercept-radius-dropped", "remainder dropped", LTAN, '            rad = q["rad"]\n',
      '            rad = 0.0 * q["rad"]\n', [LTCELLS]),
    m("ltan-lower-bound-sign", "sign", LTAN, "        return next_down(self.lo - self.e), next_up(self.hi + self.e)",
      "        return next_down(self.lo + self.e), next_up(self.hi + self.e)", [LTCELLS]),
    m("ltan-input-slope-dropped", "remainder dropped", LTAN, "    return d, _up(_up(ec + slope) + _bmv_upper_nonneg(abs0, E))",
      "    return d, _up(ec + _bmv_upper_nonneg(abs0, E))", [LTT + "::test_kernel_jet_bounds_contain_the_arb_network_on_random_cells"]),
    m("ltan-first-layer-radius-dropped", "remainder dropped", LTAN, "            first = B\n",
      "            first = [(c, s, 0.0 * e) for c, s, e in B]\n",
      [LTT + "::test_a_wide_input_is_bounded_through_the_first_layer"]),
    m("ltan-bias-rounding-dropped", "rounding: linear jet", LTAN,
      "                v = _up(v + _up(g * np.abs(layer.b)))\n", "                v = v\n", [LTROUND]),
]

FAMILYC = "workbench/certify/family.py"
FAMILYO = "workbench/operator/family.py"
RECIPEF = "workbench/certify/recipe.py"
TFAM = T + "test_family.py"
MUTANTS += [
    # --- a plant family, box by box (issue 22) ---------------------------------------------------
    m("family-box-not-widened", "family: box", RECIPEF,
      "            return math.nextafter(B_nu + self.half_width, math.inf)\n", "            return B_nu\n",
      [TFAM + "::test_family_certificate_spot_checks_and_check"]),
    m("family-half-width-rounded-down", "family: box", FAMILYO, "        h = math.nextafter(h, math.inf)\n",
      "        h = h\n", [TFAM + "::test_a_box_is_covered_in_exact_arithmetic"]),
    # a recorded (or forged) shift half-width smaller than the box: the replay would enclose fewer plants
    m("box-recorded-half-width-not-checked", "family: box", RECIPEF,
      "                and Fraction(h) >= max(Fraction(g0) - Fraction(lo), Fraction(hi) - Fraction(g0))):",
      "                and True):", [T + "test_recipe.py::test_a_half_width_that_does_not_cover_the_box_is_refused"]),
    # a format-3 shift box migrated to an interval wider than the one certified
    m("migrated-box-lower-end-outwards", "family: box", CHECK, "        lo = math.nextafter(lo, math.inf)\n",
      "        lo = lo\n", [T + "test_certificate_format.py::test_an_inexact_half_width_box_is_recorded_inwards"]),
    m("migrated-box-upper-end-outwards", "family: box", CHECK, "        hi = math.nextafter(hi, -math.inf)\n",
      "        hi = hi\n", [T + "test_certificate_format.py::test_an_inexact_half_width_box_is_recorded_inwards"]),
    m("family-pass-if-any-box-passes", "verdict", FAMILYC, "    if all(v is Verdict.PASS for v in verdicts):",
      "    if any(v is Verdict.PASS for v in verdicts):", [TFAM + "::test_family_verdict_rule"]),
    # the independent spot checks drawn over the whole range again: a box may get none
    m("family-spot-checks-not-per-box", "family: spot checks", FAMILYC,
      "    draws = spot_gammas(family, spot_checks, seed, [(lo, hi) for lo, hi, _, _ in cuts] if spot_checks_per_box else None)\n",
      "    draws = spot_gammas(family, spot_checks, seed, None)\n",
      [TFAM + "::test_family_certificate_spot_checks_and_check"]),
]

LTBLOCK = LTT + "::test_blocked_kernel_jet_bounds_contain_the_arb_network"
MUTANTS += [
    # --- a refinement round's leaves evaluated together (issue 21) -------------------------------
    m("blocks-weights-of-another-block", "batched leaves", LTAN,
      "np.broadcast_to(Wb[:, None], (L, own) + Wb.shape[1:])",
      "np.broadcast_to(np.roll(Wb, 1, axis=0)[:, None], (L, own) + Wb.shape[1:])", [LTBLOCK]),
    m("blocks-off-diagonal-pairs", "batched leaves", LTAN,
      "    return M.reshape(L, n // L, L, m // L)[idx, :, idx, :]",
      "    return M.reshape(L, n // L, L, m // L)[idx, :, (idx + 1) % L, :]", [LTBLOCK]),
    m("blocks-first-block-for-all", "batched leaves", CELLSF,
      "    return [{k: {t: v[t][i] for t in v} for k, v in out.items()} for i in range(len(blocks))]",
      "    return [{k: {t: v[t][0] for t in v} for k, v in out.items()} for i in range(len(blocks))]",
      [LTT + "::test_blocks_evaluated_together_give_each_blocks_own_bounds"]),
]

TANCH = T + "test_kernel_anchors.py"
MUTANTS += [
    # --- anchored kernel models: the Taylor shift of a lattice model (issue 21) ------------------
    m("anchor-shift-remainder-dropped", "kernel anchors", KERNEL,
      "    ker = up_sum(mm_upper(W_abs, A.ker) + next_up(tail[:, None] * R[None, :]))",
      "    ker = up_sum(mm_upper(W_abs, A.ker))", [TANCH]),
    m("anchor-shift-remainder-one-power-short", "kernel anchors", KERNEL,
      "math.nextafter(float(math.comb(LA, m) * abs(s_exact) ** (LA - m)), math.inf)",
      "math.nextafter(float(math.comb(LA, m) * abs(s_exact) ** (LA - m + 1)), math.inf)", [TANCH]),
    m("anchor-shift-weights-unsigned", "kernel anchors", KERNEL, "            v = math.comb(r, m) * s_exact ** (r - m)",
      "            v = math.comb(r, m) * abs(s_exact) ** (r - m)", [TANCH]),
    m("anchor-model-cached-by-history", "kernel anchors", KERNEL,
      "        m = _anchored_model(pb, nu)", "        m = _anchored_model(pb, nu) if len(pb._models) % 2 else _build_model(pb, nu, L, a_poly, a_ker)",
      [TANCH + "::test_anchored_enclosures_do_not_depend_on_call_order"]),
]

NETB = T + "test_network_bounds.py"
MLPF = "workbench/certify/enclose/network/mlp.py"
ACTF = "workbench/certify/enclose/network/activations.py"
MUTANTS += [
    # --- order-4 network jets and the third-order Taylor form of a cell (issue 21) -------------
    m("jet4-interval-faa-di-bruno", "third-order form", MLPF,
      "        t3 = fscale(6.0, fmul(D[3], fmul(Y1s, Y[2])))", "        t3 = fscale(5.0, fmul(D[3], fmul(Y1s, Y[2])))",
      [NETB + "::test_point_enclosures_contain_exact_values"]),
    m("jet4-affine-faa-di-bruno", "third-order form", MLPF,
      "        t3 = _a_scale(6.0, _a_mul(D[3], _a_mul(Y11, Y[2], r), r), r)",
      "        t3 = _a_scale(5.0, _a_mul(D[3], _a_mul(Y11, Y[2], r), r), r)",
      [NETB + "::test_kernel_enclosures_contain_autograd"]),
    m("tanh-fifth-derivative", "third-order form", ACTF,
      "            inner = fsub((2.0, 2.0), fscale(15.0, fmul(Q, fsub((1.0, 1.0), Q))))",
      "            inner = fsub((2.0, 2.0), fscale(14.0, fmul(Q, fsub((1.0, 1.0), Q))))",
      [NETB + "::test_activation_range_contains_and_is_tight"]),
    m("tanh-sixth-derivative-critical-table", "third-order form", ACTF,
      "-16 * t * q * (17 - 60 * t2 + 45 * t2 * t2)", "-16 * t * q * (17 - 59 * t2 + 45 * t2 * t2)",
      [NETB + "::test_arb_derivative_formulas_behind_the_critical_table"]),
    m("cell-order3-remainder-sixth", "third-order form", CELLSF,
      "            u3 = up_nonneg(up_nonneg(lin + up_nonneg(0.5 * q)) + up_nonneg(cub / 6.0))",
      "            u3 = up_nonneg(up_nonneg(lin + up_nonneg(0.5 * q)) + up_nonneg(cub / 7.0))", [CELLS]),
    m("cell-order3-multinomial", "third-order form", CELLSF,
      "            c21 = up_nonneg(3.0 * up_nonneg(mag(C[(a + 2, b + 1)]) * up_nonneg(rx2 * rn)))",
      "            c21 = up_nonneg(2.0 * up_nonneg(mag(C[(a + 2, b + 1)]) * up_nonneg(rx2 * rn)))", [CELLS]),
    m("cell-order3-centre-mixed", "third-order form", CELLSF,
      "                                    + up_nonneg(2.0 * up_nonneg(mag(D[(a + 1, b + 1)]) * up_nonneg(rx * rn))))",
      "                                    + up_nonneg(1.0 * up_nonneg(mag(D[(a + 1, b + 1)]) * up_nonneg(rx * rn))))", [CELLS]),
    m("cell-order3-centre-half", "third-order form", CELLSF,
      "            u3 = up_nonneg(up_nonneg(lin + up_nonneg(0.5 * q)) + up_nonneg(cub / 6.0))",
      "            u3 = up_nonneg(up_nonneg(lin + up_nonneg(0.4 * q)) + up_nonneg(cub / 6.0))", [CELLS]),
]

PROVF = "workbench/certify/enclose/network/provider.py"
MUTANTS += [
    # --- order-4 linear jet and Arb centres (issue 21: --tight to 1.05) ---------------------------
    m("ltan4-bell-six", "order-4 linear jet", LTAN, "(6.0, 3, (1, 1, 2))", "(5.0, 3, (1, 1, 2))",
      [LTT + "::test_fourth_order_planes_hold_on_the_box"]),
    m("ltan4-bell-pairs", "order-4 linear jet", LTAN, "(3.0, 2, (2, 2)), (4.0, 2, (1, 3))",
      "(2.0, 2, (2, 2)), (4.0, 2, (1, 3))", [LTT + "::test_fourth_order_planes_hold_on_the_box"]),
    m("precise-centre-at-the-edge", "precise centres", CELLSF,
      "    np_ = _precise_points(network, xc, nc, sorted(pts)) if precise else network.points(xc, nc, sorted(pts))",
      "    np_ = _precise_points(network, x_edges[:-1], nc, sorted(pts)) if precise else network.points(xc, nc, sorted(pts))",
      [CELLS + "::test_precise_centres_remove_the_point_allowance"]),
    m("precise-centres-of-blocks-at-the-edges", "precise centres", CELLSF,
      "    np_ = network_points(network, centres, sorted(pts))",
      "    np_ = network_points(network, [(xe[:-1], ne[:-1]) for xe, ne in blocks], sorted(pts))",
      [CELLS + "::test_precise_centres_remove_the_point_allowance"]),
    m("precise-points-of-the-wrong-block", "precise centres", PROVF,
      "            parts = [arb.points(np.asarray(xs, dtype=float), np.asarray(ns, dtype=float), low) for xs, ns in centres]",
      "            parts = [arb.points(np.asarray(xs, dtype=float), np.asarray(ns, dtype=float), low) for xs, ns in centres[::-1]]",
      [LTT + "::test_precise_points_of_blocks_are_each_blocks_arb_values"]),
]

TBOX = T + "test_parameter_box.py"
BTAY = "workbench/certify/enclose/beta_taylor.py"
MUTANTS += [
    # --- a parameter box: the parameter as an interval through every enclosure (issue 22) --------
    m("box-ball-is-its-lower-end", "parameter box", ARBF,
      "        return interval_ball(float(v[0]), float(v[1]))\n", "        return exact_arb(float(v[0]))\n",
      [TBOX + "::test_chebyshev_box_functions_contain_every_plant_of_the_box",
       TBOX + "::test_exponential_box_kernel_contains_the_closed_form_of_every_plant"]),
    m("box-float-interval-is-its-lower-end", "parameter box", ARBF,
      "    return (float(v[0]), float(v[1])) if is_interval_param(v) else (float(v), float(v))\n",
      "    return (float(v[0]), float(v[0])) if is_interval_param(v) else (float(v), float(v))\n",
      [TBOX + "::test_branch_input_box_enclosure_contains_every_plant"]),
    m("box-gamma-upper-end-dropped", "parameter box", BTAY, "    mhi = next_up(g_hi + nhi)[:, None]",
      "    mhi = next_up(g_lo + nhi)[:, None]", [TBOX + "::test_branch_input_box_enclosure_contains_every_plant"]),
    m("box-not-given-to-the-network", "parameter box", PROVF, "        self.family, self.params = beta_family(plant, box)",
      "        self.family, self.params = beta_family(plant)",
      [TBOX + "::test_chebyshev_box_kernel_and_network_contain_every_plant_of_the_box"]),
    m("box-kernel-coefficients-of-the-centre", "parameter box", KBETA, "        c = arb_series([Aball], prec=L)\n",
      "        c = arb_series([arb(Aball.mid())], prec=L)\n",
      [TBOX + "::test_chebyshev_box_kernel_and_network_contain_every_plant_of_the_box"]),
]
JET2 = "workbench/certify/enclose/jet2.py"
EXPRF = "workbench/certify/enclose/expr.py"
MUTANTS += [
    # --- an expression's parameter box: the symbol bound to the box's ball (issue 22) -----------
    m("box-jet-parameter-at-its-midpoint", "parameter box", JET2,
      "                return emit(\"const\", (), bindings[node.name])\n",
      "                return emit(\"const\", (), arb(bindings[node.name].mid()))\n",
      [TBOX + "::test_an_expression_box_kernel_contains_the_closed_form_of_every_plant"]),
    m("box-not-sent-to-the-dask-worker", "parameter box", FAMILYC,
      "to_spec(box.centre), box.to_json(), B_nu", "to_spec(box.centre), None, B_nu",
      [TBOX + "::test_parameter_boxes_on_dask_give_the_local_boxes_and_bounds"]),
    m("box-arb-parameter-at-its-midpoint", "parameter box", EXPRF,
      "                return const_slot(bindings[node.name])\n",
      "                return const_slot(arb(bindings[node.name].mid()))\n",
      [TBOX + "::test_an_expression_box_beta_contains_every_plant"]),
]
SHARPR = "workbench/certify/sharp/region.py"
SHARPS = "workbench/certify/sharp/scalars.py"
TSHARP = "tests/test_sharp_roa.py"
MUTANTS += [
    # --- the sharp region (Lemma S, docs/sharp_roa.md; issue 39) ------------------------------
    m("sharp-drops-the-g_x-cross-term", "sharp region", SHARPR, "+ b * S.N_gx * X * Y\n",
      "+ 0 * S.N_gx * X * Y\n", [TSHARP + "::test_level_matches_the_documented_formula"], count=2),
    m("sharp-convolution-drops-the-diagonal-cell", "sharp region", SHARPS,
      "    return fl.fadd((lo, hi), _hull0(diag_lo * h, diag_hi * h))\n", "    return lo, hi\n",
      [TSHARP + "::test_interval_convolution_closed_form"]),
    m("sharp-weight-at-the-cell-lower-end", "sharp region", SHARPS,
      "    w_half = fl.libm_enclosure(np.exp(c * s_hi / 2))[1]", "    w_half = fl.libm_enclosure(np.exp(c * s_lo / 2))[1]",
      [TSHARP + "::test_scalars_of_the_constant_one_are_above_their_closed_forms"]),
    m("sharp-t-cell-near-corner", "sharp region", SHARPR,
      "        X = exact_arb(upper(two.sqrt() * exact_arb(t0).cos()))",
      "        X = exact_arb(upper(two.sqrt() * exact_arb(t1).cos()))",
      [TSHARP + "::test_one_t_cell_takes_the_far_corner"]),
]
MUTANTS += [
    m("sharp-full-kernel-drops-the-nu-R-term", "sharp region", SHARPR,
      "    m = (1 - eta) * c - nuR - ", "    m = (1 - eta) * c - 0 * nuR - ",
      [TSHARP + "::test_eps_terms_match_the_documented_formulas"]),
    m("sharp-gain-only-drops-Gamma-nu-in-ell", "sharp region", SHARPR,
      "S.L_Y * Y + Gam * S.G1) + Gam\n", "S.L_Y * Y + Gam * S.G1) + 0 * Gam\n",
      [TSHARP + "::test_eps_terms_match_the_documented_formulas"]),
]
SHARPC = "workbench/certify/sharp/chain.py"
TCSHARP = "tests/test_certify_sharp.py"
MUTANTS += [
    # --- certify --variant sharp (docs/sharp_roa.md, "certify --variant sharp"; issue 39) -------
    m("sharp-row-region-at-eps-zero", "sharp certify", CERT, "        region = region_at(cells, th, upper)\n",
      "        region = region_at(cells, th, 0.0)\n", [TCSHARP + "::test_rows_follow_the_bracket"]),
    m("sharp-bisection-swapped", "sharp certify", SHARPC, "        if certified(mid):\n            lo = mid\n",
      "        if not certified(mid):\n            lo = mid\n",
      [TCSHARP + "::test_the_bracket_is_certified_below_and_not_above"]),
    m("sharp-best-row-by-margin", "sharp certify", CERT, "        if by_region and want is Verdict.PASS:\n",
      "        if False:\n", [TCSHARP + "::test_best_sharp_row_is_the_largest_region_not_the_largest_margin"]),
    m("sharp-margin-from-the-ball-midpoint", "sharp certify", CERT,
      "        margin = math.log10(max(th.eps_lo, 1e-300)) - math.log10(max(upper, 1e-300))\n",
      "        margin = math.log10(max(th.eps_hi, 1e-300)) - math.log10(max(upper, 1e-300))\n",
      [TCSHARP + "::test_rows_follow_the_bracket"]),
]
FLOATE = "workbench/certify/float_error.py"
TFLOAT = "tests/test_float_error.py"
MUTANTS += [
    # --- the rounding allowance of the deployed network (certify --arithmetic; issue 41) ----------
    m("float-dot-product-gamma-dropped", "float32 allowance", FLOATE,
      "    ez = mm_upper(t.ex, aW) + g1 * (mm_upper(xh, aW) + np.abs(b)) + (n + 1) * fmt.eta\n",
      "    ez = mm_upper(t.ex, aW) + (n + 1) * fmt.eta\n", [TFLOAT + "::test_one_layer_against_exact_rationals"]),
    m("float-tanh-rounding-dropped", "float32 allowance", FLOATE,
      "        ea = L * ez + T * u * np.minimum(1.0, wide_mag) + T * eta\n", "        ea = L * ez\n",
      [TFLOAT + "::test_activation_step_against_torch"]),
    m("float-tangent-product-rounding-dropped", "float32 allowance", FLOATE,
      "    eda = es * dzh + sm * edz + u * sh * dzh + eta\n", "    eda = es * dzh + sm * edz + eta\n",
      [TFLOAT + "::test_activation_step_against_torch"]),
    m("float-deployed-upper-without-allowance", "float32 allowance", FLOATE,
      "        return Bound(lo, float(next_up(next_up(b.upper + e))) if e else float(b.upper), at)\n",
      "        return Bound(lo, float(b.upper), at)\n",
      [TFLOAT + "::test_deployed_bounds_widen_the_upper_and_keep_sound_lowers"]),
]
BOXL = "workbench/certify/box_lower.py"
TBOXL = "tests/certify/test_box_lower.py"
MUTANTS += [
    # --- honest lower bounds on a parameter box (issue 40, item 3) ---------------------------------
    m("box-lower-probes-the-centre-only", "box lower bound", BOXL,
      "        probes += [{name: lo}, {name: hi}]\n", "        probes += []\n",
      [TBOXL + "::test_probe_plants_are_the_centre_the_ends_and_the_corners",
       TBOXL + "::test_box_lower_is_a_real_error_at_a_plant_of_the_box"]),
    # (mig → mag is not a useful mutant here: the point enclosures are ~1e-12 wide, below any reference)
    m("box-lower-sum-of-maxima-at-different-points", "box lower bound", BOXL,
      "                low[name] = sum(low[t] for t in ts)\n",
      "                low[name] = sum(low[t].max() for t in ts) + 0 * low[ts[0]]\n",
      [TBOXL + "::test_box_lower_is_a_real_error_at_a_plant_of_the_box"]),
]
BB = "workbench/certify/search/branch_bound.py"
TBUD = "tests/certify/test_budget.py"
MUTANTS += [
    # --- budgets that hold (issue 42, item 3): each mutant lets a run outlast its deadline -----------
    m("budget-measured-round-not-cut", "budget", BB,
      "            cut = per_leaf is not None and fits < want\n", "            cut = False\n",
      [TBUD + "::test_a_round_whose_cost_was_measured_is_cut_before_it_starts"]),
    m("budget-first-round-in-one-call", "budget", BB,
      "            chunked = per_leaf is None and fits < want\n", "            chunked = False\n",
      [TBUD + "::test_a_round_of_leaves_is_cut_to_end_by_the_deadline",
       "tests/certify/test_sups.py::test_the_budget_is_checked_inside_the_uniform_phase"]),
    m("budget-chunks-not-sized-by-their-cost", "budget", BB,
      "                size = min(size, int(left / (SAFETY * each)))\n", "                size = size\n",
      ["tests/certify/test_sups.py::test_the_budget_is_checked_inside_the_uniform_phase"]),
    m("budget-kernel-models-not-stopped", "budget", BB,
      "        if done < total:\n", "        if False:\n",
      [TBUD + "::test_a_budget_that_ends_in_the_kernels_models_is_refused_with_what_it_would_take"]),
    m("budget-no-finish-reserve", "budget", BB,
      "        self.stop_at = self.deadline - (finish_reserve(self.max_seconds) if local_search else 0.0)\n",
      "        self.stop_at = self.deadline\n",
      [TBUD + "::test_a_round_of_leaves_is_cut_to_end_by_the_deadline"]),
]
MUTANTS += [
    # --- the end of the uniform phase priced (issue 42, item 2) -------------------------------------
    m("uniform-end-leaf-cells-priced-as-uniform", "search", BB,
      "        return LEAF_CELL_COST * split * split * int(np.count_nonzero(bad)) <= 2 * bad.size\n",
      "        return 8 * int(np.count_nonzero(bad)) <= bad.size\n",
      ["tests/certify/test_sups.py::test_the_uniform_phase_ends_when_the_bad_cells_are_cheaper_as_leaves"]),
    # --- an own plant's kernel to x-order 4 (issue 40, item 6) -------------------------------------
    m("general-kernel-stops-at-x-order-3", "kernel", "workbench/certify/enclose/kernel_general.py",
      "A_MAX = 4\n", "A_MAX = 3\n",
      ["tests/certify/test_kernel_general.py::test_specialisation_agrees_with_the_exponential_closed_form",
       "tests/certify/test_recipe.py::test_the_defaults_are_the_documented_ones"]),
]
MUTANTS += [
    # --- two-sided ReLU planes for k̂_ν, k̂_x, k̂_xν (issue 42, item 1) ------------------------------
    m("relu-planes-sides-swapped", "relaxation", LTAN,
      "        s = np.where(pos, su[k][:, None, :], sl[k][:, None, :])\n",
      "        s = np.where(pos, sl[k][:, None, :], su[k][:, None, :])\n",
      [T + "test_relu_planes.py::test_relu_jet_bounds_contain_exact_values_on_random_cells",
       T + "test_relu_planes.py::test_relu_derivative_cells_contain_the_arb_network_and_are_tighter"]),
    m("relu-tangent-lower-intercept-sign", "relaxation", LTAN,
      "        c_lo = np.where(on | off | dpos | dneg, 0.0, -cl)\n",
      "        c_lo = np.where(on | off | dpos | dneg, 0.0, cl)\n",
      [T + "test_relu_planes.py::test_relu_planes_hold_on_the_box"]),
    m("relu-chord-intercept-one-end", "relaxation", LTAN,
      "    return a, np.maximum(left, right)\n", "    return a, right\n",
      [T + "test_relu_planes.py::test_relu_planes_hold_on_the_box"]),
    m("relu-plane-constant-rounding-dropped", "rounding: linear jet", LTAN,
      "    v = _up(rad[:, None, :] + _up(gamma_up(w) * np.abs(psi)))\n",
      "    v = rad[:, None, :]\n",
      [T + "test_relu_planes.py::test_the_two_sided_constant_covers_its_float_sum_exactly"]),
]
MUTANTS += [
    # --- the linear jet's cross term through the slope vectors (issue 42, item 1) -------------------
    m("cross-slopes-remainder-dropped", "remainder dropped", LTAN,
      "    ca = next_up(next_up(rxt * np.maximum(next_up(B2[1] - sv[0]), next_up(sv[1] - B2[0]))) + rest_a)\n",
      "    ca = next_up(rxt * np.maximum(next_up(B2[1] - sv[0]), next_up(sv[1] - B2[0])))\n",
      [LTT + "::test_the_cross_term_bound_holds_at_its_extreme_points_exactly"]),
    m("cross-slopes-other-side-remainder-dropped", "remainder dropped", LTAN,
      "    cb = next_up(next_up(rnt * np.maximum(next_up(T2[1] - sw[0]), next_up(sw[1] - T2[0]))) + rest_b)\n",
      "    cb = next_up(rnt * np.maximum(next_up(T2[1] - sw[0]), next_up(sw[1] - T2[0])))\n",
      [LTT + "::test_the_cross_term_bound_holds_at_its_extreme_points_exactly"]),
    m("cross-slopes-deviation-without-remainder", "remainder dropped", LTAN,
      "    by_aff = affine_radius(np.abs(aff_s) * r + aff_e)\n", "    by_aff = affine_radius(np.abs(aff_s) * r)\n",
      [LTT + "::test_the_cross_term_bound_holds_at_its_extreme_points_exactly"]),
    m("cross-slopes-centre-term-one-sided", "sign", LTAN,
      "    ca = next_up(next_up(rxt * np.maximum(next_up(B2[1] - sv[0]), next_up(sv[1] - B2[0]))) + rest_a)\n",
      "    ca = next_up(next_up(rxt * next_up(B2[1] - sv[0])) + rest_a)\n",
      [LTT + "::test_the_cross_term_bound_holds_at_its_extreme_points_exactly"]),
]
MUTANTS += [
    # --- the Arb network's passes kept per input (the precise centres of --tight) -------------------
    m("arb-branch-pass-kept-without-its-nu", "precise centres", "workbench/certify/enclose/network/exact.py",
      '                g, dg = self._kept(("branch", float(nu)), lambda nu=float(nu): self._branch(nu))',
      '                g, dg = self._kept(("branch",), lambda nu=float(nu): self._branch(nu))',
      [T + "test_certify.py::test_arb_network_kept_passes_give_what_fresh_passes_give"]),
]
