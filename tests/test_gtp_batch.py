"""GtpEnvBatch (K C++ envs stepped by one call) gives the episodes GtpEnv.step gives, bit for bit."""

import numpy as np
import pytest

from warehouse.compile import load_layout
from warehouse.envs.gtp import batch as gtp_batch
from warehouse.envs.gtp.env import GtpEnv
from warehouse.heuristics import make_policy

pytestmark = pytest.mark.skipif(gtp_batch.GtpBatch is None, reason="warehouse._core without GtpBatch")

K = 4


def _arrays(env, k):
    out = {}
    for kind in env.kinds:
        n = env.n_agents[kind]
        out[f"obs/{kind}"] = np.full((k, n, env.obs_dim[kind]), np.nan, np.float32)
        out[f"mask/{kind}"] = np.zeros((k, n, env.n_actions[kind]), np.bool_)
        out[f"deciding/{kind}"] = np.zeros((k, n), np.bool_)
        out[f"reward/{kind}"] = np.full((k, n), np.nan, np.float32)
    out["manager_obs"] = np.full((k, env.manager_obs_dim), np.nan, np.float32)
    return out


def _put(out, e, b, env):
    for kind in env.kinds:
        out[f"obs/{kind}"][e] = b.obs[kind]
        out[f"mask/{kind}"][e] = b.mask[kind] != 0
        out[f"deciding/{kind}"][e] = b.deciding[kind]
        out[f"reward/{kind}"][e] = b.reward[kind]
    out["manager_obs"][e] = env.manager_obs()


@pytest.mark.parametrize("layout,steps", [("gtp/small", 300), ("tests/data/layouts/valid/gtp_tiny.json", 200)])
def test_batch_matches_single_env_steps(layout, steps):
    L = load_layout(layout)
    ref = [GtpEnv(L, max_steps=steps) for _ in range(K)]
    bat = [GtpEnv(L, max_steps=steps) for _ in range(K)]
    ref_out, out = _arrays(ref[0], K), _arrays(bat[0], K)
    ref_pol, pol = [make_policy("cta") for _ in range(K)], [make_policy("cta") for _ in range(K)]
    for e in range(K):
        for envs, arrs, pols in ((ref, ref_out, ref_pol), (bat, out, pol)):
            _put(arrs, e, envs[e].reset(seed=10 + e), envs[e])
            pols[e].reset(envs[e], seed=10 + e)
    batch = gtp_batch.GtpEnvBatch(bat, out, manager_obs=True)
    done, pick_rate = np.zeros(K, np.bool_), np.zeros(K)
    ref_done = np.zeros(K, np.bool_)
    deliveries = 0
    for t in range(2 * steps):            # sitting out steps, an env needs more than `steps` to finish
        active = ~ref_done
        if t % 3 == 0:
            active[t % K] = False           # envs sit out steps, as the trainer's finished envs do
        actions = {k: np.zeros((K, ref[0].n_agents[k]), np.int64) for k in ref[0].kinds}
        for e in np.flatnonzero(active):
            a = ref_pol[e].act({k: ref_out[f"obs/{k}"][e] for k in ref[0].kinds},
                               {k: ref_out[f"mask/{k}"][e] for k in ref[0].kinds})
            b = pol[e].act({k: out[f"obs/{k}"][e] for k in ref[0].kinds},
                           {k: out[f"mask/{k}"][e] for k in ref[0].kinds})
            for k in a:
                np.testing.assert_array_equal(a[k], b[k])
                actions[k][e] = a[k]
            step = ref[e].step(a)
            _put(ref_out, e, step, ref[e])
            ref_done[e] = step.done
            deliveries += step.info["deliveries"]
        batch.step(actions, active, done, pick_rate)
        for name in out:
            np.testing.assert_array_equal(out[name], ref_out[name], err_msg=f"{name} after step {t}")
        np.testing.assert_array_equal(done, ref_done)
        for r, b in zip(ref, bat):
            np.testing.assert_array_equal(r.state(), b.state())
            np.testing.assert_array_equal(r.empty_racks(), b.empty_racks())
        if ref_done.all():
            break
    assert ref_done.all() and deliveries > 0
    for e in range(K):
        assert bat[e].episode_stats() == ref[e].episode_stats()
        assert pick_rate[e] == ref[e].pick_rate()


def test_bad_action_names_env_and_agent_and_moves_no_env():
    L = load_layout("gtp/small")
    envs = [GtpEnv(L) for _ in range(3)]
    out = _arrays(envs[0], 3)
    for e, env in enumerate(envs):
        _put(out, e, env.reset(seed=e), env)
    batch = gtp_batch.GtpEnvBatch(envs, out, manager_obs=False)
    before = [(list(env._kernel.pos), env.steps) for env in envs]
    actions = {k: np.zeros((3, envs[0].n_agents[k]), np.int64) for k in envs[0].kinds}
    actions["agv"][:, 0] = 1          # env 0 would move ...
    actions["picker"][2, 1] = envs[0].n_actions["picker"]   # ... but env 2's picker_1 is out of range
    with pytest.raises(ValueError, match=r"env 2, picker_1: action \d+ out of range"):
        batch.step(actions, np.ones(3, np.bool_), np.zeros(3, np.bool_), np.zeros(3))
    assert [(list(env._kernel.pos), env.steps) for env in envs] == before


def test_batch_refuses_mixed_envs():
    L = load_layout("gtp/small")
    envs = [GtpEnv(L), GtpEnv(L, backend="python")]
    assert not gtp_batch.GtpEnvBatch.supports(envs)
    with pytest.raises(ValueError, match="C\\+\\+-backed GtpEnvs of one shape"):
        gtp_batch.GtpEnvBatch(envs, _arrays(envs[0], 2), manager_obs=False)
