"""Learning curves and a summary table from learner run folders.

    PYTHONPATH=. python benchmarks/plot_train_curves.py results/learn/gtp_small/*/seed_* \
        --baseline CTA=53.52 --smooth 100 --png benchmarks/results/train_gtp_small_curves.png \
        --out benchmarks/results/train_gtp_small.txt

Each run folder needs config.json and progress.csv (final.json when finished).
Curves: pick rate per episode, smoothed with a trailing mean over --smooth
episodes, mean over seeds with a min-max band. Table: per algorithm, the final
pick rate (mean of each run's last 50 episodes, then mean ± sd over seeds),
episodes trained, and for every algorithm the first episode at which its
smoothed mean curve reaches each other algorithm's final value ("reach"), and
with --reach-levels the first episode at which it reaches each given level.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import textwrap
from collections import defaultdict
from pathlib import Path

import numpy as np

from warehouse.experiments.curves import smooth
from warehouse.experiments.sooner import SAMPLED_SPLITS, SoonerTest, first_crossing, sooner_test
from warehouse.experiments.row_names import ALGO_ORDER, algo_label, ordered, variant_of

import record  # benchmarks/, the script's folder, is first on sys.path


def load_run(folder: Path) -> tuple[str, int, np.ndarray, bool]:
    """(algo with its variant suffixes, e.g. hseac+dist; seed; pick rate per episode; finished?)"""
    cfg = json.loads((folder / "config.json").read_text())
    with open(folder / "progress.csv", newline="") as fh:
        rates = np.array([float(r["pick_rate"]) for r in csv.DictReader(fh)])
    return variant_of(cfg["algo"], cfg), int(cfg["seed"]), rates, (folder / "final.json").exists()


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--smooth", type=int, default=100)
    p.add_argument("--window", type=int, default=50, help="final pick rate = mean of the last this-many episodes")
    p.add_argument("--baseline", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("--title", default="")
    p.add_argument("--png", default=None)
    p.add_argument("--out", default=None)
    p.add_argument("--sooner", action="append", default=[], metavar="FAST:SLOW[@LEVEL]",
                   help="seed by seed, does FAST reach LEVEL (default: SLOW's final) in fewer episodes than SLOW? "
                        "(one-sided Mann-Whitney test on each run's first episode there, exact up to 12 + 12 runs, "
                        f"past that on {SAMPLED_SPLITS:,} sampled splits; needs scipy)")
    p.add_argument("--sooner-levels", default="", metavar="L1,L2,...",
                   help="also run every --sooner test at these levels, one line each: a p-value at one level "
                        "can hinge on a single run crossing it a little earlier or later")
    p.add_argument("--reach-levels", default="", metavar="L1,L2,...",
                   help="also list the first episode where each algorithm's smoothed mean curve reaches these "
                        "pick rates (e.g. how many episodes each learner needs to get to 60 lines/h)")
    args = p.parse_args()

    runs: dict[str, list[tuple[int, np.ndarray, bool]]] = defaultdict(list)
    for folder in args.runs:
        if (folder / "progress.csv").exists() and (folder / "config.json").exists():
            algo, seed, rates, done = load_run(folder)
            if len(rates):
                runs[algo].append((seed, rates, done))
    if not runs:
        print("no runs with progress.csv", file=sys.stderr)
        return 1
    baselines = {b.split("=")[0]: float(b.split("=")[1]) for b in args.baseline}
    order = ordered(runs, ALGO_ORDER)      # a variant (hseac+dist) right after its algo
    w = max(6, *(len(a) for a in order))  # column width

    curves, finals = {}, {}
    for algo in order:
        n = min(len(r) for _, r, _ in runs[algo])   # common length over seeds
        sm = np.stack([smooth(r[:n], args.smooth) for _, r, _ in runs[algo]])
        curves[algo] = sm
        finals[algo] = np.array([r[-args.window:].mean() for _, r, _ in runs[algo]])

    lines = [record.command_line(),
             f"# final = mean pick rate of each run's last {args.window} episodes; mean ± sd over seeds; "
             f"curves smoothed over {args.smooth} episodes",
             f"{'algo':{w}} {'seeds':>5} {'episodes':>15} {'final':>16} {'per seed':40}"]
    for name, value in baselines.items():
        lines.append(f"{name:{w}} {'':>5} {'':>15} {value:>16.2f}")
    for algo in order:
        eps = [len(r) for _, r, _ in runs[algo]]
        f = finals[algo]
        sd = f.std(ddof=1) if len(f) > 1 else 0.0
        per = ", ".join(f"s{s}:{v:.1f}{'' if d else '*'}" for (s, _, d), v in zip(runs[algo], f))
        eps_s = f"{min(eps)}-{max(eps)}" if min(eps) != max(eps) else str(eps[0])
        lines.append(f"{algo:{w}} {len(f):>5} {eps_s:>15} {f.mean():>9.2f} ± {sd:5.2f} {per}")
        for name, value in baselines.items():
            lines.append(f"{'':{w}} {'':>5} {'':>15} {'vs ' + name:>9} {100 * (f.mean() / value - 1):+6.1f}%")
    lines.append("# reach: first episode where the row's smoothed mean curve reaches the column's final value")
    lines.append(f"{'reach':{w}} " + " ".join(f"{a:>{w}}" for a in order))
    for a in order:
        lines.append(f"{a:{w}} " + " ".join(reach_cell(curves[a].mean(0), finals[b].mean(), w) for b in order))
    lines.append("# (* = run not finished: its budget was cut)")
    reach_levels = levels_list(args.reach_levels, "--reach-levels")
    if reach_levels:
        lines.append(f"# first episode where each smoothed mean curve reaches a pick rate (curves over {args.smooth})")
        lines.append(f"{'level':{w}} " + " ".join(f"{level:>7g}" for level in reach_levels))
        for a in order:
            lines.append(f"{a:{w}} " + " ".join(reach_cell(curves[a].mean(0), level, 7) for level in reach_levels))
    scan = levels_list(args.sooner_levels, "--sooner-levels")
    for spec in args.sooner:
        lines.extend(sooner_lines(spec, runs, finals, args.smooth, scan))
    record.emit(lines, args.out)

    if args.png:
        import matplotlib

        matplotlib.use("agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 4.5))
        for algo in order:
            sm = curves[algo]
            x = np.arange(1, sm.shape[1] + 1)
            label = f"{algo_label(algo)} ({sm.shape[0]} seed{'s' if sm.shape[0] > 1 else ''})"
            # variant labels run to 100 characters: wrapped, they stay inside the axes
            line, = ax.plot(x, sm.mean(0), label=textwrap.fill(label, 60), ls="-" if algo.startswith("h") else "--")
            if sm.shape[0] > 1:
                ax.fill_between(x, sm.min(0), sm.max(0), color=line.get_color(), alpha=0.15)
        for name, value in baselines.items():
            ax.axhline(value, color="k", ls=":", lw=1)
            ax.text(1, value, f" {name} {value:.1f}", va="bottom", fontsize=8)
        ax.set_xlabel("training episode")
        ax.set_ylabel(f"pick rate (order-lines/h), trailing mean of {args.smooth}")
        ax.set_title(args.title)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(args.png, dpi=110)
    return 0


def reach_cell(mean_curve: np.ndarray, level: float, width: int) -> str:
    hit = first_crossing(mean_curve, level)
    return f"{hit:>{width}}" if hit is not None else f"{'never':>{width}}"


def levels_list(text: str, option: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise SystemExit(f"{option} {text!r}: give pick rates separated by commas, e.g. 64,64.5,65") from None


def kind(t: SoonerTest) -> str:
    return "exact" if t.exact else f"sampled ({SAMPLED_SPLITS:,} splits)"


def sooner_lines(spec: str, runs: dict, finals: dict, window: int, scan: list[float]) -> list[str]:
    pair, _, level_s = spec.partition("@")
    fast, _, slow = pair.partition(":")
    for algo in (fast, slow):
        if algo not in runs:
            raise SystemExit(f"--sooner {spec}: no runs of {algo!r}; the runs hold {', '.join(sorted(runs))}")
    if level_s and len(levels_list(level_s, f"--sooner {spec}")) != 1:
        raise SystemExit(f"--sooner {spec}: give one level after @ (more levels go in --sooner-levels)")
    level = float(level_s) if level_s else float(finals[slow].mean())
    fast_runs, slow_runs = [r for _, r, _ in runs[fast]], [r for _, r, _ in runs[slow]]
    t = sooner_test(fast_runs, slow_runs, level, window=window)

    def firsts(algo: str, eps: tuple[int, ...]) -> str:
        cells = ", ".join(f"s{s}:{'never' if e == t.never else e}" for (s, _, _), e in zip(runs[algo], eps))
        return f"#   {algo}: {cells} (median {np.median(eps):,.0f})"

    out = [f"# sooner, seed by seed: first episode where each run's curve (smoothed over {window}) reaches {level:.2f}"
           f"{'' if level_s else f' ({slow} final)'}",
           firsts(fast, t.fast), firsts(slow, t.slow),
           f"#   {fast} first in {t.fast_first:g} of {t.pairs} run pairs; one-sided {kind(t)} Mann-Whitney p {t.p_value:.3f}"]
    if scan:
        out.append(f"#   at other levels: level, median first episode {fast} / {slow}, {fast} first in pairs, p")
        for other in scan:
            u = sooner_test(fast_runs, slow_runs, other, window=window)
            out.append(f"#   {other:8.2f} {u.fast_median:7,.0f} / {u.slow_median:<7,.0f} {u.fast_first:5g} of {u.pairs}"
                       f"  p {u.p_value:.3f}{'' if u.exact else ' (sampled)'}")
    return out


if __name__ == "__main__":
    sys.exit(main())
