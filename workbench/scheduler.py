"""Connecting to a Dask scheduler (``--scheduler``), for the ROA sweep and the certify cell partition.

One place for what both need: the address check made before any work, and a client that
reports an unreachable scheduler as an input error after :data:`CONNECT_TIMEOUT_S`
(dask's own default is 30 s).

Before a ``tcp://`` address is handed to Dask it is probed (:func:`probe`, issue 38): Dask's
client trusts the first 8 bytes it reads as a message length, so a server that is not a Dask
scheduler made it try to allocate exabytes ("Unable to allocate 3.07 EiB", exit 4).  A Dask
scheduler sends its handshake as soon as a connection is accepted — an 8-byte little-endian
length, then one small frame block: a frame count, the frames' lengths and a msgpack map with
``compression``, ``python`` and ``pickle-protocol`` — so the probe reads at most
:data:`MAX_HANDSHAKE_BYTES` within :data:`CONNECT_TIMEOUT_S` and refuses anything else with an
:class:`InputError` (exit 3).  Other schemes (``tls://``, ``inproc://``, …) go to Dask as they are.
"""

from __future__ import annotations

import contextlib
import re
import socket
import struct
import threading
import time

from .errors import InputError

# a scheduler address that does not answer is reported after this long
CONNECT_TIMEOUT_S = 10
# a Dask handshake is about 60 bytes; anything announcing more is not one
MAX_HANDSHAKE_BYTES = 4096

_ADDRESS = re.compile(r"^(?:[a-z][a-z0-9+]*://)?[A-Za-z0-9._\-\[\]:/]+$")


def check_address(scheduler) -> str:
    """A Dask scheduler address (``tcp://host:8786``, ``host:8786``, ``tls://…``), or InputError."""
    if not isinstance(scheduler, str) or not _ADDRESS.match(scheduler.strip()):
        raise InputError(f"--scheduler must be a Dask scheduler address such as tcp://host:8786, got {scheduler!r}")
    return scheduler.strip()


def _read_exactly(sock: socket.socket, n: int, deadline: float) -> bytes:
    data = b""
    while len(data) < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError("timed out")
        sock.settimeout(left)
        chunk = sock.recv(n - len(data))
        if not chunk:
            raise ConnectionError("the connection was closed")
        data += chunk
    return data


def probe(address: str, timeout: float | None = None) -> None:
    """Refuse (:class:`InputError`) a ``tcp://`` address where something answers that is not a
    Dask scheduler (see the module docstring); an address where nothing listens is left to
    Dask's own connect (reported by :func:`connect`)."""
    from distributed.comm.addressing import parse_address, parse_host_port

    timeout = CONNECT_TIMEOUT_S if timeout is None else timeout
    scheme, location = parse_address(address)
    if scheme != "tcp":
        return
    host, port = parse_host_port(location)
    deadline = time.monotonic() + timeout
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except OSError:
        return  # nothing listens (or unreachable): Dask's connect says so, with its own timeout
    with sock:
        try:
            (total,) = struct.unpack("<Q", _read_exactly(sock, 8, deadline))
            if not 16 <= total <= MAX_HANDSHAKE_BYTES:
                raise ValueError(f"it announced a first message of {total} bytes")
            body = _read_exactly(sock, total, deadline)
        except (OSError, TimeoutError, ConnectionError, ValueError) as exc:
            why = str(exc) or type(exc).__name__
            raise InputError(f"--scheduler {address!r}: something answers there, but not a Dask scheduler "
                             f"(no Dask handshake within {timeout:g} s: {why[:120]})") from None
    (frames,) = struct.unpack_from("<Q", body)
    lengths = struct.unpack_from(f"<{frames}Q", body, 8) if 1 <= frames <= 16 and 8 + 8 * frames <= total else None
    if lengths is None or 8 + 8 * frames + sum(lengths) != total or b"pickle-protocol" not in body:
        raise InputError(f"--scheduler {address!r}: something answers there, but not a Dask scheduler (its first "
                         "message is not a Dask handshake)")


def connect(scheduler):
    """(client, owned): a new ``distributed.Client`` for an address (owned: the caller closes
    it), or the ``distributed.Client`` given (not owned)."""
    from distributed import Client

    if isinstance(scheduler, Client):
        return scheduler, False
    address = check_address(scheduler)
    probe(address)
    try:
        return Client(address, timeout=CONNECT_TIMEOUT_S), True
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler {scheduler!r}: no Dask scheduler answered within {CONNECT_TIMEOUT_S} s "
                         f"({type(exc).__name__}: {str(exc)[:120]})") from None


# a Dask worker's periodic callbacks that cost a long pure-Python task its time (issue 42; one box of
# chebyshev_family_g3-4 with a budget of 1,500 cells, one thread, a quiet 2-core machine: 30.6 and
# 31.5 s in a plain process, 36.1 s in a LocalCluster worker (1.17×), 31.4 and 34.0 s with these off
# (1.03–1.08×)): the sampling profiler (every 10 ms, a walk of every thread's stack under the GIL), the
# event-loop tick (20 ms), the system monitor (500 ms) and the memory monitor (100 ms; the nanny
# still enforces the memory limit).  The heartbeat and the rest are left running.
QUIET_CALLBACKS = ("profile", "tick", "monitor", "memory_monitor")
_QUIET_LOCK = threading.Lock()
_QUIET = {"tasks": 0, "stopped": []}


@contextlib.contextmanager
def quiet_worker():
    """While a long task of ours runs in a Dask worker, its :data:`QUIET_CALLBACKS` are stopped (on
    the worker's event loop, thread-safely; started again when the worker's last such task ends).
    Outside a worker: nothing.  The dashboard's profile and the tick's warnings of a blocked event loop
    are what is given up for those minutes."""
    try:
        from distributed import get_worker

        worker = get_worker()
    except (ImportError, ValueError):
        yield
        return
    with _QUIET_LOCK:
        _QUIET["tasks"] += 1
        if _QUIET["tasks"] == 1:
            stopped = [pc for name, pc in worker.periodic_callbacks.items()
                       if name in QUIET_CALLBACKS and pc.is_running()]
            _QUIET["stopped"] = stopped
            worker.loop.add_callback(lambda: [pc.stop() for pc in stopped])
    try:
        yield
    finally:
        with _QUIET_LOCK:
            _QUIET["tasks"] -= 1
            if _QUIET["tasks"] == 0:
                again, _QUIET["stopped"] = _QUIET["stopped"], []
                worker.loop.add_callback(lambda: [pc.start() for pc in again])
