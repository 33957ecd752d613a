"""The rollout planner's native (C++) tries: the same lines and clock as the Python copies, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.envs.ptg.events import pick_factor
from warehouse.envs.ptg.testing import ptg_from_ascii
from warehouse.heuristics.rollout import RolloutCN
from warehouse.heuristics.rollout_native import (NativeTries, Snapshot, future_orders, pick_factors, pick_noise_kind,
                                              unsupported_reason)

TINY = "tests/data/layouts/valid/ptg_tiny.json"


def aisles_env() -> PTGEnv:
    """Orders released over time (Poisson), per-unit pick times, lines per order that vary, agents starting
    anywhere: the paths of the sim that the shipped layouts leave quiet."""
    lay = ptg_from_ascii(["D......D", ".r.r.r.r", ".r.r.r.r", ".r.r.r.r", "........"], n_agvs=4, n_pickers=2,
                         levels=2, episode_orders=16, lines_per_order={"distribution": "shifted_poisson", "mean": 2.5, "shift": 1,
                                                            "max": 4})
    prof = dict(lay.orders)
    prof["release"] = {"mode": "poisson", "rate_per_hour": 400.0, "initial": 4}
    prof["units_per_line"] = {"distribution": "empirical", "values": [1, 2, 3], "weights": [0.5, 0.3, 0.2]}
    return PTGEnv(lay, order_profile=prof, pick_unit_s=2.0, agv_start="random", picker_start="random")


def replenished_env(layout: str = TINY, **kw) -> PTGEnv:
    """A layout with a high chance of replenishment, so that tries meet closed locations often."""
    lay = load_layout(layout)
    prof = dict(lay.orders)
    prof["replenishment"] = {"probability_per_pick": 0.3, "duration_s": 40.0}
    return PTGEnv(lay, order_profile=prof, **kw)


ENVS = {"tiny": lambda: PTGEnv(load_layout(TINY)), "aisles": aisles_env, "small": lambda: PTGEnv(load_layout("ptg/small")),
        "capped": lambda: PTGEnv(load_layout("ptg/small"), max_steps=150),   # episodes cut by the env's step limit
        # random pick times, each of pick_duration's three forms (normal with cv 0.5 clamps some picks at 0 s)
        "normal": lambda: PTGEnv(load_layout("ptg/small"), noise="normal", noise_cv=0.5),
        "lognormal": lambda: PTGEnv(load_layout(TINY), noise="lognormal", noise_cv=0.3),
        "uniform": lambda: PTGEnv(load_layout("ptg/small"), noise="uniform", noise_cv=0.2),
        # replenishment closes locations at random, its draws interleaved with the pick times'
        "replenished": lambda: PTGEnv(load_layout("layouts/examples/ptg-one-way-abc.json")),
        "replenished+noise": lambda: replenished_env("ptg/small", noise="lognormal", noise_cv=0.3),
        "tiny, replenished+noise": lambda: replenished_env(noise="normal", noise_cv=0.3)}


def random_legal(mask: dict[str, np.ndarray], rng: np.random.Generator, base: dict[str, np.ndarray]):
    """``base`` with some deciding agents sent elsewhere or waiting (legal moves; pickers never share a location)."""
    out = {k: v.copy() for k, v in base.items()}
    for v in range(len(out["agv"])):
        ok = np.flatnonzero(mask["agv"][v, 1:]) + 1
        if ok.size and rng.random() < 0.5:
            out["agv"][v] = rng.choice(ok) if rng.random() < 0.8 else 0   # a waiting AGV: the sim's idle ticks
    used = set()
    for p in range(len(out["picker"])):
        ok = [a for a in np.flatnonzero(mask["picker"][p, 1:]) + 1 if a not in used]
        if ok and rng.random() < 0.5:
            out["picker"][p] = rng.choice(ok)
        elif out["picker"][p] in used:
            out["picker"][p] = 0
        if out["picker"][p]:
            used.add(int(out["picker"][p]))
    return out


@pytest.mark.parametrize("name", sorted(set(ENVS) - {"tiny, replenished+noise"}))   # too short for 20 tries
def test_native_tries_end_as_the_python_copies_do(name):
    env = ENVS[name]()
    assert unsupported_reason(env) is None
    python = RolloutCN(engine="python")
    batch = env.reset(seed=11)
    python.reset(env, 11)
    native = NativeTries(env, python.weight)
    rng = np.random.default_rng(5)
    compared = differed = points = 0
    while not batch.done and compared < 60:
        cn = python.base.act(batch.obs, batch.mask)
        trial = random_legal(batch.mask, rng, cn)
        if env.steps % 2 == 0 and any((trial[k] != cn[k]).any() for k in cn):   # a move CN would not make
            left = env.sim.n_orders - env.sim.next_order
            futures = [None, ([], [])] + ([env.sampler.sample_given(env.item_weights, left, rng)] if left > 0 else [])
            # the most lines any future holds (the real one included), so a noisy snapshot draws enough pick times
            lines = [sum(map(len, env.sim.orders_locs[env.sim.next_order:]))]
            state = native.snapshot(env, future_lines=max(lines + [sum(map(len, f[0])) for f in futures[1:]]))
            horizons = (30.0, 300.0, None) if points < 2 else (30.0, 300.0)   # to the end: slow in Python
            for horizon in horizons:
                for future in futures:
                    python.horizon_s = horizon
                    expected = python._play_copy(trial, future)
                    got = native.play(state, trial, None if future is None else future_orders(*future), horizon)
                    assert got == expected, (env.steps, horizon, future is None)
                    compared += 1
                    differed += expected != python._play_copy(cn, future)
            points += 1
        batch = env.step(cn)
    assert compared >= 20
    if name != "tiny":   # two AGVs on six locations: other moves often end the same
        assert differed > 0   # the trial moves mattered: the tries are not all one copy


def planner_episode(env: PTGEnv, planner: RolloutCN, seed: int) -> tuple[np.ndarray, dict, int]:
    """One episode of ``planner``: its joint moves, the episode's summary and its try count."""
    batch = env.reset(seed=seed)
    planner.reset(env, seed)
    assert (planner._native is None) == (planner.engine == "python")
    moves = []
    while not batch.done:
        actions = planner.act(batch.obs, batch.mask)
        moves.append(np.concatenate([actions["agv"], actions["picker"]]))
        batch = env.step(actions)
    return np.stack(moves), env.episode_summary(), planner.tries


