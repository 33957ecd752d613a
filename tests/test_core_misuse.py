"""The C++ core's bindings refuse what their Python callers never pass, instead of reading or writing out of
bounds: each case was a segfault, a hang or an ASan report (a sanitizer build run over the bindings)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

core = pytest.importorskip("warehouse._core", reason="the C++ extension is not built")

I32, I64, U8 = np.int32, np.int64, np.uint8
PTG_TINY = Path(__file__).parent / "data" / "layouts" / "valid" / "ptg_tiny.json"


def gtp_kernel(**changes):
    """A 1 x 3 grid: a delivery cell, a highway cell, one rack; one AGV and one picker."""
    arguments = dict(
        rows=1, cols=3, free=np.ones(3, U8), loaded=np.ones(3, U8), picker=np.ones(3, U8),
        highway=np.array([1, 1, 0], U8), loc_cell=np.array([0, 2], I32), n_delivery=1, n_agvs=1, n_pickers=1,
        stuck_threshold=5, stuck_release=15, fixing_steps=4, turn_penalty=True, first_reached=True,
        delivery_lag=True, status_idx=np.array([0, 1, 2], I64), pos_idx=np.array([3, 4, 5, 6], I64),
        target_idx=np.array([7, 8, 9, 10], I64), rack_order=np.array([0], I64), rack_offset=11, source_size=13,
        gather_agv=np.array([0], I64), gather_picker=np.array([1], I64), obs_dim_agv=1, obs_dim_picker=1)
    return core.GtpKernel(**{**arguments, **changes})


def reset(kernel):
    kernel.reset(np.array([0, 1], I32), np.array([0, 0], I32), np.array([0], I32))


@pytest.mark.parametrize("call", [
    lambda k: k.step(np.zeros(1, I64), np.zeros(1, I64)),
    lambda k: k.deliverers(),
    lambda k: k.free_shelves(),
    lambda k: k.mode(0),
    lambda k: k.end_step(),
    lambda k: k.write_outputs(np.zeros(13, np.float32), np.zeros(1, np.float32), np.zeros(1, np.float32),
                              np.zeros(6, np.int8), np.zeros(2, np.float32), np.zeros(2, U8), np.zeros(1, U8)),
])
def test_a_gtp_kernel_read_before_its_first_reset_says_so(call):
    with pytest.raises(RuntimeError, match=r"no episode yet; call reset\(\) first"):
        call(gtp_kernel())


def test_gtp_kernel_indices_are_checked():
    k = gtp_kernel()
    reset(k)
    for agent in (-1, 2, 10**6):
        with pytest.raises(IndexError, match="GtpKernel.mode: agent"):
            k.mode(agent)
    ok = dict(cells=np.array([0, 1], I32), heads=np.array([0, 0], I32), reqs=np.array([0], I32),
              agvs=np.zeros(0, I32), items=np.zeros(0, I32))
    for name, bad, words in [("cells", np.array([0, 99], I32), "cell out of range"),
                             ("heads", np.array([0, 7], I32), "heading out of range"),
                             ("reqs", np.array([50], I32), "shelf out of range"),   # was a heap write
                             ("agvs", np.array([3], I32), "one carried item per carrying AGV")]:
        with pytest.raises(ValueError, match=words):
            k.set_state(*{**ok, name: bad}.values())
    with pytest.raises(ValueError, match="carrying AGV or item out of range"):
        k.set_state(*{**ok, "agvs": np.array([0], I32), "items": np.array([5], I32)}.values())
    with pytest.raises(ValueError, match="grid too large"):   # 65536 * 65536 wrapped to 0 cells
        gtp_kernel(rows=65536, cols=65536)


@pytest.mark.parametrize("active", [1, "x", [1], object()])
def test_gtp_batch_arguments_must_be_arrays(active):
    k = gtp_kernel()
    reset(k)
    batch = core.GtpBatch([k], [np.zeros(13, np.float32)], [np.zeros(1, U8)], np.array([], I64))
    with pytest.raises(ValueError, match="GtpBatch.step: active must be a numpy array, got"):
        batch.step(active, np.zeros(1, I64), np.zeros(1, I64), False, np.zeros(12, I64))


def test_gtp_batch_refuses_a_missing_kernel_and_outlives_its_callers_lists():
    with pytest.raises(ValueError, match=r"kernels\[0\] is not a GtpKernel"):
        core.GtpBatch([None], [np.zeros(13, np.float32)], [np.zeros(1, U8)], np.array([], I64))
    with pytest.raises(ValueError, match=r"sources\[e\] must be a numpy array, got list"):
        core.GtpBatch([gtp_kernel()], [[0.0] * 13], [np.zeros(1, U8)], np.array([], I64))
    k = gtp_kernel()
    reset(k)
    kernels, sources, empties = [k], [np.zeros(13, np.float32)], [np.zeros(1, U8)]
    batch = core.GtpBatch(kernels, sources, empties, np.array([], I64))
    kernels.clear(), sources.clear(), empties.clear()   # freed the buffers the batch writes (use after free)
    counters = np.zeros(12, I64)
    batch.step(np.ones(1, U8), np.zeros(1, I64), np.zeros(1, I64), False, counters)
    assert len(batch) == 1


@pytest.fixture
def ptg_snapshot():
    from warehouse.compile import load_layout
    from warehouse.envs.ptg.env import PTGEnv
    from warehouse.heuristics.rollout_native import NativeTries

    env = PTGEnv(load_layout(PTG_TINY))
    env.reset(seed=1)
    tries = NativeTries(env, 2.0)
    return env, tries, tries.snapshot_fields(env)


def test_a_ptg_snapshot_with_inconsistent_fields_is_refused(ptg_snapshot):
    env, tries, fields = ptg_snapshot
    V = env.params.n_agvs
    one_event = {"heap_seq": np.array([10**6], I64), "heap_agent": np.array([0], I32)}
    cases = [
        # an event at NaN: the event loop never reached it, with the GIL released (a hang Ctrl-C could not stop)
        ({**one_event, "heap_t": np.array([np.nan]), "heap_kind": np.array([4], I32)}, "not finite"),
        # a pick done by a picker serving no AGV indexed queues[-1]
        ({**one_event, "heap_t": np.array([fields["t"] + 1.0]), "heap_kind": np.array([2], I32),
          "pk_serving": np.full_like(fields["pk_serving"], -1),
          "tgt": np.where(np.arange(len(fields["tgt"])) == V, -1, fields["tgt"])}, "serving no queued AGV"),
    ]
    for change, words in cases:
        with pytest.raises(ValueError, match=words):
            tries.model.snapshot({**fields, **change})
    L = len(fields["loc_agv_count"])
    decreasing = np.zeros(L + 1, I64)
    decreasing[1] = 1000   # the first and last were all that was checked
    with pytest.raises(ValueError, match="queue_offsets must not decrease"):
        tries.model.snapshot({**fields, "queue_offsets": decreasing, "queue_agents": np.zeros(0, I32)})


def test_a_ptg_try_refuses_future_offsets_past_its_lines(ptg_snapshot):
    env, tries, fields = ptg_snapshot
    state = tries.model.snapshot(fields)
    nd = env.layout.n_delivery
    future = (np.array([0, 50, 2], I64), np.array([nd, nd], I32), np.array([1, 1], I32))   # read locs[2..49]
    with pytest.raises(ValueError, match="offsets must increase"):
        tries.model.play(state, [0] * env.params.n_agvs, [0] * env.params.n_pickers, future, 10.0)


def test_a_batch_with_an_env_never_reset_moves_no_env():
    # the check came from inside the stepping loop: env 0 had moved when env 1 refused
    ready, fresh = gtp_kernel(), gtp_kernel()
    reset(ready)
    batch = core.GtpBatch([ready, fresh], [np.zeros(13, np.float32)] * 2, [np.zeros(1, U8), np.zeros(1, U8)],
                          np.array([], I64))
    before = (list(ready.target), list(ready.req), list(ready.pos))
    with pytest.raises(RuntimeError, match="no episode yet"):
        batch.step(np.ones(2, U8), np.array([2, 2], I64), np.zeros(2, I64), False, np.zeros(24, I64))
    assert (list(ready.target), list(ready.req), list(ready.pos)) == before
