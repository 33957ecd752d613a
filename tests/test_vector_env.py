"""Vector env: N copies in lockstep, in-process and in subprocesses, match N single envs."""

import functools

import numpy as np

from warehouse.envs.registry import make_env
from warehouse.envs.vector import VectorEnv
from warehouse.heuristics.random_policy import RandomPolicy

TINY = "tests/data/layouts/valid/gtp_tiny.json"
make_tiny = functools.partial(make_env, TINY, max_steps=25)


def _drive(venv_or_envs, steps, n):
    rng = np.random.default_rng(0)
    pol = RandomPolicy()
    pol._rng = rng
    out = []
    if isinstance(venv_or_envs, VectorEnv):
        b = venv_or_envs.reset(seed=100)
        for _ in range(steps):
            acts = {k: np.stack([pol.act({}, {k: b.mask[k][i]})[k] for i in range(n)]) for k in b.mask}
            b = venv_or_envs.step(acts)
            out.append((b.obs["agv"].copy(), b.reward["picker"].copy(), b.done.copy(), b.mask["picker"].copy()))
        return out
    envs = venv_or_envs
    bs = [e.reset(seed=100 + i) for i, e in enumerate(envs)]
    for _ in range(steps):
        acts = {k: np.stack([pol.act({}, {k: bs[i].mask[k]})[k]
                             for i in range(n)]) for k in bs[0].mask}
        new = []
        for i, e in enumerate(envs):
            b = e.step({k: acts[k][i] for k in acts})
            if b.done:
                r = e.reset(None)
                b.obs, b.mask = r.obs, r.mask
            new.append(b)
        bs = new
        out.append((np.stack([b.obs["agv"] for b in bs]), np.stack([b.reward["picker"] for b in bs]),
                    np.array([b.done for b in bs]), np.stack([b.mask["picker"] for b in bs])))
    return out


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            np.testing.assert_array_equal(u, v)


def test_vector_matches_single_envs_inproc_and_subprocess():
    n, steps = 3, 60  # crosses two auto-resets (25-step episodes)
    singles = _drive([make_tiny() for _ in range(n)], steps, n)
    with VectorEnv(make_tiny, n) as venv:
        assert venv.obs_dim["agv"] == make_tiny().obs_dim["agv"]
        inproc = _drive(venv, steps, n)
    with VectorEnv(make_tiny, n, workers="subprocess") as venv:
        sub = _drive(venv, steps, n)
        assert venv.manager_obs().shape == (n, venv.manager_obs_dim)
    _same(singles, inproc)
    _same(inproc, sub)
    assert any(x[2].any() for x in inproc)


def test_final_info_on_autoreset():
    with VectorEnv(make_tiny, 2) as venv:
        venv.reset(seed=0)
        zero = {k: np.zeros((2, venv.n_agents[k]), dtype=np.int64) for k in venv.kinds}
        for _ in range(25):
            b = venv.step(zero)
        assert b.done.all()
        assert b.info[0]["final"]["episode"]["steps"] == 25
        assert (b.deciding["agv"]).all()


def test_make_vector_from_id():
    from warehouse.envs.registry import make_vector
    with make_vector("gtp-small-v0", 2, workers="subprocess", max_steps=5) as venv:
        b = venv.reset(seed=1)
        assert b.obs["agv"].shape == (2, 8, 371) and b.mask["picker"].shape == (2, 4, 171)
        zero = {k: np.zeros((2, venv.n_agents[k]), dtype=np.int64) for k in venv.kinds}
        b = venv.step(zero)
        assert b.reward["agv"].shape == (2, 8) and not b.done.any()


def test_a_refused_action_names_its_env_and_leaves_the_vector_env_usable_after_reset():
    import pytest

    for workers in ("inproc", "subprocess"):
        with VectorEnv(make_tiny, 3, workers=workers) as venv:
            first = venv.reset(seed=4)
            zero = {k: np.zeros((3, venv.n_agents[k]), dtype=np.int64) for k in venv.kinds}
            bad = {k: a.copy() for k, a in zero.items()}
            bad["agv"][1, 0] = 10**6
            with pytest.raises(ValueError, match=r"^env 1: agv_0: action 1000000 out of range"):
                venv.step(bad)
            # env 0 stepped, env 1 did not: stepping on would pair steps of different times
            with pytest.raises(RuntimeError, match="out of step; call reset"):
                venv.step(zero)
            again = venv.reset(seed=4)   # the worker that refused is alive and answers
            assert all(np.array_equal(first.obs[k], again.obs[k]) for k in venv.kinds)
            assert venv.step(zero).reward["agv"].shape == (3, venv.n_agents["agv"])
