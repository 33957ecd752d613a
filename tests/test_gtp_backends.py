"""The C++ kernel reproduces the Python reference dynamics step for step."""

import numpy as np
import pytest

from warehouse.compile import load_layout
from warehouse.compile.compiled import CellType
from warehouse.envs.gtp import fast
from warehouse.envs.gtp.env import GtpEnv
from warehouse.heuristics import make_policy

pytestmark = pytest.mark.skipif(not fast.available(), reason="warehouse._core without GtpKernel")


@pytest.mark.parametrize("layout,policy,steps,kw", [
    ("gtp/small", "random", 500, {}),
    ("gtp/small", "cta", 500, {}),
    ("gtp/large", "cta", 200, {"observation": "global"}),
    ("tests/data/layouts/valid/gtp_tiny.json", "random", 300, {"enforce_mask": False, "path_search": "optimal"}),
])
def test_cpp_matches_python(layout, policy, steps, kw):
    L = load_layout(layout)
    envs = [GtpEnv(L, backend=b, max_steps=steps, **kw) for b in ("python", "cpp")]
    pols = [make_policy(policy) for _ in envs]
    batches = [e.reset(seed=7) for e in envs]
    for e, p in zip(envs, pols):
        p.reset(e, seed=7)
    for t in range(steps + 1):
        a, b = batches
        for k in ("agv", "picker"):
            np.testing.assert_array_equal(a.obs[k], b.obs[k], err_msg=f"obs {k} step {t}")
            np.testing.assert_array_equal(a.mask[k], b.mask[k], err_msg=f"mask {k} step {t}")
            np.testing.assert_allclose(a.reward[k], b.reward[k], rtol=0, atol=1e-7, err_msg=f"reward step {t}")
            np.testing.assert_array_equal(a.deciding[k], b.deciding[k])
        assert {k: v for k, v in a.info.items()} == {k: v for k, v in b.info.items()}, t
        np.testing.assert_array_equal(envs[0].state(), envs[1].state())
        if a.done:
            break
        acts = [p.act(x.obs, x.mask) for p, x in zip(pols, batches)]
        for k in acts[0]:
            np.testing.assert_array_equal(acts[0][k], acts[1][k])
        batches = [e.step(x) for e, x in zip(envs, acts)]
    assert batches[0].done


def test_python_planner_fallback_matches_core():
    """The pure-Python turn-penalised first-reached A* picks the very paths of the core."""
    from warehouse.envs.gtp.planner import _GRID_PATHS, Planner, _astar_py
    if _GRID_PATHS is None:
        pytest.skip("no warehouse._core.grid_paths")
    for name in ("gtp/small", "layouts/examples/gtp-wide-highways.json"):
        layout = load_layout(name)
        planner, cols = Planner(layout), layout.grid_shape[1]
        rng = np.random.default_rng(0)
        for mode in (0, 2):
            passable = planner.passable[mode]
            cells = np.flatnonzero(passable.ravel())
            for _ in range(100):
                s, g = (int(x) for x in rng.choice(cells, 2))
                got, off = _GRID_PATHS(passable, np.array([divmod(s, cols)], dtype=np.int32),
                                       np.array([divmod(g, cols)], dtype=np.int32), True, True)
                assert _astar_py(passable, s, g, cols) == got[off[0]:off[1]].tolist()


@pytest.mark.parametrize("backend", ["python", "cpp"])
def test_a_picker_sent_to_a_delivery_cell_stays_idle(backend):
    # TA-RWARE's find_path bars pickers from the whole last row: a picker given a delivery cell (masked, so only
    # with enforce_mask off) finds no path and stays idle; ours walked beside it, waited and was counted stuck
    env = GtpEnv(load_layout("gtp/small"), backend=backend, enforce_mask=False)
    env.reset(seed=0)
    picker0 = env.n_agents["agv"]
    acts = {k: np.zeros(env.n_agents[k], np.int64) for k in ("agv", "picker")}
    acts["picker"][0] = 1   # delivery location 0
    env.step(acts)
    assert not env.core.busy[picker0] and env.core.target[picker0] == -1


