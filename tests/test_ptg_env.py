"""PTG env: hand-built scenarios with exact timings, queueing, masks, episode end."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse.envs.ptg.env import PTGEnv
from warehouse.envs.ptg.testing import aisle_ascii, ptg_from_ascii
from warehouse.errors import WarehouseError

# One aisle, three bays on both sides, depot below. Locations: 0 = depot,
# 1 (0,0) 2 (0,2) 3 (1,0) 4 (1,2) 5 (2,0) 6 (2,2); aisle nodes (r, 1); depot (3, 1).
ONE_AISLE = ["r.r", "r.r", "r.r", "#D#"]


def make(n_agvs=1, n_pickers=1, **kw):
    kw.setdefault("agv_speed", 2.0)
    kw.setdefault("picker_speed", 1.0)
    kw.setdefault("pick_time_s", 8.0)
    kw.setdefault("depot_time_s", 30.0)
    lay = ptg_from_ascii(ONE_AISLE, n_agvs=n_agvs, n_pickers=n_pickers, **kw)
    return PTGEnv(lay)


def act(env, agv=None, picker=None):
    a = {"agv": np.zeros(env.n_agents["agv"], np.int64), "picker": np.zeros(env.n_agents["picker"], np.int64)}
    for i, loc in (agv or {}).items():
        a["agv"][i] = loc + 1
    for i, loc in (picker or {}).items():
        a["picker"][i] = loc + 1
    return env.step(a)


def test_layout_distances():
    env = make()
    lay = env.layout
    assert lay.n_delivery == 1 and lay.n_items == 6
    assert lay.location_distance(0, 1) == 3 and lay.location_distance(0, 5) == 1
    assert lay.location_distance(5, 1) == 2 and lay.location_distance(1, 2) == 0


def test_one_agv_one_picker_two_lines_exact_timing():
    env = make()
    b = env.reset(seed=0, orders=([[1, 5]], [[1, 1]]))
    assert b.deciding["agv"].tolist() == [True] and b.deciding["picker"].tolist() == [False]
    assert np.flatnonzero(b.mask["agv"][0]).tolist() == [0, 2, 6]
    assert np.flatnonzero(b.mask["picker"][0]).tolist() == [0]
    b = act(env, agv={0: 5})
    # New picker option: decision right away, no time passes.
    assert b.elapsed_s == 0.0 and b.deciding["picker"][0] and not b.deciding["agv"][0]
    assert np.flatnonzero(b.mask["picker"][0]).tolist() == [0, 6]
    b = act(env, picker={0: 5})
    # AGV arrives 0.5 s, picker 1.0 s (1 m at 1 m/s), pick 8 s.
    assert b.info["time_s"] == pytest.approx(9.0) and b.elapsed_s == pytest.approx(9.0)
    assert b.reward["agv"][0] == pytest.approx(0.1 - 0.01 * 9 / 5)
    assert b.reward["picker"][0] == pytest.approx(0.1 - 0.01 * 9 / 5)
    assert np.flatnonzero(b.mask["agv"][0]).tolist() == [0, 2]
    b = act(env, agv={0: 1})
    assert b.elapsed_s == 0.0
    b = act(env, picker={0: 1})
    assert b.info["time_s"] == pytest.approx(9.0 + 2.0 + 8.0)   # walk 2 m, pick
    assert np.flatnonzero(b.mask["agv"][0]).tolist() == [0, 1]  # complete: depot only
    assert not b.deciding["picker"][0]  # nothing to serve
    b = act(env, agv={0: 0})
    # 3 m at 2 m/s + 30 s depot handling.
    total = 1.0 + 8.0 + 2.0 + 8.0 + 1.5 + 30.0
    assert b.done and b.info["time_s"] == pytest.approx(total)
    assert b.reward["agv"][0] == pytest.approx(0.1 - 0.01 * (1.5 + 30) / 5)
    ep = b.info["episode"]
    assert ep["lines"] == 2 and ep["orders"] == 1
    assert ep["pick_rate"] == pytest.approx(2 * 3600 / total)
    assert env.pick_rate() == pytest.approx(2 * 3600 / total)
    assert ep["picker_utilisation"] == pytest.approx(16.0 / total)
    assert ep["agv_distance_m"] == pytest.approx(1 + 2 + 3)
    assert ep["picker_distance_m"] == pytest.approx(1 + 2)
    # AGV waited 0.5 s for the picker at location 5 and 1 s at location 1.
    assert ep["agv_wait_s_per_line"] == pytest.approx((0.5 + 1.0) / 2)


def test_queue_at_shared_location():
    env = make(n_agvs=2)
    b = env.reset(seed=0, orders=([[5], [5]], [[1], [1]]))
    b = act(env, agv={0: 5, 1: 5})
    assert b.elapsed_s == 0.0
    b = act(env, picker={0: 5})
    assert b.info["time_s"] == pytest.approx(9.0)
    # AGV 0 served first (FIFO; equal arrival times: lower index), AGV 1 still queued.
    assert b.deciding["agv"].tolist() == [True, False]
    assert env.sim.agv_remaining.tolist() == [0, 1]
    assert np.flatnonzero(b.mask["picker"][0]).tolist() == [0, 6]
    assert b.obs["picker"][0, 6 + 6 * 1 + 5] == 1.0  # agv_1 'waiting' flag
    b = act(env, picker={0: 5})   # already there: no walk
    assert b.info["time_s"] == pytest.approx(17.0)
    assert env.sim.agv_wait_s.tolist() == pytest.approx([0.5, 8.5])


def test_agv_arrival_is_a_decision_point_for_an_idle_picker():
    env = make()
    env.reset(seed=0, orders=([[1]], [[1]]))
    act(env, agv={0: 1})
    b = act(env)                         # picker waits (no-op)
    assert b.info["time_s"] == pytest.approx(1.5) and b.deciding["picker"][0]
    assert b.obs["picker"][0, 6 + 5] == 1.0  # agv_0 waiting


def test_picker_masks_exclude_locations_taken_by_other_pickers():
    env = make(n_agvs=2, n_pickers=2)
    env.reset(seed=0, orders=([[1], [5]], [[1], [1]]))
    b = act(env, agv={0: 1, 1: 5})
    assert np.flatnonzero(b.mask["picker"][0]).tolist() == [0, 2, 6]
    b = act(env, picker={0: 5})
    # Picker 0 walks to 5: picker 1 may only take 1; picker 0 is busy (no-op only).
    assert np.flatnonzero(b.mask["picker"][1]).tolist() == [0, 2]
    assert np.flatnonzero(b.mask["picker"][0]).tolist() == [0]
    # Never a delivery location.
    assert not b.mask["picker"][:, 1].any()


def test_same_step_picker_conflict_lower_index_wins():
    env = make(n_agvs=1, n_pickers=2)
    env.reset(seed=0, orders=([[5]], [[1]]))
    act(env, agv={0: 5})
    act(env, picker={0: 5, 1: 5})
    assert env.sim.picks_by_picker.tolist() == [1, 0]


def test_busy_agents_actions_are_ignored():
    env = make(n_agvs=1, n_pickers=1)
    env.reset(seed=0, orders=([[1, 5]], [[1, 1]]))
    act(env, agv={0: 5})
    # AGV busy: a would-be-illegal action for it is ignored, not an error.
    b = act(env, agv={0: 1}, picker={0: 5})
    assert env.sim.agv_tgt[0] == -1 and b.info["time_s"] == pytest.approx(9.0)


def test_masked_and_out_of_range_actions_raise():
    env = make()
    env.reset(seed=0, orders=([[1, 5]], [[1, 1]]))
    with pytest.raises(ValueError, match="masked out"):
        act(env, agv={0: 3})
    with pytest.raises(ValueError, match="out of range"):
        env.step({"agv": np.array([99]), "picker": np.array([0])})
    with pytest.raises(ValueError, match="out of range"):
        env.step({"agv": np.array([-1]), "picker": np.array([0])})
    with pytest.raises(ValueError, match="shape"):
        env.step({"agv": np.array([0, 0]), "picker": np.array([0])})
    with pytest.raises(ValueError, match="'picker'"):
        env.step({"agv": np.array([0])})
    with pytest.raises(ValueError, match="masked out"):
        act(env, picker={0: 5})        # no AGV heading there


def test_a_refused_step_changes_nothing():
    # the AGV's move is legal, the picker's is masked out (or out of range): the step is refused whole and
    # the AGV does not start moving (it did, and the next step's clock ran on from there)
    env = make(n_agvs=1, n_pickers=1)
    env.reset(seed=0, orders=([[1, 5]], [[1, 1]]))
    twin = env.clone()
    for bad in (5, 99):
        with pytest.raises(ValueError, match="picker_0"):
            act(env, agv={0: 1}, picker={0: bad})
    for _ in range(6):
        mine, theirs = act(env, agv={0: 1}), act(twin, agv={0: 1})
        assert mine.info["time_s"] == theirs.info["time_s"]
        assert all(np.array_equal(mine.obs[k], theirs.obs[k]) for k in env.kinds)
    assert env.steps == twin.steps


def test_gtp_layout_is_rejected():
    from warehouse.envs.gtp.testing import layout_from_ascii
    gtp = layout_from_ascii(["..x..", "..x..", "ggggg"], n_agvs=1, n_pickers=1, request_queue=1)
    with pytest.raises(WarehouseError, match="ptg"):
        PTGEnv(gtp)


def test_retired_agvs_and_episode_end():
    env = make(n_agvs=2, n_pickers=1)
    b = env.reset(seed=0, orders=([[5]], [[1]]))    # one order for two AGVs
    assert b.deciding["agv"].tolist() == [True, False]
    assert b.mask["agv"][1].sum() == 1
    act(env, agv={0: 5})
    b = act(env, picker={0: 5})
    b = act(env, agv={0: 0})
    assert b.done and b.info["episode"]["orders"] == 1
    with pytest.raises(RuntimeError):
        act(env)


def test_nothing_pending_advances_idle_tick():
    env = make()
    env.reset(seed=0, orders=([[1]], [[1]]))
    b = act(env)
    assert b.elapsed_s == pytest.approx(5.0)
    assert b.reward["agv"][0] == pytest.approx(-0.01)


def _random_episode(env, seed, policy_seed):
    rng = np.random.default_rng(policy_seed)
    b = env.reset(seed=seed)
    trace = [b.info["time_s"]]
    obs_sum = 0.0
    while not b.done:
        a = {}
        for k in env.kinds:
            m = b.mask[k]
            out = np.zeros(m.shape[0], np.int64)
            for i in np.flatnonzero(b.deciding[k]):
                idx = np.flatnonzero(m[i])
                out[i] = idx[rng.integers(idx.size)]
            a[k] = out
        b = env.step(a)
        trace.append(b.info["time_s"])
        obs_sum += float(b.obs["picker"].sum()) + float(b.reward["agv"].sum())
    return trace, obs_sum, b.info["episode"]


def _medium_like():
    return ptg_from_ascii(aisle_ascii(4, 5), n_agvs=4, n_pickers=2, levels=2, episode_orders=12)


def test_whole_episode_determinism_and_completion():
    env = PTGEnv(_medium_like())
    t1, s1, e1 = _random_episode(env, 3, 7)
    t2, s2, e2 = _random_episode(env, 3, 7)
    assert t1 == t2 and s1 == s2 and e1 == e2
    assert e1["orders"] == 12 and not e1["truncated"]
    t3, _, _ = _random_episode(env, 4, 7)
    assert t3 != t1


def test_observation_layout_and_dims():
    from warehouse.envs.ptg.observations import obs_offsets
    env = PTGEnv(_medium_like())
    b = env.reset(seed=1)
    for k in env.kinds:
        assert b.obs[k].shape == (env.n_agents[k], env.obs_dim[k]) and b.obs[k].dtype == np.float32
        assert b.mask[k].dtype == np.int8 and (b.mask[k][:, 0] == 1).all()
        assert b.mask[k].shape == (env.n_agents[k], env.n_actions[k])
        rows = obs_offsets(k, 4, 2, env.max_lines)
        assert rows[-1][1] + rows[-1][2] == env.obs_dim[k]
    assert env.manager_obs().shape == (env.manager_obs_dim,)
    assert env.state().shape == (env.manager_obs_dim,)
    # AGV sees only its own order: the own-order block matches the picker's copy.
    od = 3 + 3 * env.max_lines
    for v in range(4):
        own = b.obs["agv"][v, -od:]
        start = 6 + 6 * 6 + v * od
        assert np.array_equal(own, b.obs["picker"][0, start:start + od])
    assert env.action_zone["agv"][0] == -1 and env.action_zone["picker"][1] == env.n_zones
    assert (env.action_zone["agv"][2:] < env.n_zones).all()


def test_max_steps_truncates():
    env = PTGEnv(_medium_like(), max_steps=5)
    b = env.reset(seed=0)
    n = 0
    while not b.done:
        b = env.step({"agv": np.zeros(4, np.int64), "picker": np.zeros(2, np.int64)})
        n += 1
    assert n == 5 and b.info["truncated"] and b.info["episode"]["truncated"]


def test_a_truncated_episodes_busy_wait_and_distance_figures_count_only_the_time_played():
    # walks, travel and picks were booked in full when they started and AGV waits only when their pick started:
    # FM cut at 10 s on PTG Medium reported pickers busy 1.43 of the time and AGVs waiting 1.29 s each (3.15)
    from warehouse.envs.registry import make_env
    from warehouse.experiments.evaluate import run_episode
    from warehouse.heuristics import make_policy

    def spent(cap):
        env = make_env("ptg/medium", max_time_s=cap)
        st = run_episode(env, make_policy("fm", paradigm="ptg"), 0)
        P, V, T = env.sim.P, env.sim.V, st["duration_s"]
        busy = st["picker_busy_fraction"] * P * T
        assert st["truncated"] and st["picker_utilisation"] <= st["picker_busy_fraction"] <= 1 + 1e-12
        return T, busy, st["agv_wait_s_mean"] * V, st["picker_distance_m_total"], st["agv_distance_m_total"], P, V

    runs = [spent(cap) for cap in (10, 20, 60, 300)]
    assert runs[0][2] > 0   # AGVs queued at the cut have waited
    for (t0, *a, P, V), (t1, *b, _, _) in zip(runs, runs[1:]):   # one episode, cut later: each figure grows,
        limits = (P * (t1 - t0), V * (t1 - t0), 1.3 * P * (t1 - t0), 2.0 * V * (t1 - t0))   # within the time added
        for before, after, most in zip(a, b, limits):
            assert -1e-9 <= after - before <= most + 1e-9, (t0, t1, before, after)


def test_a_truncated_episodes_replenishment_wait_counts_only_the_blocks_time_played(monkeypatch):
    # a pick that waits out a replenishment booked the whole block when it started: cut at 966 s, this episode
    # read 63.81 s of replenishment wait, 49.71 of them after its clock
    from warehouse.envs.ptg.events import PTGSim
    from warehouse.envs.registry import make_env
    from warehouse.experiments.evaluate import run_episode
    from warehouse.heuristics import make_policy

    blocks: list[tuple[float, float]] = []   # (pick start, block seconds) over the uncut episode
    start_pick = PTGSim._start_pick

    def logged(self, p, v, loc):
        blocks.append((self.t, max(self.loc_blocked_until[loc] - self.t, 0.0)))
        start_pick(self, p, v, loc)

    monkeypatch.setattr(PTGSim, "_start_pick", logged)
    run_episode(make_env("examples/ptg-one-way-abc"), make_policy("fm", paradigm="ptg"), 1)
    monkeypatch.setattr(PTGSim, "_start_pick", start_pick)
    assert sum(b for _, b in blocks) > 0
    for cap in (966, 979, 992):
        st = run_episode(make_env("examples/ptg-one-way-abc", max_time_s=cap), make_policy("fm", paradigm="ptg"), 1)
        T = st["duration_s"]
        played = sum(min(t + b, T) - t for t, b in blocks if t <= T)
        assert st["truncated"] and abs(st["replenish_wait_s"] - played) < 1e-6, (cap, st["replenish_wait_s"], played)
