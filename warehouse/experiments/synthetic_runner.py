"""The synthetic runner: a deterministic pure-Python stand-in for a run (no env, no torch) with a learning
curve's shape, for the tests and for dry runs of the sweep machinery."""

from __future__ import annotations

import math
import os
import time
import zlib
from pathlib import Path

import numpy as np

from warehouse.episode_seeds import episode_seed
from warehouse.experiments.run_folder import ProgressLog, final_summary, write_json_atomic
from warehouse.experiments.run_spec import RunSpec, algo_name, is_heuristic, paradigm_of
from warehouse.run_files import set_final_aside

# the synthetic runner's test knobs (which runs fail, how slow) and the one that changes its figures
SYNTHETIC_TEST_KNOBS = ("sleep_s", "fail_seeds", "crash_seeds")
SYNTHETIC_OPTIONS = (*SYNTHETIC_TEST_KNOBS, "scale")

_SYNTHETIC_LEVEL = {"fm": 0.85, "pdm": 0.80, "cta": 0.80, "nearest": 0.83, "coordinated": 0.86, "rollout": 0.9, "random": 0.30,
                    "iac": 1.00, "snac": 0.95, "seac": 1.00, "hiac": 1.05, "hsnac": 1.05, "hseac": 1.06}


def synthetic_runner(spec: RunSpec, run_dir: Path) -> dict:
    """Deterministic fake run: pick rate = level * (1 - exp(-e / tau)) + noise, from (seed, episode) only.

    Options: ``sleep_s`` (per episode, to make it killable mid-way), ``fail_seeds``
    (seeds that raise after half their episodes), ``crash_seeds`` (seeds whose process
    dies outright after half their episodes; only sensible in a worker pool),
    ``scale`` (pick-rate scale, default 1000 for PTG layouts and 60 otherwise).
    """
    run_dir = Path(run_dir)
    opts = spec.options
    scale = float(opts.get("scale", 1000.0 if paradigm_of(spec.layout_key) == "ptg" else 60.0))
    level = _SYNTHETIC_LEVEL.get(algo_name(spec.algo), 0.5) * scale
    learns = not is_heuristic(spec.algo)
    tau = max(1.0, spec.episodes / 4)
    set_final_aside(run_dir)
    write_json_atomic(run_dir / "config.json", {"runner": "synthetic", **spec.to_dict(), "layout_key": spec.layout_key})
    rates: list[float] = []
    with ProgressLog(run_dir / "progress.csv", ["episode", "env_steps", "pick_rate", "seed"],
                     max_rows=spec.episodes) as log:
        rates = [float(r["pick_rate"]) for r in log.rows]
        for e in range(len(log.rows), spec.episodes):
            if spec.seed in opts.get("fail_seeds", ()) and e >= spec.episodes // 2:
                raise RuntimeError(f"synthetic failure of seed {spec.seed} at episode {e}")
            if spec.seed in opts.get("crash_seeds", ()) and e >= spec.episodes // 2:
                os._exit(17)  # a hard crash (segfault, OOM kill) of the process running the run
            rng = np.random.default_rng([episode_seed(spec.seed, e), zlib.crc32(spec.key.encode())])
            trend = 1.0 - math.exp(-(e + 1) / tau) if learns else 1.0
            rate = level * (0.4 + 0.6 * trend) + rng.normal(0.0, 0.02 * scale)
            if opts.get("sleep_s"):
                time.sleep(float(opts["sleep_s"]))
            log.append({"episode": e + 1, "env_steps": (e + 1) * 500, "pick_rate": rate, "seed": spec.seed})
            rates.append(rate)
    final = final_summary(rates, algo=spec.algo, layout=spec.layout_key, seed=spec.seed)
    write_json_atomic(run_dir / "final.json", final)
    return final
