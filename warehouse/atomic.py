"""Atomic file writes: readers see the old file or the complete new one, never a
partial one, and a failed or killed write leaves no temp file behind
(except after SIGKILL, when a hidden ``.NAME.*.tmp`` beside the target may stay).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import IO, Any, Callable


def atomic_write(path: str | Path, write: Callable[[IO[bytes]], None], *, make_parents: bool = False) -> None:
    """Call ``write(fileobj)`` on a temp file in ``path``'s folder, fsync it, then rename
    it over ``path``. A missing folder is an error unless ``make_parents``."""
    path = Path(path)
    if make_parents:
        path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:   # name the file asked for, not the hidden temp file beside it
        raise type(exc)(exc.errno, exc.strerror, str(path)) from None
    try:
        if hasattr(os, "fchmod"):   # mkstemp makes 0600; the result should look like any written file
            os.fchmod(fd, _mode_for(path))
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _mode_for(path: Path) -> int:
    """The permissions ``open(path, "w")`` would leave: the file's own when it exists, else
    0666 less the umask (read by setting it and putting it back: there is no getter)."""
    try:
        return path.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0o022)
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write_text(path: str | Path, text: str, *, make_parents: bool = False) -> None:
    atomic_write(path, lambda fh: fh.write(text.encode("utf-8")), make_parents=make_parents)


def atomic_write_json(path: str | Path, data: Any, *, default: Callable[[Any], Any] | None = None,
                      make_parents: bool = False) -> None:
    """``data`` as indented, key-sorted JSON with a trailing newline."""
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True, default=default) + "\n",
                      make_parents=make_parents)
