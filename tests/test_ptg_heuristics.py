"""FM and PDM finish every order on every shipped PTG layout; policy plumbing."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.envs.ptg.testing import aisle_ascii, ptg_from_ascii
from warehouse.heuristics.follow_me import FollowMe
from warehouse.heuristics.pick_dont_move import PickDontMove

LAYOUTS = ["layouts/ptg/small.json", "layouts/ptg/medium.json", "layouts/ptg/large.json",
           "layouts/ptg/disjoint.json", "tests/data/layouts/valid/ptg_tiny.json",
           # one-way aisles (asymmetric distances), ABC + replenishment, queue release:
           "layouts/examples/ptg-one-way-abc.json",
           # Zipf popularity, Poisson arrivals:
           "layouts/examples/ptg-three-zones-building.json"]


def run_episode(env, policy, seed):
    b = env.reset(seed=seed)
    policy.reset(env, seed)
    while not b.done:
        a = policy.act(b.obs, b.mask)
        for k in env.kinds:
            # Heuristics only ever choose legal actions for deciding agents.
            rows = np.flatnonzero(b.deciding[k] & (a[k] > 0))
            assert all(b.mask[k][i, a[k][i]] for i in rows)
        b = env.step(a)
    return b.info["episode"]


@pytest.mark.parametrize("path", LAYOUTS)
@pytest.mark.parametrize("policy", [FollowMe, PickDontMove])
def test_heuristic_finishes_every_order(path, policy):
    env = PTGEnv(load_layout(path))
    ep = run_episode(env, policy(), seed=0)
    assert ep["orders"] == env.params.episode_orders and not ep["truncated"]
    assert ep["lines"] == env.sim.lines_total
    assert ep["pick_rate"] > 0


@pytest.mark.parametrize("routing", ["sshape", "largest_gap"])
def test_aisle_routing_variants_finish(routing):
    lay = ptg_from_ascii(aisle_ascii(4, 6), n_agvs=4, n_pickers=2, levels=2, episode_orders=10)
    env = PTGEnv(lay)
    for pol in (FollowMe(routing=routing), PickDontMove(routing=routing, anticipate=True)):
        assert run_episode(env, pol, seed=1)["orders"] == 10


def test_heuristics_are_deterministic():
    env = PTGEnv(load_layout("layouts/ptg/small.json"), n_orders=20)
    for pol in (FollowMe(), PickDontMove()):
        assert run_episode(env, pol, 5) == run_episode(env, pol, 5)


def test_heuristics_reject_gtp_envs():
    class Fake:
        paradigm = "gtp"
    for pol in (FollowMe(), PickDontMove()):
        with pytest.raises(ValueError, match="PTG"):
            pol.reset(Fake())
