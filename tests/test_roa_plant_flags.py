"""roa and the plant flags: --gammas sweeps the chebyshev family only (issue 20)."""

from __future__ import annotations

import pathlib
import subprocess
import sys

import pytest


@pytest.mark.parametrize("flags", [["--beta", "3+2*x*cos(nu)"], ["--plant", "exponential"]])
def test_gammas_with_another_plant_is_refused(flags):
    r = subprocess.run([str(pathlib.Path(sys.executable).parent / "workbench"), "roa", *flags, "--gammas", "3,4", "--no-theory"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 3, r.stderr
    assert "--gammas" in r.stderr and flags[0] in r.stderr
