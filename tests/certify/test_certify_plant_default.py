"""``certify MODEL`` with no plant flag certifies the plant a single-plant checkpoint was fitted
for (its sidecar's plant spec), not the default Chebyshev plant (a wrong FAIL otherwise)."""

from __future__ import annotations

import argparse
import json
import pathlib

from workbench import plants
from workbench.cli import main
from workbench.commands.certify import _checkpoint_plant, _no_plant_flags

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_a_single_plant_checkpoint_names_its_plant_a_family_network_does_not():
    assert plants.to_spec(_checkpoint_plant(str(ROOT / "models/exponential_fullkernel"))) == \
        plants.to_spec(plants.exponential())
    assert plants.to_spec(_checkpoint_plant(str(ROOT / "models/chebyshev_g3_fullkernel"))) == \
        plants.to_spec(plants.chebyshev(3.0))
    assert _checkpoint_plant(str(ROOT / "models/paper_notebook")) is None  # trained on γ ∈ [3, 8]


def test_any_plant_flag_overrides_the_checkpoint():
    ns = dict(plant=None, beta=None, gamma=None)
    assert _no_plant_flags(argparse.Namespace(**ns))
    assert not _no_plant_flags(argparse.Namespace(**(ns | {"gamma": 4.0})))
    assert not _no_plant_flags(argparse.Namespace(**(ns | {"beta": "x"})))


def test_certify_without_plant_flags_uses_the_checkpoints_plant(capsys):
    rc = main(["certify", str(ROOT / "models/exponential_fullkernel"), "--approach", "gain-only", "--c", "1",
               "--quick", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["plant"]["spec"] == plants.to_spec(plants.exponential())
    assert rc == 0 and out["verdict"] == "PASS"
