"""Hand-built GTP scenarios with exact outcomes (TA-RWARE semantics)."""

import numpy as np
import pytest

from warehouse.envs.gtp import fast
from warehouse.envs.gtp.env import GtpEnv
from warehouse.envs.gtp.testing import item_at, layout_from_ascii, set_state

BACKENDS = ["python"] + (["cpp"] if fast.available() else [])


@pytest.fixture(params=BACKENDS)
def backend(request):
    return request.param

UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3

# 4 x 6: racks (1,1) item 0, (1,2) item 1; deliveries (3,0) loc 0, (3,1) loc 1.
L1 = ["......",
      ".xx...",
      "......",
      "gg...."]


def env_l1(backend, n_agvs=1, n_pickers=1, **kw):
    layout = layout_from_ascii(L1, n_agvs=n_agvs, n_pickers=n_pickers, request_queue=1, max_steps=100)
    env = GtpEnv(layout, backend=backend, **kw)
    env.reset(seed=0)
    return env


def act(env, agv=(), picker=()):
    a = np.zeros(env.n_agents["agv"], dtype=np.int64)
    a[: len(agv)] = agv
    p = np.zeros(env.n_agents["picker"], dtype=np.int64)
    p[: len(picker)] = picker
    return env.step({"agv": a, "picker": p})


def rc(env, i):
    return divmod(env.core.pos[i], env.grid_shape[1])


def test_location_order_and_items(backend):
    env = env_l1(backend)
    assert env.n_delivery == 2 and env.n_items == 2
    assert item_at(env, 1, 1) == 0 and item_at(env, 1, 2) == 1
    assert env.n_actions == {"agv": 5, "picker": 5}
    assert env.action_zone["agv"].tolist() == [-1, 1, 1, 0, 0]


def test_turn_costs_a_step(backend):
    env = env_l1(backend)
    set_state(env, agvs=[(1, 4, UP)], pickers=[(3, 5, UP)], requests=[0])
    act(env, agv=[3])                       # go to item 0 at (1,1): first turn left
    assert rc(env, 0) == (1, 4) and env.core.head[0] == LEFT
    act(env)
    assert rc(env, 0) == (1, 3)
    act(env)
    act(env)
    assert rc(env, 0) == (1, 1)


def test_load_needs_a_picker_on_the_cell(backend):
    env = env_l1(backend)
    set_state(env, agvs=[(1, 5, LEFT)], pickers=[(0, 3, LEFT)], requests=[0])
    b = act(env, agv=[3], picker=[3])       # picker's target not valid yet: no AGV targets it
    assert b.info["invalid_actions"] == 1 and b.deciding["picker"][0]
    b = act(env, picker=[3])                # now the AGV targets item 0: the picker accepts it
    assert b.info["invalid_actions"] == 0 and not b.deciding["picker"][0]
    act(env)                                # step 3: picker next to the rack cell (0,1)
    act(env)                                # step 4: AGV arrives at (1,1); picker waited for it
    assert rc(env, 0) == (1, 1) and rc(env, 1) == (0, 1)
    act(env)                                # step 5: AGV toggles; picker turns to face the cell
    assert rc(env, 1) == (0, 1) and env.core.head[1] == DOWN
    b = act(env)                            # step 6: picker steps onto the rack cell: no load yet
    assert rc(env, 1) == (1, 1) and env.core.carrying[0] == -1
    b = act(env)                            # step 7: picker there since the step's start: load
    assert env.core.carrying[0] == 0
    assert b.reward["picker"][0] == pytest.approx(0.099)
    assert b.reward["agv"][0] == pytest.approx(-0.001)
    assert b.deciding["agv"][0]


def test_adjacent_picker_steps_on_at_once_and_agv_joins_it(backend):
    env = env_l1(backend)
    set_state(env, agvs=[(1, 4, LEFT)], pickers=[(0, 1, DOWN)], requests=[0])
    act(env, agv=[3])
    act(env, picker=[3])                    # a fresh one-cell path is taken at once
    assert rc(env, 1) == (1, 1)
    act(env)                                # the AGV may enter a rack cell holding a picker
    assert rc(env, 0) == (1, 1) and env.core.carrying[0] == -1
    act(env)
    assert env.core.carrying[0] == 0


