"""B̆ and K over a plant family range (issue 40, item 5): `bounds` and `constants` with a range.

The enclosure is :func:`workbench.certify.range_bounds.range_bounds` (the one ``certify`` takes
for a box).  Checked against what it claims, never against stored numbers: its upper ends lie
above |β|, |β_ν|, |β_x|, |β_xν| of real plants of the range (the plants' own numpy forms, at
the range's ends and inside it, on a grid that includes the domain's edges), and above the
gradient norm of β for K; a degenerate box [a, a] gives the single plant's bounds; ε*(c) over a
range lies below ε*(c) of each plant in it; the CLI end to end; bad inputs refused with the flag.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from workbench.certify.range_bounds import box_beta_bounds, range_bounds
from workbench.certify.recipe import PlantBox
from workbench.cli import main
from workbench.errors import InputError
from workbench.operator.family import FamilyRange
from workbench.schemas import problems

B_NU = 0.1
FUNCTIONS = ("beta", "beta_nu", "beta_x", "beta_xnu")

RANGES = {
    "chebyshev gamma (shift)": (FamilyRange("chebyshev", "gamma", 3.0, 4.0), {}),
    "chebyshev gamma, 2 boxes (shift)": (FamilyRange("chebyshev", "gamma", 3.0, 4.0), {"boxes": 2}),
    "chebyshev amplitude (enclosed)": (FamilyRange("chebyshev", "amplitude", 4.5, 5.5), {}),
    "exponential a0 (enclosed), 2 boxes": (FamilyRange("exponential", "a0", 1.0, 2.0), {"boxes": 2}),
    "expression a (enclosed)": (FamilyRange("expression", "a", 1.0, 2.0, beta="a*cos((3+nu)*x)"), {}),
}


def _plant_sups(plant, B_nu=B_NU, nx=401, nnu=41):
    """max |f| of β and its derivatives over a grid of [0, 1] × [−B_ν, B_ν] (edges included), from
    the plant's own numpy forms; and max |∇β|₂ = hypot(β_x, β_ν) (a lower value of K)."""
    X, NU = np.meshgrid(np.linspace(0.0, 1.0, nx), np.linspace(-B_nu, B_nu, nnu), indexing="ij")
    vals = {f: np.asarray(getattr(plant, f)(X, NU), dtype=float) for f in FUNCTIONS}
    out = {f: float(np.abs(v).max()) for f, v in vals.items()}
    out["grad_beta"] = float(np.hypot(vals["beta_x"], vals["beta_nu"]).max())
    return out


@pytest.mark.parametrize("name", list(RANGES))
def test_the_range_enclosure_lies_above_every_sampled_plant(name):
    family, kw = RANGES[name]
    r = range_bounds(family, B_NU, sample=False, **kw)
    values = np.linspace(family.lo, family.hi, 7)  # both ends and five plants inside
    for v in values:
        sups = _plant_sups(family.plant_at(float(v)))
        for i, f in enumerate(FUNCTIONS):
            assert sups[f] <= r.upper[i], (name, v, f, sups[f], r.upper[i])
            assert sups[f] <= float(r.upper_strings[i])
        assert sups["grad_beta"] <= r.K_upper, (name, v)
        # the box holding v bounds it on its own
        box = next(b for b in r.boxes if b.lo <= v <= b.hi)
        for i, f in enumerate(FUNCTIONS):
            assert sups[f] <= box.upper[i], (name, v, f)
    for i in range(4):  # the range's bound is the largest box's
        assert r.upper[i] == max(b.upper[i] for b in r.boxes)


def test_the_shift_route_is_the_centre_plant_on_the_widened_range_and_is_tight():
    family = FamilyRange("chebyshev", "gamma", 3.0, 4.0)
    r = range_bounds(family, B_NU, sample=False)
    (b,), = [r.boxes]
    assert r.route == "shift" and b.box.route == "shift"
    assert b.box.half_width >= 0.5 and b.W >= B_NU + 0.5
    # exact, not loose: within the enclosure's tolerance of the largest plant value found
    ends = [_plant_sups(family.plant_at(v), nx=2001, nnu=201) for v in (3.0, 4.0)]
    for i, f in enumerate(FUNCTIONS):
        seen = max(s[f] for s in ends)
        assert seen <= r.upper[i] <= seen * (1 + 2e-3), (f, seen, r.upper[i])


