"""FM, PDM and NL finish every order on every shipped PTG layout; NL goes nearest; policy plumbing."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.envs.ptg.testing import aisle_ascii, ptg_from_ascii
from warehouse.heuristics.follow_me import FollowMe
from warehouse.heuristics.nearest import NearestLocation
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
@pytest.mark.parametrize("policy", [FollowMe, PickDontMove, NearestLocation])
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
    for pol in (FollowMe(), PickDontMove(), NearestLocation()):
        assert run_episode(env, pol, 5) == run_episode(env, pol, 5)


def test_heuristics_reject_gtp_envs():
    class Fake:
        paradigm = "gtp"
    for pol in (FollowMe(), PickDontMove(), NearestLocation()):
        with pytest.raises(ValueError, match="PTG"):
            pol.reset(Fake())


def test_nearest_location_goes_to_the_nearest_allowed_location():
    env = PTGEnv(load_layout("layouts/ptg/small.json"), n_orders=20)
    pol = NearestLocation()
    b = env.reset(seed=2)
    pol.reset(env, 2)
    lay = env.layout
    di = np.asarray(lay.location_dist_index)
    metres = np.asarray(lay.dist_m)[di][:, di]
    checked = 0
    while not b.done:
        a = pol.act(b.obs, b.mask)
        chosen = []
        for k, offset in (("agv", 0), ("picker", env.n_agents["agv"])):
            for i in np.flatnonzero(b.deciding[k] & (a[k] > 0)):
                here = metres[env.sim.cur[offset + i]]
                valid = np.flatnonzero(b.mask[k][i, 1:])
                if k == "picker":
                    valid = np.setdiff1d(valid, chosen)   # another picker took it this step
                    chosen.append(a[k][i] - 1)
                assert here[a[k][i] - 1] == here[valid].min()
                checked += 1
        b = env.step(a)
    assert checked > 100
