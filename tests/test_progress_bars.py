"""The certifier's progress bars under a replay (issue 43: ``--check``'s bar showed "604800 s
left", the replay's week-long time sentinel, where the replay is bounded by the recorded
partition, not by time)."""

from __future__ import annotations

import io

from workbench.certify.certificate import _TerminalBar
from workbench.certify.recipe import REPLAY_SECONDS
from workbench.commands import certify as certify_command


def _rows(left0: float):
    return [{"seconds": s, "seconds_left": left0 - s, "cells": 64 * 2 ** i, "full-kernel": [1e-7, 2.0 / (i + 1)]}
            for i, s in enumerate((1.0, 3.0, 7.0))]


def test_the_cli_bar_of_a_replay_shows_no_time_budget(capsys):
    for row in _rows(REPLAY_SECONDS):
        certify_command._progress(row)
    certify_command._BAR.pop().close()
    err = capsys.readouterr().err
    assert "replaying the recorded partition (no time limit)" in err
    assert "604" not in err and "s left" not in err
    for row in _rows(60.0):  # a timed run keeps its budget and its countdown
        certify_command._progress(row)
    certify_command._BAR.pop().close()
    err = capsys.readouterr().err
    assert "/60 s" in err and "53 s left" in err and "replaying" not in err


def test_the_api_bar_of_a_replay_shows_no_time_budget():
    out = io.StringIO()
    bar = _TerminalBar(out)
    for row in _rows(REPLAY_SECONDS):
        bar(row)
    bar.close()
    text = out.getvalue()
    assert "replaying the recorded partition" in text and "604" not in text and "s left" not in text


def test_the_bar_of_a_timed_run_is_its_budget_from_the_start_and_survives_running_past_it():
    """issue 42: the bar's total is the run's budget from its first row (the kernel's models are a
    stage of it) and does not jump; a last row a little past the budget keeps the bar printable
    (tqdm drops a total that the count exceeds, which the bar format cannot print)."""
    out = io.StringIO()
    bar = _TerminalBar(out)
    rows = [{"stage": "kernel models", "done": 3, "total": 50, "seconds": 1.0, "elapsed": 2.0, "budget": 60.0},
            {"cells": 512, "seconds": 20.0, "elapsed": 21.0, "budget": 60.0, "full-kernel": [1e-7, 2.0]},
            {"cells": 1024, "seconds": 60.0, "elapsed": 61.3, "budget": 60.0, "full-kernel": [1e-7, 1.0]}]
    totals = []
    for row in rows:
        bar(row)
        totals.append(bar._bar.total)
    bar.close()
    text = out.getvalue()
    assert "kernel models 3/50" in text and "/60 s" in text and "1024 cells" in text
    assert totals == [60.0, 60.0, 61.3], totals  # the budget from the start; past it, the time run
    for row in rows:  # the CLI's own bar, the same rows
        certify_command._progress(row)
    certify_command._BAR.pop().close()
