"""Keep the per-episode record of learner runs in the repository, so that curves and reach tables
can be redrawn after the (git-ignored) run folders are gone.

    PYTHONPATH=. python benchmarks/keep_curves.py results/learn_zone/gtp_small_lr1e-3 \
        --dest benchmarks/results/curves/gtp_small_zone_lr1e-3

For every run folder ``<root>/<algo>/seed_<s>`` below the given roots this writes
``<dest>/<algo>/seed_<s>/`` with config.json, final.json (when the run finished) and a
progress.csv of only the episode and pick_rate columns (about 100 kB per 10,000 episodes,
against 1.5 MB for the full log). ``plot_train_curves.py`` reads the kept folders as it
reads run folders.
"""

from __future__ import annotations

import argparse
import csv
import shutil
import sys
from pathlib import Path

from warehouse.atomic import atomic_write_text

KEPT_COLUMNS = ("episode", "pick_rate")


def keep_run(run: Path, dest: Path) -> int:
    """Copy one run's record into dest; returns the number of episodes kept."""
    dest.mkdir(parents=True, exist_ok=True)
    with open(run / "progress.csv", newline="") as fh:
        rows = [(r["episode"], r["pick_rate"]) for r in csv.DictReader(fh)]
    lines = [",".join(KEPT_COLUMNS)] + [f"{e},{p}" for e, p in rows]
    atomic_write_text(dest / "progress.csv", "\n".join(lines) + "\n")
    for name in ("config.json", "final.json"):
        if (run / name).exists():
            shutil.copyfile(run / name, dest / name)
    return len(rows)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("roots", nargs="+", type=Path, help="run-set folders holding <algo>/seed_<s> run folders")
    p.add_argument("--dest", type=Path, required=True)
    args = p.parse_args()
    kept = 0
    for root in args.roots:
        for run in sorted(root.glob("*/seed_*")):
            if (run / "progress.csv").exists() and (run / "config.json").exists():
                n = keep_run(run, args.dest / run.parent.name / run.name)
                print(f"{run} -> {args.dest / run.parent.name / run.name} ({n} episodes)")
                kept += 1
    if not kept:
        print("no run folders with progress.csv and config.json", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
