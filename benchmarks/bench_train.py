"""End-to-end training throughput: env steps per second with acting and learning included.

    PYTHONPATH=. python benchmarks/bench_train.py --layout gtp/small --algos iac hseac \
        --envs 16 --env-workers 0 2 --episodes 32 --out benchmarks/results/train_speed.txt

Each cell trains from scratch for ``--episodes`` episodes into a temporary run
folder (paper hyperparameters; TensorBoard and the progress bar off) and reports
the trainer's own steps/s (env steps / wall time of the training loop: env
stepping, acting, buffer bookkeeping, updates, CSV rows and checkpoints).
An algo may carry config overrides: ``hseac+manager_head_obs=false`` (values
parsed as JSON where they can be).

The first cell (first algo, envs and workers) is the baseline: a closing summary
gives every cell's median steps/s over ``--repeats`` rounds and its ratio to the
baseline's median. The rounds interleave the cells (every cell once per round), so
load from other processes drifts over all of them alike and the ratios stay
comparable on a busy machine even where the absolute figures do not.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from pathlib import Path

import record  # benchmarks/, the script's folder, is first on sys.path


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layout", default="gtp/small")
    p.add_argument("--algos", nargs="+", default=["iac", "seac", "hiac", "hseac"])
    p.add_argument("--envs", nargs="+", type=int, default=[16])
    p.add_argument("--env-workers", nargs="+", type=int, default=[0, 2])
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--episodes", type=int, default=32)
    p.add_argument("--repeats", type=int, default=1, help="rounds over all cells; the summary takes medians")
    p.add_argument("--out", default=None, help="append the table to this file")
    args = p.parse_args()

    import numpy as np

    from warehouse.cli.options import parse_key_values
    from warehouse.learn.config import TrainConfig
    from warehouse.learn.trainer import train

    lines = [*record.header("load taken before the runs"),
             f"{'layout':12} {'algo':6} {'envs':>4} {'workers':>7} {'episodes':>8} {'env steps':>9} "
             f"{'updates':>7} {'wall s':>7} {'steps/s':>8} {'load':>5}"]
    print("\n".join(lines), flush=True)
    cells = [(spec, envs, workers) for spec in args.algos for envs in args.envs for workers in args.env_workers]
    parsed = {}   # every spec's overrides before the first run, so a typo fails at once
    for spec in args.algos:
        algo, *sets = spec.split("+")
        parsed[spec] = algo, parse_key_values(sets, flag="--algos ALGO+KEY=VALUE")
    sps: dict[tuple, list[float]] = {cell: [] for cell in cells}
    for _round in range(args.repeats):
        for spec, envs, workers in cells:
            algo, overrides = parsed[spec]
            tmp = Path(tempfile.mkdtemp(prefix="bench_train_"))
            try:
                cfg = TrainConfig(layout=args.layout, algo=algo, episodes=args.episodes, envs=envs,
                                  env_workers=workers, threads=args.threads, progress=False,
                                  tensorboard=False, checkpoint_every=10_000, **overrides)
                res = train(cfg, tmp / "run", resume=False)
            finally:
                shutil.rmtree(tmp, ignore_errors=True)
            sps[(spec, envs, workers)].append(res["sps"])
            line = (f"{args.layout:12} {spec:6} {envs:>4} {workers:>7} {res['episodes']:>8} "
                    f"{res['env_steps']:>9} {res['updates']:>7} {res['wall_s']:>7.1f} {res['sps']:>8.0f} "
                    f"{os.getloadavg()[0]:>5.1f}")
            lines.append(line)
            print(line, flush=True)
    base = float(np.median(sps[cells[0]]))
    summary = [f"# summary: median steps/s over {args.repeats} round(s); ratio = cell / baseline (first row)",
               f"{'algo':6} {'envs':>4} {'workers':>7} {'median steps/s':>14} {'ratio':>6}"]
    for spec, envs, workers in cells:
        median = float(np.median(sps[(spec, envs, workers)]))
        summary.append(f"{spec:6} {envs:>4} {workers:>7} {median:>14.0f} {median / base:>6.2f}")
    print("\n".join(summary), flush=True)
    lines += summary
    if args.out:
        record.emit(lines, args.out, echo=False, append=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
