"""workbench: verification and analysis of neural-operator gain-scheduled PDE backstepping.

The user API (torch is imported only by the jobs that use a network):

* plants: :class:`Plant`, :class:`PlantFamily`, :class:`CompactSet`, :func:`from_spec`,
  :func:`to_spec` — β(x, ν) of eq. `ut_def` (``workbench.plants``);
* :func:`estimate_bounds` → :class:`Bounds` — B̆ and K, sampled (``workbench.bounds``);
* :func:`solve_kernel` → :class:`KernelSolution` — eq. `kernel` (``workbench.kernels``);
* :func:`constants` → :class:`Constants` — Theorems 3 and 5; ε* is the step ``eps_star``
  (``workbench.constants``);
* :func:`certify` → :class:`Certificate` — a network against ε*(c) (``workbench.certify``), with
  the :class:`Recipe` (every choice that changes the bounds), the :class:`Budget` and the
  :class:`PlantBox` (the plants covered) as values;
* :func:`simulate` → :class:`SimResult` — the closed loop (``workbench.simulate``);
* :func:`roa_sweep` → :class:`RoaResult` — empirical regions of attraction (``workbench.roa``);
* :class:`Verdict` — PASS / FAIL / UNDECIDED and the exit codes (``workbench.verdict``);
* :func:`plot_trajectory`, :func:`plot_omega` — figures of a :class:`SimResult`, returned as
  matplotlib Axes (``workbench.simulate.plot``).

Every name is imported on first use: ``import workbench`` itself loads no numpy, scipy, sympy
or torch.  Examples: ``examples/`` in the repository.
"""

from __future__ import annotations

import sys as _sys
import types as _types

# name → the module it lives in.  Imported on first use (PEP 562), so ``import workbench`` (and
# ``workbench --help``) loads none of numpy, scipy, sympy or torch (issue 23).
_LAZY = {
    "Plant": "plants", "PlantFamily": "plants", "CompactSet": "plants", "from_spec": "plants",
    "to_spec": "plants",
    "Bounds": "bounds", "estimate_bounds": "bounds",
    "KernelSolution": "kernels", "solve_kernel": "kernels",
    "Constants": "constants", "constants": "constants",
    "SimResult": "simulate", "simulate": "simulate",
    "RoaResult": "roa", "roa_sweep": "roa",
    "Verdict": "verdict",
    "InputError": "errors",
    "Certificate": "certify", "certify": "certify", "Recipe": "certify", "Budget": "certify", "PlantBox": "certify",
    "plot_trajectory": "simulate.plot", "plot_omega": "simulate.plot",
}

__all__ = [
    "Plant", "PlantFamily", "CompactSet", "from_spec", "to_spec", "Bounds", "estimate_bounds",
    "KernelSolution", "solve_kernel", "Constants", "constants", "SimResult", "simulate",
    "RoaResult", "roa_sweep", "Verdict", "InputError", "Certificate", "certify", "Recipe", "Budget", "PlantBox",
    "fit_single_plant",
    "plot_trajectory", "plot_omega",
]

# The names below shadow the sub-packages of the same name: ``workbench.constants``,
# ``workbench.certify`` and ``workbench.simulate`` are the functions; import from a package with
# ``from workbench.certify import ...`` (importing it does not import torch).
_SHADOWED = frozenset({"constants", "certify", "simulate"})


def __getattr__(name: str):
    from ._lazy import attribute

    return attribute(globals(), _LAZY, name)


def __dir__():
    return sorted(set(globals()) | set(__all__))


class _Package(_types.ModuleType):
    """The package module: importing a sub-package ``constants``, ``certify`` or ``simulate``
    does not rebind the package attribute of that name, which stays the function."""

    def __setattr__(self, name, value):
        if name in _SHADOWED and isinstance(value, _types.ModuleType):
            return  # the import system binding the sub-package: the function stays (``__getattr__``)
        super().__setattr__(name, value)


_sys.modules[__name__].__class__ = _Package


def fit_single_plant(plant, B_nu, out, **kw):
    """Train and save a certifiable full-kernel DeepONet for one plant (``workbench fit``).

    Imported on call (torch is loaded then); see
    :func:`workbench.operator.single_plant.fit_single_plant` for every keyword.

    Parameters
    ----------
    plant : Plant
    B_nu : float
        Half-width of the scheduling range the network is trained on.
    out : str or path
        The checkpoint directory to write (new or empty).
    **kw
        Passed on (epochs, sizes, seed, progress, ...).

    Returns
    -------
    dict
        The run's summary (the checkpoint written and its errors), as ``workbench fit --json``.

    Raises
    ------
    InputError
        On a bad plant, range or output directory.
    """
    from .operator.single_plant import fit_single_plant as _fit

    return _fit(plant, B_nu, out, **kw)
