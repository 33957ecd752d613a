"""Learning curves side by side as a table: mean pick rate per block of episodes, one row per run.

    PYTHONPATH=. python benchmarks/curve_blocks.py --block 1000 \
        "IAC=results/learn/gtp_small_lr1e-3/iac/seed_0" \
        "HIAC joint credit=results/learn_ablation/gtp_small_jointcredit_lr1e-3/hiac/seed_0" ...

For ablations where the runs differ in one setting: the same seed and layout, so
equal blocks are equal episode seeds (every run's episode e uses env seed
SeedSequence([seed, e])). A block a run has not finished is left blank; a
partly finished last block is marked with its episode count.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from warehouse.run_files import read_progress

import record  # benchmarks/, the script's folder, is first on sys.path


def column(folder: Path, metric: str) -> np.ndarray:
    """One progress.csv column per episode (blank cells, e.g. losses of a batch without updates, are NaN)."""
    rows = read_progress(folder / "progress.csv")
    if rows and metric not in rows[0]:
        raise SystemExit(f"{folder}/progress.csv has no column {metric!r}; it has {', '.join(rows[0])}")
    return np.array([float(r[metric]) if r[metric] != "" else np.nan for r in rows])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", metavar="LABEL=FOLDER")
    p.add_argument("--block", type=int, default=1000, help="episodes per block")
    p.add_argument("--window", type=int, default=50, help="final = mean of the last this-many episodes")
    p.add_argument("--out", default=None, help="also write the table to this file (command line first)")
    p.add_argument("--metric", default="pick_rate", help="progress.csv column to tabulate, e.g. entropy")
    args = p.parse_args()
    runs = []
    for item in args.runs:
        label, sep, folder = item.partition("=")
        if not sep:
            p.error(f"expected LABEL=FOLDER, got {item!r}")
        runs.append((label, column(Path(folder), args.metric), (Path(folder) / "final.json").exists()))
    n_blocks = max(int(np.ceil(len(r) / args.block)) for _, r, _ in runs)
    width = max(len(label) for label, _, _ in runs)
    def span(b: int) -> str:
        lo, hi = b * args.block, (b + 1) * args.block
        return f"{lo // 1000}-{hi // 1000}k" if args.block % 1000 == 0 else f"{lo}-{hi}"
    head = f"{'run':<{width}} " + " ".join(f"{span(b):>7}" for b in range(n_blocks)) + f"  {'episodes':>8} {'final':>6}"
    digits = 1 if args.metric == "pick_rate" else 3
    def fmt(x: float) -> str:
        return f"{x:.{digits}f}"
    lines = [record.command_line(),
             f"# mean {args.metric.replace('_', ' ')} per block of {args.block} episodes; final = mean of the last {args.window}"
             " (* = run not finished)", head]
    for label, rates, done in runs:
        cells = []
        for b in range(n_blocks):
            part = rates[b * args.block:(b + 1) * args.block]
            cells.append(f"{fmt(np.nanmean(part)):>7}" if len(part) == args.block else
                         (f"{fmt(np.nanmean(part)):>6}'" if len(part) else " " * 7))
        final = f"{fmt(np.nanmean(rates[-args.window:])):>6}" + ("" if done else "*")
        lines.append(f"{label:<{width}} " + " ".join(cells) + f"  {len(rates):>8} {final}")
    lines.append("# ' = block not complete")
    text = "\n".join(lines) + "\n"
    record.emit(text, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
