"""Empirical regions of attraction: bisection on the initial amplitude, sweeps, executors.

For a plant, an initial-condition *shape* s (``initial.shape_values``: ``const``, ``sin:M``,
``random:SEED``, ``file:PATH.npy``, scaled to max|s| = 1) and a controller, the run from
u₀ = A·s is called **stable** when, over the horizon T,

    no blow-up (‖u‖_L2 stays finite and below ``blowup_l2`` = 100)  and  Ω(u(T)) ≤ fraction · Ω(u₀),

with Ω the norm of eq. `u_norm_def` (the blow-up test is on ‖u‖_L2, which converges with
the grid; an Ω threshold can be added).  Each evaluation records simulate's outcome
(converged, blew_up, settled_elsewhere, not_settled).  The verdict depends on T and on the fraction, so
both travel with every result (:class:`Criterion`).  :func:`find_boundary` brackets the
boundary amplitude in [amp_min, amp_max] and bisects geometrically (midpoint √(lo·hi))
until hi/lo ≤ 1 + rtol; it reports the largest stable amplitude found (``boundary``), the
smallest unstable one (``unstable_at``) and Ω(u₀) at the boundary, which is what
Theorems 3 and 5 bound from below by Ω₀ (the ratio is the conservatism of the theory).
Bisection assumes the stable amplitudes form an interval [0, A*); where they do not, it
finds *a* boundary point.  With ``scan`` > 0 it then runs that many amplitudes evenly
spaced around the result, and the point's :class:`Band` gives [first failure, last
success] over every evaluation: an interleaved band where stability is not monotone in
the amplitude, else the bracket; its resolution (scan spacing) and tolerance (rtol) travel
with it.  A gs-operator point is identified by the sha256 of its weights, not its path.

:func:`roa_sweep` runs many points (γ × shape × controller) on local processes
(``concurrent.futures.ProcessPoolExecutor``, the default), serially (``workers=1``) or on a
Dask cluster (``scheduler`` = address or ``distributed.Client``).  Each finished point is
appended to a JSONL file at once, so an interrupted sweep resumes without redoing finished
points; a point that raises (or whose worker dies) is recorded with ``status: "failed"``
and its error, and is retried on the next resume.

:func:`theory_omega0` gives the theoretical Ω₀ of both approaches at their best c (the
constants engine, ``workbench.constants.optimal_c``) and best B_ν from a list, and
:func:`decay_constant` the empirical M in Ω(u(t)) ≤ M Ω(u₀) e^{-ct/2} (eq. `Omega_bound`
of Theorems 3 and 5).
"""

from .bisect import decay_constant, find_boundary, horizon_verdicts, run_amplitude, HorizonVerdicts
from .bisect import band_of, bisect_and_scan
from .points import Band, Criterion, Evaluation, PointResult, RoaPoint, RoaResult, SimSettings, network_identity
from .storage import load_results, repair_results
from .sweep import roa_sweep, sweep_points
from .theory import (format_table, omega0_columns, omega0_columns_text, summary_rows, theory_log10, theory_omega0,
                     theory_sharp)

__all__ = [
    "Criterion", "SimSettings", "RoaPoint", "Evaluation", "PointResult", "RoaResult", "HorizonVerdicts", "Band",
    "band_of", "bisect_and_scan", "network_identity",
    "find_boundary", "run_amplitude", "horizon_verdicts", "decay_constant", "load_results", "repair_results",
    "roa_sweep", "sweep_points", "theory_omega0", "theory_sharp", "theory_log10", "omega0_columns", "omega0_columns_text", "summary_rows", "format_table",
]
