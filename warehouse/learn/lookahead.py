"""Lookahead features: what a rollout planner's tries say of each deciding worker's best few locations.

A learner with ``lookahead="rollout:..."`` reads, per location, the positive part of
``RolloutCN.candidate_gains``: the paired gain in lines of that worker's move over CN's (every other
agent keeping CN's move), in standard errors over the planner's draws of the future orders, 0 at CN's
move, at the locations not tried and where the tries found the move worse (the gated terms take square
roots, and the planner too departs only on a gain). Where the future is certain (every order taken) a
gain is +8, as sure as it gets, where the planner's order ranks the move better (``RolloutCN.move_gain``).
Divided by 8, where the gains are clipped, it lies in [0, 1]. The actors score it as one more gated term
(``DistanceActor``), the zone heads its best per zone.
With ``base_z`` the term at each deciding worker's CN move is ``base_z`` / 8: a linear gate then weighs
every gain against that bar, as the planner's ``depart_z`` does, and the policy starts from CN's own moves.
A planner with ``gains=sequential`` gives the sequential planner's tries (``RolloutCN.lookahead``).
This is planning as an input (as in imagination-augmented agents, Weber et al. 2017), not learnt: every
decision costs the planner's tries, in training and in play, and a policy trained with it needs it
wherever it plays. The planner never sees the order queue when its ``future_orders`` is ``resampled``.

No torch here: the features are numpy, computed on the envs in this process.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from warehouse.errors import WarehouseError

SCALE = 8.0   # gains are clipped at 8 standard errors (rollout.paired_gain): the feature lies in [0, 1]
# What a stored planner that does not name ``certain`` read where the future is certain: runs before session 20
# stored none and read the gains in lines; new runs store ``certain=sure`` (``naming_certain``), so that every
# checkpoint plays with the gains it was trained on.
STORED_CERTAIN = "lines"
NEW_RUN_CERTAIN = "sure"   # what a new run reads (and stores) when its planner names none


def naming_certain(spec: str, certain: str) -> str:
    """``spec`` with its ``certain`` option named: as given, else ``certain``."""
    from warehouse.heuristics import split_policy_spec
    try:
        if "certain" in split_policy_spec(spec)[1]:
            return spec
    except ValueError as err:
        raise WarehouseError(f"--lookahead {spec}: {err}") from None
    return f"{spec}{',' if ':' in spec else ':'}certain={certain}"


class LookaheadFeatures:
    """One planner per env slot; ``features`` gives the gains of the slots' current decisions."""

    def __init__(self, spec: str, n_envs: int, base_z: float = 0.0):
        self.base_z = float(base_z)   # the term at each deciding worker's CN move, in standard errors
        from warehouse.heuristics import make_policy
        spec = naming_certain(spec, STORED_CERTAIN)
        try:
            self.planners = [make_policy(spec, paradigm="ptg") for _ in range(n_envs)]
        except ValueError as err:
            raise WarehouseError(f"--lookahead {spec}: {err}") from None
        if not all(hasattr(p, "lookahead") for p in self.planners):
            raise WarehouseError(f"--lookahead {spec}: not a planner with lookahead gains (use rollout:...)")

    def reset(self, slot: int, env: Any, seed: int | None) -> None:
        self.planners[slot].reset(env, seed)

    def features(self, slot: int, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The gains of slot's env at this step, their positive part scaled to [0, 1]: per kind float32
        [n_agents, n_actions]."""
        cn, gains = self.planners[slot].lookahead(obs, mask)
        out = {k: np.clip(g / SCALE, 0.0, 1.0).astype(np.float32) for k, g in gains.items()}
        if self.base_z:   # CN's move of each worker with a location to choose scores the bar
            for k, term in out.items():
                choosing = np.flatnonzero((np.asarray(mask[k])[:, 1:] != 0).any(1))
                moves = np.asarray(cn[k])[choosing]
                term[choosing[moves > 0], moves[moves > 0]] = self.base_z / SCALE
        return out

    def batch(self, slots, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Per kind [K, n, A] for envs obs[k][e] / mask[k][e]: the gains of the envs in ``slots``, zeros elsewhere
        (the trainer passes the envs where some agent chooses)."""
        out = {k: np.zeros(np.shape(m), np.float32) for k, m in mask.items()}
        for e in slots:
            for k, g in self.features(e, {k: o[e] for k, o in obs.items()}, {k: m[e] for k, m in mask.items()}).items():
                out[k][e] = g
        return out
