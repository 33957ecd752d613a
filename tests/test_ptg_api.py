"""PTG through the shared faces: registry, PettingZoo ParallelEnv, vector env, rendering."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse.envs.ptg.env import PTGEnv
from warehouse.envs.ptg.testing import aisle_ascii, ptg_from_ascii


def small_env(**kw):
    return PTGEnv(ptg_from_ascii(aisle_ascii(3, 4), n_agvs=4, n_pickers=2, levels=2, episode_orders=8), **kw)


def test_make_env_dispatches_on_paradigm():
    from warehouse.envs.registry import make, make_env
    env = make_env("tests/data/layouts/valid/ptg_tiny.json")
    assert isinstance(env, PTGEnv)
    env = make("ptg-medium-v0")
    assert env.n_agents == {"agv": 12, "picker": 6} and env.layout.n_items == 400


def test_parallel_api():
    from pettingzoo.test import parallel_api_test

    from warehouse.envs.parallel import ArrayParallelEnv
    parallel_api_test(ArrayParallelEnv(small_env(), name="ptg-test"), num_cycles=1000)


def test_pettingzoos_seed_test_passes_with_masked_actions_as_no_ops():
    # its test samples every action space without the masks, which PTG refuses by default
    import functools

    from pettingzoo.test import parallel_seed_test

    from warehouse.envs.parallel import ArrayParallelEnv
    parallel_seed_test(functools.partial(lambda: ArrayParallelEnv(small_env(masked_actions="noop"))), num_cycles=100)
    with pytest.raises(ValueError, match="masked_actions must be 'raise' or 'noop'"):
        small_env(masked_actions="ignore")


def test_masked_actions_as_no_ops_play_the_episode_their_legal_part_plays():
    """A whole episode of unmasked random actions under "noop" against the same actions with the masked-out
    ones replaced by the no-op under the default "raise": the same steps, rewards and clock, bit for bit."""
    noop, strict = small_env(masked_actions="noop"), small_env()
    rng = np.random.default_rng(5)
    a, b = noop.reset(seed=3), strict.reset(seed=3)
    made_noops = 0
    while not a.done:
        raw = {k: rng.integers(0, noop.n_actions[k], noop.n_agents[k]) for k in noop.kinds}
        # busy agents' masks hold the no-op only, and the env ignores their actions: zeroing them changes nothing
        kept = {k: np.where(np.take_along_axis(a.mask[k], raw[k][:, None], 1)[:, 0] == 1, raw[k], 0) for k in raw}
        given = {k: raw[k].copy() for k in raw}
        a, b = noop.step(given), strict.step(kept)
        assert all(np.array_equal(given[k], raw[k]) for k in raw)   # the caller's arrays are left as given
        made_noops += a.info["invalid_actions"]
        assert b.info["invalid_actions"] == 0
        for k in noop.kinds:
            assert np.array_equal(a.reward[k], b.reward[k]) and np.array_equal(a.obs[k], b.obs[k])
        assert a.info["time_s"] == b.info["time_s"] and a.done == b.done
    assert made_noops > 0 and noop.pick_rate() == strict.pick_rate()
    assert a.info["episode"]["invalid_actions"] == made_noops and b.info["episode"]["invalid_actions"] == 0


def test_parallel_face_state_and_masks():
    from warehouse.envs.parallel import ArrayParallelEnv
    pe = ArrayParallelEnv(small_env(), render_mode="ansi")
    obs, _infos = pe.reset(seed=0)
    assert set(obs) == {f"agv_{i}" for i in range(4)} | {"picker_0", "picker_1"}
    assert obs["agv_0"]["action_mask"].dtype == np.int8 and obs["agv_0"]["action_mask"][0] == 1
    assert pe.state().shape == (pe.env.manager_obs_dim,)
    assert "t=" in pe.render()


def test_vector_env_matches_single_envs():
    from warehouse.envs.vector import VectorEnv
    from warehouse.heuristics.pick_dont_move import PickDontMove
    venv = VectorEnv(small_env, 2)
    vb = venv.reset(seed=10)
    singles = [small_env(), small_env()]
    sb = [e.reset(seed=10 + i) for i, e in enumerate(singles)]
    for i in range(2):
        for k in ("agv", "picker"):
            assert np.array_equal(vb.obs[k][i], sb[i].obs[k])
            assert np.array_equal(vb.mask[k][i], sb[i].mask[k])
    # Step a few times with the PDM policy driven by the single envs' states.
    pols = [PickDontMove(), PickDontMove()]
    for p, e in zip(pols, singles):
        p.reset(e)
    for _ in range(20):
        acts = [p.act(b.obs, b.mask) for p, b in zip(pols, sb)]
        vb = venv.step({k: np.stack([a[k] for a in acts]) for k in ("agv", "picker")})
        sb = [e.step(a) if not b.done else b for e, a, b in zip(singles, acts, sb)]
        for i in range(2):
            if not sb[i].done:
                assert np.array_equal(vb.obs["picker"][i], sb[i].obs["picker"])
                assert vb.elapsed_s[i] == pytest.approx(sb[i].elapsed_s)


def test_rgb_ansi_and_gif(tmp_path):
    from warehouse.heuristics.follow_me import FollowMe
    from warehouse.render.episode import record_episode
    env = small_env()
    env.reset(seed=0)
    img = env.render("rgb_array")
    R, C = env.layout.grid_shape
    assert img.dtype == np.uint8 and img.shape[:2] == (R * 10, C * 10)
    assert "pick rate" in env.render("ansi")
    with pytest.raises(ValueError):
        env.render("human")
    info = record_episode(env, FollowMe(), 1, tmp_path / "run.gif", max_frames=30).info
    assert info["episode"]["orders"] == 8
    from PIL import Image
    with Image.open(tmp_path / "run.gif") as im:
        assert im.n_frames > 5


def test_action_zone_covers_every_action():
    env = small_env()
    for k in env.kinds:
        z = env.action_zone[k]
        assert z.shape == (env.n_actions[k],) and z[0] == -1
        assert set(np.unique(z[1:]).tolist()) <= set(range(env.n_zones + 1))


def test_parallel_face_terminates_a_finished_episode_and_truncates_a_capped_one():
    from warehouse.envs.parallel import ArrayParallelEnv
    from warehouse.heuristics import make_policy

    for cap, terminated in ((None, True), (5, False)):
        env = small_env(max_steps=cap)
        face = ArrayParallelEnv(env)
        face.reset(seed=0)
        policy = make_policy("fm", paradigm="ptg")
        policy.reset(env, seed=0)
        while face.agents:
            acts = policy.act(face._batch.obs, face._batch.mask)   # FM plays the array env's last batch
            _, _, terms, truncs, infos = face.step({f"{k}_{i}": acts[k][i] for k in env.kinds
                                                    for i in range(env.n_agents[k])})
        assert set(terms.values()) == {terminated} and set(truncs.values()) == {not terminated}
        assert infos["agv_0"]["episode"]["truncated"] is (not terminated)


def test_parallel_face_refuses_a_planners_non_observing_copy():
    from warehouse.envs.parallel import ArrayParallelEnv

    env = small_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="observing=False"):
        ArrayParallelEnv(env.clone(observing=False))
