"""The rollout planner's tries in C++ (``warehouse._core.PtgRolloutModel``), for deterministic PTG episodes.

A try copies the env, steps a candidate joint action and plays CN for the horizon
(``RolloutCN._play_copy``). The native try does the same on arrays taken from the env once per
decision (``snapshot``) and returns the same lines and clock, bit for bit
(``tests/test_ptg_rollout_native.py``). It covers what the shipped PTG layouts use: no pick-time
noise and no replenishment, whose random draws only the Python env makes; ``unsupported_reason``
says why an env does not qualify, and the planner plays those in Python.
"""

from __future__ import annotations

import numpy as np

from warehouse.envs.ptg.params import IDLE_TICK_S
from warehouse.heuristics.nearest import location_metres

try:
    from warehouse._core import PtgRolloutModel  # type: ignore[attr-defined]
except ImportError:  # pragma: no cover - an install without the extension has no native tries
    PtgRolloutModel = None


def unsupported_reason(env) -> str | None:
    """Why ``env``'s episodes cannot be tried natively, or None when they can."""
    if PtgRolloutModel is None:
        return "the C++ extension warehouse._core is not built"
    p = env.params
    if p.noise != "none" and p.noise_cv > 0:
        return f"pick times are random (noise {p.noise}, cv {p.noise_cv})"
    if env.sampler.replenish_p > 0:
        return "locations are replenished at random"
    return None


def _csr(parts: list) -> tuple[np.ndarray, np.ndarray]:
    offsets = np.zeros(len(parts) + 1, np.int64)
    np.cumsum([len(x) for x in parts], out=offsets[1:])
    flat = np.concatenate(parts).astype(np.int32) if parts else np.zeros(0, np.int32)
    return offsets, flat


def future_orders(locs: list, units: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A draw of future orders (``OrderSampler.sample_given``'s lists) as (offsets, locations, units)."""
    offsets, flat_locs = _csr(list(locs))
    return offsets, flat_locs, _csr(list(units))[1]


class NativeTries:
    """Native tries on one env and its copies: the layout's model is built once, a snapshot per decision."""

    def __init__(self, env, weight: float) -> None:
        reason = unsupported_reason(env)
        if reason is not None:
            raise ValueError(f"native rollout tries need a deterministic PTG episode: {reason}")
        lay, p = env.layout, env.params
        self.layout = lay
        self.model = PtgRolloutModel(
            n_agvs=p.n_agvs, n_pickers=p.n_pickers, n_delivery=lay.n_delivery, from_m=location_metres(lay),
            agv_speed=p.agv_speed, picker_speed=p.picker_speed, pick_s=p.pick_s, pick_unit_s=p.pick_unit_s,
            depot_s=p.depot_s, max_time_s=p.max_time_s, idle_tick_s=IDLE_TICK_S,
            max_steps=-1 if env.max_steps is None else int(env.max_steps), cn_weight=float(weight))

    def snapshot(self, env):
        """The state of ``env``'s running episode, for every try of one decision."""
        return self.model.snapshot(self.snapshot_fields(env))

    def snapshot_fields(self, env) -> dict:
        """The arrays and numbers of ``env``'s running episode that a try reads, by name."""
        if env.layout is not self.layout:
            raise ValueError("snapshot() takes the env these tries were built for (the same layout)")
        sim = env.sim
        heap = sim.heap
        order_offsets, order_locs = _csr(list(sim.orders_locs))
        queue_offsets = np.zeros(sim.L + 1, np.int64)
        agents = []
        for loc in sorted(sim.queues):
            q = sim.queues[loc]
            queue_offsets[loc + 1] = len(q)
            agents.extend(q)
        np.cumsum(queue_offsets, out=queue_offsets)
        return {
            "t": float(sim.t), "seq": int(sim.seq), "steps": int(env.steps),
            "heap_t": np.array([e[0] for e in heap], np.float64), "heap_seq": np.array([e[1] for e in heap], np.int64),
            "heap_kind": np.array([e[2] for e in heap], np.int32), "heap_agent": np.array([e[3] for e in heap], np.int32),
            "order_offsets": order_offsets, "order_locs": order_locs, "order_units": _csr(list(sim.orders_units))[1],
            "release_t": sim.release_t, "next_order": int(sim.next_order), "orders_done": int(sim.orders_done),
            "lines_done": int(sim.lines_done), "cur": sim.cur, "tgt": sim.tgt, "agv_state": sim.agv_state,
            "agv_order": sim.agv_order, "agv_remaining": sim.agv_remaining, "agv_need": sim.agv_need,
            "agv_units": sim.agv_units, "agv_arrive_t": sim.agv_arrive_t, "pk_state": sim.pk_state,
            "pk_serving": sim.pk_serving, "loc_agv_count": sim.loc_agv_count, "loc_picker": sim.loc_picker,
            "queue_offsets": queue_offsets, "queue_agents": np.array(agents, np.int32), "agv_mask": sim.agv_mask,
            "pk_row": sim.pk_row, "n_pk_opts": int(sim.n_pk_opts)}

    def play(self, state, actions: dict[str, np.ndarray], future, horizon_s: float | None) -> tuple[float, float]:
        """(lines picked, -seconds) at the end of a try, as ``RolloutCN._play_copy`` returns them; ``future``:
        None (the real orders) or ``future_orders(...)``."""
        lines, t, _ = self.model.play(state, np.asarray(actions["agv"], np.int64), np.asarray(actions["picker"], np.int64),
                                      future, -1.0 if horizon_s is None else float(horizon_s))
        return float(lines), -float(t)
