"""Connecting to a Dask scheduler (``--scheduler``), for the ROA sweep and the certify cell partition.

One place for what both need: the address check made before any work, and a client that
reports an unreachable scheduler as an input error after :data:`CONNECT_TIMEOUT_S`
(dask's own default is 30 s).
"""

from __future__ import annotations

import re

from .errors import InputError

# a scheduler address that does not answer is reported after this long
CONNECT_TIMEOUT_S = 10

_ADDRESS = re.compile(r"^(?:[a-z][a-z0-9+]*://)?[A-Za-z0-9._\-\[\]:/]+$")


def check_address(scheduler) -> str:
    """A Dask scheduler address (``tcp://host:8786``, ``host:8786``, ``tls://…``), or InputError."""
    if not isinstance(scheduler, str) or not _ADDRESS.match(scheduler.strip()):
        raise InputError(f"--scheduler must be a Dask scheduler address such as tcp://host:8786, got {scheduler!r}")
    return scheduler.strip()


def connect(scheduler):
    """(client, owned): a new ``distributed.Client`` for an address (owned: the caller closes
    it), or the ``distributed.Client`` given (not owned)."""
    from distributed import Client

    if isinstance(scheduler, Client):
        return scheduler, False
    address = check_address(scheduler)
    try:
        return Client(address, timeout=CONNECT_TIMEOUT_S), True
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler {scheduler!r}: no Dask scheduler answered within {CONNECT_TIMEOUT_S} s "
                         f"({type(exc).__name__}: {str(exc)[:120]})") from None
