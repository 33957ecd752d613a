"""benchmarks/compare_final_policies.py: the over-seeds comparison, read from eval_final_policies's cache."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.stats import ttest_ind

ROOT = Path(__file__).resolve().parents[1]
EPISODES = 4


def make_run(run_set: Path, algo: str, seed: int, rates: dict[str, list[float]], cache: Path,
             layout: str = "gtp/small") -> None:
    """A finished run with a checkpoint, and its evaluations already in the cache (so nothing is played)."""
    run = run_set / algo / f"seed_{seed}"
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "latest.pt").write_bytes(b"")
    (run / "config.json").write_text(json.dumps({"algo": algo, "seed": seed, "layout": layout}))
    (run / "final.json").write_text(json.dumps({"pick_rate_final": 1.0}))
    set_cache = cache / run_set.name   # the command names the set by its relative path, its cache key
    set_cache.mkdir(parents=True, exist_ok=True)
    for mode, values in rates.items():
        detail = [{"seed": s, "pick_rate": v} for s, v in enumerate(values)]
        (set_cache / f"{algo}_seed_{seed}_{mode}.json").write_text(json.dumps({"episodes_detail": detail}))


def compare(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, str(ROOT / "benchmarks" / "compare_final_policies.py"), *args,
                           "--episodes", str(EPISODES), "--cache", "cache"],
                          capture_output=True, text=True, env=env, cwd=tmp_path)


def test_the_learners_are_compared_over_seeds_on_the_same_episodes(tmp_path):
    a = {0: [10, 11, 12, 13], 1: [11, 12, 13, 14], 2: [10, 12, 12, 14]}
    b = {0: [9, 10, 11, 12], 1: [10, 10, 10, 10]}
    for seed, r in a.items():
        make_run(tmp_path / "zone", "hseac", seed, {"sampled": r, "greedy": r}, tmp_path / "cache")
    for seed, r in b.items():
        make_run(tmp_path / "dist", "iac", seed, {"sampled": r, "greedy": [x + 1 for x in r]}, tmp_path / "cache")
    done = compare(tmp_path, "zone/hseac", "dist/iac")
    assert done.returncode == 0, done.stderr
    a_means = np.array([np.mean(r) for r in a.values()])
    b_means = np.array([np.mean(r) for r in b.values()])
    welch = ttest_ind(a_means, b_means, equal_var=False)
    lines = [" ".join(line.split()) for line in done.stdout.splitlines()]
    assert "sampled A 12.00 ± 0.50 over 3 seeds (0:11.50, 1:12.50, 2:12.00)" in lines
    assert "sampled B 10.25 ± 0.35 over 2 seeds (0:10.50, 1:10.00)" in lines
    gain = 100 * (a_means.mean() / b_means.mean() - 1)
    # per episode: A's seed means 10.33 11.67 12.33 13.67, B's 9.5 10 10.5 11: A above on all 4
    assert any(line.startswith(f"sampled A - B {gain:+.2f}% over seeds, Welch t {welch.statistic:.2f}, "
                               f"two-sided p {welch.pvalue:.4f}") and line.endswith("(A above on 4 of 4)")
               for line in lines)
    greedy_gain = 100 * (a_means.mean() / (b_means.mean() + 1) - 1)   # B's greedy rates are 1 higher
    assert any(line.startswith(f"greedy A - B {greedy_gain:+.2f}% over seeds") for line in lines)


def test_a_finished_run_without_its_checkpoint_is_named(tmp_path):
    for seed in (0, 1):
        make_run(tmp_path / "zone", "hseac", seed, {"sampled": [1] * EPISODES}, tmp_path / "cache")
        make_run(tmp_path / "dist", "iac", seed, {"sampled": [1] * EPISODES}, tmp_path / "cache")
    (tmp_path / "dist" / "iac" / "seed_1" / "checkpoints" / "latest.pt").unlink()
    done = compare(tmp_path, "zone/hseac", "dist/iac")
    assert done.returncode != 0
    assert "seed_1 finished but kept no checkpoints/latest.pt" in done.stderr


def test_runs_of_two_layouts_are_not_compared(tmp_path):
    for seed in (0, 1):
        # the same layout named two ways is one layout; a PTG layout of the same file name is another
        make_run(tmp_path / "zone", "hseac", seed, {"sampled": [1] * EPISODES}, tmp_path / "cache",
                 layout="layouts/gtp/small.json" if seed else "gtp/small")
        make_run(tmp_path / "dist", "iac", seed, {"sampled": [1] * EPISODES}, tmp_path / "cache",
                 layout="layouts/ptg/small.json")
    done = compare(tmp_path, "zone/hseac", "dist/iac")
    assert done.returncode != 0
    assert "trained on different layouts" in done.stderr and "ptg/small" in done.stderr
