"""``workbench bench speedup``: the paper's Table I side by side (kernel time and error per dx,
the equal-accuracy times) and the closed-loop timing; ``--json`` prints the computed object.

The computation and its documentation are in :mod:`workbench.studies.speedup`; this module
prints it as a table.  The ``operator`` report writes the same numbers to ``reports/speedup.md``.
"""

from __future__ import annotations

from ..studies.speedup import CASES, PAPER_TABLE, TARGET, compute


def _s(v) -> str:
    if v is None:
        return "—"
    return f"{v * 1e3:.3g} ms" if v < 1 else f"{v:.3g} s"


def render(res: dict) -> str:
    """The tables as Markdown."""
    L = [f"Kernel time per dx (one ν; errors = max over {len(res['cases'])} (γ, ν) cases against a Romberg reference "
         f"at n = {res['reference_n']}; network: {res['model']}; 1 torch thread)", "",
         "| dx | paper analytical | paper NO | paper speedup | notebook loop | FFT solver | network (CPU) "
         "| network, cached trunk | gs-table lookup "
         "| notebook err | FFT err | network err | table err | NO / notebook speedup | fastest |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        L.append(f"| {r['dx']:g} | {r['paper_analytical_s']:g} s | {r['paper_operator_s']:g} s | {r['paper_speedup']:g}× "
                 f"| {_s(r['notebook_s'])} | {_s(r['fft_s'])} | {_s(r['operator_s'])} | {_s(r['operator_cached_s'])} | {_s(r['table_s'])} "
                 f"| {r['notebook_err']:.2e} | {r['fft_err']:.2e} | {r['operator_err']:.2e} | {r['table_err']:.2e} "
                 f"| {r['speedup_operator_vs_notebook']:.3g}× | {r['fastest']} |")
    eq = res["equal_accuracy"]
    L += ["", f"Equal accuracy: time for one kernel with max error ≤ {TARGET:g}", "",
          "| method | n | time | error | how |", "|---|---|---|---|---|"]
    for m in ("notebook", "fft", "table", "operator"):
        e = eq[m]
        extra = f" (ν-step {e['nu_step']:g}; {e['table_rows_for_nu_in_[-5,5]']} rows for ν ∈ [−5, 5])" if m == "table" else ""
        L.append(f"| {m} | {e['n'] if e['n'] is not None else '—'} | {_s(e['s'])} | {e['err']:.2e} | {e['how']}{extra} |")
    L += ["", "**Who wins.** " + "; ".join(
        f"dx = {r['dx']:g}: fastest {r['fastest']}, most accurate {r['most_accurate']}" for r in res["rows"])
        + f". At equal accuracy ({TARGET:g}): {eq['fastest']} "
        f"({_s(eq[eq['fastest']]['s'])}); the network never reaches it (error floor {eq['operator']['err']:.2g})."]
    cl = res["closed_loop"]
    L += ["", f"Closed loop like the paper's run (paper scheme, 100 nodes, dt = {cl['dt']:g}, T = {cl['T']:g}: "
          f"{cl['steps']:,} steps{', scaled to 400,000' if cl['steps'] != 400_000 else ''}; γ = 3, u₀ = 0.37; "
          f"network {cl['model']})", "",
          "| controller | engine | run to T | wall time (scaled to 400k steps) | wall − open-loop wall | one kernel call (numpy) × 400k "
          "| notebook's kernel time | max abs(u − u_gs-exact) at T |",
          "|---|---|---|---|---|---|---|---|"]
    for name, r in cl["runs"].items():
        L.append(f"| {name} | {r['engine']} | {r['T']:g} | {r['wall_s_scaled']:.3g} s | {r['kernel_share_s_scaled']:.3g} s "
                 f"| {r['kernel_s_scaled']:.3g} s | "
                 f"{'≈%g s' % r['paper_kernel_s'] if r['paper_kernel_s'] else '—'} | "
                 f"{r.get('max_abs_diff_vs_gs_exact_at_T', 0.0):.2e} |")
    L.append(f"| notebook loop (one solve × 400k) | python | — | — | — | {cl['notebook_loop_kernel_s_scaled']:.3g} s | ≈177 s | — |")
    L += ["", "'wall − open-loop wall' is the kernel's share of the run (the same loop with U = 0 subtracted); "
          "'one kernel call × 400k' times the per-step kernel call alone in numpy (for gs-exact the vectorised "
          "recursion; the compiled loop runs it faster, inside the step)."]
    m = res["machine"]
    L += ["", f"Measured in {m['seconds']:.0f} s on {m['cpus']} shared CPU cores, load average "
          f"{m['loadavg_start']} → {m['loadavg_end']} (1/5/15 min): absolute times are pessimistic when the load "
          "exceeds the core count; ratios measured in the same run are more stable."]
    return "\n".join(L)


def run(quick: bool) -> str:
    return render(compute(quick))


def run_json(quick: bool) -> dict:
    return compute(quick)


__all__ = ["compute", "render", "run", "run_json", "PAPER_TABLE", "CASES", "TARGET"]
