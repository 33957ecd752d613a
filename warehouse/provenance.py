"""Which code made a run: a learner's config.json records it for each stretch of the run, a heuristic run's
final.json for the run; a sweep that reports finished runs says when they were made by other code.

A training run replays bit for bit only on the code and library versions that made it: a change that
rounds one float otherwise (fused Adam against foreach Adam did, session 30) flips a rare sampled action,
and from there the runs part, hundreds of episodes in. So a run keeps what made it (``code_record``), and a
run resumed on other code keeps each segment's record (``extend_history``): whoever replays its figures
knows which commit to check out, and that a resumed-across-changes run is replayable by none.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

import warehouse
from warehouse.run_files import read_json

# git answers in milliseconds; a hung or missing git must not hold a run's start
_GIT_TIMEOUT_S = 5.0


def _git(root: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                              timeout=_GIT_TIMEOUT_S, check=True)
    except (OSError, subprocess.SubprocessError, ValueError):   # ValueError: output that is not text
        return None
    return done.stdout


# what counts as code: a change elsewhere (a run folder, a record, the docs) does not change a run's numbers
CODE_PATHS = ("warehouse", "cpp", "CMakeLists.txt")


def git_state(package_dir: Path | None = None) -> tuple[str | None, str | None]:
    """(commit, uncommitted) of the checkout the package runs from: the commit, and None when the code paths
    match it, else a short hash of their uncommitted changes (tracked edits and new files git does not ignore),
    so that two different edits of one commit are told apart. (None, None) for an installed copy.

    Only a checkout whose own ``warehouse/`` is this package counts: a copy installed into a virtual
    environment that happens to lie inside some other git tree must not record that tree's commit.
    """
    package_dir = (package_dir or Path(warehouse.__file__).parent).resolve()
    root = package_dir.parent
    if not (root / ".git").exists():
        return None, None
    top = _git(root, "rev-parse", "--show-toplevel")
    if top is None or Path(top.strip()).resolve() != root:
        return None, None
    commit = _git(root, "rev-parse", "HEAD")
    # diff-index: no index refresh (git diff rewrites .git/index, racing a user's git add), no external diff,
    # textconv or colour from the user's config, so the hash is the same on every machine
    diff = _git(root, "diff-index", "-p", "--binary", "--no-ext-diff", "--no-textconv", "--no-color", "HEAD", "--",
                *CODE_PATHS)
    new_files = _git(root, "ls-files", "--others", "--exclude-standard", "-z", "--", *CODE_PATHS)
    if commit is None or diff is None or new_files is None:
        return None, None
    if not diff and not new_files:
        return commit.strip(), None
    digest = hashlib.sha256(diff.encode())
    for name in sorted(n for n in new_files.split("\0") if n):
        digest.update(b"\0" + name.encode() + b"\0")
        try:
            digest.update((root / name).read_bytes())
        except OSError:   # gone since git listed it
            pass
    return commit.strip(), digest.hexdigest()[:16]


def code_record() -> dict[str, Any]:
    """The package's version, its git commit and a hash of the checkout's uncommitted code changes (None for
    a clean checkout; both None for an installed copy), and the versions of what the numbers depend on."""
    commit, uncommitted = git_state()
    return {"warehouse": warehouse.__version__, "git_commit": commit, "git_uncommitted": uncommitted,
            "python": platform.python_version(), "numpy": np.__version__, "torch": _torch_version()}


def _torch_version() -> str | None:
    """torch's version, the same whether or not this process has imported it (never imported here: env code
    runs without torch)."""
    torch = sys.modules.get("torch")
    if torch is not None:
        return torch.__version__
    try:
        return importlib.metadata.version("torch")
    except importlib.metadata.PackageNotFoundError:
        return None


# the segment of a run's episodes whose code nobody recorded (a run from before the record, or a damaged config.json)
UNRECORDED = {"from_episode": 0, "warehouse": None, "git_commit": None}


def code_changes(before: dict[str, Any], now: dict[str, Any]) -> str:
    """What differs between two code records, for a note: "git_commit abc123 -> def456, torch 2.12 -> 2.13"."""
    def short(v: Any) -> str:
        return v[:12] if isinstance(v, str) and len(v) == 40 else str(v)
    keys = [k for k in {**before, **now} if k != "from_episode" and before.get(k) != now.get(k)]
    return ", ".join(f"{k} {short(before.get(k))} -> {short(now.get(k))}" for k in keys)


def extend_history(history: Any, record: dict[str, Any], from_episode: int) -> list[dict[str, Any]]:
    """``history`` (a run's earlier ``code_history``; anything else reads as none) with ``record`` added as
    the code from ``from_episode`` on, unless the last segment already ran on the same code. Segments that
    start at or after ``from_episode`` are dropped: the run resumes from a checkpoint before them.

    A run resumed from a folder that predates the record starts its history with an unknown segment, so a
    reader is not told that the current code made episodes it did not make.
    """
    kept = [dict(h) for h in history if isinstance(h, dict)] if isinstance(history, list) else []
    # a segment from the resume point on made no episode that survived (its run died before a checkpoint)
    kept = [h for h in kept if isinstance(h.get("from_episode"), int) and h["from_episode"] < from_episode]
    if not kept and from_episode > 0:
        kept = [dict(UNRECORDED)]
    if kept and {k: v for k, v in kept[-1].items() if k != "from_episode"} == record:
        return kept
    return [*kept, {"from_episode": int(from_episode), **record}]


# what the sweep's note compares and names; the library versions are kept for the reader, not compared there
SAME_CODE_KEYS = ("warehouse", "git_commit", "git_uncommitted")


def recorded_code(folder: Path) -> list[dict[str, Any]] | None:
    """The code records a finished run folder keeps, one per stretch: a learner run's ``code_history`` (an
    ``UNRECORDED`` segment for episodes whose code nobody recorded), a heuristic run's final.json ``code`` (the
    code that finished it; the episodes of a run resumed from partial rows are not told apart). None for a run
    from before the record."""
    config = read_json(folder / "config.json")
    history = config.get("code_history") if isinstance(config, dict) else None
    if isinstance(history, list) and history and all(isinstance(h, dict) for h in history):
        return history
    final = read_json(folder / "final.json")
    if isinstance(final, dict) and isinstance(final.get("code"), dict):
        return [final["code"]]
    return None


def _differs(record: dict[str, Any], now: dict[str, Any]) -> bool:
    """Whether ``record`` is other code than ``now``: another version, or, when both ran from a checkout, another
    commit or other uncommitted changes (a checkout's record and an installed copy's cannot be told apart here)."""
    if record.get("warehouse") != now.get("warehouse"):
        return True
    if record.get("git_commit") is None or now.get("git_commit") is None:
        return False
    return any(record.get(k) != now.get(k) for k in ("git_commit", "git_uncommitted"))


def other_code_note(folders: list[Path], now: dict[str, Any] | None = None) -> str | None:
    """A line for a sweep that reports ``folders``, finished runs it does not rerun, when some were made, wholly
    or in part, by other code than ``now`` (this code) or record none; None when every one was made by this code."""
    if not folders:
        return None
    now = now or code_record()
    other, unrecorded = [], 0
    for folder in folders:
        records = recorded_code(folder)
        if records is None or any(r == UNRECORDED for r in records):
            unrecorded += 1
        differing = [r for r in records or () if r != UNRECORDED and _differs(r, now)]
        if differing:
            other.append(differing[0])
    if not other and not unrecorded:
        return None

    def compared(record: dict[str, Any]) -> dict[str, Any]:
        return {k: record.get(k) for k in SAME_CODE_KEYS}

    parts = []
    if other:
        change = code_changes(compared(other[0]), compared(now))
        parts.append(f"{len(other)} {'was' if len(other) == 1 else 'were'} made, wholly or in part, by other code "
                     f"({'the first: ' if len(other) > 1 else ''}{change})")
    if unrecorded:
        parts.append(f"{unrecorded} {'has' if unrecorded == 1 else 'have'} episodes whose code is not recorded "
                     "(made before the record)")
    return (f"note: of the {len(folders)} finished runs, {' and '.join(parts)}; their figures are reported as they "
            "were, not rerun: remove their folders to rerun them on this code")
