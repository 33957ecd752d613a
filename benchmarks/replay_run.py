"""Replay the start of a committed learner run on the code of a given commit, and say where it parts.

    python benchmarks/replay_run.py COMMIT RUN_DIR --episodes 64 [--patch FILE] [--out RECORD --append]
        [-- EXTRA TRAIN FLAGS]

RUN_DIR is a run folder (its config.json and progress.csv; a compacted copy under
``benchmarks/results/table1_runs`` will do). The script checks COMMIT out in a temporary git worktree,
applies ``--patch`` (a ``git diff``) if given, builds that tree's C++ core (cached by the content of its
``cpp/`` tree), trains RUN_DIR's layout, algorithm, seed, envs and lr there for ``--episodes`` episodes,
and compares the two progress.csv files row by row on the columns both have (pick rate, entropies,
steps). The first episode that differs says where the replay parts; none, that the committed run's
start is what that code makes. Flags the config records beyond those five (features, credit, ...)
are given after ``--``; the replay's config.json is compared with the committed one on every
training field both hold, so a forgotten flag is named, not mistaken for a change in the code.

Why: a run replays bit for bit only on the code that made it (a float rounded otherwise flips a rare
sampled action); this finds which commit a run's figures come from, or which commit moved them.
Needs git, cmake and a compiler, and the dev venv's pybind11 and cmeel-eigen.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

import record
from warehouse.run_files import read_json, read_progress

REPO = Path(__file__).resolve().parents[1]
CACHE = Path(os.environ.get("WAREHOUSE_REPLAY_CACHE", Path(tempfile.gettempdir()) / "warehouse-replay-builds"))
COMPARED = ("env_steps", "pick_rate", "entropy", "manager_entropy")
# fields that say how a run was watched or where it lives, not what it trains
UNCOMPARED = {"episodes", "progress", "tensorboard", "checkpoint_every", "threads", "env_workers",
              "env_workers_resolved", "layout", "layout_path", "final_window", "torch", "code_history"}
FROM_CONFIG = (("algo", "--algo"), ("seed", "--seed"), ("envs", "--envs"), ("lr", "--lr"))


def git(*args: str, cwd: Path = REPO) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout.strip()


def build_core(tree: Path) -> Path:
    """The tree's ``_core`` module, built once per content of its ``cpp/`` files and CMakeLists.txt as they lie
    (a ``--patch`` included), this Python's extension suffix and this pybind11."""
    import pybind11
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    digest = hashlib.sha256(f"{suffix} {pybind11.__version__}".encode())
    for path in sorted([tree / "CMakeLists.txt", *(p for p in (tree / "cpp").rglob("*") if p.is_file())]):
        digest.update(b"\0" + str(path.relative_to(tree)).encode() + b"\0" + path.read_bytes())
    build = CACHE / digest.hexdigest()[:16]
    module = build / f"_core{suffix}"
    if not module.exists():
        site = sysconfig.get_paths()["purelib"]
        subprocess.run(["cmake", "-S", str(tree), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                        f"-DCMAKE_PREFIX_PATH={site}", f"-Dpybind11_DIR={pybind11.get_cmake_dir()}"],
                       check=True, capture_output=True)
        subprocess.run(["cmake", "--build", str(build), "-j", str(os.cpu_count() or 2)], check=True, capture_output=True)
    return module


def train_flags(config: dict, extra: list[str]) -> list[str]:
    flags = [config["layout"]]
    for field, flag in FROM_CONFIG:
        flags += [flag, str(config[field])]
    return flags + extra


def config_differences(committed: dict, replayed: dict) -> list[str]:
    return [f"{k}: {committed[k]!r} -> {replayed[k]!r}" for k in sorted(set(committed) & set(replayed))
            if k not in UNCOMPARED and not isinstance(committed[k], dict) and committed[k] != replayed[k]]


