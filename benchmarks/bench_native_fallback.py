"""What running without the C++ core costs: the same jobs with ``warehouse._core`` and with it hidden, side by side.

    python benchmarks/bench_native_fallback.py --out benchmarks/results/native_fallback.txt

Without the core (a source checkout's ``warehouse/`` after a plain ``pip install .``, which ``python -m warehouse``
imports there), routing, the simulators and the order draws fall back to pure Python: the same numbers, more time.
Each job runs in a fresh interpreter twice, once as installed and once with ``sys.modules["warehouse._core"] = None``
(every ``import warehouse._core`` then raises ImportError, as when the module is absent), in alternating order over
``--repeats`` rounds; the medians and their ratio are printed. Each job gets an empty layout cache, so that compiling
(the distance tables) is part of it, as on a first run.

Jobs: ``warehouse run`` of CTA on GTP Small and of FM on PTG Medium (seeded episodes, compiling included), and
``warehouse train`` of HSEAC on GTP Small for ``--train-episodes`` episodes with 32 envs (the learner's end-to-end
steps/s, as in benchmarks/results/train_learning.sh). The pure-Python runs must give the same pick rates.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import record  # benchmarks/, the script's folder, is first on sys.path

HIDE_CORE = "import sys; sys.modules['warehouse._core'] = None; "


def run_cli(argv: list[str], hide_core: bool, env: dict[str, str]) -> tuple[float, str]:
    """Wall seconds and stdout of ``warehouse ARGV`` in a fresh interpreter."""
    code = (HIDE_CORE if hide_core else "") + f"from warehouse.cli import main; raise SystemExit(main({argv!r}))"
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"warehouse {' '.join(argv)} (core {'hidden' if hide_core else 'present'}) failed:\n"
                         f"{done.stderr[-2000:]}")
    return wall, done.stdout


def run_job(layout: str, policy: str, episodes: int):
    def job(hide_core: bool, env: dict[str, str]) -> tuple[float, float, float]:
        wall, out = run_cli(["run", layout, "--policy", policy, "--episodes", str(episodes), "--seed", "0", "--json",
                             "-q"], hide_core, env)
        result = json.loads(out)
        return wall, result["steps_per_second"], result["pick_rate_mean"]
    return job


def train_job(episodes: int):
    def job(hide_core: bool, env: dict[str, str]) -> tuple[float, float, float]:
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "run")
            wall, _ = run_cli(["train", "gtp/small", "--algo", "hseac", "--seed", "0", "--episodes", str(episodes),
                               "--envs", "32", "--lr", "1e-3", "--out", out, "--no-progress", "--no-tensorboard"],
                              hide_core, env)
            with open(os.path.join(out, "final.json")) as f:
                final = json.load(f)
        return wall, final["sps"], final["pick_rate_mean"]
    return job


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeats", type=int, default=3, help="rounds of each job, with and without the core")
    p.add_argument("--gtp-episodes", type=int, default=20)
    p.add_argument("--ptg-episodes", type=int, default=3)
    p.add_argument("--train-episodes", type=int, default=64)
    p.add_argument("--out", default=None)
    args = p.parse_args()
    jobs = [(f"run gtp/small --policy cta --episodes {args.gtp_episodes}", run_job("gtp/small", "cta", args.gtp_episodes)),
            (f"run ptg/medium --policy fm --episodes {args.ptg_episodes}", run_job("ptg/medium", "fm", args.ptg_episodes)),
            (f"train gtp/small --algo hseac --episodes {args.train_episodes} --envs 32", train_job(args.train_episodes))]
    lines = record.header(f"{args.repeats} rounds a job, the order alternating")
    lines.append(f"{'job':<54} {'wall s':>15} {'steps/s':>15} {'ratio':>6}  same pick rate")
    lines.append(f"{'':<54} {'core':>7} {'python':>7} {'core':>7} {'python':>7}")
    for name, job in jobs:
        walls: dict[bool, list[float]] = {False: [], True: []}
        rates: dict[bool, list[float]] = {False: [], True: []}
        picks: set[float] = set()
        for r in range(args.repeats):
            for hide in ((False, True) if r % 2 == 0 else (True, False)):
                with tempfile.TemporaryDirectory() as cache:   # compile every time, as a first run does
                    wall, rate, pick = job(hide, dict(os.environ, WAREHOUSE_CACHE_DIR=cache))
                walls[hide].append(wall)
                rates[hide].append(rate)
                picks.add(pick)
        wall_core, wall_python = statistics.median(walls[False]), statistics.median(walls[True])
        rate_core, rate_python = statistics.median(rates[False]), statistics.median(rates[True])
        same = f"yes, {picks.pop():.4f}" if len(picks) == 1 else f"NO: {sorted(picks)}"
        lines.append(f"{name:<54} {wall_core:7.2f} {wall_python:7.2f} {rate_core:7.0f} {rate_python:7.0f} "
                     f"{rate_core / rate_python:5.1f}x  {same}")
    lines.append("# wall: median seconds of the whole command (interpreter start, compiling, the job); steps/s: median of")
    lines.append("# the episodes' own steps/s (run: env steps; train: env steps end to end, acting and learning included);")
    lines.append("# ratio = core steps/s / pure-Python steps/s")
    record.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
