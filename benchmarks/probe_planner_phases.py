"""Where in a shift does the rollout planner's gain over CN come from: while orders are still to come, or at the end?

    PYTHONPATH=. python benchmarks/probe_planner_phases.py --seeds 9501-9540 \
        --out benchmarks/results/ptg_planner_phases.txt

Once every order of the episode is taken, the planner's one copy per try plays the real future: the rest of
the shift is a known scheduling problem, and its tries compare moves with no noise (``future_is_certain``).
Before that its copies play draws of the orders to come. The same planner (``--planner``) is played three ways
on the same seeded episodes, paired against CN: trying moves at every decision (the planner), only once every
order is taken (CN before), and only while orders are still to come (CN after). The two halves' gains need not
add up to the whole: each half plays from the states the other half's policy leaves.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp

import numpy as np

from warehouse.compile import load_layout
from warehouse.envs.ptg import PTGEnv
from warehouse.experiments.evaluate import mean_ci
from warehouse.experiments.sweep import parse_seeds
from warehouse.heuristics import make_policy, split_policy_spec
from warehouse.heuristics.rollout import RolloutCN

import record  # benchmarks/, the script's folder, is first on sys.path

PLANNER = "rollout:candidates=5,horizon_s=150,future_orders=resampled,future_samples=32,depart_z=2"
PHASES = ("always", "orders taken", "orders to come")


def every_order_taken(sim) -> bool:
    """Whether every order of the episode is on an AGV: from then on the planner's tries play the known future."""
    return sim.next_order >= sim.n_orders


class PhasePlanner(RolloutCN):
    """The rollout planner that tries moves only in one phase of the episode and plays CN's move in the other."""

    def __init__(self, phase: str, **options) -> None:
        super().__init__(**options)
        if phase not in PHASES:
            raise ValueError(f"phase must be one of {', '.join(PHASES)}, got {phase!r}")
        self.phase = phase

    def _choices(self, mask):
        if self.phase != "always" and every_order_taken(self.env.sim) != (self.phase == "orders taken"):
            return []
        return super()._choices(mask)


_LAYOUT: str = ""


def _init(layout: str) -> None:
    global _LAYOUT
    _LAYOUT = layout


def _play(job: tuple[str, str | None, int]) -> tuple[float, float, int, int]:
    """(pick rate, seconds after the last order was taken, decisions then, decisions in all) of one episode."""
    spec, phase, seed = job
    env = PTGEnv(load_layout(_LAYOUT))
    if phase is None:
        policy = make_policy(spec, paradigm="ptg")
    else:
        _, options = split_policy_spec(spec)
        policy = PhasePlanner(phase, **options)
    batch = env.reset(seed=seed)
    policy.reset(env, seed)
    taken_at, late, steps = None, 0, 0
    while not batch.done:
        if every_order_taken(env.sim):
            taken_at = env.sim.t if taken_at is None else taken_at
            late += 1
        batch = env.step(policy.act(batch.obs, batch.mask))
        steps += 1
    return float(env.pick_rate()), float(env.sim.t - (taken_at if taken_at is not None else env.sim.t)), late, steps


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layout", default="ptg/medium")
    p.add_argument("--planner", default=PLANNER)
    p.add_argument("--seeds", default="9501-9540")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", default=None)
    args = p.parse_args()
    name, _ = split_policy_spec(args.planner)
    if name != "rollout":
        p.error(f"--planner {args.planner!r}: give a rollout planner (rollout:OPTIONS)")
    make_policy(args.planner, paradigm="ptg")   # bad options fail here, before any episode
    seeds = parse_seeds(args.seeds)
    if len(seeds) < 2:
        p.error("--seeds: give at least 2 episodes (the gains are paired means with a CI)")
    runs = [("CN", "coordinated", None)] + [(f"planner, tries {ph}", args.planner, ph) for ph in PHASES]
    with mp.Pool(args.workers, initializer=_init, initargs=(args.layout,)) as pool:
        out = {label: np.array(pool.map(_play, [(spec, ph, s) for s in seeds])) for label, spec, ph in runs}
    cn = out["CN"][:, 0]
    lines = [*record.header(f"{args.layout}, planner {args.planner}, seeds {args.seeds} ({len(seeds)} episodes, "
                            "the same for every policy); gain = paired mean against CN ± 95% CI"),
             f"{'policy':<30} {'pick rate':>9} {'gain vs CN':>16} {'s after the last order taken':>29} "
             f"{'decisions then / all':>21}"]
    for label, _, _ in runs:
        r = out[label]
        gain = mean_ci(100.0 * (r[:, 0] / cn - 1.0))
        lines.append(f"{label:<30} {r[:, 0].mean():9.1f} {gain.mean:+8.2f}% ± {gain.half_width:4.2f} {r[:, 1].mean():29.0f} "
                     f"{r[:, 2].mean():10.0f} / {r[:, 3].mean():.0f}")
    record.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
