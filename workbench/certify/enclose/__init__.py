"""Enclosures: sets of floats proved to contain the true functions over points and cells.

* :mod:`.expr`        — sympy expression → Arb function (β over boxes);
* :mod:`.beta`        — β and its derivatives as Arb functions, per plant family;
* :mod:`.beta_taylor` — ∂_ν^k β at the sensors over ν-intervals (the network's branch input);
* :mod:`.series`, :mod:`.kernel_beta`, :mod:`.kernel` — the true kernel k of eq. `kernel`
  by power series with proved remainders;
* :mod:`.network`     — the DeepONet k̂ and its derivatives;
* :mod:`.plant_forms` — a plant's and a parameter box's forms for the enclosures;
* the providers :mod:`..search` asks for points and cells, each built from the recipe and the plant
  box in its own module: :mod:`.kernel_provider` (k), :mod:`.network.provider` (k̂),
  :mod:`.sympy_provider` (a closed form, the tests' reference).

Built only on :mod:`..arith`; used by :mod:`..recipe`, :mod:`..search` and :mod:`..certificate`.
"""