def test_picker_plans_are_those_of_ta_rwares_grid_without_the_last_row():
    # plain A* ("optimal") planned 4.9% of picker paths otherwise on our grid, whose last row was open to pickers
    from warehouse import _core
    from warehouse.envs.gtp.planner import Planner
    from warehouse.envs.gtp.types import MODE_PICKER

    L = load_layout("gtp/small")
    rows, cols = L.grid_shape
    planner = Planner(L, path_search="optimal")
    ta_rware = (np.asarray(L.highway, bool) & (L.cell_type != CellType.DELIVERY)).astype(np.uint8)   # no goals
    ta_rware[-1, :] = 0
    assert np.array_equal(planner.passable[MODE_PICKER], ta_rware)
    racks = np.flatnonzero(~np.asarray(L.highway, bool).ravel())
    differ = 0
    for start in np.flatnonzero(ta_rware.ravel())[::3].tolist():
        for goal in racks[::17].tolist():
            grid = ta_rware.copy()
            grid.flat[goal] = 1
            cells, off = _core.grid_paths(grid, np.array([divmod(start, cols)], np.int32),
                                          np.array([divmod(goal, cols)], np.int32), False, False)
            differ += list(planner.plan(MODE_PICKER, start, goal)) != cells[off[0]:off[1]].tolist()[1:]
    assert differ == 0


@pytest.mark.parametrize("backend", ["python", "cpp"])
def test_on_a_grid_drawn_by_hand_a_picker_sent_to_a_goal_stays_idle_and_keeps_its_last_row(backend):
    # a drawn grid does not count its goals as highway: the goal check missed them (the picker walked beside the
    # goal and was counted stuck), and barring the last row left a rack reachable only through it unserved
    from warehouse.envs.gtp.testing import layout_from_ascii, set_state

    env = GtpEnv(layout_from_ascii(["......", ".xx...", "......", "gg...."], n_agvs=1, n_pickers=1,
                                   request_queue=1, max_steps=100), backend=backend, enforce_mask=False)
    env.reset(seed=0)
    set_state(env, agvs=[(1, 5, 0)], pickers=[(0, 3, 3)], requests=[0])
    env.step({"agv": np.zeros(1, np.int64), "picker": np.array([1])})   # delivery location 0
    assert not env.core.busy[1] and env.core.target[1] == -1
    env = GtpEnv(layout_from_ascii(["#####", "#x#..", "g...."], n_agvs=1, n_pickers=1, request_queue=1,
                                   max_steps=60), backend=backend)
    b = env.reset(seed=0)
    set_state(env, agvs=[(2, 4, 3)], pickers=[(1, 4, 3)], requests=[0])
    rack = env.n_delivery + 1
    assert env.path_length(1, env.n_delivery) > 0   # the picker's way to the rack runs through the last row
    for t in range(60):
        picker = rack if b.mask["picker"][0][rack] else 0
        b = env.step({"agv": np.array([rack if t == 0 else 0]), "picker": np.array([picker])})
        if b.done:
            break
    assert env.episode_stats()["loads"] >= 1


def test_a_grid_built_in_code_with_a_rack_no_picker_can_reach_is_refused():
    # the mask offered the rack, the picker's plan was empty and it stayed idle without a word (layout files are
    # refused this when compiled: unreachable-location)
    from warehouse.envs.gtp.testing import layout_from_ascii

    with pytest.raises(ValueError, match=r"2 rack cell\(s\) touch no cell a picker may walk on \(first: row 1, col 0\)"):
        GtpEnv(layout_from_ascii(["g....", "xx...", "xx..."], n_agvs=1, n_pickers=1, request_queue=1))
    GtpEnv(layout_from_ascii(["g....", "xx...", "xx..."], n_agvs=1, n_pickers=0, request_queue=1))   # AGVs alone
