"""``workbench report --quick``, the main job's quick look (issue 43): ≤ 4 min on a quiet machine.

The whole command runs in a fresh interpreter into a temporary folder (``--out``), as a user runs
it; the table shows each report's seconds (from the ``[report] NAME: N files in X s`` lines it
prints), the total wall time, the child's CPU time (user + system, ``getrusage``) and the load
average before and after, since other jobs share the cores.  The target is judged on the wall
time; ``quiet est.`` = the CPU time (its own processes and theirs), about what the run takes on a
free core: the reports run one after the other, and only the ROA sweeps spread over processes, so
on a quiet 2-core machine the wall time is at most this and a little below it.

Measured once for issue 43 (2 shared cores, load average 1.75 at the start, 7.0 at the end, three
agents' jobs beside it): 263 s wall — kernels 4 s, constants 29 s, proofs 95 s, operator 24 s, roa
33 s, sharp 8 s, certify 64 s.

``bench report --quick`` (CI) times ``report kernels --quick`` only: the harness, not the target.
"""

from __future__ import annotations

import os
import re
import resource
import subprocess
import sys
import tempfile
import time

TARGET_S = 240.0
LINE = re.compile(r"^\[report\] (\S+): (\d+) files in ([0-9.]+) s$")


def _load() -> str:
    try:
        return "%.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        return "unknown"


def sections(stderr: str) -> dict[str, float]:
    """{report name: seconds} from the ``[report] NAME: N files in X s`` lines of ``workbench report``."""
    out = {}
    for line in stderr.splitlines():
        m = LINE.match(line.strip())
        if m:
            out[m.group(1)] = float(m.group(3))
    return out


def measure(quick: bool) -> dict:
    """Run ``workbench report --quick`` (``quick``: ``report kernels --quick``) in a fresh interpreter."""
    names = ["kernels"] if quick else []
    with tempfile.TemporaryDirectory(prefix="workbench-bench-report-") as tmp:
        argv = [sys.executable, "-c", "import sys; from workbench.cli import main; sys.exit(main())",
                "report", *names, "--quick", "--out", tmp]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        load0, t0 = _load(), time.perf_counter()
        r = subprocess.run(argv, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise RuntimeError(f"workbench report --quick exited {r.returncode}: {r.stderr.strip().splitlines()[-1:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"command": " ".join(["workbench", "report", *names, "--quick"]), "wall_s": wall, "cpu_s": cpu,
            "sections": sections(r.stderr), "load_before": load0, "load_after": _load(), "quick": quick,
            "target_s": None if quick else TARGET_S}


def run_json(quick: bool) -> dict:
    return measure(quick)


def run(quick: bool) -> str:
    m = measure(quick)
    quiet = m["cpu_s"]
    lines = [f"{'case':<44} {'wall s':>8} {'cpu s':>8} {'quiet est.':>10} {'target s':>9}  verdict",
             "-" * 100]
    for name, s in m["sections"].items():
        lines.append(f"{'  ' + name:<44} {s:8.1f}")
    if m["target_s"] is None:
        verdict, tgt = "— (quick: the harness only)", "—"
    else:
        verdict = ("met" if m["wall_s"] <= m["target_s"] else "MISSED") + " / " + \
            ("met" if quiet <= m["target_s"] else "missed") + " (wall / quiet est.)"
        tgt = f"≤ {m['target_s']:g}"
    lines.append(f"{m['command']:<44} {m['wall_s']:8.1f} {m['cpu_s']:8.1f} {quiet:10.1f} {tgt:>9}  {verdict}")
    lines.append(f"load average {m['load_before']} before, {m['load_after']} after; quiet est. = the CPU time "
                 "(a serial run on a free core)")
    return "\n".join(lines)
