r"""Lemmas 4/5 (`lemma:V_bound`, `lemma:local_stability_target`), 8/9
(`lemma:lyap_loc_estimate_pbc`, `lemma:loc_exp_stability_target_pbc`) and Theorems 3/5
(`theorem:loc_stability_base`, `theorem:loc_stability_base_exact_k`) on simulated
closed-loop trajectories and their target-system transforms, c = 1:

    Lemma 4   V(t) ≤ V(0) e^{-ct/2},  V = ½∫e^{cx}(w² + w_x²),  w = u - k̂∗u
    Lemma 5   Ψ(w(t)) ≤ e^c Ψ(w₀) e^{-ct/2},            Ψ = ‖w‖² + ‖w_x‖²
    Lemma 8   V(t) ≤ V(0) e^{-ct/2},  V = (c/2)∫e^{cx}(w² + w_x²) + w(0)²/8,  w = u - k∗u
    Lemma 9   Ψ(w(t)) ≤ 4ce^c Ψ(w₀) e^{-ct/2},          Ψ = w(0)² + ‖w‖² + ‖w_x‖²
    Thm 3, 5  Ω(u(t)) ≤ M Ω(u₀) e^{-ct/2}  for Ω(u₀) ≤ Ω₀   (printed M, Ω₀ of the engine)

Closed loop: the accurate scheme (exact transport at CFL 1), n and 2n nodes (the error
of every ratio is the difference between them), t ∈ (0, T] (at t = 0 each claim is an
equality).  Full-kernel runs use k̂ = k + ε k̃ with ε = ε*/2, k̃ = cos(ωx+φ)/max(1, ω)
(‖k̃‖, ‖k̃_x‖ ≤ 1), through the ``gs-operator`` controller; gain-only runs use the exact
gain-scheduled kernel (``gs-exact``): its ε* (≈ 10⁻³²⁶ on the paper's plant) is far below
the kernel solver's own error, so those runs are *outside* the hypothesis ε < ε* — a pass
is stronger than the lemma needs.  Initial conditions: seeded smooth target states w₀ with
w₀(1) = w₀'(1) = 0, mapped to u₀ by the exact discrete inverse (so u₀ is compatible with
the feedback), scaled to Ω(u₀) = Ω₀/2.  Where Ω₀ is below double range (gain-only on the
paper's plant, 10⁻⁷¹⁴) they are scaled to Ω(u₀) = 10⁻²⁰⁰ instead: at such amplitudes the
double-precision closed loop is exactly homogeneous (β(x, ν) and k(x, ν) at |ν| < 10⁻⁹⁰
round to their values at ν = 0), so every ratio is the same at any smaller amplitude.

Finding (not a claim of the paper, excluded from the overall verdict): how far outside Ω₀
the theorems' inequality still holds on [0, T] — amplitude sweeps up to the region of
attraction, with the effective M' = max_t Ω(u(t))e^{ct/2}/Ω(u₀) against M.
"""

from __future__ import annotations

import math

import numpy as np

from workbench import kernels
from workbench.simulate import simulate
from workbench.simulate.controllers import make
from workbench.constants.result import Quantity
from workbench.verdict import Verdict

from . import Claim, Decision, cite, decide_le, grouped
from ._common import SEED, cases, constants_of

C = 1.0


def _weights(n1, h):
    w = np.full(n1, h)
    w[0] = w[-1] = h / 2
    return w


def _w0_shapes(x, rng, count):
    out = []
    for i in range(count):
        c = rng.normal(size=4) / np.arange(1, 5)
        s = (1 - x) ** 2 * (c[0] + c[1] * x + c[2] * np.cos(np.pi * x) + c[3] * np.sin(2 * np.pi * x))
        out.append(s / np.max(np.abs(s)))
    return np.array(out)


def _khat_fn(eps, om, ph):
    def predict(beta, nu, om=om, ph=ph, eps=eps):
        m = beta.shape[-1] - 1
        xg = np.arange(m + 1) / m
        return kernels.kernel_from_samples(beta, 1.0 / m) + eps * np.cos(om * xg + ph) / max(1.0, om)
    return predict


