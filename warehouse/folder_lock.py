"""One writer per folder: an exclusive ``flock`` on a lock file inside it.

The lock belongs to the open file, so it dies with its process: a killed sweep or
trainer frees its folder, and nothing has to clean a stale lock up. POSIX only
(``fcntl``), like the rest of the process handling.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from warehouse.errors import WarehouseError


# The trainer's lock on its run folder: two trainers would interleave progress.csv rows and overwrite each
# other's checkpoints.
TRAINER_LOCK = ".train.lock"
TRAINER_BUSY = "another trainer is running in this folder; wait for it or choose another --out"


def acquire(folder: Path, name: str, busy: str) -> IO[str]:
    """Hold ``folder/name`` exclusively (the folder must exist) or raise WarehouseError ``folder: busy``.
    Returns the open lock file; closing it releases the lock."""
    fh = open(folder / name, "a+")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.seek(0)
        holder = fh.read().strip()
        fh.close()
        raise WarehouseError(f"{folder}: {busy}" + (f" (pid {holder})" if holder else "")) from None
    fh.seek(0)
    fh.truncate()
    fh.write(str(os.getpid()))
    fh.flush()
    return fh


@contextlib.contextmanager
def held(folder: Path, name: str, busy: str) -> Iterator[None]:
    fh = acquire(folder, name, busy)
    try:
        yield
    finally:
        fh.close()


def refuse_if_held(folder: Path, name: str, busy: str) -> None:
    """Raise as ``acquire`` would if another process holds the lock; hold nothing (a caller that checks before
    the work that takes the lock itself, so that the busy folder is what it reports)."""
    if folder.is_dir():
        acquire(folder, name, busy).close()
