"""Env parameters and actions a user gets wrong are refused by name, before an episode runs on them."""
import warnings

import numpy as np
import pytest

from warehouse.envs.registry import make


@pytest.mark.parametrize("env_id, overrides, words", [
    ("ptg-small-v0", {"agv_speed": 0}, "agv_speed must be a finite number > 0"),   # was a ZeroDivisionError
    ("ptg-small-v0", {"agv_speed": -1}, "agv_speed must be a finite number > 0"),  # was a clock running backwards
    ("ptg-small-v0", {"agv_speed": float("inf")}, "agv_speed must be a finite number > 0"),   # instant travel
    ("ptg-small-v0", {"pick_s": -5}, "pick_s must be a finite number >= 0"),
    ("ptg-small-v0", {"pick_s": float("inf")}, "pick_s must be a finite number >= 0"),   # an infinite episode
    ("ptg-small-v0", {"depot_s": float("inf")}, "depot_s must be a finite number >= 0"),
    ("ptg-small-v0", {"max_time_s": 0}, "max_time_s must be a finite number > 0"),
    ("ptg-small-v0", {"noise_cv": 0.5}, "noise_cv=0.5 changes nothing while the pick-time noise is 'none'"),
    ("ptg-small-v0", {"n_orders": 20, "episode_orders": 30}, "n_orders and episode_orders both set"),
    ("ptg-small-v0", {"episode_orders": 0}, "episode_orders must be >= 1"),
    ("ptg-small-v0", {"n_orders": 0}, "n_orders must be an integer >= 1"),
    ("ptg-small-v0", {"agv_start": "anywhere"}, "agv_start must be 'depot' or 'random'"),
    ("ptg-small-v0", {"n_agvs": "3"}, r"n_agvs must be an integer, got '3' \(str\)"),
    ("ptg-small-v0", {"episode_orders": 2.5}, "episode_orders must be an integer"),
    ("ptg-small-v0", {"max_steps": 2.7}, "max_steps must be an integer"),   # int() made it 2
    ("ptg-small-v0", {"max_steps": "10"}, "max_steps must be an integer"),  # int() read the string
    ("ptg-small-v0", {"n_orders": "3"}, "n_orders must be an integer"),
    ("ptg-small-v0", {"n_orders": True}, "n_orders must be an integer"),
    ("gtp-small-v0", {"step_seconds": 0}, "step_seconds must be a finite number > 0"),
    ("gtp-small-v0", {"n_pickers": 0}, "n_pickers=0: .* no shelf would ever be delivered"),   # 0 lines/h
    ("gtp-small-v0", {"max_steps": 2.7}, "max_steps must be an integer"),   # int() made it 2
    ("gtp-small-v0", {"max_steps": "10"}, r"max_steps must be an integer, got '10' \(str\)"),
    ("gtp-small-v0", {"delivery_lag": "no"}, "delivery_lag must be true or false"),
    # "False" from --env was truthy: the option switched on
    ("gtp-small-v0", {"enforce_mask": "False"}, "enforce_mask must be true or false, got 'False'"),
    ("gtp-small-v0", {"loaded_agv_on_highway": "no"}, "loaded_agv_on_highway must be true or false"),
    # 0 lines/h episodes without a word
    ("gtp-small-v0", {"stuck_threshold": 0}, "stuck_threshold must be >= 1, got 0"),
    ("gtp-small-v0", {"column_length": -20}, "column_length must be >= 1, got -20"),
    ("gtp-small-v0", {"fixing_clash_steps": -4}, "fixing_clash_steps must be >= 0, got -4"),
    ("gtp-small-v0", {"step_seconds": float("inf")}, "step_seconds must be a finite number > 0"),
])
def test_bad_parameters_are_refused_by_name(env_id, overrides, words):
    with pytest.raises(ValueError, match=words):
        make(env_id, **overrides)


def test_an_unknown_gtp_parameter_lists_the_known_ones():
    with pytest.raises(TypeError, match=r"unknown GTP parameter\(s\): \['bogus'\]; known: .*max_steps"):
        make("gtp-small-v0", bogus=1)


def test_integral_numbers_are_taken_as_their_parameters_types():
    env = make("ptg-small-v0", n_agvs=3.0, agv_speed=2)
    assert (env.params.n_agvs, type(env.params.n_agvs), type(env.params.agv_speed)) == (3, int, float)


