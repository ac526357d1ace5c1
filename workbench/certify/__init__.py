"""Certify a trained network against ε*(c): every number behind a PASS is an enclosure.

:func:`certify` → :class:`Certificate` (verdicts per approach and c); :func:`recertify`
re-runs a certificate's JSON.  The package is laid out by what each part proves, data
flowing one way (a module imports only from its own folder and the folders before it):

1. :mod:`.arith`   — rounding-safe arithmetic: every outward-rounding float primitive, with
   its assumptions (IEEE-754, BLAS summation order, libm accuracy) stated once in
   :mod:`.arith.floats`; interval arrays; exact float ↔ Arb conversions; Arb intervals;
2. :mod:`.enclose` — enclosures of β, the true kernel (power series) and the network, each
   module building its own provider from the recipe and the plant box
   (:mod:`.enclose.kernel_provider`, :mod:`.enclose.network.provider`; the plant's and a box's
   forms in :mod:`.enclose.plant_forms`);
3. :mod:`.recipe` — the values a certification is made of: the :class:`Recipe` (every choice
   that changes the bounds, versioned), the :class:`Budget` and the :class:`PlantBox`;
4. :mod:`.search`  — bounds of sups over D by branch and bound, run here or on Dask;
5. :mod:`.certificate` — ε*(c) against those bounds: PASS / FAIL / UNDECIDED, in the steps of
   the proof (settings, enclosures, constants, search, verdict, certificate).
"""

from .certificate import QUICK_SETTINGS, Certificate, PerC, certify, recertify
from .recipe import Budget, PlantBox, Recipe


__all__ = ["Budget", "Certificate", "PerC", "PlantBox", "QUICK_SETTINGS", "Recipe", "certify", "recertify"]
