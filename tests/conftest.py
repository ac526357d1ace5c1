"""Shared fixtures: float64 everywhere, a seeded generator, the Agg backend for figures, one Dask
cluster for the whole run, and a SIGINT that stops the suite.

The suite runs on pytest-xdist workers (``make test``: one per core, ``--dist loadgroup``); every
test that needs the Dask cluster is marked ``xdist_group("dask")`` so that one worker holds the
cluster and the others never start one.
"""

import os
import signal
import threading

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

# ---------------------------------------------------------------------------------------------
# A SIGINT stops the suite.  The CLI's contract is to turn Ctrl-C into exit 130 (cli.main catches
# KeyboardInterrupt), so a test that calls ``main()`` in-process swallows the first Ctrl-C: the
# test fails on its exit code and pytest goes on to the next one.  The handler below remembers
# that a SIGINT arrived (then raises KeyboardInterrupt as Python's default handler does), and the
# hook after each test stops the session when one did, whatever the code under test made of it.
# ---------------------------------------------------------------------------------------------
_SIGINT_SEEN = threading.Event()


def _remembering_sigint(signum, frame):
    _SIGINT_SEEN.set()
    raise KeyboardInterrupt


def pytest_configure(config):
    # only where Python's own handler is installed: a run started with SIGINT ignored (``cmd &``
    # in a non-interactive shell) keeps ignoring it, and a worker thread cannot set handlers
    if threading.current_thread() is threading.main_thread() and \
            signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _remembering_sigint)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    yield
    if _SIGINT_SEEN.is_set():
        pytest.exit("interrupted by SIGINT (Ctrl-C)", returncode=130)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(autouse=True)
def _arb_context_restored():
    """Every test starts at the Arb context it found and leaves it so: a test that sets
    ``flint.ctx.prec`` (or ``cap``) for its references must not change the precision of the
    enclosures a later test computes (the order of the suite then changed a verdict margin)."""
    import flint

    prec, cap = flint.ctx.prec, flint.ctx.cap
    yield
    flint.ctx.prec, flint.ctx.cap = prec, cap


@pytest.fixture(autouse=True)
def _numpy_global_seed_restored():
    """The legacy global numpy generator is left as it was found (a test that seeds it must not
    change what a later test on the same worker draws)."""
    state = np.random.get_state()
    yield
    np.random.set_state(state)


@pytest.fixture(scope="session")
def dask_cluster():
    """One 2-worker Dask LocalCluster for the run (processes: the specs and blocks really are
    pickled and the providers rebuilt in another process).  Tests that use it are marked
    ``@pytest.mark.xdist_group("dask")``, so one xdist worker starts it, once."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None,
                                  silence_logs=40) as c:
        yield c
