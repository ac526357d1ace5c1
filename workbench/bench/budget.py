"""``workbench bench budget``: budgets that hold (issue 42).

Each shipped network is certified by the command a user types, ``workbench certify MODEL
--max-seconds T`` (a family network over its whole range, the boxes sharing T), in a fresh
process; the row is the wall time of that process — imports, set-up, search and writing
included — against the target T + 10 %, with the verdict it reached and how the search
stopped.  ``--quick`` is the same run with T = 60 (the default recipe, issue 42: the coarse
recipe it used to be decided less than the defaults).  A budget too small for the first cell
grid ends with exit 3 and the budget it would take (:class:`workbench.errors.BudgetTooSmall`),
which the row shows.

Time it on a quiet machine (nothing else running) with ``OPENBLAS_NUM_THREADS=1``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

# (network, plant flags): each shipped network over what it was fitted for
NETWORKS = (("chebyshev_g3_fullkernel", ("--plant", "chebyshev", "--gamma", "3")),
            ("exponential_fullkernel", ("--plant", "exponential")),
            ("chebyshev_family_g3-4", ("--plant", "chebyshev", "--gamma", "3:4")),
            ("chebyshev_family_g3-8", ("--plant", "chebyshev", "--gamma", "3:8", "--boxes", "10")))
TARGET = 1.10  # wall ≤ this × the budget


def one(model: str, flags, seconds: float | None, quick: bool = False) -> dict:
    """One ``workbench certify`` in a fresh process: wall seconds, exit code, verdict, how it stopped."""
    cmd = [sys.executable, "-m", "workbench.cli", "certify", f"models/{model}", *flags, "--json"]
    cmd += ["--quick"] if quick else ["--max-seconds", f"{seconds:g}"]
    env = dict(os.environ, OPENBLAS_NUM_THREADS=os.environ.get("OPENBLAS_NUM_THREADS", "1"))
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    verdict, stopped = "—", ""
    if p.returncode in (0, 1, 2):
        obj = json.loads(p.stdout)
        verdict = obj["verdict"]
        if obj.get("kind") == "family":
            stopped = ", ".join(sorted({b["certificate"]["branch_and_bound"]["stopped"] for b in obj["boxes"]}))
        else:
            stopped = obj["branch_and_bound"]["stopped"]
    elif p.returncode == 3:
        stopped = p.stderr.strip().splitlines()[-1][:160] if p.stderr.strip() else "exit 3"
    budget = 60.0 if quick else float(seconds)
    return {"network": model, "flag": "--quick" if quick else f"--max-seconds {seconds:g}", "budget": budget,
            "wall": wall, "ratio": wall / budget, "exit": p.returncode, "verdict": verdict, "stopped": stopped}


def rows(quick: bool) -> list[dict]:
    nets = NETWORKS[:1] if quick else NETWORKS
    out = []
    for model, flags in nets:
        for seconds in ((20.0,) if quick else (60.0, 120.0)):
            out.append(one(model, flags, seconds))
        if not quick:
            out.append(one(model, flags, None, quick=True))
    return out


def run(quick: bool) -> str:
    lines = [f"| network | flag | wall s | wall / budget (target ≤ {TARGET:g}) | exit | verdict | stopped |",
             "|---|---|---|---|---|---|---|"]
    for r in rows(quick):
        lines.append(f"| {r['network']} | {r['flag']} | {r['wall']:.1f} | {r['ratio']:.3f} | {r['exit']} | "
                     f"{r['verdict']} | {r['stopped']} |")
    return "\n".join(lines)


__all__ = ["NETWORKS", "one", "rows", "run"]
