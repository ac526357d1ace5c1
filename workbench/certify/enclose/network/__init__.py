"""Rigorous enclosures of the DeepONet k̂(x, ν) and its derivatives (float64, rounding covered).

* :mod:`.activations` — σ^{(j)} at points and over intervals (critical points isolated in Arb);
* :mod:`.mlp`         — Taylor-mode propagation through an MLP, as intervals and affine forms;
* :mod:`.deeponet`    — trunk features, branch coefficients, ∂_x^a ∂_ν^b k̂ over cells;
* :mod:`.float_path`  — the same recursion in plain float64 (sampling only, proves nothing);
* :mod:`.exact`       — the network and its first derivatives in Arb (a reference, and lower bounds);
* :mod:`.linear`      — rounding-safe linear relaxation (CROWN-style back-substitution), k̂ on cells.
* :mod:`.linear_tangent` — the same for the jet (value and tangents in one pass), ∂_x^a ∂_ν^b k̂, a, b ≤ 3.
"""

from ...arith.intervals import Enclosure, matmul
from .activations import MAX_ORDER, MAX_ORDER_BY_ACTIVATION, activation_range
from .deeponet import (
    ReluPatterns,
    branch_input_derivs,
    branch_pattern_hull,
    branch_taylor,
    kernel_derivative,
    kernel_enclosures,
    trunk_taylor,
)
from .float_path import kernel_derivatives_points
from .mlp import Jet, cell_center, mlp_taylor


__all__ = [
    "Enclosure", "Jet", "matmul", "activation_range", "mlp_taylor", "trunk_taylor", "branch_taylor",
    "branch_input_derivs", "kernel_derivative", "kernel_enclosures", "kernel_derivatives_points",
    "ReluPatterns", "branch_pattern_hull", "cell_center", "MAX_ORDER", "MAX_ORDER_BY_ACTIVATION",
]
