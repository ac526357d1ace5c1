"""Certify a trained network against ε*(c): every number behind a PASS is an enclosure.

* :mod:`.certificate` — :func:`certify` → :class:`Certificate` (verdicts per approach and c);
* :mod:`.sups`        — rigorous lower/upper bounds of the error sups, branch and bound;
* :mod:`.providers`   — the true kernel and the network as enclosure providers;
* :mod:`.beta_enclosure`   — rigorous B̆ (Arb boxes) and β at the sensors over ν-intervals;
* :mod:`.kernel_enclosure` — the true kernel with proved error bounds (power series);
* :mod:`.network_bounds`   — interval Taylor mode through the DeepONet, rounding covered;
* :mod:`.sympy_provider`   — closed-form functions enclosed by Arb (tests, exponential kernel).
"""

from .certificate import QUICK_SETTINGS, Certificate, PerC, certify, recertify

__all__ = ["Certificate", "PerC", "certify", "recertify", "QUICK_SETTINGS"]
