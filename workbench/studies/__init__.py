"""Compute-only studies behind the reports: each module computes what one report shows.

* :mod:`.constants`   — constant sweeps against c and the bounds, order fits, monotonicity,
  tightening gains, the Lemma 8 bracket check, optimal (c, B_ν) (report ``constants``);
* :mod:`.roa`         — open-loop and paper-case runs, boundary against horizon / grid,
  the jump study (report ``roa``);
* :mod:`.convergence` — closed-form linear closed loop and self-convergence of the
  simulator schemes (report ``roa``);
* :mod:`.operator`    — notebook-target gap and Sobolev-loss study (report ``operator``).

Studies sit above the domain packages (plants, kernels, constants, operator, simulate, roa)
and below ``report`` (drawing and Markdown) and ``commands``.
"""
