"""Final policies of finished learning runs against a heuristic on the same seeded episodes, greedy and sampled.

    PYTHONPATH=. python benchmarks/eval_final_policies.py results/learn/gtp_small_lr1e-3 --heuristic cta \
        --episodes 100 --cache results/eval_final --out benchmarks/results/eval_final_gtp_small.txt

Every finished run (``final.json`` present) under RUNS (``ALGO/seed_S``) has its last checkpoint evaluated
on episodes with seeds 0 .. N-1, greedy (most probable action) and sampled (as in training), and the heuristic
on the same seeds. Episode i of every policy is the same warehouse (same orders and start), so the gain is
paired: its CI is the mean of the per-episode differences +- 1.96 standard errors. The training metric of
Table I (the run's ``pick_rate_final``: mean of its last 50 training episodes) is printed beside it. Evaluations are cached as JSON in
--cache, so a rerun only evaluates what is new.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import shlex
from pathlib import Path

import numpy as np

from warehouse.atomic import atomic_write_json

import record  # benchmarks/, the script's folder, is first on sys.path


def evaluate(policy: str, layout: str, episodes: int, greedy: bool, cache: Path) -> np.ndarray:
    """Pick rate per episode (seeds 0 .. episodes-1), evaluated once and cached."""
    from warehouse.cli import main as cli

    cache.parent.mkdir(parents=True, exist_ok=True)
    if not cache.exists():
        if policy.endswith(".pt"):
            argv = ["eval", policy, "--episodes", str(episodes), "--seed", "0", "--out", str(cache)]
            argv += ["--greedy"] if greedy else []
        else:
            argv = ["run", layout, "--policy", policy, "--episodes", str(episodes), "--seed", "0", "--quiet",
                    "--out", str(cache.with_suffix(""))]
        with contextlib.redirect_stdout(io.StringIO()):   # eval prints its summary; the table is ours
            code = cli(argv)
        if code != 0:
            raise SystemExit(f"evaluation failed: {shlex.join(argv)}")
        if not policy.endswith(".pt"):
            detail = json.loads((cache.with_suffix("") / "episodes.json").read_text())
            atomic_write_json(cache, {"episodes_detail": detail})   # a killed run leaves no half-written cache
    detail = json.loads(cache.read_text())["episodes_detail"]
    rates = {int(d["seed"]): float(d["pick_rate"]) for d in detail}
    if sorted(rates) != list(range(episodes)):
        raise SystemExit(f"{cache}: expected episodes with seeds 0..{episodes - 1}; delete it to re-evaluate")
    return np.array([rates[s] for s in range(episodes)])


def run_set_cache(cache_root: str | Path, run_set: Path) -> Path:
    """The cache folder of one run set (ALGO/seed_S/ folders), keyed by the set's whole path: two sets may share
    a folder name (results/learn/gtp_small_lr1e-3 and results/learn_distance/gtp_small_lr1e-3), and their
    checkpoints must never share cached evaluations."""
    return Path(cache_root) / run_set.as_posix().strip("/").replace("/", "__")


def policy_cache(cache_root: str | Path, run_folder: Path, greedy: bool) -> Path:
    """The cached evaluation of a run folder's (RUN_SET/ALGO/seed_S) final checkpoint."""
    return (run_set_cache(cache_root, run_folder.parent.parent)
            / f"{run_folder.parent.name}_{run_folder.name}_{'greedy' if greedy else 'sampled'}.json")


def final_policy_rates(run_folder: Path, layout: str, episodes: int, greedy: bool, cache_root: str | Path) -> np.ndarray:
    """Pick rate per episode of a run's last checkpoint (seeds 0 .. episodes-1), evaluated once and cached."""
    return evaluate(str(run_folder / "checkpoints" / "latest.pt"), layout, episodes, greedy,
                    policy_cache(cache_root, run_folder, greedy))


def paired(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Mean of a - b in percent of mean(b), with its 95% CI half-width (normal approximation)."""
    d = a - b
    half = 1.96 * d.std(ddof=1) / math.sqrt(len(d))
    return 100 * d.mean() / b.mean(), 100 * half / b.mean()


def seed_number(run: Path) -> int:
    """A run folder's seed, ``seed_10`` -> 10: sorting on it puts seed_3 before seed_10."""
    return int(run.name.removeprefix("seed_"))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", help="a run set: ALGO/seed_S/ folders")
    p.add_argument("--heuristic", default="cta")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--cache", default="results/eval_final")
    p.add_argument("--out", default=None)
    p.add_argument("--no-greedy", action="store_true",
                   help="sampled play only (half the evaluation time)")
    args = p.parse_args()
    runs_dir = Path(args.runs)
    run_set = runs_dir.as_posix().strip("/")
    cache = run_set_cache(args.cache, runs_dir)
    if args.out and Path(args.out).exists():
        # the record is rewritten, not appended to: it must be this run set's (session 19 wrote another
        # set's evaluation over session 18's record this way)
        first = Path(args.out).read_text().partition("\n")[0]
        if run_set not in first.split():
            raise SystemExit(f"{args.out} holds another run set's record ({first[:160]}); give another --out")
    folders = sorted((f for f in runs_dir.glob("*/seed_*") if (f / "final.json").exists()),
                     key=lambda f: (f.parent.name, seed_number(f)))
    if not folders:
        raise SystemExit(f"{runs_dir}: no finished runs (ALGO/seed_S/final.json)")
    layout = json.loads((folders[0] / "config.json").read_text())["layout"]
    base = evaluate(args.heuristic, layout, args.episodes, False, cache / f"{args.heuristic}.json")
    lines = [*record.header(),
             f"# {layout}: {args.heuristic.upper()} {base.mean():.2f} over episodes with seeds 0-{args.episodes - 1}; "
             "every policy below on the same episodes. gain = paired mean difference, % of the heuristic, ± 95% CI; "
             "train final = the run's pick_rate_final (mean of its last final_window training episodes)",
             f"{'run':14} {'train final':>13} {'sampled':>8} {'gain':>15}"
             + ("" if args.no_greedy else f" {'greedy':>8} {'gain':>15}")]
    for folder in folders:
        name = f"{folder.parent.name}/{folder.name}"
        train = float(json.loads((folder / "final.json").read_text())["pick_rate_final"])
        cells = []
        for greedy in (False,) if args.no_greedy else (False, True):
            rates = final_policy_rates(folder, layout, args.episodes, greedy, args.cache)
            gain, half = paired(rates, base)
            cells.append(f"{rates.mean():8.2f} {gain:+7.1f}% ± {half:4.1f}")
        lines.append(f"{name:14} {train:13.2f} " + " ".join(cells))
    record.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