@pytest.mark.slow
def test_the_enclosed_route_over_a_gamma_range_is_sound_and_looser():
    family = FamilyRange("chebyshev", "gamma", 3.0, 4.0)
    shift = range_bounds(family, B_NU, sample=False)
    enc = range_bounds(family, B_NU, route="enclosed", sample=False)
    assert enc.route == "enclosed"
    for i in range(4):
        assert enc.upper[i] >= shift.upper[i] * (1 - 1e-3)
    for v in (3.0, 3.5, 4.0):
        sups = _plant_sups(family.plant_at(v))
        assert all(sups[f] <= enc.upper[i] for i, f in enumerate(FUNCTIONS))


@pytest.mark.parametrize("plant_name, parameter, value", [("chebyshev", "amplitude", 5.0), ("chebyshev", "gamma", 3.0),
                                                          ("exponential", "lam1", 1.0)])
def test_a_degenerate_box_gives_the_single_plant_bounds(plant_name, parameter, value):
    from workbench import plants

    plant = plants.family(plant_name).build(**{parameter: value})
    lipschitz = plant_name == "chebyshev"  # the exponential family's K searches take ~15 s
    one = box_beta_bounds(PlantBox(plant), B_NU, lipschitz=lipschitz)
    box = PlantBox.of(plant, {parameter: (value, value)}).resolve(None)
    assert box.route == ("shift" if parameter == "gamma" else "enclosed")
    deg = box_beta_bounds(box, B_NU, lipschitz=lipschitz)
    if not lipschitz:
        one, deg = one.upper + (0.0,), deg.upper + (0.0,)
    else:
        one, deg = (*one.upper, one.K_upper), (*deg.upper, deg.K_upper)
    tol = 3e-4  # both searches stop at upper <= (1 + 1e-4) lower
    for a, b in zip(one, deg):
        assert abs(a - b) <= tol * max(a, b), (a, b)


def test_a_very_narrow_range_gives_the_single_plant_bounds():
    from workbench import plants

    one = box_beta_bounds(PlantBox(plants.chebyshev(gamma=3.0, amplitude=5.0)), B_NU)
    r = range_bounds(FamilyRange("chebyshev", "amplitude", 5.0, 5.0 + 1e-12), B_NU, lipschitz=False, sample=False)
    for a, b in zip(one.upper, r.upper):
        assert abs(a - b) <= 3e-4 * max(a, b)


def test_constants_over_a_range_lie_below_every_plant_of_it():
    from workbench.bounds import estimate_bounds
    from workbench.constants import constants

    family = FamilyRange("chebyshev", "gamma", 3.0, 4.0)
    r = range_bounds(family, B_NU, lipschitz=False, sample=False)
    for approach in ("full-kernel", "gain-only"):
        for c in ("0.5", "1", "2"):
            if approach == "gain-only" and float(c) < 1:
                continue
            got = constants(approach, c, r.upper_strings, repr(B_NU))
            assert got.ok, (approach, c)
            hi = float(got.ball("eps_star").upper())
            for v in (3.0, 3.25, 3.5, 4.0):
                b = estimate_bounds(family.plant_at(v), B_NU)
                # the plant's sampled sups (lower values of its true sups) and its sampled upper bounds
                for vec in (b.sampled, b.upper):
                    one = constants(approach, c, tuple(repr(float(x)) for x in vec), repr(B_NU))
                    assert hi <= float(one.ball("eps_star").lower()), (approach, c, v)


