"""`warehouse bench LAYOUT`: how fast this machine simulates a layout.

For sizing a sweep before launching it: steps per second and agent-steps per
second of the array env with a given policy over whole seeded episodes. The
benchmarks/ scripts compare against baselines; this command only measures.
"""

from __future__ import annotations

import argparse
import json
import time

from warehouse.cli.options import seed_number
from warehouse.envs.api import policy_actions


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="measure env steps/s of a layout with a policy",
                       description="Time whole seeded episodes of LAYOUT under POLICY and print steps/s.")
    p.add_argument("layout", metavar="LAYOUT", help="layout JSON, compiled .npz, or a shipped layout name")
    p.add_argument("--policy", default="random", help="heuristic name (default random)")
    p.add_argument("--episodes", type=int, default=3, help="episodes to time (default 3)")
    p.add_argument("--seed", type=seed_number, default=0, help="seed of the first episode (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=run)


def measure(layout, policy_name: str, *, episodes: int, seed: int) -> dict:
    from warehouse.envs.registry import make_env
    from warehouse.heuristics import make_policy

    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    env = make_env(layout)
    policy = make_policy(policy_name, paradigm=env.layout.paradigm)
    n_agents = sum(env.n_agents.values())
    steps = 0
    simulated_s = 0.0
    t0 = time.perf_counter()
    for i in range(episodes):
        batch = env.reset(seed=seed + i)
        policy.reset(env, seed=seed + i)
        while not batch.done:
            batch = env.step(policy_actions(policy, batch))
            steps += 1
            simulated_s += batch.elapsed_s
    wall = time.perf_counter() - t0
    return {
        "layout": env.layout.name, "policy": policy_name, "episodes": episodes, "steps": steps,
        "wall_seconds": wall, "steps_per_second": steps / wall, "agent_steps_per_second": steps * n_agents / wall,
        "seconds_per_episode": wall / episodes, "simulated_seconds": simulated_s,
    }


def run(args: argparse.Namespace) -> int:
    from warehouse.errors import WarehouseError

    try:
        result = measure(args.layout, args.policy, episodes=args.episodes, seed=args.seed)
    except ValueError as err:
        raise WarehouseError(str(err)) from err
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{result['layout']} / {result['policy']}: {result['episodes']} episodes, {result['steps']} steps "
              f"in {result['wall_seconds']:.2f} s")
        print(f"  {result['steps_per_second']:,.0f} steps/s, {result['agent_steps_per_second']:,.0f} agent-steps/s, "
              f"{result['seconds_per_episode']:.3f} s per episode")
    return 0
