"""Benchmark `constants`: a 200-point c-sweep of every constant (both approaches, three
variants, Arb enclosures) and the IPOPT optimisation of c for one bound set.

Targets (issue 3): sweep ≤ 10 s, optimisation ≤ 2 s on the 2-core machine.
"""

from __future__ import annotations

import time

import numpy as np

from ..constants import constants, optimal_c
from ..constants.casadi_ import log_sweep

PAPER = ("5", "7.85398", "48.0155", "30.9529")


def run(quick: bool) -> str:
    n = 20 if quick else 200
    rows = []
    # warm-up: compile the chains (sympy -> closures, CasADi Functions) once
    for ap in ("full-kernel", "gain-only"):
        for v in ("printed", "corrected", "tightened"):
            constants(ap, 1.0, PAPER, "0.1", v)
            log_sweep(ap, [1.0], [float(b) for b in PAPER], 0.1, v)
    t0 = time.perf_counter()
    count = 0
    for ap in ("full-kernel", "gain-only"):
        cs = np.linspace(1.0 if ap == "gain-only" else 0.05, 10.0, n)
        for v in ("printed", "corrected", "tightened"):
            for c in cs:
                r = constants(ap, float(c), PAPER, "0.1", v)
                count += len(r.values)
    t_sweep = time.perf_counter() - t0
    rows.append(("Arb sweep: %d c × 2 approaches × 3 variants (%d enclosures)" % (n, count), t_sweep, 10.0))
    t0 = time.perf_counter()
    for ap in ("full-kernel", "gain-only"):
        cs = np.linspace(1.0 if ap == "gain-only" else 0.05, 10.0, n)
        for v in ("printed", "corrected", "tightened"):
            log_sweep(ap, cs, [float(b) for b in PAPER], 0.1, v)
    rows.append((f"CasADi log-domain sweep, same grid (double)", time.perf_counter() - t0, None))
    for ap in ("full-kernel", "gain-only"):
        t0 = time.perf_counter()
        o = optimal_c(ap, [float(b) for b in PAPER], 0.1, "printed")
        rows.append((f"optimal c, {ap} printed (c* = {o.c:.4g}, log10 Ω₀ = {o.Omega0.log10:.4f}, {o.solver_status})",
                     time.perf_counter() - t0, 2.0))
    t0 = time.perf_counter()
    o = optimal_c("full-kernel", [float(b) for b in PAPER], 0.1, "printed", epsilon=10**-2.45)
    rows.append((f"optimal c s.t. ε=10^-2.45 < ε*(c), full-kernel (c* = {o.c:.4g})", time.perf_counter() - t0, 2.0))
    lines = ["| task | seconds | target |", "|---|---|---|"]
    for name, t, target in rows:
        verdict = "" if target is None else (f"≤ {target:g} s " + ("met" if t <= target else "MISSED"))
        lines.append(f"| {name} | {t:.3f} | {verdict} |")
    return "\n".join(lines)
