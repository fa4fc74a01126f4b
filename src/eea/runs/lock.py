"""One writer per directory: an exclusive lock on a run or a replication directory.

``eea run``, ``eea resume``, ``eea replicate`` and ``eea report`` hold the lock of the
directory they write into for as long as they write. The lock is an ``flock`` on the file
`LOCK_NAME` in the directory, which holds the holder's process id and command line for the
message a second writer gets, and is removed when the holder lets go. The kernel releases
the lock when its holder ends, however it ends (a crash or ``kill -9`` included), so a
lock file left by a dead process never blocks.
Within one process the lock is re-entrant (``eea replicate`` writes its report into the
directory it already holds).
"""

from __future__ import annotations

import fcntl
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from eea.errors import LockedError

LOCK_NAME = ".eea.lock"
"""The lock file in a locked directory (left in place; empty of meaning when unlocked)."""

_held: dict[Path, list[int]] = {}
"""Directories this process holds: path -> [file descriptor, depth]."""


def _holder(path: Path) -> str:
    try:
        text = (path / LOCK_NAME).read_text().strip()
    except OSError:
        return "another process"
    pid, _, command = text.partition(" ")
    return f"process {pid} ({command})" if pid.isdigit() else "another process"


def acquire(path: Path, what: str) -> None:
    """Take the lock of directory ``path`` (re-entrant within this process).

    Args:
        path: the directory (it must exist).
        what: what it is, for the message (``run directory``, ``replication directory``).

    Raises:
        LockedError: one line naming the process that holds it.
    """
    key = path.resolve()
    if key in _held:
        _held[key][1] += 1
        return
    while True:
        fd = os.open(key / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise LockedError(
                f"{what} {str(path)!r} is in use by {_holder(path)}; one writer at a time: "
                "wait for it to finish, or stop it"
            ) from None
        try:  # the file a releasing holder removed is no lock: take the one now there
            if os.stat(key / LOCK_NAME).st_ino == os.fstat(fd).st_ino:
                break
        except FileNotFoundError:
            pass
        os.close(fd)
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()} {' '.join(['eea', *sys.argv[1:]])}\n".encode())
    _held[key] = [fd, 1]


def release(path: Path) -> None:
    """Give back one hold of the lock of ``path``; the last one unlocks it."""
    key = path.resolve()
    entry = _held.get(key)
    if entry is None:
        return
    entry[1] -= 1
    if entry[1] == 0:
        del _held[key]
        (key / LOCK_NAME).unlink(missing_ok=True)  # a finished directory holds no lock file
        fcntl.flock(entry[0], fcntl.LOCK_UN)
        os.close(entry[0])


@contextmanager
def locked(path: Path, what: str) -> Iterator[None]:
    """Hold the lock of directory ``path`` for the ``with`` block (see `acquire`)."""
    acquire(path, what)
    try:
        yield
    finally:
        release(path)
