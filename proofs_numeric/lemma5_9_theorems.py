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
    x = np.arange(n + 1) / n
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
            s *= math.sqrt(target_omega / om)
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
                             "log10_Omega0": log_om0, "eps": eps}
                    if kind == "Om":
                        # Ω(u(t)) ≤ M Ω(u₀)e^{-ct/2}: compare log10 of the ratio with log10 M
                        lm = np.log10(np.maximum(meas, 1e-300))
                        d = decide_le(lm, np.abs(np.log10(np.maximum(meas + err, 1e-300)) - lm), logM)
                        j = d.index[0]
                        d = Decision(d.verdict, 10.0 ** (lm[j] - logM) if lm[j] - logM > -300 else 0.0, d.index,
                                     float(meas[j]), float(err[j]), math.inf, float(lm[j] - logM))
                        where["t"] = float(tt[keep][j])
                        where["log10_M"] = logM
                        decs["T5" if gain_only else "T3"].append((d, where, int(keep.sum())))
                    else:
                        d = decide_le(meas, err, 1.0)
                        where["t"] = float(tt[keep][d.index[0]])
                        decs[kind].append((d, where, int(keep.sum())))
            if case.name == cases(quick)[0].name:
                findings["T5" if gain_only else "T3"].append(_outside(case, cst, shapes, n, T, gain_only, pert,
                                                                      (eps, om_, ph)))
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
    for key, (lab, eq, stmt) in spec.items():
        if decs[key]:
            out += grouped(eq, cite(lab), stmt, decs[key], note, id=f"{lab}:trajectories")
    for key, rows in findings.items():
        for f in rows:
            if f is not None:
                out.append(f)
    return out


def _outside(case, cst, shapes, n, T, gain_only, pert, eps_pair) -> Claim | None:
    """How far outside Ω₀ the theorem's inequality holds on [0, T] (a finding)."""
    logM, log_om0 = cst.M.log10, cst.Omega0.log10
    levels = [10.0**e for e in (-200, -100, -40, -20, -10, -6, -3)] + [0.01, 0.1, 0.3, 1.0, 2.0, 4.0, 8.0, 16.0]
    levels = [v for v in levels if math.log10(v) > log_om0]
    rows = []
    T = 3 * T  # long enough for the slow trajectories near the region of attraction to settle
    for om in levels:
        res = _run(case.plant, shapes[:1], n, T, gain_only, pert, eps_pair, om)[0]
        t, N = res
        if t.size < 2:
            rows.append((om, math.inf, False))
            continue
        ratio = _ratios(t, N, "Om")[1:]
        converged = bool(N[5][-1] <= 1e-6 * N[5][0]) and t[-1] >= T - 1e-9
        rows.append((om, float(np.log10(np.max(ratio))) if np.all(np.isfinite(ratio)) else math.inf, converged))
    holds = [r for r in rows if r[1] <= logM and r[2]]
    fails = [r for r in rows if not (r[1] <= logM and r[2])]
    largest = max((r[0] for r in holds), default=None)
    smallest_fail = min((r[0] for r in fails), default=None)
    lab = "theorem:loc_stability_base_exact_k" if gain_only else "theorem:loc_stability_base"
    where = {"plant": case.name, "log10_Omega0": log_om0, "log10_M": logM,
             "largest_Omega_u0_holding": largest, "decades_above_Omega0": (math.log10(largest) - log_om0) if largest else None,
             "smallest_Omega_u0_failing": smallest_fail,
             "log10_effective_M": {f"{r[0]:.3g}": round(r[1], 3) for r in rows}}
    return Claim("eq:omega_def_pbc" if gain_only else "eq:u_norm_def", cite(lab),
                 "finding: Ω(u(t)) ≤ MΩ(u₀)e^{-ct/2} on [0,T] for Ω(u₀) > Ω₀ (outside the hypothesis)",
                 Verdict.PASS if not fails else Verdict.FAIL,
                 max(0.0, min(1.0, 10.0 ** (max(r[1] for r in rows) - logM))) if rows else 0.0, where, len(rows),
                 "a trajectory counts as holding when it converges (Ω(T) ≤ 1e-6 Ω(u₀)) and M' = max_t Ω(u(t))"
                 "e^{ct/2}/Ω(u₀) ≤ M on [0,T]; a non-converging one breaks the bound at a finite time beyond T",
                 plants="paper plant" if case.name == cases(True)[0].name else case.name,
                 id=f"{lab}:outside-Omega0", finding=True)
