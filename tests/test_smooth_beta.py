"""A --beta plant must be C² on D = [0,1] × [−B_ν, B_ν] (issue 18): decided by Arb enclosures of
its jets, so a pole is refused exactly when it lies on D."""

from __future__ import annotations

import pytest

from workbench import plants
from workbench.commands.common import require_smooth
from workbench.errors import InputError


@pytest.mark.parametrize("text", ["tan(2*x)", "1/(x-1/3)", "sqrt(x-0.5)+1", "x**2.5 + nu", "1/(nu-0.05)"])
def test_a_pole_or_branch_point_on_D_is_refused(text):
    with pytest.raises(InputError, match="not C²"):
        require_smooth(plants.expression(text), 0.1)


def test_the_same_pole_is_refused_only_when_D_reaches_it():
    p = plants.expression("1/(nu-0.5)")
    require_smooth(p, 0.1)  # the pole at ν = 0.5 lies outside [−0.1, 0.1]
    require_smooth(p, 0.49)
    with pytest.raises(InputError, match="not C²"):
        require_smooth(p, 0.6)


@pytest.mark.parametrize("text", ["3 + 2*x*cos(nu)", "exp(x*nu)*sin(3*x)", "1/(2 + x - nu)"])
def test_smooth_formulas_pass(text):
    require_smooth(plants.expression(text), 0.5)


def test_closed_form_families_are_not_checked():
    require_smooth(plants.chebyshev(3.0), 0.1)  # acos has no derivative at x = 1, but β is smooth