def test_no_picker_no_load(backend):
    env = env_l1(backend)
    set_state(env, agvs=[(1, 2, LEFT)], pickers=[(3, 5, UP)], requests=[0])
    act(env, agv=[3])
    for _ in range(30):
        b = act(env)
    assert env.core.carrying[0] == -1 and not b.deciding["agv"][0]  # still waiting to load


@pytest.mark.parametrize("lag", [True, False])
def test_delivery_counts_once_and_refills_queue(backend, lag):
    env = env_l1(backend, delivery_lag=lag)
    set_state(env, agvs=[(2, 0, DOWN)], pickers=[(0, 5, UP)], requests=[0], carrying={0: 0})
    b = act(env, agv=[1])                   # onto delivery (3,0)
    assert rc(env, 0) == (3, 0)
    if lag:                                 # TA-RWARE: registered in the step after arrival
        assert b.info["deliveries"] == 0
        b = act(env)
    assert b.info["deliveries"] == 1
    assert b.reward["agv"][0] == pytest.approx(0.999)
    assert env.core.requests == [1]         # the only shelf neither requested nor carried
    total = 1
    for _ in range(5 if lag else 6):
        b = act(env)
        total += b.info["deliveries"]
    assert total == 1 and env.episode_stats()["deliveries"] == 1
    assert env.pick_rate() == pytest.approx(1 * 3600 / (5 * 7))


def test_head_on_swap_does_not_move_and_counts_one_clash(backend):
    layout = layout_from_ascii(["x......g", "........"], n_agvs=2, n_pickers=0, request_queue=1)
    env = GtpEnv(layout, enforce_mask=False, backend=backend)
    env.reset(seed=0)
    set_state(env, agvs=[(0, 2, RIGHT), (0, 3, LEFT)], requests=[0])
    b = env.step({"agv": np.array([1, 2]), "picker": np.zeros(0, dtype=np.int64)})
    assert rc(env, 0) == (0, 2) and rc(env, 1) == (0, 3)
    assert b.info["clashes"] == 1
    for _ in range(20):
        env.step({"agv": np.array([0, 0]), "picker": np.zeros(0, dtype=np.int64)})
    assert rc(env, 0) == (0, 7) and rc(env, 1) == (0, 0)    # they got past each other


def test_chain_follower_waits_a_step(backend):
    # TA-RWARE never lets an agent enter a cell occupied at the start of the step.
    layout = layout_from_ascii(["x......g"], n_agvs=2, n_pickers=0, request_queue=1)
    env = GtpEnv(layout, enforce_mask=False, backend=backend)
    env.reset(seed=0)
    set_state(env, agvs=[(0, 3, RIGHT), (0, 2, RIGHT)], requests=[0])
    env.step({"agv": np.array([1, 1]), "picker": np.zeros(0, dtype=np.int64)})
    assert rc(env, 0) == (0, 4) and rc(env, 1) == (0, 2)
    env.step({"agv": np.array([0, 0]), "picker": np.zeros(0, dtype=np.int64)})
    assert rc(env, 0) == (0, 5) and rc(env, 1) == (0, 3)


def test_cycle_of_four_moves_together():
    backend = "python"  # pokes the Python core's paths directly
    layout = layout_from_ascii(["....", "....", "...x", "g..."], n_agvs=4, n_pickers=0, request_queue=1)
    env = GtpEnv(layout, enforce_mask=False, backend=backend)
    env.reset(seed=0)
    core = env.core
    # a 2x2 ring at rows 0-1, cols 0-1, each agent facing the next cell clockwise
    set_state(env, agvs=[(0, 0, RIGHT), (0, 1, DOWN), (1, 1, LEFT), (1, 0, UP)], requests=[0])
    C = env.grid_shape[1]
    for i, nxt in enumerate([(0, 1), (1, 1), (1, 0), (0, 0)]):
        core.busy[i] = True
        core.path[i] = [3 * C, nxt[0] * C + nxt[1]]  # reversed: next cell last
        core.target[i] = 0
    env.step({"agv": np.zeros(4, dtype=np.int64), "picker": np.zeros(0, dtype=np.int64)})
    # the clash rule still stops agents entering occupied cells, so a ring blocks in TA-RWARE
    assert [rc(env, i) for i in range(4)] == [(0, 0), (0, 1), (1, 1), (1, 0)]