def first_difference(committed: list[dict], replayed: list[dict]) -> tuple[int | None, str]:
    """(the first episode whose compared columns differ, or None; a line that shows the two rows). Rows pair by
    episode number and values compare as numbers (36 and 36.0 agree); a replayed episode the committed run lacks,
    or no column both files have, is an error, never a match."""
    columns = [c for c in COMPARED if committed and replayed and c in committed[0] and c in replayed[0]]
    if not columns:
        raise ValueError(f"no column to compare: the committed rows have {sorted(committed[0]) if committed else 'none'}, "
                         f"the replayed {sorted(replayed[0]) if replayed else 'none'}")
    by_episode = {int(r["episode"]): r for r in committed}
    for b in replayed:
        episode = int(b["episode"])
        if episode not in by_episode:
            raise ValueError(f"the replay has episode {episode}, the committed run does not")
        a = by_episode[episode]
        differ = [c for c in columns if _number(a[c]) != _number(b[c])]
        if differ:
            return episode, " ".join(f"{c} {a[c]} -> {b[c]}" for c in differ)
    return None, f"columns {', '.join(columns)}"


def _number(value: str) -> float | str:
    try:
        return float(value)
    except ValueError:
        return value   # an empty cell (a loss no update wrote) compares as text


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("commit")
    ap.add_argument("run", type=Path, help="a run folder with config.json and progress.csv")
    ap.add_argument("--episodes", type=int, default=64)
    ap.add_argument("--patch", type=Path, help="a git diff applied to the checked-out tree (to test a suspect)")
    ap.add_argument("--out", help="record file")
    ap.add_argument("--append", action="store_true")
    args, extra = ap.parse_known_args()
    extra = [a for a in extra if a != "--"]
    config = read_json(args.run / "config.json")
    missing = [k for k in ("layout", *(f for f, _ in FROM_CONFIG)) if not isinstance(config, dict) or k not in config]
    if missing:
        sys.exit(f"{args.run}: config.json is missing, damaged or lacks {', '.join(missing)}: nothing to replay")
    committed = read_progress(args.run / "progress.csv")
    if len(committed) < args.episodes:
        sys.exit(f"{args.run}: progress.csv has {len(committed)} episodes, fewer than --episodes {args.episodes}")
    commit = git("rev-parse", "--short", args.commit)
    with tempfile.TemporaryDirectory(prefix="replay-") as tmp:
        tree, out = Path(tmp) / "tree", Path(tmp) / "run"
        git("worktree", "add", "--quiet", "--detach", str(tree), commit)
        try:
            if args.patch:
                git("apply", str(args.patch.resolve()), cwd=tree)
            core = build_core(tree)
            (tree / "warehouse" / core.name).write_bytes(core.read_bytes())
            cmd = [sys.executable, str(REPO / "benchmarks" / "run_in_tree.py"), str(tree),
                   str(tree / "warehouse" / "__main__.py"), "train", *train_flags(config, extra),
                   "--episodes", str(args.episodes), "--out", str(out), "--no-progress", "--no-tensorboard"]
            done = subprocess.run(cmd, cwd=tree, capture_output=True, text=True)
            if done.returncode != 0:
                sys.exit(f"training at {commit} failed (rc {done.returncode}):\n{done.stderr[-2000:]}")
            replayed = read_progress(out / "progress.csv")
            differ = config_differences(config, read_json(out / "config.json") or {})
        finally:
            git("worktree", "remove", "--force", str(tree))
    if len(replayed) < args.episodes:
        sys.exit(f"the replay at {commit} wrote {len(replayed)} episodes of {args.episodes}: nothing to conclude")
    try:
        episode, shown = first_difference(committed, replayed)
    except ValueError as e:
        sys.exit(f"{args.run}: {e}")
    where = f"parts at episode {episode}: {shown}" if episode else f"same for {len(replayed)} episodes ({shown})"
    lines = [f"{args.run} at {commit}{' + ' + args.patch.name if args.patch else ''}: {where}"]
    if differ:
        lines.append(f"  the replay's config differs from the run's (a flag missing after --?): {'; '.join(differ)}")
    # an appended entry keeps its own command, so each line of the record can be made again
    record.emit([record.command_line()] + lines if args.append else [*record.header(), *lines], args.out,
                append=args.append)
    return 0


if __name__ == "__main__":
    sys.exit(main())
