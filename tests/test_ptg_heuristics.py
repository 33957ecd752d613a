"""FM, PDM, NL and CN finish every order on every shipped PTG layout; NL goes nearest; CN coordinates; plumbing."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.envs.ptg.testing import aisle_ascii, ptg_from_ascii
from warehouse.heuristics import make_policy
from warehouse.heuristics.coordinated_nearest import CoordinatedNearest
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
@pytest.mark.parametrize("policy", [FollowMe, PickDontMove, NearestLocation, CoordinatedNearest])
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


def test_pdm_with_more_pickers_than_zones_puts_every_picker_to_work():
    # PTG Small has 4 zones: 4 pickers more were left idle, and 8 pickers picked exactly what 4 did
    rates = {}
    for pickers in (4, 8):
        env, pdm = PTGEnv(load_layout("layouts/ptg/small.json"), n_pickers=pickers, n_orders=30), PickDontMove()
        b = env.reset(seed=0)
        pdm.reset(env, 0)
        sent = np.zeros(pickers, dtype=int)   # targets each picker was given
        while not b.done:
            a = pdm.act(b.obs, b.mask)
            sent += a["picker"] > 0
            b = env.step(a)
        rates[pickers] = env.pick_rate()
        assert (sent > 0).all(), sent
    assert rates[8] > rates[4] * 1.05


def test_pdm_agvs_end_at_the_depot_their_route_was_planned_for_the_shortest_over_depots():
    # the route was planned to the depot nearest the order's start, and the AGV then went to the one nearest its
    # last stop: on a two-depot building 196 of 465 routes ended elsewhere than planned
    from warehouse.heuristics.aisle_routing import route

    layout = load_layout("layouts/examples/ptg-three-zones-building.json")
    assert layout.n_delivery == 2
    env, pdm = PTGEnv(layout, n_orders=40), PickDontMove()
    b = env.reset(seed=0)
    pdm.reset(env, 0)
    checked = 0
    while not b.done:
        a = pdm.act(b.obs, b.mask)
        for v in np.flatnonzero(b.deciding["agv"]):   # an AGV done with the order it planned heads to its depot
            if env.sim.agv_remaining[v] == 0 and pdm.router.order_of_route[v] == env.sim.agv_order[v]:
                assert a["agv"][v] - 1 == pdm.router.end_depot[v]
                checked += 1
        b = env.step(a)
    assert checked > 20
    # each plan's depot gives the shortest route: replan the last AGV's order to both depots
    locs = np.flatnonzero(env.sim.agv_need[0]) if env.sim.agv_need[0].any() else np.array([10, 20, 30])
    lengths = []
    for end in range(layout.n_delivery):
        order = route(layout, locs, 5, end, "tsp").tolist()
        stops = [5, *order, end]
        lengths.append(float(layout.location_distance(np.array(stops[:-1]), np.array(stops[1:])).sum()))
    assert pdm.router._plan(locs, 5)[1] == int(np.argmin(lengths))


def test_heuristics_are_deterministic():
    env = PTGEnv(load_layout("layouts/ptg/small.json"), n_orders=20)
    for pol in (FollowMe(), PickDontMove(), NearestLocation(), CoordinatedNearest()):
        assert run_episode(env, pol, 5) == run_episode(env, pol, 5)


def test_heuristics_reject_gtp_envs():
    class Fake:
        paradigm = "gtp"
    for pol in (FollowMe(), PickDontMove(), NearestLocation(), CoordinatedNearest()):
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


def test_coordinated_nearest_without_coordination_is_nl_move_for_move():
    env = PTGEnv(load_layout("layouts/ptg/small.json"), n_orders=20)
    plain, nl = CoordinatedNearest(weight=0.0, soonest_pick=False), NearestLocation()
    b = env.reset(seed=3)
    plain.reset(env, 3)
    nl.reset(env, 3)
    steps = 0
    while not b.done:
        a, ref = plain.act(b.obs, b.mask), nl.act(b.obs, b.mask)
        for k in env.kinds:
            np.testing.assert_array_equal(a[k], ref[k])
        b = env.step(a)
        steps += 1
    assert steps > 100


def test_coordinated_nearest_weighs_the_pickers_and_the_agvs_arrivals():
    """Every AGV choice minimises own travel + W x nearest picker's walk; every picker choice
    starts its pick soonest; recomputed here from the simulator's own travel_m."""
    env = PTGEnv(load_layout("layouts/ptg/small.json"), n_orders=20)
    pol = CoordinatedNearest(weight=2.0)
    b = env.reset(seed=4)
    pol.reset(env, 4)
    sim, V, n_delivery = env.sim, env.n_agents["agv"], env.layout.n_delivery
    agv_checks = picker_checks = differs_from_nl = 0
    nl = NearestLocation()
    nl.reset(env, 4)
    while not b.done:
        a, ref = pol.act(b.obs, b.mask), nl.act(b.obs, b.mask)
        stands = [int(t) if t >= 0 else int(c) for t, c in zip(sim.pk_tgt, sim.pk_loc)]
        for v in np.flatnonzero(b.deciding["agv"] & (a["agv"] > 0)):
            valid = np.flatnonzero(b.mask["agv"][v, 1:])
            if not (valid >= n_delivery).any():
                continue
            score = {loc: sim.travel_m(int(sim.cur[v]), loc) + 2.0 * min(sim.travel_m(s, loc) for s in stands)
                     for loc in valid}
            assert score[a["agv"][v] - 1] == pytest.approx(min(score.values()))
            agv_checks += 1
            differs_from_nl += int(a["agv"][v] != ref["agv"][v])
        chosen = []
        for p in np.flatnonzero(b.deciding["picker"] & (a["picker"] > 0)):
            valid = [loc for loc in np.flatnonzero(b.mask["picker"][p, 1:]) if loc not in chosen]
            agv_at = {}
            for v in np.flatnonzero(sim.agv_tgt >= 0):
                agv_at[int(sim.agv_tgt[v])] = min(agv_at.get(int(sim.agv_tgt[v]), np.inf),
                                                  max(float(sim.agv_arrive_t[v]), sim.t))
            start = {loc: max(sim.t + sim.travel_m(int(sim.cur[V + p]), loc) / sim.p.picker_speed,
                              agv_at.get(loc, sim.t)) for loc in valid}
            assert start[a["picker"][p] - 1] == pytest.approx(min(start.values()))
            chosen.append(a["picker"][p] - 1)
            picker_checks += 1
        b = env.step(a)
    assert agv_checks > 50 and picker_checks > 50 and differs_from_nl > 0


