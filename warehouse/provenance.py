"""Which code made a learner run, as its config.json records it.

A training run replays bit for bit only on the code and library versions that made it: a change that
rounds one float otherwise (fused Adam against foreach Adam did, session 30) flips a rare sampled action,
and from there the runs part, hundreds of episodes in. So a run keeps what made it (``code_record``), and a
run resumed on other code keeps each segment's record (``extend_history``): whoever replays its figures
knows which commit to check out, and that a resumed-across-changes run is replayable by none.
"""

from __future__ import annotations

import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

import warehouse

# git answers in milliseconds; a hung or missing git must not hold a run's start
_GIT_TIMEOUT_S = 5.0


def _git(root: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                              timeout=_GIT_TIMEOUT_S, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout


def git_state(package_dir: Path | None = None) -> tuple[str | None, bool | None]:
    """(commit, dirty) of the checkout the package runs from; (None, None) for an installed copy.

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
    # tracked files only: run folders and build outputs under an ignored or untracked path are not code
    status = _git(root, "status", "--porcelain", "--untracked-files=no", "--", "warehouse", "cpp", "CMakeLists.txt")
    if commit is None or status is None:
        return None, None
    return commit.strip(), bool(status.strip())


def code_record() -> dict[str, Any]:
    """The package's version, its git commit and whether the checkout had uncommitted code changes (None
    for an installed copy), and the versions of what the numbers depend on."""
    commit, dirty = git_state()
    torch = sys.modules.get("torch")   # recorded when loaded, never imported here: env code runs without torch
    return {"warehouse": warehouse.__version__, "git_commit": commit, "git_dirty": dirty,
            "python": platform.python_version(), "numpy": np.__version__,
            "torch": getattr(torch, "__version__", None)}


def extend_history(history: Any, record: dict[str, Any], from_episode: int) -> list[dict[str, Any]]:
    """``history`` (a run's earlier ``code_history``; anything else reads as none) with ``record`` added as
    the code from ``from_episode`` on, unless the last segment already ran on the same code.

    A run resumed from a folder that predates the record starts its history with an unknown segment, so a
    reader is not told that the current code made episodes it did not make.
    """
    kept = [dict(h) for h in history if isinstance(h, dict)] if isinstance(history, list) else []
    if not kept and from_episode > 0:
        kept = [{"from_episode": 0, "warehouse": None, "git_commit": None}]
    if kept and {k: v for k, v in kept[-1].items() if k != "from_episode"} == record:
        return kept
    return [*kept, {"from_episode": int(from_episode), **record}]
