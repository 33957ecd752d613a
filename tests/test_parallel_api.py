"""PettingZoo face: the official parallel API test on every shipped GTP layout."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from warehouse.envs.registry import make_parallel

LAYOUTS = ["gtp/small", "gtp/large", "layouts/examples/gtp-wide-highways.json",
           "tests/data/layouts/valid/gtp_tiny.json"]


@pytest.mark.parametrize("layout", LAYOUTS)
def test_parallel_api(layout):
    env = make_parallel(layout, max_steps=40)
    parallel_api_test(env, num_cycles=100)


def test_spaces_and_infos():
    env = make_parallel("gtp-small-v0", max_steps=3)
    obs, infos = env.reset(seed=0)
    assert env.possible_agents[:2] == ["agv_0", "agv_1"] and env.possible_agents[-1] == "picker_3"
    for agent in env.possible_agents:
        assert env.observation_space(agent).contains(obs[agent])
        assert obs[agent]["action_mask"][0] == 1
    assert obs["agv_0"]["observation"].shape == (371,) and obs["picker_0"]["observation"].shape == (72,)
    assert env.state().shape == env.state_space.shape
    for _ in range(3):
        obs, _rew, term, trunc, infos = env.step({})
    assert all(trunc.values()) and not any(term.values()) and env.agents == []
    info = infos["agv_0"]
    for key in ("deliveries", "clashes", "stucks", "agv_dist", "agv_idle", "picker_idle", "pick_rate"):
        assert key in info
    assert info["episode"]["steps"] == 3


def test_bad_agent_or_action():
    env = make_parallel("gtp-small-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="unknown agent"):
        env.step({"robot_9": 0})
    with pytest.raises(ValueError, match="agv_2: action 999"):
        env.step({"agv_2": 999})
    for bad in (1.5, "x", None, True, [1, 2]):  # int() would truncate 1.5 and turn True into 1
        with pytest.raises(ValueError, match="agv_1: action must be"):
            env.step({"agv_1": bad})


def test_integral_actions_of_any_numeric_type_are_the_same_step():
    env = make_parallel("gtp-small-v0")
    first, _ = env.reset(seed=0)
    legal = int(np.flatnonzero(first["agv_0"]["action_mask"])[1])  # a real move, not the no-op
    steps = []
    for action in (0, legal, np.int32(legal), float(legal), np.array([legal])):
        env.reset(seed=0)
        obs, *_ = env.step({"agv_0": action})
        steps.append(obs["agv_0"]["observation"])
    assert not np.array_equal(steps[0], steps[1])
    for observation in steps[2:]:
        assert np.array_equal(observation, steps[1])


def test_render_rgb():
    env = make_parallel("gtp-small-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.ndim == 3


def test_reset_options_the_array_env_takes_reach_it():
    from warehouse.envs.parallel import ArrayParallelEnv
    from warehouse.envs.registry import make

    ptg = make("ptg-small-v0")
    face = ArrayParallelEnv(ptg)
    face.reset(seed=0, options={"orders": ([[10, 11]], [[1, 2]]), "other": 1})
    assert ptg.sim.n_orders == 1   # the scripted order, not the layout's sampled ones
    face.reset(seed=0)
    assert ptg.sim.n_orders > 1
