"""Honest lower bounds on a parameter box (workbench.certify.box_lower, issue 40 item 3): the error
at real plants inside the box, so a network wrong over part of a box FAILs there."""

from __future__ import annotations

import numpy as np

from workbench import plants
from workbench.certify import certify
from workbench.certify.box_lower import box_lowers, box_plants, plant_with
from workbench.certify.recipe import Budget, PlantBox, Recipe
from workbench.kernels import solve_kernel
from workbench.operator.io import load_model
from workbench.operator.model import derivatives

EXP = "models/exponential_fullkernel"  # fitted at a0 = 1 (exponential defaults)
TERMS = ("k", "k_nu", "k_x", "k_xnu")


def test_probe_plants_are_the_centre_the_ends_and_the_corners():
    centre = plants.from_spec("exponential:1.5,0.5,-1,1")
    one = PlantBox.of(centre, {"a0": (1.0, 2.0)})
    got = [p for p, _ in box_plants(one)]
    assert got == [{}, {"a0": 1.0}, {"a0": 2.0}]
    assert dict(box_plants(one)[2][1].params)["a0"] == 2.0 and dict(box_plants(one)[2][1].params)["a1"] == 0.5
    two = PlantBox.of(centre, {"a0": (1.0, 2.0), "lam1": (0.9, 1.1)})
    got = [p for p, _ in box_plants(two)]
    assert got[:5] == [{}, {"a0": 1.0}, {"a0": 2.0}, {"lam1": 0.9}, {"lam1": 1.1}]
    assert {"a0": 1.0, "lam1": 0.9} in got and {"a0": 2.0, "lam1": 1.1} in got
    e = plants.expression("a*(1+0.3*sin(3*x)) + nu*x**2", {"a": 1.5})
    assert dict(plant_with(e, {"a": 2.0}).params)["a"] == 2.0


def test_box_lower_is_a_real_error_at_a_plant_of_the_box():
    """The lower bound over a0 ∈ [1.4, 1.6] is the error at one of its plants, measured against the
    reference (Romberg) solver at the named point: at least the lower, and close to it."""
    model = load_model(EXP)
    centre = plants.from_spec("exponential:1.5,0.5,-1,1")
    box = PlantBox.of(centre, {"a0": (1.4, 1.6)}).resolve(model)
    got = box_lowers(model, box, 0.1, Recipe.for_model(EXP, centre, box=True), TERMS,
                     {"full-kernel": TERMS})
    v, (x, nu), params = got["full-kernel"]
    assert params == {"a0": 1.6} and v > 1.0  # the far end, where the network (fitted at a0 = 1) is worst
    plant = plant_with(centre, params)
    ref = solve_kernel(plant, [nu], n=2048, method="reference")
    i = int(round(x * 2048))
    d = derivatives(model, plant, [nu], np.array([x]))
    measured = sum(abs(float(d[q][0, 0]) - float(getattr(ref, q)[0, i])) for q in TERMS)
    assert v - 1e-8 <= measured <= v * 1.001 + 1e-8


def test_a_network_wrong_over_the_box_fails_at_once():
    """The exponential network is accurate at a0 = 1 only: the box a0 ∈ [1.4, 1.6] FAILs from the
    probe plants' lower bound, whatever the box's own (wide) upper bound; a box a hair wide around
    a0 = 1 keeps a non-zero lower bound (the error at a0 = 1 itself)."""
    model = load_model(EXP)
    centre = plants.from_spec("exponential:1.5,0.5,-1,1")
    cert = certify(EXP, centre, 0.1, ("full-kernel",), (1.0,), box=PlantBox.of(centre, {"a0": (1.4, 1.6)}),
                   budget=Budget(60.0, 300), progress=None)
    assert str(cert.verdict) == "FAIL"
    s = cert.bounds.sums["full-kernel"]
    assert s.lower > 1.0 and any("lower bounds on the box from real plants" in n for n in cert.notes)
    near = plants.from_spec("exponential:1,0.5,-1,1")
    box = PlantBox.of(near, {"a0": (1 - 1e-9, 1 + 1e-9)}).resolve(model)
    got = box_lowers(model, box, 0.1, Recipe.for_model(EXP, near, box=True), TERMS, {"full-kernel": TERMS})
    assert 0 < got["full-kernel"][0] < 1e-2


def test_certify_says_when_a_formula_plant_gets_the_weaker_taylor_form(capsys, monkeypatch):
    """Issue 40, item 6: a --beta plant's kernel is enclosed to x-order 4, so a tanh network's cells get
    the third-order form as a built-in family's do, and nothing is said; were its kernel enclosed to
    x-order 3 only (as before), the second-order form would be used — and said on stderr."""
    from workbench.certify.enclose import kernel_general
    from workbench.commands.certify import _say_weaker_form

    formula = plants.expression("a*(1+0.5*nu)*exp((-1+nu)*x)", {"a": 1.0})
    recipe = Recipe.for_model(EXP, formula)
    assert recipe.taylor_order == 3
    _say_weaker_form(recipe, formula, EXP)
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(kernel_general, "A_MAX", 3)
    _say_weaker_form(Recipe.for_model(EXP, formula), formula, EXP)
    assert "enclosed to x-order 3 only, so the cells use the second-order Taylor form" in capsys.readouterr().err
    builtin = plants.from_spec("exponential:1,0.5,-1,1")
    _say_weaker_form(Recipe.for_model(EXP, builtin), builtin, EXP)
    assert capsys.readouterr().err == ""