@pytest.mark.parametrize("options", [{}, {"horizon_s": 60.0, "candidates": 2},
                                     {"horizon_s": 60.0, "future_orders": "resampled", "future_samples": 3,
                                      "depart_z": 1.0},
                                     {"future_orders": "none"}])
@pytest.mark.parametrize("name", ["tiny", "aisles", "lognormal", "tiny, replenished+noise"])
def test_native_and_python_planners_make_the_same_moves(name, options):
    (moves_py, summary_py, tries_py), (moves_native, summary_native, tries_native) = (
        planner_episode(ENVS[name](), RolloutCN(engine=engine, **options), 2) for engine in ("python", "auto"))
    assert np.array_equal(moves_py, moves_native)
    assert summary_py == summary_native
    assert tries_py == tries_native > 0


def test_native_engine_needs_the_extension(monkeypatch):
    import warehouse.heuristics.rollout_native as rollout_native
    monkeypatch.setattr(rollout_native, "PtgRolloutModel", None)
    env = PTGEnv(load_layout(TINY))
    assert "not built" in unsupported_reason(env)
    auto = RolloutCN()
    auto.reset(env, 0)
    assert auto._native is None   # auto falls back to the Python copies
    with pytest.raises(ValueError, match="engine=native cannot play this episode: the C\\+\\+ extension"):
        RolloutCN(engine="native").reset(env, 0)
    with pytest.raises(ValueError, match="engine must be one of auto, native, python"):
        RolloutCN(engine="gpu")


