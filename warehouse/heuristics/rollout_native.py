"""The rollout planner's tries in C++ (``warehouse._core.PtgRolloutModel``).

A try copies the env, steps a candidate joint action and plays CN for the horizon
(``RolloutCN._play_copy``). The native try does the same on arrays taken from the env once per
decision (``snapshot``) and returns the same lines and clock, bit for bit
(``tests/test_ptg_rollout_native.py``). Its random draws are the env generator's own, from a copy
taken at the snapshot: random pick times alone are drawn there at once, the factor of every pick
a try could start, in the order the Python copy would draw them; with replenishment the two kinds
of draw interleave as the try plays, so each try asks its own copy of the generator for them one
at a time (slower: a Python call per draw).
"""

from __future__ import annotations

import copy

import numpy as np

from warehouse.envs.ptg.events import pick_factor, pick_time_is_random
from warehouse.envs.ptg.orders import flatten_orders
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
    return None


def pick_noise_kind(params) -> int:
    """PtgRolloutModel's ``pick_noise``: how events.py's ``pick_duration`` meets its draw (0: no draw)."""
    if not pick_time_is_random(params):
        return 0
    return 1 if params.noise == "normal" else 2


def pick_factors(params, rng: np.random.Generator, n: int) -> np.ndarray:
    """The factors of ``n`` picks that events.py's ``pick_factor`` would draw from ``rng`` one at a time,
    drawn at once (numpy's generator gives the same numbers either way) with its arithmetic: a pick
    takes max(0, base * factor) (normal) or base * factor seconds."""
    cv = params.noise_cv
    if params.noise == "normal":
        return 1.0 + cv * rng.standard_normal(n)
    if params.noise == "lognormal":
        s2 = np.log1p(cv * cv)
        return np.exp(np.sqrt(s2) * rng.standard_normal(n) - 0.5 * s2)
    half = cv * np.sqrt(3.0)
    return rng.uniform(1.0 - half, 1.0 + half, n)


# A draw of future orders (``OrderSampler.sample_given``'s lists) in the form the tries take: (offsets, locations, units).
future_orders = flatten_orders


class TryDraws:
    """One try's random draws, one at a time, from its own copy of the env's generator (with replenishment)."""

    def __init__(self, params, rng: np.random.Generator) -> None:
        self.params, self.rng = params, rng

    def pick_factor(self) -> float:
        return pick_factor(self.params, self.rng)

    def random(self) -> float:
        return self.rng.random()


class Snapshot:
    """A running episode's state as every try of one decision starts from it: the native state, and with
    replenishment a copy of the env's generator (each try draws from its own copy of that)."""

    __slots__ = ("core", "rng")

    def __init__(self, core, rng: np.random.Generator | None) -> None:
        self.core, self.rng = core, rng


