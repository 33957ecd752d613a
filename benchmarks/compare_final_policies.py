"""Two learners' final policies on the same seeded episodes: is one learner above the other, over seeds?

    PYTHONPATH=. python benchmarks/compare_final_policies.py \\
        results/learn_zone/gtp_small_lr1e-3/hseac results/learn_distance/gtp_small_lr1e-3/iac \\
        --episodes 100 --cache results/eval_final --out benchmarks/results/compare_final_gtp_small_zone.txt

Each finished run (``seed_S/final.json``) under the two ALGO folders has its last checkpoint played on the
episodes with seeds 0 .. N-1, sampled (as in training) and greedy, through eval_final_policies.py's cache (a
policy it has evaluated is not played again). A training final (the mean of a run's last 50 training episodes)
is noisy: each run ends on its own random episodes. Here every policy plays the same episodes, so what varies
between two runs' figures is the runs themselves. The unit is the seed: a learner is above another when its
runs' mean pick rates are, by Welch's t-test over seeds. Beside it, the per-episode paired difference of the two
learners' seed-averaged pick rates (its CI says how sure the difference is on these episodes, for these runs).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from warehouse.experiments.run_spec import layout_key

from eval_final_policies import final_policy_rates, paired, seed_number
import record  # benchmarks/, the script's folder, is first on sys.path


def finished_runs(algo_dir: Path) -> list[Path]:
    runs = sorted((f for f in algo_dir.glob("seed_*") if (f / "final.json").exists()), key=seed_number)
    missing = [f.name for f in runs if not (f / "checkpoints" / "latest.pt").exists()]
    if missing:
        raise SystemExit(f"{algo_dir}: {', '.join(missing)} finished but kept no checkpoints/latest.pt; "
                         "move those runs out of the folder to compare the rest")
    if len(runs) < 2:
        raise SystemExit(f"{algo_dir}: {len(runs)} finished run(s); the comparison over seeds needs at least 2")
    return runs


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", type=Path, help="RUN_SET/ALGO folder of seed_S runs (the learner expected higher)")
    p.add_argument("b", type=Path, help="RUN_SET/ALGO folder of seed_S runs to compare against")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--cache", default="results/eval_final")
    p.add_argument("--out", default=None)
    p.add_argument("--append", action="store_true", help="add this comparison below the records already in --out")
    args = p.parse_args()
    from scipy.stats import ttest_ind   # the test extra; the README's test command installs it

    groups = {name: finished_runs(d) for name, d in (("A", args.a), ("B", args.b))}
    layouts = {json.loads((r / "config.json").read_text())["layout"] for runs in groups.values() for r in runs}
    if len({layout_key(x) for x in layouts}) != 1:   # "gtp/small" and "layouts/gtp/small.json" are one layout
        raise SystemExit(f"the runs were trained on different layouts ({', '.join(sorted(layouts))})")
    layout = sorted(layouts)[0]
    lines = [*record.header(),
             f"# {layout}: final policies on the episodes with seeds 0-{args.episodes - 1}; A = {args.a}, "
             f"B = {args.b}; per seed the mean pick rate over those episodes"]
    for greedy in (False, True):
        mode = "greedy" if greedy else "sampled"
        rates = {name: np.stack([final_policy_rates(r, layout, args.episodes, greedy, args.cache) for r in runs])
                 for name, runs in groups.items()}
        for name, runs in groups.items():
            per_seed = ", ".join(f"{r.name.removeprefix('seed_')}:{m:.2f}" for r, m in zip(runs, rates[name].mean(1)))
            lines.append(f"{mode:8} {name} {rates[name].mean():7.2f} ± {rates[name].mean(1).std(ddof=1):4.2f} "
                         f"over {len(runs)} seeds ({per_seed})")
        a_means, b_means = rates["A"].mean(1), rates["B"].mean(1)
        welch = ttest_ind(a_means, b_means, equal_var=False)
        a_episodes, b_episodes = rates["A"].mean(0), rates["B"].mean(0)   # per episode, averaged over seeds
        gain, half = paired(a_episodes, b_episodes)
        lines.append(f"{mode:8} A - B  {100 * (a_means.mean() / b_means.mean() - 1):+.2f}% over seeds, Welch t "
                     f"{welch.statistic:.2f}, two-sided p {welch.pvalue:.4f}; per episode {gain:+.2f}% "
                     f"± {half:.2f} (A above on {int((a_episodes > b_episodes).sum())} of {len(a_episodes)})")
    record.emit(lines, args.out, append=args.append)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
