"""A SIGINT stops the test suite (issue 36), even when the code under test swallows the
KeyboardInterrupt the way ``workbench.cli.main`` does (exit 130 is the CLI's contract).

The suite's own ``tests/conftest.py`` is copied next to a two-test file: the first test catches
the interrupt as the CLI does, the second must never run.
"""

from __future__ import annotations

import pathlib
import shutil
import signal
import subprocess
import sys
import time

import pytest

HERE = pathlib.Path(__file__).resolve().parent

SUITE = '''
import pathlib, time

HERE = pathlib.Path(__file__).parent


def cli_like():
    try:
        (HERE / "started").write_text("1")
        time.sleep(60)
        return 0
    except KeyboardInterrupt:  # what workbench.cli.main does: print "interrupted", return 130
        return 130


def test_first_swallows_the_interrupt():
    assert cli_like() in (0, 130)


def test_second_must_not_run():
    (HERE / "second_ran").write_text("1")
'''


def _run_and_interrupt(tmp_path, extra):
    shutil.copy(HERE / "conftest.py", tmp_path / "conftest.py")
    (tmp_path / "test_two.py").write_text(SUITE)
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:randomly", *extra,
           str(tmp_path / "test_two.py")]
    # SIGINT back to its default in the child: a run started in the background by a
    # non-interactive shell inherits SIGINT ignored (then no handler is installed at all)
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    t0 = time.time()
    while not (tmp_path / "started").exists():
        assert proc.poll() is None, proc.stdout.read()
        assert time.time() - t0 < 120, "the first test never started"
        time.sleep(0.05)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise AssertionError("pytest did not stop within 30 s of a SIGINT")
    return proc.returncode, out


@pytest.mark.parametrize("extra, said", [([], "interrupted by SIGINT"),
                                         # make test's way: the signal to the xdist controller
                                         (["-n", "1"], "KeyboardInterrupt")])
def test_a_sigint_stops_the_suite_although_the_test_swallowed_it(tmp_path, extra, said):
    rc, out = _run_and_interrupt(tmp_path, extra)
    assert rc != 0, out
    assert not (tmp_path / "second_ran").exists(), out
    assert said in out, out


def test_without_the_guard_the_suite_goes_on(tmp_path):
    """The control: the same two tests without the conftest's guard run on past the interrupt (so
    the test above fails when the guard is broken)."""
    rc, out = _run_and_interrupt(tmp_path, ["--noconftest"])
    assert (tmp_path / "second_ran").exists() and rc == 0, out
