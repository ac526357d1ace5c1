"""Rounding-safe arithmetic: the bottom layer of the certifier.

* :mod:`.floats` — every outward-rounding float64 primitive, with the assumptions (IEEE-754,
  BLAS summation, libm accuracy) stated once;
* :mod:`.intervals` — :class:`Enclosure` interval arrays and rounding-safe matrix products;
* :mod:`.arb_float` — exact float ↔ Arb conversions, directed rounding of balls;
* :mod:`.arb_interval` — exact-range functions on Arb balls and exact-end-point intervals.
"""
