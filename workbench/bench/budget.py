"""``workbench bench budget``: budgets that hold (issue 42).

Each shipped network is certified by the command a user types, ``workbench certify MODEL
--max-seconds T`` (a family network over its whole range, the boxes sharing T), in a fresh
process; the row is the wall time of that process — imports, set-up, search and writing
included — against the target T + 10 %, with the verdict it reached and how the search
stopped.  ``--quick`` is the same run with T = 60 (the default recipe, issue 42: the coarse
recipe it used to be decided less than the defaults).  A budget too small for the first cell
grid ends with exit 3 and the budget it would take (:class:`workbench.errors.BudgetTooSmall`),
which the row shows.

``parity`` (item 4): two family boxes, the same fixed work each (a budget of cells), in two plain
processes and as two tasks on a 2-worker Dask cluster (target: Dask / plain ≤ 1.1; the worker's
profiler and monitors are off during our tasks, :func:`workbench.scheduler.quiet_worker`).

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
    if not quick:
        return budget_table(quick) + "\n\n" + parity_table()
    return budget_table(quick)


def budget_table(quick: bool) -> str:
    lines = [f"| network | flag | wall s | wall / budget (target ≤ {TARGET:g}) | exit | verdict | stopped |",
             "|---|---|---|---|---|---|---|"]
    for r in rows(quick):
        lines.append(f"| {r['network']} | {r['flag']} | {r['wall']:.1f} | {r['ratio']:.3f} | {r['exit']} | "
                     f"{r['verdict']} | {r['stopped']} |")
    return "\n".join(lines)


# --------------------------------------------------------------------------- Dask at parity (item 4)
PARITY_MODEL = "models/chebyshev_family_g3-4"
PARITY_BOXES = ((3.0, 3.25), (3.25, 3.5))
PARITY_CELLS = 1500  # the same work in both: a budget of cells, not of seconds


def _parity_args(lo: float, hi: float) -> tuple:
    from .. import plants
    from ..certify.recipe import Budget, PlantBox
    from ..operator.family import FamilyRange
    from ..operator.io import load_model

    plant0, _ = FamilyRange("chebyshev", "gamma", 3.0, 4.0).box_plant(lo, hi)
    box = PlantBox.of(plant0, {"gamma": (lo, hi)}).resolve(load_model(PARITY_MODEL))
    return (PARITY_MODEL, plants.to_spec(plant0), box.to_json(), 0.1, ("full-kernel",), [1.0], "printed",
            Budget(None, PARITY_CELLS), None, 0)


def parity_box(lo: float, hi: float) -> float:
    """One box certified here (the plain process of the comparison): its certify seconds."""
    from ..certify.family import certify_box_task

    return certify_box_task(*_parity_args(lo, hi)).seconds


def _warm(sleep: float = 0.0) -> None:
    import workbench.certify.certificate  # noqa: F401  (a worker's first import, outside the timing)

    time.sleep(sleep)


def parity() -> dict:
    """The two boxes in two plain processes at once, then as two tasks on a 2-worker LocalCluster
    (one thread each), warmed by one import: wall seconds of each (target ratio ≤ 1.1)."""
    from concurrent.futures import ProcessPoolExecutor

    from distributed import Client, LocalCluster

    from ..certify.family import certify_box_task

    with ProcessPoolExecutor(2) as pool:
        list(pool.map(_warm, (1.0, 1.0)))  # both processes started and warm (each sleeps: both are needed)
        t0 = time.perf_counter()
        list(pool.map(parity_box, *zip(*PARITY_BOXES)))
        plain = time.perf_counter() - t0
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=40) as cluster, Client(cluster) as client:
        client.run(_warm)
        t0 = time.perf_counter()
        client.gather([client.submit(certify_box_task, *_parity_args(lo, hi), pure=False) for lo, hi in PARITY_BOXES])
        dask = time.perf_counter() - t0
    return {"plain": plain, "dask": dask, "ratio": dask / plain}


def parity_table() -> str:
    r = parity()
    return ("| two boxes of chebyshev_family_g3-4, 1,500 cells each | wall s |\n|---|---|\n"
            f"| 2 plain processes | {r['plain']:.1f} |\n| 2-worker Dask LocalCluster | {r['dask']:.1f} |\n"
            f"| ratio (target ≤ 1.1) | {r['ratio']:.3f} |")


__all__ = ["NETWORKS", "one", "parity", "rows", "run"]
