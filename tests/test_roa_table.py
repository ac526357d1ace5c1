"""The ROA CLI table (issue 43, item 6): columns stay aligned for a plant spec of any length, and
the theory's gap is headed in decades (it was "ratio FK 13.8")."""

from __future__ import annotations

from workbench.roa.theory import format_table


def _row(plant, controller="gs-exact", shape="const"):
    return {"status": "ok", "plant": plant, "shape": shape, "controller": controller, "bracket": "bracketed",
            "boundary": 0.3, "Omega0_boundary": 0.1, "theory": {}, "band": None}


def test_columns_stay_aligned_for_a_long_plant_spec_and_gaps_are_in_decades():
    long_spec = "expr:(1+0.3*sin(3*x))*a+nu*x**2;a=1.5"  # 37 characters, over the old fixed 22
    table = format_table([_row(long_spec), _row("chebyshev:3.0:5.0", "gs-operator", "random:1")])
    head, rule, *rows = table.splitlines()
    assert "gap FK dec" in head and "gap GO dec" in head and "ratio" not in head
    for name in ("shape", "controller", "bracket"):
        col = head.index(name)
        for r in rows:
            assert r[col - 1] == " " and r[col] != " ", (name, r)  # each row's entry starts under its header
    assert len(rule) == len(head)
