"""Issue 38, item 8b: an unused ``--beta-param`` is refused (it was accepted silently)."""

from __future__ import annotations

import pytest

from workbench import plants
from workbench.cli import main
from workbench.commands import simulate as simulate_command
from workbench.errors import InputError


def _no_work(*a, **k):
    raise AssertionError("the run started with an unused --beta-param")


def test_an_unused_beta_param_is_refused_naming_it(monkeypatch, capsys):
    monkeypatch.setattr(simulate_command, "simulate", _no_work)
    assert main(["simulate", "--beta", "a*cos((3+nu)*x)", "--beta-param", "a=5", "--beta-param", "b=2",
                 "--ic", "const:0.1", "--T", "0.01"]) == 3
    err = capsys.readouterr().err
    assert "--beta-param b" in err and len(err.strip().splitlines()) == 1


def test_unused_parameters_are_refused_by_the_library_and_for_a_family_range():
    from workbench.operator.family import FamilyRange

    with pytest.raises(InputError, match="--beta-param b: not used"):
        plants.expression("a*cos((3+nu)*x)", {"a": 5.0, "b": 2.0})
    with pytest.raises(InputError, match="--beta-param b: not used"):
        FamilyRange("expression", "a", 4.0, 5.0, (("b", 2.0),), beta="a*cos((3+nu)*x)")
    assert dict(plants.expression("a*cos((3+nu)*x)", {"a": 5.0}).params)  # a used parameter is fine
