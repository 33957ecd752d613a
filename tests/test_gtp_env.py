"""GTP env on the shipped layouts: sizes, seeds, whole-episode determinism, CTA vs random."""

import hashlib

import numpy as np
import pytest

from warehouse.compile import load_layout
from warehouse.envs.gtp.env import GtpEnv
from warehouse.envs.registry import make, make_env
from warehouse.heuristics import make_policy

TINY = "tests/data/layouts/valid/gtp_tiny.json"


@pytest.fixture(scope="module")
def small():
    return load_layout("gtp/small")


@pytest.fixture(scope="module")
def large():
    return load_layout("gtp/large")


def test_sizes_match_tarware(small, large):
    for layout, agv_dim, pick_dim, n_act, g_dim in ((small, 371, 72, 171, 392), (large, 983, 126, 463, 1022)):
        env = GtpEnv(layout)
        assert env.obs_dim == {"agv": agv_dim, "picker": pick_dim}
        assert env.n_actions == {"agv": n_act, "picker": n_act}
        b = env.reset(seed=0)
        assert b.obs["agv"].shape == (env.n_agents["agv"], agv_dim) and b.obs["agv"].dtype == np.float32
        assert b.mask["picker"].shape == (env.n_agents["picker"], n_act) and b.mask["picker"].dtype == np.int8
        assert env.state().shape == (g_dim,)
        assert env.manager_obs().shape == (env.manager_obs_dim,)
        n = sum(env.n_agents.values())
        assert env.manager_obs_dim == 4 * n + 3 * env.n_agents["agv"] + 2 * layout.n_items
        genv = GtpEnv(layout, observation="global")
        assert genv.obs_dim == {"agv": g_dim, "picker": g_dim}


def test_action_zone(small):
    env = GtpEnv(small)
    z = env.action_zone["agv"]
    assert z[0] == -1 and z.dtype == np.int32
    assert (z[1:1 + env.n_delivery] == env.n_zones).all()
    assert set(z[1 + env.n_delivery:].tolist()) == set(range(env.n_zones))
    assert np.bincount(z[1 + env.n_delivery:]).tolist() == [16] * 10


def test_observation_content(small):
    env = GtpEnv(small)
    b = env.reset(seed=3)
    core = env.core
    C = env.grid_shape[1]
    r, c = divmod(core.pos[0], C)
    assert b.obs["agv"][0, :7].tolist() == [0, 0, 0, r, c, 0, 0]
    racks = b.obs["agv"][0, -2 * env.n_items:].reshape(-1, 2)
    assert racks[:, 0].sum() == env.n_items and racks[:, 1].sum() == env.params.request_queue
    assert (b.obs["agv"][:, -2 * env.n_items:] == b.obs["agv"][0, -2 * env.n_items:]).all()
    # picker 0 sees itself first (4 values), then every AGV's 7 values
    pr, pc = divmod(core.pos[env.n_agents["agv"]], C)
    assert b.obs["picker"][0, :4].tolist() == [pr, pc, 0, 0]
    r1, c1 = divmod(core.pos[1], C)
    assert b.obs["picker"][0, 4 + 7 + 3:4 + 7 + 5].tolist() == [r1, c1]


def _rollout(env, policy, seed, steps=None, policy_seed=None):
    h = hashlib.sha256()
    b = env.reset(seed=seed)
    policy.reset(env, seed=seed if policy_seed is None else policy_seed)
    n = 0
    while not b.done and (steps is None or n < steps):
        a = policy.act(b.obs, b.mask)
        b = env.step(a)
        n += 1
        for k in env.kinds:
            h.update(b.obs[k].tobytes()); h.update(b.mask[k].tobytes()); h.update(b.reward[k].tobytes())
    return h.hexdigest(), env.episode_stats()


def test_whole_episode_determinism():
    env = make_env(TINY)
    other = make_env(TINY)
    for name in ("random", "cta"):
        a = _rollout(env, make_policy(name), seed=5)
        b = _rollout(other, make_policy(name), seed=5)
        c = _rollout(env, make_policy(name), seed=6)
        assert a == b
        assert a[0] != c[0]
        assert a[1]["steps"] == env.params.max_steps


def test_seed_contract_unseeded_resets_continue_the_generator():
    env, twin = make_env(TINY), make_env(TINY)
    env.reset(seed=11); twin.reset(seed=11)
    x = [_rollout(env, make_policy("random"), seed=None, steps=30, policy_seed=1)[0] for _ in range(2)]
    y = [_rollout(twin, make_policy("random"), seed=None, steps=30, policy_seed=1)[0] for _ in range(2)]
    assert x == y and x[0] != x[1]


def test_ptg_layout_is_rejected():
    ptg = load_layout("tests/data/layouts/valid/ptg_tiny.json")
    with pytest.raises(ValueError, match="paradigm 'ptg'"):
        GtpEnv(ptg)


def test_render_modes():
    env = make("gtp-small-v0")
    env.reset(seed=0)
    frame = env.render("rgb_array")
    R, C = env.grid_shape
    assert frame.shape == (R * 12, C * 12, 3) and frame.dtype == np.uint8
    text = env.render("ansi")
    assert len(text.splitlines()) == R + 1 and all(len(line) == C for line in text.splitlines()[:R])
    with pytest.raises(ValueError):
        env.render("human")


def test_cta_well_above_random(small):
    env = GtpEnv(small)
    rates = {}
    for name in ("cta", "random"):
        r = []
        for seed in range(4):
            _rollout(env, make_policy(name), seed=seed)
            r.append(env.pick_rate())
        rates[name] = np.mean(r)
    # 100-episode means: CTA 53.7, random 36.9 lines/h (benchmarks/results/gtp_cta_fidelity.txt)
    assert rates["cta"] > rates["random"] + 8 and rates["cta"] > 45


def test_manager_obs_content(small):
    env = GtpEnv(small)
    b = env.reset(seed=2)
    cta = make_policy("cta")
    cta.reset(env, seed=2)
    for _ in range(20):
        b = env.step(cta.act(b.obs, b.mask))
    assert env.core.target[0] >= 0
    m = env.manager_obs()
    n, na = sum(env.n_agents.values()), env.n_agents["agv"]
    own = b.obs["agv"][0]
    assert m[0:4].tolist() == own[3:7].tolist()                 # AGV 0 (row, col, target)
    assert m[4 * n:4 * n + 3].tolist() == own[0:3].tolist()     # AGV 0 status
    assert (m[4 * n + 3 * na:] == own[-2 * env.n_items:]).all()  # racks
    rows = env._obs.field_table(na, n - na, env.n_items)
    assert sum(r[2] for r in rows if r[0] == "manager") == env.manager_obs_dim
    assert sum(r[2] for r in rows if r[0] == "agv") == env.obs_dim["agv"]
    assert sum(r[2] for r in rows if r[0] == "picker") == env.obs_dim["picker"]
