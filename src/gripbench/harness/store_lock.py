"""One writer at a time for a result store: a lock file beside it, held for a whole sweep.

Two ``gripbench bench`` runs into one ``--out`` at the same time would both pass the
configuration check of :meth:`~.store.ResultStore.claim` (neither sees the
other's rows yet) and then mix their rows; one appending while the other cuts a torn last
line could even lose rows. :class:`StoreLock` makes the check and the appends one critical
section: the sweep takes the lock before it claims the store and keeps it until its last
row is written.

The lock is ``fcntl.flock`` on ``<store>.lock`` where ``fcntl`` exists (the kernel drops it
when its process dies, so a crashed sweep never leaves a lock behind); elsewhere the file is
created with ``os.O_EXCL`` and holds its owner's pid, and a lock whose process is gone is
stale and taken over. Either way the file records who holds it (pid, host, start time), for
the message the second writer gets.
"""

from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path
from types import TracebackType

from gripbench.errors import InputError

try:  # POSIX
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["StoreBusyError", "StoreLock"]


class StoreBusyError(InputError):
    """Another process is writing to the result store."""


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    except OSError:
        return False
    return True


class StoreLock:
    """An exclusive, non-blocking lock on ``path`` (a context manager).

    Parameters
    ----------
    path : Path
        The lock file (created if needed; left in place after release).
    store : str
        What the lock guards, for the message of :class:`StoreBusyError`.
    """

    def __init__(self, path: str | Path, store: str) -> None:
        self.path = Path(path)
        self.store = store
        self._fd: int | None = None

    def __enter__(self) -> StoreLock:
        """Take the lock (see :meth:`acquire`)."""
        self.acquire()
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        """Release the lock."""
        self.release()

    @property
    def held(self) -> bool:
        """Whether this object holds the lock."""
        return self._fd is not None

    def acquire(self) -> None:
        """Take the lock, or raise :class:`StoreBusyError` naming its holder."""
        if self._fd is not None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if fcntl is not None:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                raise self._busy() from None
        else:  # pragma: no cover - Windows
            fd = self._create_exclusive()
        os.ftruncate(fd, 0)
        os.pwrite(fd, self._owner().encode(), 0)
        self._fd = fd

    def _create_exclusive(self) -> int:  # pragma: no cover - Windows
        for _ in range(2):
            try:
                return os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                holder = self._holder()
                if holder and _pid_alive(int(holder.get("pid", -1))):
                    raise self._busy() from None
                self.path.unlink(missing_ok=True)  # stale: its process is gone
        raise self._busy()

    def release(self) -> None:
        """Release the lock (a no-op when not held)."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        if fcntl is not None:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
        else:  # pragma: no cover - Windows
            os.close(fd)
            self.path.unlink(missing_ok=True)

    @staticmethod
    def _owner() -> str:
        return json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                           "since": time.strftime("%Y-%m-%d %H:%M:%S %Z")}) + "\n"

    def _holder(self) -> dict | None:
        try:
            data = json.loads(self.path.read_text() or "null")
        except (OSError, ValueError):
            return None
        return data if isinstance(data, dict) else None

    def _busy(self) -> StoreBusyError:
        holder = self._holder()
        who = (f"pid {holder.get('pid')} on {holder.get('host')}, since {holder.get('since')}"
               if holder else "another process")
        return StoreBusyError(
            f"{self.store} is being written by another gripbench run ({who}); wait for it "
            f"to finish, or write this sweep to another --out (the lock is {self.path})"
        )
