"""The constants engine: every explicit constant of Theorems 3 and 5, exact at any magnitude.

Public API (explicit re-exports):

* ``constants(approach, c, bounds, B_nu, variant="printed", sups=None) -> Constants``
* ``optimal_c(approach, bounds, B_nu, variant="printed", sups=None, epsilon=None) -> OptimalC``
* ``measured_sups(plant, B_nu, n=...) -> dict`` (for the ``tightened`` variant)
* ``chain_for(approach, variant)``: the sympy steps (LaTeX, equation labels)
* ``cross_check(...)``: Arb vs mpmath vs CasADi for one point
* ``ERRATA``: the errata table (``errata`` module)

Modules: ``chain`` (symbols, Step), ``full_kernel`` and ``gain_only`` (the sympy
transcriptions), ``evaluate`` (Arb + mpmath), ``casadi_`` (log-domain CasADi functions,
elasticities, IPOPT), ``sups`` (measured kernel sups), ``errata``, ``result``.
"""

from .api import chain_for as chain_for
from .api import constants as constants
from .cross_check import cross_check as cross_check
from .chain import APPROACHES as APPROACHES
from .chain import VARIANTS as VARIANTS
from .errata import ERRATA as ERRATA
from .result import ConstantValue as ConstantValue
from .result import Constants as Constants
from .result import OptimalC as OptimalC
from .result import Quantity as Quantity


def optimal_c(approach, bounds, B_nu, variant="printed", sups=None, epsilon=None, **kw):
    """The c maximising Ω₀ (subject to ε < ε*(c) if ``epsilon`` is given); see ``casadi_``."""
    from .casadi_ import optimal_c as _opt

    return _opt(approach, bounds, B_nu, variant=variant, sups=sups, epsilon=epsilon, **kw)


def measured_sups(plant, B_nu, n=None, **kw):
    """Measured sup-norms of k, k_ν, k_x, k_xν, l, l_ν over [0,1]×[-B_ν,B_ν]; see ``sups``."""
    from .sups import measured_sups as _ms

    return _ms(plant, B_nu, n=n, **kw) if n is not None else _ms(plant, B_nu, **kw)
