"""Play one PTG episode with a policy, keeping its moves: shared by the planner and lookahead tests."""

from __future__ import annotations


def play(env, policy, seed, check=None):
    """(episode summary, the joint move of every step); ``check(env, batch, actions)`` sees each step first."""
    batch = env.reset(seed=seed)
    policy.reset(env, seed)
    moves = []
    while not batch.done:
        actions = policy.act(batch.obs, batch.mask)
        if check:
            check(env, batch, actions)
        moves.append({k: v.copy() for k, v in actions.items()})
        batch = env.step(actions)
    return env.episode_summary(), moves
