"""A curated mutation run over the certifier: is every soundness mutant killed by the tests?

    make mutate                                  # all mutants of tools/mutants.py
    .venv/bin/python tools/mutate.py --only ID [--only ID ...] [--jobs 2] [--timeout 300]
    .venv/bin/python tools/mutate.py --list

Each mutant (tools/mutants.py) names a file, an exact source snippet, its replacement, the
tests that should kill it and the class of error it stands for.  The working tree is never
touched (other people use it): the tracked and the untracked-but-not-ignored files are copied
once per worker into a temporary directory, each mutant is applied to that copy (the file is
restored afterwards), and the tests run there with the copy first on ``sys.path``.  A mutant
whose snippet is not found exactly once is reported NOT APPLICABLE (the code changed: update
the list) and makes the run fail, never silently skipped.  The unmutated copy is tested first:
a failing baseline aborts the run (a mutant would be "killed" by a test that fails anyway).

The table (killed / survived / not applicable per mutant) goes to stdout and to
``reports/mutation.md``.  Exit status: 0 iff every mutant was applicable and killed.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import os
import pathlib
import queue
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from mutants import MUTANTS  # noqa: E402


def _files() -> list[str]:
    out = subprocess.run(["git", "ls-files", "-z", "-co", "--exclude-standard"], cwd=ROOT, check=True,
                         capture_output=True).stdout.decode()
    return [f for f in out.split("\0") if f and (ROOT / f).is_file()]


def _copy_tree(dest: pathlib.Path) -> None:
    for f in _files():  # ~9 MB: the whole tree, as the tests see it
        target = dest / f
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, target)


def _env(copy: pathlib.Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(copy) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env.setdefault("OMP_NUM_THREADS", "1")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    return env


def _pytest(copy: pathlib.Path, tests, timeout: float) -> tuple[str, float, str]:
    """('pass' | 'fail' | 'timeout', seconds, tail of the output)."""
    # the default selection (pyproject's ``-m 'not slow'``): a mutant must be killed by the tests
    # that CI runs, so a killing test moved behind ``-m slow`` shows here as an ERROR (none ran)
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "--timeout",
           str(int(timeout)), *tests]
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd, cwd=copy, env=_env(copy), capture_output=True, text=True, timeout=timeout + 30)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - t0, ""
    out = (r.stdout + r.stderr).strip().splitlines()
    status = "pass" if r.returncode == 0 else ("timeout" if "Timeout" in r.stdout + r.stderr else "fail")
    if r.returncode in (4, 5):  # usage error / no tests collected: the selection is wrong
        status = "error"
    return status, time.perf_counter() - t0, "\n".join(out[-6:])


def _check_imports(copy: pathlib.Path) -> None:
    r = subprocess.run([sys.executable, "-c", "import workbench, sys; print(workbench.__file__)"], cwd=copy,
                       env=_env(copy), capture_output=True, text=True, check=True)
    got = pathlib.Path(r.stdout.strip()).resolve()
    if copy.resolve() not in got.parents:
        raise SystemExit(f"mutate: the copy does not import its own workbench (got {got}); refusing to run")


def _apply(copy: pathlib.Path, m: dict) -> tuple[str | None, str]:
    """Mutate the copy's file; returns (original text or None, status)."""
    path = copy / m["file"]
    if not path.is_file():
        return None, f"NOT APPLICABLE: {m['file']} does not exist"
    text = path.read_text()
    n = text.count(m["find"])
    if n != m.get("count", 1):
        return None, f"NOT APPLICABLE: snippet found {n} times in {m['file']} (expected {m.get('count', 1)})"
    path.write_text(text.replace(m["find"], m["replace"]))
    return text, "applied"


