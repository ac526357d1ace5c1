"""Issue 38, item 8a: a ``--scheduler`` address where something other than a Dask scheduler
answers is a clear exit 3 within the connect timeout (it was "Unable to allocate 3.07 EiB",
exit 4: Dask trusted a length read from whatever answered).

Tested only against servers of this test's own on 127.0.0.1, never another address.
"""

from __future__ import annotations

import pathlib
import socket
import threading
import time

import pytest

from workbench import scheduler
from workbench.cli import main
from workbench.errors import InputError


class _Server:
    """A TCP server on 127.0.0.1 (a free port) that sends ``reply`` to each connection and then
    keeps it open until the test ends."""

    def __init__(self, reply: bytes):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.reply = reply
        self.open: list[socket.socket] = []
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    @property
    def address(self) -> str:
        return f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.open.append(conn)
            try:
                conn.sendall(self.reply)
            except OSError:
                pass

    def close(self):
        for c in self.open:
            c.close()
        self.sock.close()


@pytest.fixture
def server(request):
    made = []

    def make(reply: bytes) -> _Server:
        made.append(_Server(reply))
        return made[-1]

    yield make
    for s in made:
        s.close()


@pytest.mark.parametrize("reply", [
    b"\xff" * 64,  # a length of 2**64 - 1 bytes: what made Dask allocate exabytes
    b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n",
    b"\x3a\x00\x00\x00\x00\x00\x00\x00" + b"\x00" * 58,  # a plausible length, then no handshake
], ids=["huge-length", "http", "no-handshake"])
def test_a_server_that_is_not_dask_is_refused_within_the_timeout(server, monkeypatch, reply):
    monkeypatch.setattr(scheduler, "CONNECT_TIMEOUT_S", 2)
    srv = server(reply)
    t0 = time.monotonic()
    with pytest.raises(InputError, match="not a Dask scheduler"):
        scheduler.connect(srv.address)
    assert time.monotonic() - t0 < 2 + 1


def test_a_silent_server_is_refused_within_the_timeout(server, monkeypatch):
    monkeypatch.setattr(scheduler, "CONNECT_TIMEOUT_S", 1)
    srv = server(b"")
    t0 = time.monotonic()
    with pytest.raises(InputError, match="no Dask handshake within 1 s"):
        scheduler.connect(srv.address)
    assert time.monotonic() - t0 < 1 + 1


def test_certify_with_a_garbage_scheduler_is_exit_3_before_any_work(server, monkeypatch, capsys):
    from workbench.certify import certificate as certificate_module

    def no_work(*a, **k):
        raise AssertionError("the work started before the scheduler was checked")

    monkeypatch.setattr(scheduler, "CONNECT_TIMEOUT_S", 2)
    monkeypatch.setattr(certificate_module, "enclosures", no_work)
    srv = server(b"\xff" * 64)
    model = pathlib.Path(__file__).resolve().parents[1] / "models" / "exponential_fullkernel"
    t0 = time.monotonic()
    assert main(["certify", str(model), "--plant", "exponential", "--quick", "--scheduler", srv.address]) == 3
    err = capsys.readouterr().err
    assert "not a Dask scheduler" in err and srv.address in err and len(err.strip().splitlines()) == 1
    assert time.monotonic() - t0 < 10
