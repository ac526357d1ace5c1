"""Recirculation functions β(x, ν) of the plant u_t = u_x + β(x, u(0,t)) u(0,t) (eq. `ut_def`).

One module per family (each owns its numpy functions and derivatives, its sympy form, its
spec round trip, its compiled-loop code and its supported parameter range):

* :mod:`.chebyshev`   — the paper's plant β = A cos((γ+ν) arccos x) (Section X);
* :mod:`.exponential` — β = a(ν) e^{λ(ν)x}, closed-form kernel k = -a e^{(λ+a)x};
* :mod:`.polynomial`  — β = Σ_j (c_j0 + c_j1 ν) x^j;
* :mod:`.expression`  — any sympy formula in x and nu.

:mod:`.base` holds :class:`Plant`, :class:`PlantFamily` and :class:`CompactSet`;
:mod:`.spec` the text form; :mod:`.registry` the list of families.
"""

from .base import NU, X, CompactSet, Parameter, Plant, PlantFamily
from .chebyshev import chebyshev
from .exponential import exponential
from .expression import expression, parse_beta
from .polynomial import polynomial
from .registry import FAMILIES, family
from .spec import from_spec, to_spec

__all__ = [
    "Plant", "PlantFamily", "Parameter", "CompactSet", "X", "NU",
    "chebyshev", "exponential", "expression", "polynomial", "parse_beta",
    "FAMILIES", "family", "from_spec", "to_spec",
]
