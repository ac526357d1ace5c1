"""Benchmark of the kernel solver against the paper notebook's loop and a competent direct solve.

Three methods side by side, on the exponential plant (closed-form kernel), one ν, one core:

* notebook — the published notebook's recursion, re-implemented here as written:
  κ_i = h·Σ_{m=1}^{i-1} κ_{i-m} β_m − β_i, each row summed with Python's built-in ``sum``
  over a numpy array (first order; the dropped j = 0 term shifts the kernel by one cell);
* direct   — O(n²) forward substitution of this solver's trapezoid scheme, ``np.dot`` per row;
* fft      — this solver (``workbench.kernels``), O(n log n).

Then the issue's other targets: FFT vs direct agreement at n = 8192, n = 2²⁰, the
reference mode for 100 ν values, and k, k_ν, k_x, k_xν for 1000 ν values at n = 1000.
Times are the best of a few repeats (``time.perf_counter``).
"""

from __future__ import annotations

import time

import numpy as np

from .. import kernels, plants
from ..kernels import notebook_loop

NU = 0.3


def direct_kernel(beta: np.ndarray, h: float) -> np.ndarray:
    """Competent O(n²) forward substitution of the trapezoid scheme, one np.dot per row."""
    n1 = len(beta)
    k = np.empty(n1)
    k[0] = -beta[0]
    denom = 1.0 - 0.5 * h * beta[0]
    for i in range(1, n1):
        s = 0.5 * beta[i] * k[0] + np.dot(beta[i - 1 : 0 : -1], k[1:i])
        k[i] = (-beta[i] + h * s) / denom
    return k


def _best_time(fn, repeats: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _error(plant, fn, n: int) -> float:
    x = np.arange(n + 1) / n
    return float(np.max(np.abs(fn(plant.beta(x, NU), 1.0 / n) - plant.closed_form_kernel(x, NU)[0])))


def _smallest_n(plant, fn, target: float) -> int:
    """Smallest n with sup error <= target (errors decrease monotonically in n here)."""
    hi = 2
    while _error(plant, fn, hi) > target:
        hi *= 2
    lo = hi // 2
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if _error(plant, fn, mid) <= target else (mid, hi)
    return hi


def _fmt_t(t: float) -> str:
    return f"{t * 1e3:10.3f} ms" if t < 10 else f"{t:10.2f} s "


def run(quick: bool = False) -> str:
    plant = plants.exponential()
    ns = [100, 1000] if quick else [100, 1000, 10_000]
    methods = {
        "notebook": lambda b, h: notebook_loop(b, h),
        "direct": lambda b, h: direct_kernel(b, h),
        "fft": lambda b, h: kernels.kernel_from_samples(b, h),
    }
    rows, times, errs = [], {}, {}
    for n in ns:
        x = np.arange(n + 1) / n
        beta = plant.beta(x, NU)
        exact = plant.closed_form_kernel(x, NU)[0]
        for name, fn in methods.items():
            reps = 1 if (name == "notebook" and n >= 10_000) else 3
            t, k = _best_time(lambda: fn(beta, 1.0 / n), reps)
            e = float(np.max(np.abs(k - exact)))
            times[name, n], errs[name, n] = t, e
            rows.append(f"| {name:8s} | {n:>7d} | {_fmt_t(t)} | {e:9.2e} |")
    out = ["| method   |       n |          time | max error |", "|---|---:|---:|---:|", *rows, ""]

    # n needed for error 1e-3: searched directly for the O(n²)/FFT trapezoid solvers; for the
    # notebook loop (seconds per solve) extrapolated from its observed order.
    out.append("| method   | observed order | n for error 1e-3 |")
    out.append("|---|---:|---:|")
    n1, n2 = ns[-2], ns[-1]
    for name in methods:
        p = np.log(errs[name, n1] / errs[name, n2]) / np.log(n2 / n1)
        if name == "notebook":
            need = f"{int(np.ceil(n2 * (errs[name, n2] / 1e-3) ** (1.0 / p)))} (extrapolated)"
        else:
            need = f"{_smallest_n(plant, methods[name], 1e-3)} (searched)"
        out.append(f"| {name:8s} | {p:14.2f} | {need} |")
    out.append("")
    nmax = ns[-1]
    out.append(
        f"speed-up of fft at n = {nmax}: {times['direct', nmax] / times['fft', nmax]:.0f}x over direct, "
        f"{times['notebook', nmax] / times['fft', nmax]:.0f}x over the notebook loop "
        "(targets: >= 10x and >= 500x at n = 10^4; fft time target <= 5 ms with error <= 1e-7)"
    )
    out.append("")

    # FFT vs direct at n = 8192.
    n = 8192
    beta = plant.beta(np.arange(n + 1) / n, NU)
    diff = float(np.max(np.abs(kernels.kernel_from_samples(beta, 1 / n) - direct_kernel(beta, 1 / n))))
    out.append(f"- FFT solve vs direct forward substitution at n = 8192: max difference {diff:.2e} (target <= 1e-13)")

    # Large n.
    n = 2**16 if quick else 2**20
    beta = plant.beta(np.arange(n + 1) / n, NU)
    t, k = _best_time(lambda: kernels.kernel_from_samples(beta, 1 / n), 1)
    e = float(np.max(np.abs(k - plant.closed_form_kernel(np.arange(n + 1) / n, NU)[0])))
    out.append(f"- fft at n = 2^{int(np.log2(n))}: {t:.2f} s, max error {e:.2e} (target <= 5 s at 2^20)")

    # Reference mode, 100 ν values, Chebyshev plant of the paper and the exponential one.
    for p, label in ((plant, "exponential"), (plants.chebyshev(3.0), "chebyshev γ=3")):
        nus = np.linspace(-0.5, 0.5, 100)
        t, sol = _best_time(lambda: kernels.solve_kernel(p, nus, 100, method="reference", tol=1e-12), 1)
        est = max(sol.error_estimate.values())
        rel = max(sol.error_estimate[q] / max(1.0, sol.sup(q)) for q in sol.error_estimate)
        line = (f"- reference mode, 100 ν values ({label}), n = 100: {t:.2f} s, estimated error {est:.1e} "
                f"absolute, {rel:.1e} relative to max(1, sup|q|)")
        if p.closed_form_kernel is not None:
            ex = p.closed_form_kernel(sol.x[None, :], nus[:, None])
            true = max(float(np.max(np.abs(getattr(sol, q) - e))) for q, e in zip(("k", "k_nu", "k_x", "k_xnu"), ex))
            line += f", true max error {true:.1e}"
        out.append(line + " (target <= 1e-12 in <= 2 s)")

    # 1000 ν values at n = 1000, four quantities.
    nus = np.linspace(-0.1, 0.1, 200 if quick else 1000)
    t, _ = _best_time(
        lambda: kernels.solve_kernel(plants.chebyshev(3.0), nus, 1000, quantities=("k", "k_nu", "k_x", "k_xnu")), 2
    )
    out.append(f"- k, k_ν, k_x, k_xν for {len(nus)} ν values at n = 1000 (chebyshev γ=3): {t:.2f} s (target <= 0.5 s)")
    return "\n".join(out)