@pytest.mark.parametrize("noise,cv", [("normal", 0.5), ("lognormal", 0.3), ("uniform", 0.2), ("uniform", 0.57)])
def test_pick_factors_drawn_at_once_are_the_ones_drawn_one_by_one(noise, cv):
    params = PTGEnv(load_layout(TINY), noise=noise, noise_cv=cv).params
    at_once = pick_factors(params, np.random.default_rng(3), 500)
    rng = np.random.default_rng(3)
    one_by_one = np.array([pick_factor(params, rng) for _ in range(500)])
    assert np.array_equal(at_once, one_by_one)   # bit for bit, not approximately
    assert pick_noise_kind(params) == (1 if noise == "normal" else 2)


def first_decision(env: PTGEnv):
    """``env`` reset (seed 0), its native tries, and CN's first joint action."""
    batch = env.reset(seed=0)
    cn = RolloutCN(candidates=1)
    cn.reset(env, 0)
    return env, NativeTries(env, 2.0), cn.act(batch.obs, batch.mask)


def test_noisy_tries_need_enough_pick_time_draws():
    """The draws are the env generator's own: a try that ran out of them would be a wrong try, so it fails."""
    env, native, actions = first_decision(PTGEnv(load_layout(TINY), noise="normal", noise_cv=0.2))
    fields = native.snapshot_fields(env)
    assert len(fields["pick_factors"]) == env.sim.lines_total   # nothing picked yet: every line may be
    state = native.snapshot(env)
    assert native.play(state, actions, None, None)[0] == env.sim.lines_total
    fields["pick_factors"] = fields["pick_factors"][:2]
    with pytest.raises(ValueError, match="pick-time draws ran out"):
        native.play(Snapshot(native.model.snapshot(fields), None), actions, None, None)
    del fields["pick_factors"]
    with pytest.raises(ValueError, match="pick times are random but the snapshot has no pick_factors"):
        native.play(Snapshot(native.model.snapshot(fields), None), actions, None, None)
    before = env.sim.rng.bit_generator.state
    native.snapshot(env)
    assert env.sim.rng.bit_generator.state == before   # the snapshot draws from a copy


def test_replenished_tries_draw_from_their_own_copy_of_the_generator():
    env, native, actions = first_decision(replenished_env())
    snap = native.snapshot(env)
    assert snap.rng is not None and "pick_factors" not in native.snapshot_fields(env)
    first = native.play(snap, actions, None, None)
    assert native.play(snap, actions, None, None) == first   # each try starts from the snapshot's generator
    before = env.sim.rng.bit_generator.state
    native.play(snap, actions, None, None)
    assert env.sim.rng.bit_generator.state == before
    with pytest.raises(ValueError, match="replenished at random: a try needs its draws"):
        native.model.play(snap.core, actions["agv"], actions["picker"], None, -1.0)