def test_coordinated_nearest_is_registered_and_checks_its_weight():
    assert isinstance(make_policy("coordinated", paradigm="ptg"), CoordinatedNearest)
    with pytest.raises(ValueError, match="does not support 'gtp'"):
        make_policy("coordinated", paradigm="gtp")
    with pytest.raises(ValueError, match="weight"):
        CoordinatedNearest(weight=-1.0)


def test_following_a_clone_plays_it_as_a_reset_would():
    """The rollout planner plays CN on thousands of env copies with follow() instead of reset()."""
    env = PTGEnv(load_layout("tests/data/layouts/valid/ptg_tiny.json"))
    b = env.reset(seed=3)
    leader, fresh = CoordinatedNearest(), CoordinatedNearest()
    leader.reset(env, 3)
    for _ in range(5):   # into the episode, so the copy's state differs from a fresh one
        b = env.step(leader.act(b.obs, b.mask))
    twin = env.clone()
    leader.follow(twin)
    fresh.reset(twin, 3)
    while not b.done:
        ours, theirs = leader.act(b.obs, b.mask), fresh.act(b.obs, b.mask)
        assert all(np.array_equal(ours[k], theirs[k]) for k in ours)
        b = twin.step(ours)
    other = PTGEnv(load_layout("tests/data/layouts/valid/ptg_tiny.json"))
    other.reset(seed=3)
    with pytest.raises(ValueError, match="copy of the env"):
        leader.follow(other)
    with pytest.raises(RuntimeError, match="reset"):
        CoordinatedNearest().follow(env)


@pytest.mark.parametrize("n_zones, n_pickers", [(10, 4), (4, 4), (3, 5), (4, 8), (1, 3), (28, 7)])
def test_zone_owners_give_every_zone_a_picker_and_every_picker_a_zone(n_zones, n_pickers):
    from warehouse.heuristics.zone_owners import zone_owners
    owns = zone_owners(n_zones, n_pickers)
    assert owns.shape == (n_pickers, n_zones + 1) and not owns[:, -1].any()   # delivery: no one's
    assert owns[:, :-1].any(axis=0).all() and owns.any(axis=1).all()
    if n_pickers <= n_zones:
        assert (owns.sum(axis=0)[:-1] == 1).all()   # one owner per zone: the partition of the paper and TA-RWARE


def test_cta_with_more_pickers_than_zones_puts_every_picker_to_work():
    # GTP Small has 10 zones: pickers 10 and 11 of 12 were never sent anywhere
    from warehouse.envs.registry import make
    env, cta = make("gtp-small-v0", n_pickers=12), make_policy("cta", paradigm="gtp")
    b = env.reset(seed=0)
    cta.reset(env, 0)
    sent = np.zeros(12, dtype=int)
    while not b.done:
        a = cta.act(b.obs, b.mask)
        sent += a["picker"] > 0
        b = env.step(a)
    assert (sent > 0).all(), sent