# ------------------------------------------------------------------------------------------ CLI
def _run(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_bounds_cli_with_a_range_text_and_json(capsys):
    rc, out, err = _run(capsys, ["bounds", "--plant", "chebyshev", "--gamma", "3:4", "--nx", "201", "--nnu", "41"])
    assert rc == 0 and out == ""
    assert "every plant of chebyshev, gamma ∈ [3, 4]" in err and "route shift" in err and "widened" in err
    assert "bounds vector" in err and "|ν'| <= 0.6" in err
    rc, out, _ = _run(capsys, ["bounds", "--amplitude", "4.5:5.5", "--boxes", "2", "--nx", "201", "--nnu", "41",
                               "--json"])
    assert rc == 0
    d = json.loads(out)
    assert d["route"] == "enclosed" and d["range"] == [4.5, 5.5] and d["parameter"] == "amplitude"
    assert d["plant"] == {"name": "chebyshev", "params": {"gamma": 3.0, "amplitude": "4.5:5.5"}}
    assert [b["range"] for b in d["boxes"]] == [[4.5, 5.0], [5.0, 5.5]]
    for name in ("B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu"):
        assert d["beta_bounds"][name] == max(b["beta_bounds"][name]["upper"] for b in d["boxes"])
        assert d["sampled_max"][name] <= d["beta_bounds"][name]  # the sanity lower value
        for b in d["boxes"]:
            for s in b["sampled"]:  # the sampled plants are the box's ends and centre
                assert b["range"][0] <= s["amplitude"] <= b["range"][1]
                assert s[name] <= b["beta_bounds"][name]["upper"]
    assert d["sampled_max"]["K"] <= d["K"]
    assert sorted({s["amplitude"] for b in d["boxes"] for s in b["sampled"]}) == [4.5, 4.75, 5.0, 5.25, 5.5]
    rc, out, _ = _run(capsys, ["bounds", "--beta", "a*cos((3+nu)*x)", "--beta-param", "a=1:2", "--nx", "201",
                               "--nnu", "41", "--json"])
    assert rc == 0 and json.loads(out)["route"] == "enclosed"


def test_constants_cli_with_a_range_text_and_json(capsys):
    rc, out, err = _run(capsys, ["constants", "--gamma", "3:4", "--c", "1"])
    assert rc == 0 and "holds for every plant of chebyshev, gamma ∈ [3, 4]" in err and "eps_star" in err
    rc, out, _ = _run(capsys, ["constants", "--gamma", "3:4", "--c", "1", "--json"])
    assert rc == 0
    d = json.loads(out)
    assert problems(d, "constants") == []
    fr = d["family_range"]
    assert fr["route"] == "shift" and fr["family"]["range"] == [3.0, 4.0] and fr["enclosure_B_nu"] >= 0.6
    assert d["B_nu"] == 0.1  # the constants' own B_nu stays the user's
    assert "every plant" in fr["holds_for"]
    one = [json.loads(_run(capsys, ["constants", "--gamma", g, "--c", "1", "--json"])[1]) for g in ("3", "4")]
    for o in one:
        assert float(d["eps_star"]["enclosure"][1]) <= float(o["eps_star"]["enclosure"][0])
        for k in d["beta_bounds"]:
            assert d["beta_bounds"][k] >= o["beta_bounds"][k] * (1 - 1e-3)
    # a sweep over c, the enclosed route with boxes
    rc, out, _ = _run(capsys, ["constants", "--plant", "exponential", "--a0", "1:2", "--boxes", "2",
                               "--approach", "gain-only", "--c", "1:2:2", "--json"])
    assert rc == 0
    rows = json.loads(out)
    assert problems(rows, "constants") == [] and len(rows) == 2
    assert all(r["family_range"]["route"] == "enclosed" and r["family_range"]["boxes"] == 2 for r in rows)


def test_constants_cli_exit_code_as_for_one_plant(capsys):
    # a c where the chain's precondition fails for the range exits 1, as for one plant
    rc_one = main(["constants", "--gamma", "4", "--approach", "gain-only", "--c", "0.5"])
    rc_range = main(["constants", "--gamma", "3:4", "--approach", "gain-only", "--c", "0.5"])
    capsys.readouterr()
    assert rc_range == rc_one


BAD = [
    (["bounds", "--gamma", "4:3"], "--gamma"),
    (["bounds", "--gamma", "3:3"], "LO < HI"),
    (["bounds", "--gamma", "nan:4"], "--gamma"),
    (["bounds", "--gamma", "3:inf"], "--gamma"),
    (["bounds", "--gamma", "3:4", "--amplitude", "4:5"], "one parameter may be a range"),
    (["bounds", "--amplitude", "4:5", "--route", "shift"], "--route shift"),
    (["bounds", "--plant", "exponential", "--a0", "1:2", "--route", "shift"], "--route shift"),
    (["bounds", "--gamma", "3:4", "--boxes", "0"], "--boxes"),
    (["bounds", "--gamma", "3", "--boxes", "2"], "--boxes needs a parameter range"),
    (["bounds", "--gamma", "3", "--route", "enclosed"], "--route needs a parameter range"),
    (["bounds", "--plant", "exponential", "--gamma", "3:4"], "--gamma"),
    (["bounds", "--plant", "chebyshev", "--gamma", "3:4", "--a0", "2"], "--a0 belongs to the exponential"),
    (["bounds", "--gamma=-1:4"], "supported range"),
    (["constants", "--gamma", "4:3"], "--gamma"),
    (["constants", "--gamma", "3:4", "--variant", "sharp"], "--variant sharp"),
    (["constants", "--amplitude", "4:5", "--variant", "tightened"], "--variant tightened"),
    (["constants", "--bounds", "1,1,1,1", "--boxes", "2"], "--boxes"),
    (["constants", "--gamma", "3:4", "--route", "shift", "--beta", "a*x"], "--beta"),
]


@pytest.mark.parametrize("argv, needle", BAD)
def test_bad_range_inputs_are_refused_naming_the_flag(capsys, argv, needle):
    assert main(argv) == 3
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1, err


def test_range_input_errors_come_before_the_heavy_imports():
    code = ("import sys\nfrom workbench.cli import main\n"
            "for argv in ([\"bounds\", \"--gamma\", \"3:4\", \"--amplitude\", \"4:5\"], "
            "[\"bounds\", \"--amplitude\", \"4:5\", \"--route\", \"shift\"], [\"constants\", \"--gamma\", \"3:4\", "
            "\"--boxes\", \"0\"]):\n"
            "    assert main(argv) == 3\n"
            "print(sorted(m for m in ('scipy', 'workbench.certify', 'torch') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True).stdout
    assert out.strip() == "[]", out


def test_a_parameter_without_an_enclosure_is_refused():
    from workbench import plants

    with pytest.raises(InputError, match="not enclosed"):
        PlantBox.of(plants.polynomial(coeffs="1,0.5"), {"coeffs": (1.0, 2.0)})
    with pytest.raises(InputError, match="polynomial"):
        FamilyRange("polynomial", "coeffs", 1.0, 2.0)
    with pytest.raises(InputError, match="route"):
        range_bounds(FamilyRange("chebyshev", "gamma", 3.0, 4.0), B_NU, route="sideways")
    with pytest.raises(InputError, match="B_nu"):
        range_bounds(FamilyRange("chebyshev", "gamma", 3.0, 4.0), float("nan"))


def test_constants_tightened_over_a_shift_range(capsys):
    """Tightened over γ ∈ [3, 4]: the kernel sups measured on the widened range cover γ = 4's own, sup|l|
    and sup|l_ν| are the enclosure's B_β and B_βν, and ε* lies below γ = 4's."""
    argv = ["constants", "--approach", "gain-only", "--variant", "tightened", "--c", "1", "--json"]
    rc, out, _ = _run(capsys, [*argv, "--gamma", "3:4"])
    assert rc == 0
    d = json.loads(out)
    assert problems(d, "constants") == [] and "tightened" in d["family_range"]["note"]
    rc, out, _ = _run(capsys, [*argv, "--gamma", "4"])
    one = json.loads(out)
    for k in ("k", "k_nu", "k_x", "k_xnu", "l", "l_nu"):
        assert d["sups"][k] >= one["sups"][k] * (1 - 1e-3), k
    assert d["sups"]["l"] == d["beta_bounds"]["B_beta"] and d["sups"]["l_nu"] == d["beta_bounds"]["B_beta_nu"]
    assert float(d["eps_star"]["enclosure"][1]) <= float(one["eps_star"]["enclosure"][0])
