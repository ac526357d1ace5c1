"""Enclosures: sets of floats proved to contain the true functions over points and cells.

* :mod:`.expr`        — sympy expression → Arb function (β over boxes);
* :mod:`.beta`        — β and its derivatives as Arb functions, per plant family;
* :mod:`.beta_taylor` — ∂_ν^k β at the sensors over ν-intervals (the network's branch input);
* :mod:`.series`, :mod:`.kernel_beta`, :mod:`.kernel` — the true kernel k of eq. `kernel`
  by power series with proved remainders;
* :mod:`.network`     — the DeepONet k̂ and its derivatives.

Built only on :mod:`..arith`; used by :mod:`..providers` and :mod:`..search`.
"""
