"""Replay the start of a committed learner run on the code of a given commit, and say where it parts.

    python benchmarks/replay_run.py COMMIT RUN_DIR --episodes 64 [--patch FILE] [--out RECORD --append]
        [-- EXTRA TRAIN FLAGS]

RUN_DIR is a run folder (its config.json and progress.csv; a compacted copy under
``benchmarks/results/table1_runs`` will do). The script checks COMMIT out in a temporary git worktree,
applies ``--patch`` (a ``git diff``) if given, builds that tree's C++ core (cached by the hash of its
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
import csv
import hashlib
import json
import os
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

import record

REPO = Path(__file__).resolve().parents[1]
CACHE = Path(os.environ.get("WAREHOUSE_REPLAY_CACHE", Path(tempfile.gettempdir()) / "warehouse-replay-builds"))
COMPARED = ("env_steps", "pick_rate", "entropy", "manager_entropy")
# fields that say how a run was watched or where it lives, not what it trains
UNCOMPARED = {"episodes", "progress", "tensorboard", "checkpoint_every", "threads", "env_workers",
              "layout", "layout_path", "final_window"}
FROM_CONFIG = (("algo", "--algo"), ("seed", "--seed"), ("envs", "--envs"), ("lr", "--lr"))


def git(*args: str, cwd: Path = REPO) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout.strip()


def build_core(tree: Path) -> Path:
    """The tree's ``_core`` module, built once per ``cpp/`` + CMakeLists content."""
    key = hashlib.sha256((git("rev-parse", "HEAD:cpp", cwd=tree) + git("rev-parse", "HEAD:CMakeLists.txt", cwd=tree)
                          + (tree / "CMakeLists.txt").read_text()).encode()).hexdigest()[:16]
    build = CACHE / key
    built = sorted(build.glob("_core*.so"))
    if not built:
        import pybind11
        site = sysconfig.get_paths()["purelib"]
        subprocess.run(["cmake", "-S", str(tree), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                        f"-DCMAKE_PREFIX_PATH={site}", f"-Dpybind11_DIR={pybind11.get_cmake_dir()}"],
                       check=True, capture_output=True)
        subprocess.run(["cmake", "--build", str(build), "-j", str(os.cpu_count() or 2)], check=True, capture_output=True)
        built = sorted(build.glob("_core*.so"))
    return built[0]


def train_flags(config: dict, extra: list[str]) -> list[str]:
    flags = [config["layout"]]
    for field, flag in FROM_CONFIG:
        flags += [flag, str(config[field])]
    return flags + extra


def config_differences(committed: dict, replayed: dict) -> list[str]:
    return [f"{k}: {committed[k]!r} -> {replayed[k]!r}" for k in sorted(set(committed) & set(replayed))
            if k not in UNCOMPARED and not isinstance(committed[k], dict) and committed[k] != replayed[k]]


def first_difference(committed: list[dict], replayed: list[dict]) -> tuple[int | None, str]:
    """(the first episode whose compared columns differ, or None; a line that shows the two rows)."""
    columns = [c for c in COMPARED if committed and replayed and c in committed[0] and c in replayed[0]]
    for a, b in zip(committed, replayed):
        if [a[c] for c in columns] != [b[c] for c in columns]:
            return int(a["episode"]), " ".join(f"{c} {a[c]} -> {b[c]}" for c in columns if a[c] != b[c])
    return None, f"columns {', '.join(columns)}"


def read_rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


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
    config = json.loads((args.run / "config.json").read_text())
    committed = read_rows(args.run / "progress.csv")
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
            replayed = read_rows(out / "progress.csv")
            differ = config_differences(config, json.loads((out / "config.json").read_text()))
        finally:
            git("worktree", "remove", "--force", str(tree))
    episode, shown = first_difference(committed, replayed)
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
