"""Every output file the workbench writes: checked up front, written whole or not at all (issue 38).

* :func:`refuse_non_regular` — before any expensive work, an output path that exists and is
  not a regular file (a FIFO, a device, a socket, a folder) is refused with an
  :class:`~workbench.errors.InputError` naming the flag and the path (``open()`` on a FIFO
  blocks until a reader comes; on a device it writes into the device).
* :func:`write_bytes`, :func:`write_text`, :func:`write_with` — the content goes to a temporary
  file in the target's own folder (so the rename cannot cross file systems), is flushed and
  fsync'd, and is then renamed over the target with :func:`os.replace`: a reader sees the old
  file or the new one, never a half-written one; on any failure (a full disk: ``ENOSPC``) the
  temporary file is removed and the target is left as it was.
* :func:`save_figure` — a matplotlib figure written so (its format from the path's suffix).
* :func:`write_together` — several files that belong together (``certify --out``'s ``.json`` and
  ``.md``): every temporary file is written first, the renames come only when all are complete;
  if a rename fails the files already renamed are removed again, so the new set appears whole
  or not at all.  (A rename within one folder needs no space, so on a full disk the failure
  comes while writing, before any rename.)

An ``OSError`` while writing is the user's environment, not a bug: it becomes an
:class:`InputError` ``"{what} {path!r}: cannot write (reason)"`` (CLI exit 3).
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import stat
import tempfile
from collections.abc import Callable, Sequence
from typing import BinaryIO

from .errors import InputError

__all__ = ["refuse_non_regular", "write_bytes", "write_text", "write_with", "write_together", "save_figure"]

Fill = Callable[[BinaryIO], None]


def refuse_non_regular(what: str, path) -> pathlib.Path:
    """``path`` as a Path, or an :class:`InputError` naming ``what`` when something that is not a
    regular file (FIFO, device, socket, folder) is already there.  A missing path is fine, and
    so is a link to a regular file (the link is replaced by the new file)."""
    p = pathlib.Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        return p
    except OSError as exc:
        raise InputError(f"{what} {str(path)!r}: cannot inspect the path ({exc.strerror or exc})") from None
    if not stat.S_ISREG(st.st_mode):
        kind = ("a folder" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                else "a socket" if stat.S_ISSOCK(st.st_mode) else "a device"
                if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "not a regular file")
        raise InputError(f"{what} {str(path)!r} exists and is {kind}; expected a regular file path to write")
    return p


def _mode() -> int:
    """The permissions a plain ``open(path, "w")`` would give (0o666 less the umask)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _cannot(what: str, path, exc: OSError) -> InputError:
    return InputError(f"{what} {str(path)!r}: cannot write ({exc.strerror or exc})")


def _write_temp(path: pathlib.Path, fill: Fill, what: str) -> str:
    """The name of a complete, fsync'd temporary file beside ``path`` holding what ``fill`` wrote."""
    refuse_non_regular(what, path)
    folder = path.parent if str(path.parent) else pathlib.Path(".")
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise _cannot(what, path, exc) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fill(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _mode())
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise _cannot(what, path, exc) from None
        raise
    return tmp


def write_together(files: Sequence[tuple[str | os.PathLike, Fill]], what: str) -> None:
    """Write every ``(path, fill)`` of ``files`` (``fill(fh)`` writes the content to a binary
    file object), all or none (see the module docstring)."""
    temps: list[tuple[str, pathlib.Path]] = []
    try:
        for path, fill in files:
            temps.append((_write_temp(pathlib.Path(path), fill, what), pathlib.Path(path)))
    except BaseException:
        for tmp, _ in temps:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        raise
    done: list[pathlib.Path] = []
    for i, (tmp, path) in enumerate(temps):
        try:
            os.replace(tmp, path)
        except OSError as exc:
            for t, _ in temps[i:]:
                with contextlib.suppress(OSError):
                    os.unlink(t)
            for d in done:
                with contextlib.suppress(OSError):
                    os.unlink(d)
            raise _cannot(what, path, exc) from None
        done.append(path)


def write_with(path, fill: Fill, what: str) -> None:
    """Write one file whole: ``fill(fh)`` writes the content to a binary file object."""
    write_together([(path, fill)], what)


def write_bytes(path, data: bytes, what: str) -> None:
    """Write ``data`` to ``path`` whole, or leave ``path`` as it was."""
    write_with(path, lambda fh: fh.write(data), what)


def write_text(path, text: str, what: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` whole, or leave ``path`` as it was."""
    write_bytes(path, text.encode(encoding), what)


def save_figure(fig, path, what: str, **savefig_kwargs) -> None:
    """``fig.savefig`` written whole (:func:`write_with`), in the format of ``path``'s suffix
    (``.png`` when it has none)."""
    fmt = pathlib.Path(path).suffix.lower().lstrip(".") or "png"
    write_with(path, lambda fh: fig.savefig(fh, format=fmt, **savefig_kwargs), what)