class NativeTries:
    """Native tries on one env and its copies: the layout's model is built once, a snapshot per decision."""

    def __init__(self, env, weight: float) -> None:
        reason = unsupported_reason(env)
        if reason is not None:
            raise ValueError(f"native rollout tries cannot play this PTG episode: {reason}")
        lay, p = env.layout, env.params
        self.layout, self.params = lay, p
        self.pick_noise = pick_noise_kind(p)
        self.replenished = env.sampler.replenish_p > 0
        self.model = PtgRolloutModel(
            n_agvs=p.n_agvs, n_pickers=p.n_pickers, n_delivery=lay.n_delivery, from_m=location_metres(lay),
            agv_speed=p.agv_speed, picker_speed=p.picker_speed, pick_s=p.pick_s, pick_unit_s=p.pick_unit_s,
            depot_s=p.depot_s, max_time_s=p.max_time_s, idle_tick_s=IDLE_TICK_S,
            max_steps=-1 if env.max_steps is None else int(env.max_steps), cn_weight=float(weight),
            pick_noise=self.pick_noise, replenish_p=float(env.sampler.replenish_p),
            replenish_s=float(env.sampler.replenish_s))

    def snapshot(self, env, future_lines: int | None = None) -> Snapshot:
        """The state of ``env``'s running episode, for every try of one decision. ``future_lines``: the most
        lines any try's future orders hold (None: the tries play the real ones)."""
        core = self.model.snapshot(self.snapshot_fields(env, future_lines))
        return Snapshot(core, copy.deepcopy(env.sim.rng) if self.replenished else None)

    def snapshot_fields(self, env, future_lines: int | None = None) -> dict:
        """The arrays and numbers of ``env``'s running episode that a try reads, by name; with random pick
        times, also the factors of every pick a try could start (``future_lines`` as in ``snapshot``)."""
        if env.layout is not self.layout:
            raise ValueError("snapshot() takes the env these tries were built for (the same layout)")
        sim = env.sim
        heap = sim.heap
        order_offsets, order_locs, order_units = flatten_orders(sim.orders_locs, sim.orders_units)
        queue_offsets = np.zeros(sim.L + 1, np.int64)
        agents = []
        for loc in sorted(sim.queues):
            q = sim.queues[loc]
            queue_offsets[loc + 1] = len(q)
            agents.extend(q)
        np.cumsum(queue_offsets, out=queue_offsets)
        fields = {
            "t": float(sim.t), "seq": int(sim.seq), "steps": int(env.steps),
            "heap_t": np.array([e[0] for e in heap], np.float64), "heap_seq": np.array([e[1] for e in heap], np.int64),
            "heap_kind": np.array([e[2] for e in heap], np.int32), "heap_agent": np.array([e[3] for e in heap], np.int32),
            "order_offsets": order_offsets, "order_locs": order_locs, "order_units": order_units,
            "release_t": sim.release_t, "next_order": int(sim.next_order), "orders_done": int(sim.orders_done),
            "lines_done": int(sim.lines_done), "cur": sim.cur, "tgt": sim.tgt, "agv_state": sim.agv_state,
            "agv_order": sim.agv_order, "agv_remaining": sim.agv_remaining, "agv_need": sim.agv_need,
            "agv_units": sim.agv_units, "agv_arrive_t": sim.agv_arrive_t, "pk_state": sim.pk_state,
            "pk_serving": sim.pk_serving, "loc_agv_count": sim.loc_agv_count, "loc_picker": sim.loc_picker,
            "queue_offsets": queue_offsets, "queue_agents": np.array(agents, np.int32), "agv_mask": sim.agv_mask,
            "pk_row": sim.pk_row, "n_pk_opts": int(sim.n_pk_opts), "loc_blocked_until": sim.loc_blocked_until}
        if self.pick_noise and not self.replenished:   # with replenishment each try draws as it plays
            # A try picks at most every line not yet picked: those of the orders taken, then its future's.
            taken = int(order_offsets[sim.next_order])
            later = int(order_offsets[-1]) - taken if future_lines is None else int(future_lines)
            fields["pick_factors"] = pick_factors(self.params, copy.deepcopy(sim.rng),
                                                  taken - int(sim.lines_done) + later)
        return fields

    def play(self, snapshot: Snapshot, actions: dict[str, np.ndarray], future,
             horizon_s: float | None) -> tuple[float, float]:
        """(lines picked, -seconds) at the end of a try, as ``RolloutCN._play_copy`` returns them; ``future``:
        None (the real orders) or ``future_orders(...)``."""
        draws = None if snapshot.rng is None else TryDraws(self.params, copy.deepcopy(snapshot.rng))
        lines, t, _ = self.model.play(snapshot.core, np.asarray(actions["agv"], np.int64),
                                      np.asarray(actions["picker"], np.int64), future,
                                      -1.0 if horizon_s is None else float(horizon_s), draws)
        return float(lines), -float(t)

    def play_many(self, snapshot: Snapshot, actions: dict[str, np.ndarray], futures: list,
                  horizon_s: float | None, threads: int = 1) -> np.ndarray:
        """[len(futures), 2]: ``play`` of one joint action against each future, as (lines picked, -seconds).
        Without replenishment the tries run in one C++ call, shared among up to ``threads`` threads (0: all
        the hardware's; the results do not depend on it); with it each try draws from Python, one by one."""
        if snapshot.rng is not None:
            return np.array([self.play(snapshot, actions, future, horizon_s) for future in futures])
        out = self.model.play_many(snapshot.core, np.asarray(actions["agv"], np.int64),
                                   np.asarray(actions["picker"], np.int64), list(futures),
                                   -1.0 if horizon_s is None else float(horizon_s), int(threads))
        out[:, 1] *= -1.0
        return out