def _run_one(copy: pathlib.Path, m: dict, timeout: float) -> dict:
    original, status = _apply(copy, m)
    row = {"id": m["id"], "class": m["class"], "file": m["file"], "tests": m["tests"]}
    if original is None:
        return row | {"result": "NOT APPLICABLE", "detail": status, "seconds": 0.0}
    try:
        outcome, secs, tail = _pytest(copy, m["tests"], timeout)
    finally:
        (copy / m["file"]).write_text(original)
    result = {"fail": "killed", "timeout": "killed (timeout)", "pass": "SURVIVED", "error": "ERROR"}[outcome]
    failed = [ln for ln in tail.splitlines() if ln.startswith(("FAILED", "ERROR"))]
    return row | {"result": result, "detail": failed[0][:160] if failed else tail.splitlines()[-1:] and tail.splitlines()[-1][:160],
                  "seconds": secs}


def _table(rows: list[dict], baseline: float, wall: float) -> str:
    killed = sum(r["result"].startswith("killed") for r in rows)
    lines = ["# Mutation run of the certifier (`make mutate`)", "",
             f"{killed} of {len(rows)} mutants killed; baseline (unmutated copy) {baseline:.0f} s; wall {wall:.0f} s.",
             "Mutants: `tools/mutants.py`; runner: `tools/mutate.py` (each on a temporary copy of the repository; "
             "the tests with the default markers, as CI runs them: none behind `-m slow`).", "",
             "| # | mutant | class | file | result | tests | s |", "|---|---|---|---|---|---|---|"]
    for i, r in enumerate(rows, 1):
        tests = ", ".join(f"`{t.split('/')[-1]}`" for t in r["tests"])
        lines.append(f"| {i} | `{r['id']}` | {r['class']} | `{r['file'].removeprefix('workbench/')}` | "
                     f"**{r['result']}** | {tests} | {r['seconds']:.0f} |")
    bad = [r for r in rows if not r["result"].startswith("killed")]
    if bad:
        lines += ["", "## Not killed", ""] + [f"- `{r['id']}`: {r['result']} — {r['detail']}" for r in bad]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", action="append", default=[], help="run only this mutant id (repeatable)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per test run")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--out", default=str(ROOT / "reports" / "mutation.md"), help="'' for no file")
    args = ap.parse_args(argv)
    ids = [m["id"] for m in MUTANTS]
    if len(set(ids)) != len(ids):
        raise SystemExit("mutate: duplicate mutant ids")
    if args.list:
        for m in MUTANTS:
            print(f"{m['id']:40s} {m['class']:28s} {m['file']}")
        return 0
    unknown = set(args.only) - set(ids)
    if unknown:
        raise SystemExit(f"mutate: unknown mutant ids {sorted(unknown)}")
    todo = [m for m in MUTANTS if not args.only or m["id"] in args.only]
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="workbench-mutate-") as tmp:
        copies = []
        for j in range(max(1, args.jobs)):
            c = pathlib.Path(tmp) / f"w{j}"
            _copy_tree(c)
            copies.append(c)
        _check_imports(copies[0])
        tests = sorted({t for m in todo for t in m["tests"]})
        status, base_s, tail = _pytest(copies[0], tests, args.timeout * 2)
        print(f"baseline: {status} in {base_s:.0f} s ({len(tests)} test selections)", file=sys.stderr, flush=True)
        if status != "pass":
            print(tail, file=sys.stderr)
            raise SystemExit("mutate: the unmutated tests fail; fix them first")
        free: queue.Queue = queue.Queue()
        for c in copies:
            free.put(c)

        def work(m):
            c = free.get()
            try:
                r = _run_one(c, m, args.timeout)
            finally:
                free.put(c)
            print(f"{r['result']:>17s}  {m['id']}  ({r['seconds']:.0f} s)", file=sys.stderr, flush=True)
            return r

        with cf.ThreadPoolExecutor(len(copies)) as ex:
            rows = list(ex.map(work, todo))
    md = _table(rows, base_s, time.perf_counter() - t0)
    print(md)
    if args.out:
        pathlib.Path(args.out).write_text(md)
    return 0 if all(r["result"].startswith("killed") for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
