"""Start-up cost of the front door (issue 23): CPU time of ``workbench --help`` and
``import workbench`` against ``python -c pass``, each in a fresh interpreter.

The target is ≤ 3× ``python -c pass``.  CPU time (user + system of the child, from
``getrusage(RUSAGE_CHILDREN)``) is what the target names; wall time is shown too.  Each row is
the median of a few runs.  For scale, the last rows are the imports a sub-command pays when it
runs (numpy; the bounds command, which pulls sympy through the plants).
"""

from __future__ import annotations

import os
import pathlib
import resource
import statistics
import subprocess
import sys
import time

TARGET = 3.0


def _entry() -> list[str]:
    script = pathlib.Path(sys.executable).with_name("workbench")
    return [str(script)] if script.exists() else [sys.executable, "-m", "workbench.cli"]


def _cases() -> list[tuple[str, list[str], bool]]:
    py = sys.executable
    return [
        ("python -c pass", [py, "-c", "pass"], False),
        ("python -c 'import workbench'", [py, "-c", "import workbench"], True),
        ("workbench --help", [*_entry(), "--help"], True),
        ("python -c 'import numpy' (for scale)", [py, "-c", "import numpy"], False),
        ("workbench bounds --help (for scale)", [*_entry(), "bounds", "--help"], False),
    ]


def _cpu(argv: list[str]) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True,
                   env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), wall


def measure(repeats: int) -> list[dict]:
    rows = []
    for label, argv, targeted in _cases():
        _cpu(argv)  # warm the file cache and the byte-code
        runs = [_cpu(argv) for _ in range(repeats)]
        rows.append({"what": label, "cpu_s": statistics.median(r[0] for r in runs),
                     "wall_s": statistics.median(r[1] for r in runs), "targeted": targeted})
    base = rows[0]["cpu_s"]
    for r in rows:
        r["ratio"] = r["cpu_s"] / base if base > 0 else float("nan")
    return rows


def run_json(quick: bool) -> dict:
    rows = measure(5 if quick else 15)
    return {"target_ratio": TARGET, "rows": rows,
            "met": all(r["ratio"] <= TARGET for r in rows if r["targeted"])}


def run(quick: bool) -> str:
    d = run_json(quick)
    lines = ["| what | CPU s (median) | wall s | × `python -c pass` | target |", "|---|---|---|---|---|"]
    for r in d["rows"]:
        verdict = (("met" if r["ratio"] <= TARGET else "**missed**") + f" (≤ {TARGET:g}×)") if r["targeted"] else "—"
        lines.append(f"| {r['what']} | {r['cpu_s']:.3f} | {r['wall_s']:.3f} | {r['ratio']:.1f} | {verdict} |")
    lines.append("")
    lines.append("CPU = user + system time of the child process; clock resolution is a few ms, so "
                 "ratios near 1 are noise.")
    return "\n".join(lines)
