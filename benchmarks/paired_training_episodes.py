"""A training run's own episodes against heuristics played on the same warehouses, paired episode by episode.

    PYTHONPATH=. python benchmarks/paired_training_episodes.py results/la_hseac_s0 --episodes 655-704 \
        --heuristic fm --heuristic coordinated --out benchmarks/results/some_record.txt

Episode e of a run (1-based, as progress.csv counts) plays the env seed ``episode_seed(run seed, e - 1)``; each
heuristic (a name, with options: ``rollout:candidates=5,...``) plays the same seeds here; ``--against OTHER_RUN``
reads another run's rates on those episodes (same layout and seed: the same warehouses, as its own training
played them). The run's pick rate per episode comes from its progress.csv, as it played them while learning
(sampled actions). Gains are paired: the mean per-episode difference in percent of the heuristic's mean, +- 1.96
standard errors. The default range is
the run's last ``final_window`` episodes: the ``pick_rate_final`` of Table I and of the issue's targets.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from warehouse.experiments.evaluate import run_episode
from warehouse.run_files import read_progress
from warehouse.heuristics import make_policy
from warehouse.learn.trainer import episode_seed, make_env_from_layout

import record  # benchmarks/, the script's folder, is first on sys.path


def paired(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    d = a - b
    half = 1.96 * d.std(ddof=1) / math.sqrt(len(d)) if len(d) > 1 else float("nan")
    return 100.0 * d.mean() / b.mean(), 100.0 * half / b.mean()


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", type=Path, help="a run folder (config.json, progress.csv)")
    p.add_argument("--episodes", default="", help="FIRST-LAST (1-based, inclusive); default: the last final_window")
    p.add_argument("--heuristic", action="append", default=[], help="a heuristic to play on the same seeds")
    p.add_argument("--against", action="append", type=Path, default=[],
                   help="another run of the same layout and seed: its own rates on those episodes (the same warehouses)")
    p.add_argument("--out", default=None, help="also append the table to this file (command line first)")
    args = p.parse_args()
    if not args.heuristic and not args.against:
        p.error("give a --heuristic or a run to compare --against")

    config = json.loads((args.run / "config.json").read_text())
    config = config.get("config", config)
    rows = read_progress(args.run / "progress.csv")
    played = {int(r["episode"]): float(r["pick_rate"]) for r in rows}
    if args.episodes:
        first, _, last = args.episodes.partition("-")
        episodes = list(range(int(first), int(last or first) + 1))
    else:
        top = max(played)
        episodes = list(range(top - int(config["final_window"]) + 1, top + 1))
    missing = [e for e in episodes if e not in played]
    if missing:
        raise SystemExit(f"{args.run}: episodes {missing[0]}..{missing[-1]} are not in progress.csv yet")
    run_rates = np.array([played[e] for e in episodes])
    env = make_env_from_layout(config["layout"])
    seeds = [episode_seed(int(config["seed"]), e - 1) for e in episodes]
    lines = [*record.header(), f"# {args.run} ({config['algo']}, seed {config['seed']}), episodes {episodes[0]}-{episodes[-1]}: "
             f"{run_rates.mean():.1f} lines/h as it played them in training",
             "heuristic or run                           mean     run vs it (paired, % ± 95% CI)  run above on"]

    def row(label: str, rates: np.ndarray) -> str:
        gain, half = paired(run_rates, rates)
        return (f"{label:40s} {rates.mean():8.1f}    {gain:+6.2f}% ± {half:4.2f}"
                f"                  {int((run_rates > rates).sum())} of {len(rates)}")

    for name in args.heuristic:
        rates = np.array([run_episode(env, make_policy(name, paradigm=env.paradigm), s)["pick_rate"] for s in seeds])
        lines.append(row(name[:40], rates))
    for other in args.against:   # its episode e played the same warehouse when its layout and seed are this run's
        theirs = json.loads((other / "config.json").read_text())
        theirs = theirs.get("config", theirs)
        if (theirs["layout"], int(theirs["seed"])) != (config["layout"], int(config["seed"])):
            raise SystemExit(f"{other}: layout {theirs['layout']} seed {theirs['seed']}, not this run's "
                             f"{config['layout']} seed {config['seed']}: its episodes are other warehouses")
        their_rows = {int(r["episode"]): float(r["pick_rate"]) for r in read_progress(other / "progress.csv")}
        if any(e not in their_rows for e in episodes):
            raise SystemExit(f"{other}: does not hold episodes {episodes[0]}-{episodes[-1]}")
        lines.append(row(str(other)[-40:], np.array([their_rows[e] for e in episodes])))
    record.emit(lines, args.out, append=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
