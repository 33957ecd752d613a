"""Rollout over CN: never worse than CN on a deterministic layout, CN itself with one candidate, legal, pure."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.heuristics import make_policy
from warehouse.heuristics.coordinated_nearest import CoordinatedNearest
from warehouse.heuristics.rollout import RolloutCN

from ptg_play import play

TINY = "tests/data/layouts/valid/ptg_tiny.json"   # no pick-time noise, no replenishment: copies play exactly


def sim_state(env):
    s = env.sim
    return (s.t, s.cur.tolist(), s.tgt.tolist(), s.agv_state.tolist(), s.pk_state.tolist(), list(s.heap),
            s.lines_done, env.steps, env._rng.bit_generator.state["state"]["state"])


def test_rollout_never_does_worse_than_cn_and_sometimes_better():
    env = PTGEnv(load_layout(TINY))
    rollout, cn = [], []
    for seed in range(6):
        rollout.append(play(env, RolloutCN(candidates=3), seed)[0]["pick_rate"])
        cn.append(play(env, CoordinatedNearest(), seed)[0]["pick_rate"])
    rollout, cn = np.asarray(rollout), np.asarray(cn)
    assert (rollout >= cn - 1e-9).all()   # every try includes CN's own move: the cost improvement property
    assert (rollout > cn + 1e-6).sum() >= 3


def test_one_candidate_is_cn_move_for_move():
    env = PTGEnv(load_layout(TINY))
    summary_ro, moves_ro = play(env, RolloutCN(candidates=1), 3)
    summary_cn, moves_cn = play(env, CoordinatedNearest(), 3)
    assert summary_ro == summary_cn
    assert all(np.array_equal(a[k], b[k]) for a, b in zip(moves_ro, moves_cn) for k in a)


@pytest.mark.parametrize("options", [{}, {"horizon_s": 60.0},
                                     {"horizon_s": 60.0, "future_orders": "resampled", "future_samples": 2},
                                     {"future_orders": "none"}])
def test_rollout_moves_are_legal_leave_the_env_alone_and_repeat(options):
    env = PTGEnv(load_layout(TINY))

    def check(env, batch, actions):
        for kind in env.kinds:
            rows = np.flatnonzero(batch.deciding[kind] & (actions[kind] > 0))
            assert all(batch.mask[kind][i, actions[kind][i]] for i in rows)
        picks = actions["picker"][actions["picker"] > 0]
        assert len(set(picks.tolist())) == picks.size      # no two pickers sent to one location

    policy = RolloutCN(candidates=3, **options)
    states = []

    def check_pure(env, batch, actions):
        check(env, batch, actions)
        states.append(sim_state(env))

    first, moves = play(env, policy, 5, check_pure)
    assert policy.tries > 0
    # act() ran between the recorded state and the step; replaying the moves must meet the same states.
    batch = env.reset(seed=5)
    for move, state in zip(moves, states):
        assert sim_state(env) == state
        batch = env.step(move)
    assert batch.done and env.episode_summary() == first
    again, _ = play(env, RolloutCN(candidates=3, **options), 5)
    assert again == first


def test_rollout_is_registered_for_ptg_only_and_checks_its_arguments():
    assert isinstance(make_policy("rollout", paradigm="ptg", candidates=2), RolloutCN)
    with pytest.raises(ValueError, match="does not support 'gtp'"):
        make_policy("rollout", paradigm="gtp")
    with pytest.raises(ValueError, match="candidates"):
        RolloutCN(candidates=0)
    with pytest.raises(ValueError, match="horizon_s"):
        RolloutCN(horizon_s=0.0)
    with pytest.raises(ValueError, match="future_orders must be one of known, resampled, none"):
        RolloutCN(future_orders="peek")
    with pytest.raises(ValueError, match="future_samples"):
        RolloutCN(future_orders="resampled", future_samples=0)
    with pytest.raises(ValueError, match="depart_z"):
        RolloutCN(depart_z=-1.0)
    with pytest.raises(ValueError, match="future_samples draws the future orders: it needs future_orders=resampled"):
        RolloutCN(future_samples=4)
    with pytest.raises(ValueError, match="depart_z weighs .* needs future_orders=resampled and future_samples >= 2"):
        RolloutCN(future_orders="resampled", depart_z=2.0)
    with pytest.raises(RuntimeError, match="reset"):
        RolloutCN().act({}, {})


def test_the_trace_names_cn_move_the_moves_tried_and_the_move_kept():
    env = PTGEnv(load_layout(TINY))
    traced = RolloutCN(candidates=3)
    traced.trace = []
    _, moves = play(env, traced, seed=1)
    _, plain_moves = play(env, RolloutCN(candidates=3), seed=1)
    assert all((m[k] == p[k]).all() for m, p in zip(moves, plain_moves) for k in m)   # tracing changes nothing
    assert traced.trace and len(moves) == len(plain_moves)
    departs = 0
    for kind, agent, cn_move, tried, scores, kept in traced.trace:
        assert kind in ("agv", "picker") and cn_move not in tried and 1 <= len(tried) <= 2
        assert kept == cn_move or kept in tried
        assert len(scores) == 1 + len(tried) and all(np.isfinite(scores[1:]))
        departs += kept != cn_move
    assert 0 < departs < len(traced.trace)   # the planner departs from CN sometimes, not always


@pytest.mark.parametrize("side_by_side", [False, True])
def test_last_plan_holds_each_decisions_cn_move_tries_and_kept_move(side_by_side):
    """Over a whole episode: the plan's kept move is the move played, its CN move CN's, its tried moves the
    trace's (sequential) or candidates_of's (side by side), and it is certain or not only where it tried; lookahead's
    plan on the same states keeps the same moves."""
    options = dict(candidates=3, horizon_s=60.0, future_orders="resampled", future_samples=3)
    if side_by_side:
        options["side_by_side"] = True
    env = PTGEnv(load_layout(TINY))
    planner = RolloutCN(**options)
    planner.trace = [] if not side_by_side else None
    twin, twin_env = RolloutCN(**options, gains="side_by_side" if side_by_side else "sequential"), PTGEnv(load_layout(TINY))
    certain_seen, departures = set(), 0

    def check(env, batch, actions):
        nonlocal departures
        plan, start = planner.last_plan, len(planner.trace or [])
        for k in actions:
            assert (plan.kept[k] == actions[k]).all()
        if plan.gains is not None:   # side by side: act reads the gains; sequential act computes none
            assert side_by_side
        tried = {(k, i, a) for k in plan.tried for i, a in zip(*np.nonzero(plan.tried[k]))}
        if side_by_side:   # candidates_of names the same moves without trying them
            cn_move, listed = planner.candidates_of(batch.obs, batch.mask)
            assert tried == {(k, i, a) for k, i, _, moves in listed for a in moves}
            assert all((cn_move[k] == plan.cn[k]).all() for k in actions)
        else:
            step_trace = planner.trace[check.seen:start]
            check.seen = start
            assert tried == {(k, i, a) for k, i, _, moves, _, _ in step_trace for a in moves}
            for k, i, cn_move, _, _, kept in step_trace:
                assert plan.cn[k][i] == cn_move and plan.kept[k][i] == kept
        assert (plan.certain is None) == (not tried)
        certain_seen.add(plan.certain)
        departures += sum(int((plan.kept[k] != plan.cn[k]).sum()) for k in actions)
    check.seen = 0
    _, moves = play(env, planner, seed=2, check=check)
    # the same decisions through lookahead (the learner's path): the same kept moves on every state
    batch = twin_env.reset(seed=2)
    twin.reset(twin_env, 2)
    for played in moves:
        cn_move, gains = twin.lookahead(batch.obs, batch.mask)
        assert twin.last_plan.gains is gains and all((twin.last_plan.kept[k] == played[k]).all() for k in played)
        batch = twin_env.step(played)
    assert batch.done and departures > 0 and {True, False} <= certain_seen   # departs; orders left and none left


def test_resampled_copies_play_fresh_future_orders_and_keep_the_taken_ones():
    env = PTGEnv(load_layout(TINY))
    batch = env.reset(seed=2)
    # the Python copies' form of the futures: lists of orders (the C++ tries take the same draws as flat arrays)
    planner = RolloutCN(candidates=3, horizon_s=60.0, future_orders="resampled", future_samples=3, engine="python")
    planner.reset(env, 2)
    cn = CoordinatedNearest()
    cn.reset(env, 2)
    for _ in range(5):
        batch = env.step(cn.act(batch.obs, batch.mask))
    sim, k = env.sim, env.sim.next_order
    assert 0 < k < sim.n_orders                       # some orders taken, some still queued
    real = [o.copy() for o in sim.orders_locs]
    futures = planner._draw_futures()
    assert len(futures) == 3
    for locs, units in futures:
        assert len(locs) == len(units) == sim.n_orders - k
    assert any(not np.array_equal(a, b) for a, b in zip(futures[0][0], real[k:]))   # a fresh draw, not the queue
    twin = env.clone(observing=False)
    planner._replace_future(twin.sim, *futures[0])
    assert all(np.array_equal(a, b) for a, b in zip(twin.sim.orders_locs[:k], real[:k]))   # taken orders stay
    assert all(np.array_equal(a, b) for a, b in zip(twin.sim.orders_locs[k:], futures[0][0]))
    assert twin.sim.lines_total == sum(len(o) for o in twin.sim.orders_locs)
    assert all(np.array_equal(a, b) for a, b in zip(sim.orders_locs, real))   # the real env keeps its queue
    tries = planner.tries
    planner._futures = futures                        # what act() sets for each decision's tries
    planner._value(cn.act(batch.obs, batch.mask))
    assert planner.tries == tries + 3                 # one copy per draw


def test_resampled_futures_keep_the_episodes_storage_assignment():
    """With ranked popularity and a random assignment, each episode stores its popular items elsewhere;
    the planner's draws follow that episode's assignment, not a fresh one per draw."""
    profile = {"lines_per_order": {"distribution": "fixed", "value": 2},
               "popularity": {"model": "zipf", "alpha": 3.0, "assignment": "random"}}
    env = PTGEnv(load_layout(TINY), n_orders=400, order_profile=profile)
    env.reset(seed=4)
    weights = env.item_weights
    assert weights is not None
    planner = RolloutCN(future_orders="resampled", future_samples=2, engine="python")
    planner.reset(env, 4)
    env.sim.next_order = 1   # as if one order were taken
    drawn = np.concatenate([o for locs, _ in planner._draw_futures() for o in locs]) - env.layout.n_delivery
    counts = np.bincount(drawn, minlength=len(weights))
    top = np.argsort(weights)[::-1][:2]   # alpha 3: the two most popular items take about 95% of the picks
    assert set(np.argsort(counts)[::-1][:2]) == set(top)
    other = PTGEnv(load_layout(TINY), n_orders=400, order_profile=profile)
    other.reset(seed=5)
    assert not np.array_equal(other.item_weights, weights)   # another episode, another assignment
    env.reset(orders=([[env.layout.n_delivery, env.layout.n_delivery + 1]], [[1, 1]]))
    assert env.item_weights is None                          # scripted orders draw no assignment


@pytest.mark.parametrize("future", ["resampled", "none"])
def test_hiding_the_future_changes_the_planners_moves(future):
    env = PTGEnv(load_layout(TINY))
    known = [play(env, RolloutCN(candidates=3, horizon_s=60.0), s)[1] for s in range(3)]
    blind = [play(env, RolloutCN(candidates=3, horizon_s=60.0, future_orders=future), s)[1] for s in range(3)]
    same = [len(a) == len(b) and all((x[k] == y[k]).all() for x, y in zip(a, b) for k in x)
            for a, b in zip(known, blind)]
    assert not all(same)


def test_a_copy_without_future_orders_ends_when_the_taken_orders_are_done():
    env = PTGEnv(load_layout(TINY))
    batch = env.reset(seed=4)
    cn = CoordinatedNearest()
    cn.reset(env, 4)
    for _ in range(5):
        batch = env.step(cn.act(batch.obs, batch.mask))
    taken = env.sim.next_order
    twin = env.clone(observing=False)
    RolloutCN._replace_future(twin.sim, [], [])
    player = CoordinatedNearest()
    player.reset(twin, 4)
    b = batch
    while not b.done:
        b = twin.step(player.act(b.obs, b.mask))
    assert twin.sim.orders_done == taken and twin.sim.next_order == taken
    assert twin.sim.lines_done == sum(len(o) for o in env.sim.orders_locs[:taken])
    assert env.sim.n_orders > taken and not env.done


def test_depart_z_moves_only_on_gains_that_clear_the_noise_of_the_draws():
    planner = RolloutCN(future_orders="resampled", future_samples=4, depart_z=2.0)
    best = np.array([[10.0, -300.0]] * 4)
    noisy = best + np.array([[3.0, 0.0], [-2.0, 0.0], [2.0, 0.0], [-1.0, 0.0]])   # mean +0.5, SE about 1.2
    sure = best + np.array([[1.0, 0.0]] * 4)                                      # +1 in every draw
    assert not planner._better(noisy, best) and planner._better(sure, best)
    assert not planner._better(best - 1.0, best) and not planner._better(best, best)
    planner.depart_z = 0.0                                                         # any mean gain
    assert planner._better(noisy, best)
    assert RolloutCN()._better(np.array([[10.0, -290.0]]), np.array([[10.0, -300.0]]))   # ties in lines: sooner wins

    env = PTGEnv(load_layout(TINY))
    departures = []
    for z in (0.0, 3.0):
        traced = RolloutCN(candidates=3, horizon_s=60.0, future_orders="resampled", future_samples=3, depart_z=z)
        traced.trace = []
        play(env, traced, 1)
        departures.append(sum(kept != cn for _, _, cn, _, _, kept in traced.trace))
    assert departures[1] < departures[0]