def test_stuck_agent_released_at_threshold(backend):
    layout = layout_from_ascii(["g....x"], n_agvs=2, n_pickers=0, request_queue=1, column_length=3)
    env = GtpEnv(layout, enforce_mask=False, backend=backend)
    release = env.params.stuck_release
    assert release == 5 + 3 + 2
    env.reset(seed=0)
    set_state(env, agvs=[(0, 3, LEFT), (0, 2, LEFT)], requests=[0])
    none = np.zeros(0, dtype=np.int64)
    b = env.step({"agv": np.array([1, 0]), "picker": none})  # AGV 0 heads for the goal through AGV 1
    stucks = [b.info["stucks"]]
    busy = [not b.deciding["agv"][0]]
    for _ in range(release + 2):
        b = env.step({"agv": np.array([0, 0]), "picker": none})
        stucks.append(b.info["stucks"])
        busy.append(not b.deciding["agv"][0])
    # steps are 1-based: busy through step `release`, freed (and counted) at step release + 1
    assert busy[:release] == [True] * release
    assert busy[release] is False or busy[release] == False
    assert stucks.index(1) == release and sum(stucks) == 1
    assert rc(env, 0) == (0, 3)


def test_masks_follow_the_rules(backend):
    env = env_l1(backend, n_agvs=2, n_pickers=2)
    b = set_state(env, agvs=[(2, 4, UP), (2, 5, UP)], pickers=[(0, 4, UP), (0, 5, UP)],
                  requests=[0], carrying={1: 1})
    # AGV 0 empty-handed: only the rack holding the requested shelf (item 0 -> action 3)
    assert b.mask["agv"][0].tolist() == [1, 0, 0, 1, 0]
    # AGV 1 carrying: both deliveries and the free rack (item 1's, now empty -> action 4)
    assert b.mask["agv"][1].tolist() == [1, 1, 1, 0, 1]
    # pickers: only racks some AGV targets: none yet
    assert b.mask["picker"].tolist() == [[1, 0, 0, 0, 0]] * 2
    b = act(env, agv=[3, 0])
    assert b.mask["agv"][0].tolist() == [1, 0, 0, 0, 0]      # its own target is taken now
    assert b.mask["picker"].tolist() == [[1, 0, 0, 1, 0]] * 2
    b = act(env, picker=[3, 0])
    assert b.mask["picker"].tolist() == [[1, 0, 0, 0, 0]] * 2  # another picker serves it
    assert b.mask["agv"].dtype == np.int8 and (b.mask["agv"][:, 0] == 1).all()


def test_masked_action_is_a_noop(backend):
    env = env_l1(backend)
    b = set_state(env, agvs=[(2, 4, UP)], pickers=[(0, 4, UP)], requests=[0])
    before = (list(env.core.pos), list(env.core.head))
    b = act(env, agv=[1])                   # a delivery cell while empty-handed: masked
    assert b.info["invalid_actions"] == 1
    assert (list(env.core.pos), list(env.core.head)) == before and env.core.target[0] == -1
    b = env.step({"agv": np.array([1.0]), "picker": np.array([0.0])})  # integral floats take the careful path
    assert b.info["invalid_actions"] == 1 and env.core.target[0] == -1
    with pytest.raises(ValueError, match="integers"):
        env.step({"agv": np.array([1.5]), "picker": np.array([0])})


def test_bad_actions_raise_clear_errors(backend):
    env = env_l1(backend)
    with pytest.raises(ValueError, match=r"agv_0: action 9 out of range; valid actions are 0\.\.4"):
        act(env, agv=[9])
    with pytest.raises(ValueError, match=r"picker_0: action -1"):
        act(env, picker=[-1])
    with pytest.raises(ValueError, match="shape"):
        env.step({"agv": np.zeros(3, dtype=np.int64), "picker": np.zeros(1, dtype=np.int64)})
    with pytest.raises(ValueError, match="lack"):
        env.step({"agv": np.zeros(1, dtype=np.int64)})
