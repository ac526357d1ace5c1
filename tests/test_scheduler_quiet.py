"""A Dask worker's profiler and monitors are off while one of our long tasks runs (issue 42: a
certify box ran ~1.17× slower in a worker than in a plain process, ~1.03–1.08× with them off,
measured in workbench/scheduler.py's notes), and on again when it ends; outside a worker the
context does nothing."""

from __future__ import annotations

import time

import pytest

from workbench.scheduler import QUIET_CALLBACKS, quiet_worker


def _states():
    from distributed import get_worker

    w = get_worker()
    return {name: w.periodic_callbacks[name].is_running() for name in (*QUIET_CALLBACKS, "heartbeat")}


def _inside_and_after():
    with quiet_worker():
        time.sleep(0.3)  # the stop runs on the worker's event loop, after this task asked for it
        inside = _states()
    time.sleep(0.3)
    return inside, _states()


def test_outside_a_worker_the_context_does_nothing():
    """The body runs, and no worker's callbacks are counted or held (none to stop)."""
    from workbench import scheduler

    ran = []
    with quiet_worker():
        ran.append(scheduler._QUIET["tasks"])
    assert ran == [0] and scheduler._QUIET == {"tasks": 0, "stopped": []}


@pytest.mark.xdist_group("dask")
def test_a_workers_profiler_and_monitors_are_off_during_the_task_and_on_after(dask_cluster):
    distributed = pytest.importorskip("distributed")
    with distributed.Client(dask_cluster) as client:
        inside, after = client.submit(_inside_and_after, pure=False).result()
    assert not any(inside[n] for n in QUIET_CALLBACKS) and inside["heartbeat"], inside
    assert all(after.values()), after