def _kernel_rows(plant, nus, x, pert):
    h = x[1] - x[0]
    beta = plant.beta(x[None, :], nus[:, None])
    return kernels.kernel_from_samples(beta, h) + pert(x)[None, :]


def _norms(u, plant, x, pert):
    """(w(0)², ‖w‖², ‖w_x‖², ∫e^{cx}w², ∫e^{cx}w_x², Ω(u)) per recorded state (rows of u)."""
    h = x[1] - x[0]
    K = _kernel_rows(plant, u[:, 0], x, pert)
    w = u - kernels.trapezoid_convolution(K, u, h)
    wx, ux = np.gradient(w, h, axis=1), np.gradient(u, h, axis=1)
    q = _weights(x.size, h)
    e = np.exp(C * x) * q
    return (w[:, 0] ** 2, w**2 @ q, wx**2 @ q, w**2 @ e, wx**2 @ e, u[:, 0] ** 2 + u**2 @ q + ux**2 @ q)


def _run(plant, shapes, n, T, gain_only, pert, eps_pair, target_omega):
    """Closed-loop runs from the target states ``shapes`` scaled to Ω(u₀) = ``target_omega``
    (a number, or one per shape); returns per shape (t, norms) over the finite records."""
    x = np.arange(n + 1) / n
    targets = np.broadcast_to(np.asarray(target_omega, float), (len(shapes),))
    h = 1.0 / n
    w0 = np.array([np.interp(x, np.linspace(0, 1, s.size), s) for s in shapes])
    u0 = np.empty_like(w0)
    for r in range(w0.shape[0]):
        # u₀ = (I - K̂(ν))⁻¹ (s w₀) with ν = u₀(0) = s w₀(0) (the convolution vanishes at x = 0),
        # s chosen so that Ω(u₀) = target: a few fixed-point passes (one suffices at tiny amplitude)
        s = 1.0
        for _ in range(4):
            nu = s * w0[r, 0]
            k = _kernel_rows(plant, np.array([nu]), x, pert)[0]
            u = np.linalg.solve(np.eye(x.size) - _conv_matrix(k, h), s * w0[r])
            om = float(_norms(u[None, :], plant, x, pert)[5][0])
            s *= math.sqrt(targets[r] / om)
        u0[r] = u
    ctrl = make("gs-exact") if gain_only else make("gs-operator", predict=_khat_fn(*eps_pair), grid_x=x)
    res = simulate(plant, ctrl, u0, scheme="accurate", n=n, T=T, record_state=True, record_every=max(1, n // 20),
                   engine="auto" if gain_only else "numpy")
    out = []
    for r in range(u0.shape[0]):
        st = res.states[r]
        ok = np.all(np.isfinite(st), axis=1)
        out.append((res.t[ok], _norms(st[ok], plant, x, pert)))
    return out


def _conv_matrix(k, h):
    from ._norms import conv_matrix

    return conv_matrix(k, h)


def _ratios(t, N, kind, M=None):
    w02, wl2, wx2, ew2, ewx2, Om = N
    decay = np.exp(-C * t / 2)
    if kind == "V4":
        V = 0.5 * (ew2 + ewx2)
        return V / (V[0] * decay)
    if kind == "L5":
        P = wl2 + wx2
        return P / (math.e**C * P[0] * decay)
    if kind == "V8":
        V = C / 2 * (ew2 + ewx2) + w02 / 8
        return V / (V[0] * decay)
    if kind == "L9":
        P = w02 + wl2 + wx2
        return P / (4 * C * math.e**C * P[0] * decay)
    if kind == "Om":
        return Om / (Om[0] * decay)  # divided by M later (M may be 10^661)
    raise ValueError(kind)


def check(quick: bool = False) -> list[Claim]:
    rng = np.random.default_rng(SEED + 9)
    n, T = (64, 3.0) if quick else (100, 6.0)
    sel = [c for c in cases(quick) if c.plant.name in ("chebyshev", "exponential")]
    sel = sel[:3] if quick else sel
    shapes = _w0_shapes(np.linspace(0, 1, 401), rng, 3 if quick else 6)
    decs = {k: [] for k in ("V4", "L5", "V8", "L9", "T3", "T5")}
    findings = {"T3": [], "T5": []}
    for case in sel:
        for gain_only in (False, True):
            cst = constants_of(case, quick, "gain-only" if gain_only else "full-kernel")
            if not cst.ok:
                continue
            eps = 0.0 if gain_only else float(cst.eps_star.value) / 2
            om_, ph = rng.uniform(0.5, 6), rng.uniform(0, 2 * np.pi)
            pert = (lambda x: 0.0 * x) if gain_only else (lambda x, e=eps, o=om_, p=ph: e * np.cos(o * x + p) / max(1.0, o))
            log_om0 = cst.Omega0.log10
            target = 0.5 * 10.0**log_om0 if log_om0 > -290 else 1e-200
            # the hypotheses, per case: Ω(u₀) ≤ Ω₀ (so V(0) ≤ R₀, Ψ(w₀) ≤ Ψ₀ through the chain) and
            # ‖k̂ - k‖ < ε*, where k̂ carries the kernel solver's own error besides the ε*/2·k̃
            kerr = _kernel_error(case.plant, case.B_nu, 2 * n)  # the 2n run gives the measured values
            eps_star = float(cst.eps_star.value) if cst.eps_star.log10 > -300 else 0.0
            why = []
            if log_om0 <= -290:
                why.append(f"Ω(u₀) = 1e-200 > Ω₀ = 10^{log_om0:.0f} (below double range; the loop is homogeneous there)")
            if not eps + kerr < eps_star:
                why.append(f"‖k̂ - k‖ ≈ {eps + kerr:.1e} ({'solver error' if gain_only else 'ε*/2 + solver error'}) "
                           f"≥ ε* = 10^{cst.eps_star.log10:.1f}")
            runs = {m: _run(case.plant, shapes, m, T, gain_only, pert, (eps, om_, ph), target) for m in (n, 2 * n)}
            logM = cst.M.log10
            for r in range(len(shapes)):
                (t1, N1), (t2, N2) = runs[n][r], runs[2 * n][r]
                common = np.intersect1d(np.round(t1, 9), np.round(t2, 9))
                i1 = np.isin(np.round(t1, 9), common)
                i2 = np.isin(np.round(t2, 9), common)
                kinds = ("V8", "L9", "Om") if gain_only else ("V4", "L5", "Om")
                for kind in kinds:
                    a, b = _ratios(t1, N1, kind)[i1], _ratios(t2, N2, kind)[i2]
                    tt = common
                    keep = tt > 0
                    meas, err = b[keep], np.abs(a[keep] - b[keep]) + 1e-12 * np.abs(b[keep])
                    where = {"plant": case.name, "state": r, "Omega_u0": float(N2[5][0]),
                             "Omega0": Quantity.of(cst.Omega0).to_json(), "eps": eps, "kernel_error": kerr}
                    if why:
                        where["outside_because"] = "; ".join(why)
                    if kind == "Om":
                        # Ω(u(t)) ≤ M Ω(u₀)e^{-ct/2}: compare log10 of the ratio with log10 M
                        lm = np.log10(np.maximum(meas, 1e-300))
                        d = decide_le(lm, np.abs(np.log10(np.maximum(meas + err, 1e-300)) - lm), logM)
                        j = d.index[0]
                        d = Decision(d.verdict, 10.0 ** (lm[j] - logM) if lm[j] - logM > -300 else 0.0, d.index,
                                     float(meas[j]), float(err[j]), math.inf, float(lm[j] - logM))
                        where["t"] = float(tt[keep][j])
                        where["M"] = Quantity.of(cst.M).to_json()
                        decs["T5" if gain_only else "T3"].append((d, where, int(keep.sum())))
                    else:
                        d = decide_le(meas, err, 1.0)
                        where["t"] = float(tt[keep][d.index[0]])
                        decs[kind].append((d, where, int(keep.sum())))
            if case.name == cases(quick)[0].name:
                # the decay bound far outside Ω₀: the first seeded state and four more (own seed)
                more = _w0_shapes(np.linspace(0, 1, 401), np.random.default_rng(SEED + 10), 4)
                findings["T5" if gain_only else "T3"].append(_outside(case, cst, np.vstack([shapes[:1], more]), n, T,
                                                                      gain_only, pert, (eps, om_, ph), quick))
    out = []
    note = (f"accurate scheme n={n},{2 * n}, T={T}, c={C:g}; ICs: seeded target states scaled to Ω(u₀) = Ω₀/2 "
            "(or 1e-200 where Ω₀ is below double range; homogeneous there)")
    spec = {
        "V4": ("lemma:V_bound", "eq:Vdot_bound", "V(t) ≤ V(0)e^{-ct/2} (full-kernel V, k̂ = k + ε*/2·k̃)"),
        "L5": ("lemma:local_stability_target", "eq:def_psi", "Ψ(w(t)) ≤ e^c Ψ(w₀) e^{-ct/2}"),
        "V8": ("lemma:lyap_loc_estimate_pbc", "eq:V_pbc_def", "V(t) ≤ V(0)e^{-ct/2} (gain-only V with w(0)²/8)"),
        "L9": ("lemma:loc_exp_stability_target_pbc", "eq:new_psi_def", "Ψ(w(t)) ≤ 4ce^c Ψ(w₀) e^{-ct/2}"),
        "T3": ("theorem:loc_stability_base", "eq:u_norm_def", "Ω(u(t)) ≤ M Ω(u₀) e^{-ct/2} for Ω(u₀) ≤ Ω₀ (printed M)"),
        "T5": ("theorem:loc_stability_base_exact_k", "eq:omega_def_pbc",
               "Ω(u(t)) ≤ M Ω(u₀) e^{-ct/2} for Ω(u₀) ≤ Ω₀ (printed M)"),
    }
    hyp = {"V4": "V(0) ≤ R₀, ε ∈ (0, ε*)", "L5": "Ψ(w₀) ≤ Ψ₀, ε ∈ (0, ε*)", "V8": "V(0) ≤ R₀, ε ∈ (0, ε*), c ≥ 1",
           "L9": "Ψ(w₀) ≤ Ψ₀, ε ∈ (0, ε*), c ≥ 1", "T3": "Ω(u₀) ≤ Ω₀, ε ∈ (0, ε*)", "T5": "Ω(u₀) ≤ Ω₀, ε ∈ (0, ε*)"}
    for key, (lab, eq, stmt) in spec.items():
        if decs[key]:
            out += grouped(eq, cite(lab), stmt, decs[key], note, id=f"{lab}:trajectories", evaluated="printed",
                           role="conclusion",
                           hypotheses=hyp[key] + " (ICs at Ω(u₀) = Ω₀/2; ε = ‖k̂ - k‖ = ε*/2 (full-kernel) or 0 "
                           "(gain-only, gs-exact) + the kernel solver's error on the 2n grid, estimated as max|k_n - k_4n| on ν ∈ {-B_ν, 0, B_ν}; k_ν's error is "
                           "not estimated)")
    for key, rows in findings.items():
        for f in rows:
            if f is not None:
                out.append(f)
    return out


def _kernel_error(plant, B_nu, n) -> float:
    """max |k_n - k_4n| on the n-grid at ν ∈ {-B_ν, 0, B_ν}: the simulator's kernel error (it
    solves eq:kernel on its own grid of n + 1 points)."""
    err = 0.0
    for nu in (-B_nu, 0.0, B_nu):
        k = {m: kernels.kernel_from_samples(plant.beta(np.arange(m + 1) / m, nu), 1.0 / m) for m in (n, 4 * n)}
        err = max(err, float(np.max(np.abs(k[n] - k[4 * n][::4]))))
    return err


# Ω(u₀) levels of the sweep outside Ω₀ (those above Ω₀ are used), then a bisection per shape
LEVELS = [10.0**e for e in (-200, -100, -40, -20, -10, -6, -3)] + [0.01, 0.1, 0.3, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0,
                                                                   64.0, 128.0, 256.0]
BISECT = 7  # steps on log Ω(u₀) between the last converging and the first non-converging level (factor 2^(1/128))
# --quick: the decades, and the octaves near the thresholds the full run finds (Ω(u₀) ≈ 5–35 on the
# paper's plant, reports/proofs_numeric.md), and three bisection steps (factor 2^(1/8)): 13 batched runs per study, not 26
LEVELS_QUICK = [10.0**e for e in (-20, -3)] + [0.1, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 256.0]
BISECT_QUICK = 3


def _outcome(res, T):
    """(log10 M', converged, max_t |u(0,t)|) of one run: M' = max_{t>0} Ω(u(t))e^{ct/2}/Ω(u₀)."""
    t, N = res
    if t.size < 2:
        return math.inf, False, math.inf
    ratio = _ratios(t, N, "Om")[1:]
    converged = bool(N[5][-1] <= 1e-6 * N[5][0]) and t[-1] >= T - 1e-9
    lm = float(np.log10(np.max(ratio))) if np.all(np.isfinite(ratio)) else math.inf
    return lm, converged, float(np.sqrt(np.max(N[0])))


def _outside(case, cst, shapes, n, T, gain_only, pert, eps_pair, quick=False) -> Claim:
    """The decay bound Ω(u(t)) ≤ MΩ(u₀)e^{-ct/2} far outside Ω₀, on several initial shapes (a finding).

    Per shape: the sweep over :data:`LEVELS`, then a bisection on log Ω(u₀) for the largest
    level whose run converges by T.  Reports the spread of that threshold over the shapes and
    the largest M' of any converging run (to compare with M)."""
    logM, log_om0 = cst.M.log10, cst.Omega0.log10
    levels = [v for v in (LEVELS_QUICK if quick else LEVELS) if math.log10(v) > log_om0]
    bisect = BISECT_QUICK if quick else BISECT
    T = 3 * T  # long enough for the slow trajectories near the region of attraction to settle
    S = len(shapes)
    runs = {s: [] for s in range(S)}  # per shape: (Ω(u₀), log10 M', converged, max|u(0,t)|)
    for om in levels:
        for s, res in enumerate(_run(case.plant, shapes, n, T, gain_only, pert, eps_pair, om)):
            runs[s].append((om, *_outcome(res, T)))
    lo, hi = np.full(S, np.nan), np.full(S, np.nan)
    for s in range(S):
        first_bad = next((i for i, r in enumerate(runs[s]) if not r[2]), None)
        if first_bad is not None and first_bad > 0:
            lo[s], hi[s] = runs[s][first_bad - 1][0], runs[s][first_bad][0]
    todo = np.isfinite(lo)
    for _ in range(bisect if todo.any() else 0):
        mid = np.where(todo, np.sqrt(lo * hi), 1.0)
        idx = np.flatnonzero(todo)
        res = _run(case.plant, shapes[idx], n, T, gain_only, pert, eps_pair, mid[idx])
        for s, r in zip(idx, res):
            o = _outcome(r, T)
            runs[s].append((float(mid[s]), *o))
            if o[1]:
                lo[s] = mid[s]
            else:
                hi[s] = mid[s]
    thresholds, censored = [], []
    for s in range(S):
        conv = [r for r in runs[s] if r[2]]
        best = max((r[0] for r in conv), default=None)
        thresholds.append(best)
        censored.append(all(r[2] for r in runs[s]))  # converged at every level: the threshold is ≥ the top one
    conv_all = [(s, r) for s in range(S) for r in runs[s] if r[2]]
    fail_all = [(s, r) for s in range(S) for r in runs[s] if not r[2]]
    worst_conv = max(conv_all, key=lambda x: x[1][1]) if conv_all else None
    dec = [math.log10(v) - log_om0 for v in thresholds if v is not None]
    lab = "theorem:loc_stability_base_exact_k" if gain_only else "theorem:loc_stability_base"
    B_nu = case.B_nu
    where = {"plant": case.name, "shapes": S, "T": T, "Omega0": Quantity.of(cst.Omega0).to_json(),
             "M": Quantity.of(cst.M).to_json(),
             "log10_Omega_u0_threshold_per_shape": [(">=" if cz else "") + f"{math.log10(v):.3f}" if v else None
                                                    for v, cz in zip(thresholds, censored)],
             "decades_above_Omega0_min": min(dec) if dec else None,
             "decades_above_Omega0_max": max(dec) if dec else None,
             "decades_spread": (max(dec) - min(dec)) if dec else None,
             "max_log10_effective_M_converging": worst_conv[1][1] if worst_conv else None,
             "at_Omega_u0": worst_conv[1][0] if worst_conv else None, "at_shape": worst_conv[0] if worst_conv else None,
             "log10_M_margin": (logM - worst_conv[1][1]) if worst_conv else None,
             "u0_at_threshold_over_B_nu": None,
             "smallest_Omega_u0_not_converging": min((r[0] for _, r in fail_all), default=None),
             "log10_effective_M_shape0": {f"{r[0]:.3g}": round(r[1], 3) for r in runs[0][:len(levels)]}}
    # |u(0,t)| at the threshold run of shape 0 against B_ν: the other hypothesis of Lemma 10
    thr0 = [r for r in runs[0] if r[2] and r[0] == thresholds[0]]
    if thr0:
        where["u0_at_threshold_over_B_nu"] = thr0[0][3] / B_nu
    # every level tried is above Ω₀; a run "holds" when it converges by T (then M' ≤ M, as M' never
    # comes near M) — a run that does not converge breaks the bound at some finite time beyond T
    holds_all = not fail_all and all(r[1] <= logM for _, r in conv_all)
    tight = 10.0 ** (worst_conv[1][1] - logM) if worst_conv and worst_conv[1][1] - logM > -300 else 0.0
    ctrl = "gs-exact (k̂ = k)" if gain_only else "gs-operator with k̂ = k + (ε*/2)k̃"
    detail = (f"{S} initial target shapes (the first seeded state and 4 more), each swept over Ω(u₀) ∈ "
              f"{{{', '.join(f'{v:g}' for v in levels)}}} and bisected ({bisect} steps) for the largest Ω(u₀) that "
              f"converges by T = {T:g} (Ω(T) ≤ 1e-6 Ω(u₀)); {ctrl}, accurate scheme n = {n}. A converging run has "
              "M' = max_t Ω(u(t))e^{ct/2}/Ω(u₀) far below M, so the comparison with M never binds: \"holds\" means "
              "\"converged by T\", and the decades above Ω₀ measure how conservative Ω₀ is, not the controller's "
              "robustness (full-kernel and gain-only differ only through Ω₀)")
    return Claim("eq:omega_def_pbc" if gain_only else "eq:u_norm_def", cite(lab),
                 "finding: Ω(u(t)) ≤ MΩ(u₀)e^{-ct/2} on [0,T] for Ω(u₀) > Ω₀ (outside the hypotheses)",
                 Verdict.PASS if holds_all else Verdict.FAIL, min(1.0, tight), where,
                 sum(len(v) for v in runs.values()), detail,
                 plants="paper plant" if case.name == cases(True)[0].name else case.name,
                 id=f"{lab}:outside-Omega0", evaluated="printed", role="conclusion", inside_hypotheses=False,
                 hypotheses=f"Ω(u₀) ≤ Ω₀ = 10^{log_om0:.2f} (which keeps |u(0,t)| ≤ B_ν = {B_nu:g}) — NOT satisfied: "
                 "every level tried is above Ω₀" + (
                     f"; at the threshold of shape 0, max_t |u(0,t)| = {where['u0_at_threshold_over_B_nu']:.3g} B_ν"
                     if where["u0_at_threshold_over_B_nu"] is not None else ""), cases=S)