def test_bad_tries_are_refused_with_what_is_wrong():
    env = PTGEnv(load_layout(TINY))
    batch = env.reset(seed=0)
    native = NativeTries(env, 2.0)
    state = native.snapshot(env)
    V, P = env.n_agents["agv"], env.n_agents["picker"]
    with pytest.raises(ValueError, match="agv_action has 1 elements, expected"):
        native.model.play(state.core, [0], [0] * P, None, 60.0)
    masked = int(np.flatnonzero(batch.mask["agv"][0] == 0)[0])
    with pytest.raises(ValueError, match="agv action masked out"):
        native.play(state, {"agv": np.array([masked] + [0] * (V - 1)), "picker": np.zeros(P, np.int64)}, None, 60.0)
    with pytest.raises(ValueError, match="future orders: a line outside the item locations"):
        native.play(state, {"agv": np.zeros(V, np.int64), "picker": np.zeros(P, np.int64)},
                    future_orders([np.array([0])], [np.array([1])]), 60.0)
    moving = PTGEnv(load_layout(TINY))   # a few steps in, so that events are pending
    b = moving.reset(seed=0)
    cn = RolloutCN(candidates=1)
    cn.reset(moving, 0)
    for _ in range(3):
        b = moving.step(cn.act(b.obs, b.mask))
    fields = cn._native.snapshot_fields(moving)
    assert len(fields["heap_t"]) > 0
    native.model.snapshot(fields)   # as it is, it passes
    fields["heap_agent"] = np.full(len(fields["heap_t"]), 99, np.int32)   # no such agent
    with pytest.raises(ValueError, match="an event of an unknown kind or agent"):
        native.model.snapshot(fields)
    fields = native.snapshot_fields(env)
    fields["order_locs"] = np.zeros_like(fields["order_locs"])   # delivery points are no order lines
    with pytest.raises(ValueError, match="an order line outside the item locations"):
        native.model.snapshot(fields)
    with pytest.raises(ValueError, match="missing field heap_t"):
        native.model.snapshot({"t": 0.0, "seq": 0, "steps": 0})
    other = PTGEnv(load_layout("ptg/small"))
    other.reset(seed=0)
    with pytest.raises(ValueError, match="the same layout"):
        native.snapshot(other)


@pytest.mark.parametrize("name", ["small", "normal", "aisles", "replenished"])
def test_tries_against_many_futures_are_the_single_tries(name):
    """play_many (one C++ call, its tries shared among threads) ends every try as play does, for any thread
    count; with replenishment it plays them one by one, each from its own copy of the generator."""
    env = ENVS[name]()
    cn = RolloutCN(candidates=1)
    batch = env.reset(seed=4)
    cn.reset(env, 4)
    native = NativeTries(env, cn.weight)
    rng = np.random.default_rng(8)
    checked = mattered = 0
    while not batch.done and checked < 6:
        actions = cn.act(batch.obs, batch.mask)
        left = env.sim.n_orders - env.sim.next_order
        if env.steps % 5 == 0 and left > 0:
            draws = [env.sampler.sample_given_flat(env.item_weights, left, rng) for _ in range(5)]
            futures = [None, *draws, future_orders([], [])]
            lines = max([sum(map(len, env.sim.orders_locs[env.sim.next_order:]))] + [len(f[1]) for f in draws])
            snap = native.snapshot(env, future_lines=lines)
            one_by_one = np.array([native.play(snap, actions, f, 400.0) for f in futures])
            for threads in (1, 2, 0):
                assert np.array_equal(native.play_many(snap, actions, futures, 400.0, threads), one_by_one)
            mattered += len({tuple(r) for r in one_by_one}) > 1
            checked += 1
        batch = env.step(actions)
    assert checked == 6 and mattered > 0   # the futures changed some tries: they are not all one copy


def test_planner_threads_do_not_change_its_moves():
    runs = [planner_episode(ENVS["aisles"](), RolloutCN(horizon_s=60.0, candidates=2, future_orders="resampled",
                                                        future_samples=6, depart_z=1.0, threads=threads), 5)
            for threads in (1, 2)]
    assert np.array_equal(runs[0][0], runs[1][0]) and runs[0][1:] == runs[1][1:] and runs[0][2] > 0
    with pytest.raises(ValueError, match="threads .* must be >= 0, got -1"):
        RolloutCN(threads=-1)


def test_many_tries_refuse_a_malformed_future():
    env, native, actions = first_decision(PTGEnv(load_layout(TINY)))
    snap = native.snapshot(env)
    with pytest.raises(ValueError, match="each future must be \\(offsets, locations, units\\) or None"):
        native.play_many(snap, actions, [None, (np.zeros(1, np.int64), np.zeros(0, np.int32))], 60.0)
