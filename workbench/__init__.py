"""workbench: verification and analysis of neural-operator gain-scheduled PDE backstepping.

The user API (torch is imported only by the jobs that use a network):

* plants: :class:`Plant`, :class:`PlantFamily`, :class:`CompactSet`, :func:`from_spec`,
  :func:`to_spec` — β(x, ν) of eq. `ut_def` (``workbench.plants``);
* :func:`estimate_bounds` → :class:`Bounds` — B̆ and K, sampled (``workbench.bounds``);
* :func:`solve_kernel` → :class:`KernelSolution` — eq. `kernel` (``workbench.kernels``);
* :func:`constants` → :class:`Constants` — Theorems 3 and 5; ε* is the step ``eps_star``
  (``workbench.constants``);
* :func:`certify` → :class:`Certificate` — a network against ε*(c) (``workbench.certify``);
* :func:`simulate` → :class:`SimResult` — the closed loop (``workbench.simulate``);
* :func:`roa_sweep` → :class:`RoaResult` — empirical regions of attraction (``workbench.roa``);
* :class:`Verdict` — PASS / FAIL / UNDECIDED and the exit codes (``workbench.verdict``).
"""

from __future__ import annotations

# The names below shadow the sub-packages of the same name: ``workbench.constants`` and
# ``workbench.certify`` are the functions; import from a package with
# ``from workbench.certify import ...`` (importing it does not import torch).
from .bounds import Bounds, estimate_bounds
from .certify import Certificate, certify
from .constants import Constants, constants
from .errors import InputError
from .kernels import KernelSolution, solve_kernel
from .plants import CompactSet, Plant, PlantFamily, from_spec, to_spec
from .roa import RoaResult, roa_sweep
from .simulate import SimResult, simulate
from .verdict import Verdict

__all__ = [
    "Plant", "PlantFamily", "CompactSet", "from_spec", "to_spec", "Bounds", "estimate_bounds",
    "KernelSolution", "solve_kernel", "Constants", "constants", "SimResult", "simulate",
    "RoaResult", "roa_sweep", "Verdict", "InputError", "Certificate", "certify", "fit_single_plant",
]


def fit_single_plant(plant, B_nu, out, **kw):
    """Train and save a certifiable full-kernel DeepONet for one plant (``workbench fit``); see
    :func:`workbench.operator.single_plant.fit_single_plant` (imported on call: torch is loaded then)."""
    from .operator.single_plant import fit_single_plant as _fit

    return _fit(plant, B_nu, out, **kw)