@pytest.mark.parametrize("orders, words", [
    (([], []), "at least one order"),
    (([[10, 11]], []), "two lists of the same length"),
    (([[10, 11]], [[1]]), "one unit count >= 1 per location"),
    (([[10, 11]], [[1, 0]]), "one unit count >= 1 per location"),
])
def test_bad_scripted_orders_are_refused(orders, words):
    env = make("ptg-small-v0")
    with pytest.raises(ValueError, match=words):
        env.reset(seed=0, orders=orders)


def test_boolean_actions_are_refused_on_gtp_as_on_ptg():
    for env_id in ("gtp-small-v0", "ptg-small-v0"):
        env = make(env_id)
        env.reset(seed=0)
        actions = {k: np.zeros(env.n_agents[k], dtype=bool) for k in env.kinds}
        actions["agv"][0] = True
        with pytest.raises(ValueError, match="int"):
            env.step(actions)


def _actions(env, first, dtype):
    actions = {k: np.zeros(env.n_agents[k], dtype=np.int64) for k in env.kinds}
    actions["agv"] = np.zeros(env.n_agents["agv"], dtype=dtype)
    actions["agv"][0] = first
    return actions


@pytest.mark.parametrize("env_id", ["gtp-small-v0", "ptg-small-v0"])
@pytest.mark.parametrize("first, dtype, words", [
    # GTP's int64 cast made it negative; both envs word the refusal alike
    (2**63, np.uint64, "agv_0: action 9223372036854775808 out of range; valid actions are 0..\\d+$"),
    (np.inf, np.float64, r"must be (integers|an int array)"),              # PTG cast it to -2**63, with a warning
    (np.nan, np.float64, r"must be (integers|an int array)"),
    (1e300, np.float64, "agv_0: action 1e\\+300 out of range"),
    (-3.0, np.float64, "agv_0: action -3 out of range"),
])
def test_actions_outside_the_int_range_are_named_as_given_without_numpy_warnings(env_id, first, dtype, words):
    env = make(env_id)
    env.reset(seed=0)
    before = env.state().copy()
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # a numpy cast or remainder warning fails the test
        with pytest.raises(ValueError, match=words):
            env.step(_actions(env, first, dtype))
    assert np.array_equal(env.state(), before)   # nothing moved


@pytest.mark.parametrize("env_id", ["gtp-small-v0", "ptg-small-v0"])
def test_actions_not_a_dict_or_naming_an_unknown_kind_are_refused(env_id):
    env = make(env_id)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions must be a dict kind -> int array, got ndarray"):
        env.step(np.zeros(sum(env.n_agents.values()), dtype=np.int64))   # was an IndexError
    actions = {**{k: np.zeros(env.n_agents[k], dtype=np.int64) for k in env.kinds}, "robot": np.zeros(2, np.int64)}
    with pytest.raises(ValueError, match=r"unknown kind\(s\) \['robot'\]; the kinds are \['agv', 'picker'\]"):
        env.step(actions)   # was taken, its actions unread


@pytest.mark.parametrize("env_id, read_outs", [
    ("ptg-small-v0", ("state", "pick_rate", "episode_summary", "manager_obs", "render")),
    ("gtp-small-v0", ("state", "pick_rate", "empty_racks", "manager_obs", "render")),
])
def test_read_outs_before_the_first_reset_say_to_reset(env_id, read_outs):
    env = make(env_id)
    for name in read_outs:   # AttributeErrors, TypeErrors and IndexErrors on arrays not built yet
        with pytest.raises(RuntimeError, match=r"no episode yet; call reset\(\) first"):
            getattr(env, name)()
    env.reset(seed=0)
    assert env.pick_rate() == 0.0 and env.state().ndim == 1


def test_render_modes_agree_between_the_paradigms():
    for env_id in ("gtp-small-v0", "ptg-small-v0"):
        with pytest.raises(ValueError, match="render_mode must be"):
            make(env_id, render_mode="human")   # GTP: refused at the first render(); PTG: an unknown parameter
        env = make(env_id)
        env.reset(seed=0)
        assert np.array_equal(env.render(None), env.render("rgb_array"))
        with pytest.raises(ValueError, match="rgb_array"):
            env.render("human")
        text = make(env_id, render_mode="ansi")
        text.reset(seed=0)
        assert isinstance(text.render(), str) and text.render() == text.render("ansi")


def test_a_registered_env_id_builds_its_layout_with_its_defaults():
    from warehouse.envs.registry import env_ids, register_env
    register_env("ptg-small-3agv-v0", "ptg/small", n_agvs=3)
    assert "ptg-small-3agv-v0" in env_ids()
    env = make("ptg-small-3agv-v0")
    assert env.layout.name == make("ptg-small-v0").layout.name and env.params.n_agvs == 3
