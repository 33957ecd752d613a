"""PTGEnv: the Person-to-Goods array environment (implements warehouse.envs.api.ArrayEnv).

Actions (both kinds): 0 = no-op (always legal), a >= 1 = location a - 1.

* AGV mask: the item locations of its order's remaining lines; once all are
  received, the delivery locations instead. Busy or retired AGVs: no-op only.
* Picker mask: item locations that some AGV targets (travelling there, queued or
  being picked) and that no picker targets (walking to, waiting at or picking).
  Busy pickers: no-op only. Two pickers choosing the same location in one step:
  the lower index gets it, the other's action becomes a no-op.

Decision points: ``step`` applies the actions, then advances simulated time to
the next event that needs a decision: an agent becoming idle (a pick done, an
order delivered), an AGV starting to wait where no picker is coming while a
picker is idle, or, right away with 0 s elapsed, new picker options created by
this step's AGV actions while a picker is idle. ``deciding`` = idle and at least
one non-no-op action legal. If every worker waits and nothing is pending, 5 s
pass (the step's reward then carries the time penalty).

Rewards (paper appendix): picker +0.1 per item picked onto an AGV; AGV +0.1 per
item received and +0.1 per order delivered; every agent -0.01 per *timestep*,
one timestep = 5 simulated seconds, charged pro rata for the seconds each step
covers (``elapsed_s``). Pick rate = order-lines picked per simulated hour.

Seed contract: ``reset(seed)`` with an int makes a fresh ``np.random.default_rng(seed)``;
``reset(None)`` continues the env's generator (a fresh OS-seeded one the first
time). The generator draws, in this order: random start locations (when the
layout asks for them), the storage assignment and the orders (see
``orders.py``), Poisson release gaps, then in event order pick-time noise (when a
pick starts) and the replenishment draw (when a pick ends; only with replenishment
on). Nothing else is random, so
a seed and a sequence of actions fix the whole episode.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from warehouse.compile.compiled import CompiledLayout
from warehouse.envs.api import (
    KINDS,
    StepBatch,
    check_action_kinds,
    checked_render_mode,
    out_of_range,
    require_episode,
)
from warehouse.envs.distances import ActionDistances, normalised
from warehouse.envs.ptg import observations as O
from warehouse.envs.ptg.coordination import Coordination
from warehouse.envs.ptg.events import A_IDLE, P_IDLE, PTGSim
from warehouse.envs.ptg.orders import OrderSampler
from warehouse.envs.ptg.params import (
    IDLE_TICK_S,
    TIMESTEP_S,
    PTGParams,
    params_from_layout,
)
from warehouse.errors import Problem, WarehouseError
from warehouse.option_values import as_declared

TIME_PENALTY = 0.01  # per timestep (TIMESTEP_S simulated seconds), every agent


def check_ptg_layout(layout: CompiledLayout) -> None:
    """Raise a WarehouseError unless ``layout`` is a usable PTG layout."""
    src = str((layout.meta or {}).get("source", "") or layout.name)
    if not isinstance(layout, CompiledLayout):
        raise TypeError(f"expected a CompiledLayout, got {type(layout).__name__}")
    if layout.paradigm != "ptg":
        raise WarehouseError([Problem(src, "/paradigm",
                                      f"PTGEnv needs a 'ptg' layout, this one is {layout.paradigm!r} "
                                      "(use warehouse.envs.registry.make_env to dispatch by paradigm)",
                                      "paradigm")])
    if layout.n_delivery < 1 or layout.n_items < 1:
        raise WarehouseError([Problem(src, "/geometry",
                                      f"a PTG layout needs at least one depot and one item location "
                                      f"(has {layout.n_delivery} and {layout.n_items})", "ptg-locations")])


class PTGEnv:
    """Event-driven PTG environment over a compiled layout."""

    kinds = KINDS
    paradigm = "ptg"

    def __init__(self, layout: CompiledLayout, *, n_orders: int | None = None,
                 order_profile: dict[str, Any] | None = None, max_steps: int | None = None,
                 render_mode: str | None = None, masked_actions: str = "raise", **param_overrides):
        """``n_orders``: orders per episode; ``order_profile``: replaces the layout's;
        ``max_steps``: truncate after this many ``step`` calls (default: no cap; the
        time cap ``max_time_s`` still applies); ``render_mode``: what ``render()`` draws by
        default (``rgb_array`` or ``ansi``), as on GTP; ``masked_actions``: ``"raise"`` refuses a
        masked-out action of an idle agent, ``"noop"`` makes it a no-op and counts it in
        ``info["invalid_actions"]`` (GTP's ``enforce_mask`` semantics, for learners and test suites that
        sample actions without the mask); other keywords override ``PTGParams``
        fields (``pick_s=10``, ``agv_speed=1.5``, ...)."""
        check_ptg_layout(layout)
        self.layout = layout
        self.params: PTGParams = params_from_layout(layout, **param_overrides)
        if n_orders is not None and param_overrides.get("episode_orders") is not None:
            raise ValueError("n_orders and episode_orders both set the orders per episode; give one "
                             f"(got {n_orders!r} and {param_overrides['episode_orders']!r})")
        if n_orders is not None:   # as_declared: int() took "3" and bool() True
            n_orders = as_declared("n_orders", int, n_orders)
            if n_orders < 1:
                raise ValueError(f"n_orders must be an integer >= 1, got {n_orders!r}")
            self.params = PTGParams(**{**self.params.__dict__, "episode_orders": n_orders})
        if max_steps is not None:   # int() made 2.7 steps 2
            max_steps = as_declared("max_steps", int, max_steps)
            if max_steps < 1:
                raise ValueError(f"max_steps must be >= 1, got {max_steps}")
        self.max_steps = max_steps
        self.render_mode = checked_render_mode(render_mode)
        if masked_actions not in ("raise", "noop"):
            raise ValueError(f"masked_actions must be 'raise' or 'noop', got {masked_actions!r}")
        self.masked_actions = masked_actions
        self.sampler = OrderSampler(layout, order_profile)
        self.item_weights: np.ndarray | None = None   # the episode's pick probability per item location (reset)
        self.max_lines = self.sampler.max_lines
        V, P, L = self.params.n_agvs, self.params.n_pickers, layout.n_locations
        self.n_agents = {"agv": V, "picker": P}
        self.n_actions = {"agv": L + 1, "picker": L + 1}
        self.n_zones = layout.n_zones
        zone = np.concatenate(([-1], layout.location_zone)).astype(np.int32)
        self.action_zone = {"agv": zone.copy(), "picker": zone.copy()}
        self.obs_dim = {k: O.obs_dim(k, V, P, self.max_lines) for k in KINDS}
        self.manager_obs_dim = O.obs_dim("manager", V, P, self.max_lines)
        self.state_dim = self.manager_obs_dim
        self.agent_ids = {"agv": [f"agv_{i}" for i in range(V)],
                          "picker": [f"picker_{i}" for i in range(P)]}
        self.sim = PTGSim(layout, self.params, self.max_lines)
        # Location features: normalised (row, col); row L = a sentinel of zeros.
        rows, cols = layout.grid_shape
        rc = layout.location_cell.astype(np.float32)
        feat = np.zeros((L + 1, 2), dtype=np.float32)
        feat[:L, 0] = rc[:, 0] / max(rows - 1, 1)
        feat[:L, 1] = rc[:, 1] / max(cols - 1, 1)
        self._loc_feat = feat
        self.sim.set_loc_feat(feat)
        # Observation buffers; the sim writes the AGVs' order blocks straight into the AGV one.
        A, na = O.AGENT_DIM, O.AGENT_DIM * (V + P)
        self._buf_agv = np.zeros((V, self.obs_dim["agv"]), dtype=np.float32)
        self._buf_pk = np.zeros((P, self.obs_dim["picker"]), dtype=np.float32)
        self.sim.order_feat_out = self._buf_agv[:, A + na:]
        self._is_item = np.zeros(L + 1, dtype=bool)
        self._is_item[1 + layout.n_delivery:] = True
        self._rng: np.random.Generator | None = None
        # False: step() returns empty observations ({}), for planners' copies played by heuristics that read
        # the env, not observations (clone(observing=False)); masks, rewards and the episode are the same.
        self.observing = True
        self.steps = 0
        self.invalid_actions = 0   # masked-out actions made no-ops this episode (masked_actions="noop")
        self.done = True
        self._action_distances: ActionDistances | None = None
        self._coordination: Coordination | None = None

    # --------------------------------------------------------------- episode
    def reset(self, seed: int | None = None, *, orders: tuple[list, list] | None = None) -> StepBatch:
        """Start an episode. ``orders=(locations, units)`` (lists of per-order arrays of
        location ids and unit counts) replaces the sampled orders: scripted scenarios."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        elif self._rng is None:
            self._rng = np.random.default_rng()
        rng = self._rng
        lay, p = self.layout, self.params
        V, P = p.n_agvs, p.n_pickers
        agv_start = self._starts(p.agv_start, V, rng)
        pk_start = self._starts(p.picker_start, P, rng)
        if orders is None:
            # Kept for planners that redraw the future orders (warehouse.heuristics.rollout).
            self.item_weights = self.sampler.item_weights(rng)
            locs, units = self.sampler.sample_given(self.item_weights, p.episode_orders, rng)
        else:
            self.item_weights = None   # scripted orders: no storage assignment was drawn
            if len(orders) != 2 or len(orders[0]) != len(orders[1]) or not len(orders[0]):
                raise ValueError("orders must be (locations, units): two lists of the same length, one entry "
                                 "(an array) per order, at least one order")
            for o, u in zip(*orders):
                if np.shape(o) != np.shape(u) or np.any(np.asarray(u) < 1):
                    raise ValueError(f"scripted order {list(o)} with units {list(u)}: one unit count >= 1 per "
                                     "location")
            raw = [np.asarray(o, dtype=np.int32) for o in orders[0]]
            srt = [np.argsort(o, kind="stable") for o in raw]
            locs = [o[k] for o, k in zip(raw, srt)]
            units = [np.asarray(u, dtype=np.int32)[k] for u, k in zip(orders[1], srt)]
            for o in locs:
                if o.size == 0 or o.size > self.max_lines or len(set(o.tolist())) != o.size \
                        or o.min() < lay.n_delivery or o.max() >= lay.n_locations:
                    raise ValueError(f"bad scripted order {o.tolist()}: 1..{self.max_lines} distinct item locations")
        release = self.sampler.release_times(len(locs), rng)
        self.sim.reset(locs, units, rng, agv_start, pk_start, release_t=release,
                       replenish=(self.sampler.replenish_p, self.sampler.replenish_s))
        self.steps = 0
        self.invalid_actions = 0
        self.done = False
        self.truncated = False
        return self._batch(0.0, {})

    def _starts(self, how: str, n: int, rng: np.random.Generator) -> np.ndarray:
        lay = self.layout
        if how == "random":
            return (lay.n_delivery + rng.integers(0, lay.n_items, n)).astype(np.int32)
        return (np.arange(n) % lay.n_delivery).astype(np.int32)

    def step(self, actions: dict[str, np.ndarray]) -> StepBatch:
        if self.done:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        sim = self.sim
        if type(actions) is not dict or len(actions) != 2:
            check_action_kinds(actions, self.kinds)
        a_agv = self._check_actions(actions, "agv")
        a_pk = self._check_actions(actions, "picker")
        # all of them before any move: a refused step changes nothing
        a_agv, a_pk, invalid = self._refuse_bad_moves(a_agv, a_pk)
        sim.rew_agv[:] = 0.0
        sim.rew_pk[:] = 0.0
        sim.fresh = False
        t0 = sim.t
        new_option = False
        n_del = sim.n_delivery
        for v in a_agv.nonzero()[0].tolist():
            a = int(a_agv[v])
            if sim.agv_state[v] != A_IDLE:
                continue  # busy: ignored
            loc = a - 1
            if loc >= n_del and sim.loc_agv_count[loc] == 0 and sim.loc_picker[loc] < 0:
                new_option = True
            sim.agv_go(v, loc)
        for p in a_pk.nonzero()[0].tolist():
            a = int(a_pk[p])
            if sim.pk_state[p] != P_IDLE:
                continue
            loc = a - 1
            if sim.loc_picker[loc] >= 0:
                continue  # taken this step by a lower-index picker
            sim.picker_go(p, loc)
        if not (new_option and (sim.pk_state == P_IDLE).any()):
            sim.run_until_fresh()
            if not sim.fresh and not sim.heap and not sim.all_done:
                sim.t += IDLE_TICK_S  # everyone waits and nothing is pending
        self.steps += 1
        self.invalid_actions += invalid
        elapsed = sim.t - t0
        info: dict[str, Any] = {"invalid_actions": invalid}   # made no-ops (masked_actions="noop"), as on GTP
        if sim.all_done:
            self.done = True
        elif sim.t >= self.params.max_time_s or (self.max_steps is not None and self.steps >= self.max_steps):
            self.done = True
            self.truncated = True
        return self._batch(elapsed, info)

    def _check_actions(self, actions: dict[str, np.ndarray], kind: str) -> np.ndarray:
        n = self.n_agents[kind]
        try:
            a = actions[kind]
        except (KeyError, TypeError):
            raise ValueError(f"actions must map {kind!r} to an int array of shape ({n},)") from None
        if not (type(a) is np.ndarray and a.shape == (n,) and a.dtype.kind in "iu"):
            a = np.asarray(a)
            # integral floats are taken; inf and nan are not integral, and a float past any action count is
            # refused before the cast (int64 would wrap it)
            if a.shape == (n,) and a.dtype.kind == "f" and np.all(np.isfinite(a) & (a == np.round(a))):
                out = np.flatnonzero((a < 0) | (a >= self.n_actions[kind]))
                if out.size:
                    raise out_of_range(kind, int(out[0]), a[out[0]], self.n_actions[kind])
                a = a.astype(np.int64)
            elif a.shape != (n,) or a.dtype.kind not in "iu":
                raise ValueError(f"actions[{kind!r}] must be an int array of shape ({n},), "
                                 f"got dtype {a.dtype} shape {a.shape}")
        return a

    def _refuse_bad_moves(self, a_agv: np.ndarray, a_pk: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
        """Out-of-range actions of any agent are refused, and masked-out ones of idle agents (busy agents' are
        ignored) refused or, with ``masked_actions="noop"``, made no-ops in copies of the arrays: (AGV actions,
        picker actions, how many were made no-ops). Scalar loops over the few non-zero actions: vectorised
        checks cost a third of a step."""
        sim = self.sim
        masked: list[tuple[int, int]] = []
        for k, (kind, acts, idle, legal) in enumerate((("agv", a_agv, sim.agv_state, sim.agv_mask),
                                                       ("picker", a_pk, sim.pk_state, sim.pk_row))):
            n = self.n_actions[kind]
            idle_code = A_IDLE if kind == "agv" else P_IDLE
            for i in acts.nonzero()[0].tolist():
                a = int(acts[i])
                if not 0 < a < n:
                    raise out_of_range(kind, i, a, n)
                if idle[i] == idle_code and not (legal[i, a] if kind == "agv" else legal[a]):
                    if self.masked_actions == "raise":
                        raise ValueError(f"{kind}_{i}: action {a} (location {a - 1}) is masked out")
                    masked.append((k, i))
        if not masked:
            return a_agv, a_pk, 0
        arrays = [a_agv.copy(), a_pk.copy()]   # the caller's arrays stay as given
        for k, i in masked:
            arrays[k][i] = 0
        return arrays[0], arrays[1], len(masked)

    def clone(self, *, observing: bool = True) -> "PTGEnv":
        """An independent copy of the env mid-episode: stepping either one leaves the other as it was.

        For planners that try actions ahead (``warehouse.heuristics.rollout``). The copy shares the
        read-only parts (layout, parameters, distance tables) and owns the rest, generator included,
        so it draws what the original would draw: the same actions give the same episode.
        ``observing=False``: the copy's steps skip building observations (15-28% of a planner's try,
        ``benchmarks/results/ptg_rollout_try.txt``).
        """
        sim = self.sim
        shared = (self.layout, self.params, self.sampler, self.item_weights, self._loc_feat, self._is_item,
                  self.action_zone, self._action_distances, self._coordination, sim.layout, sim.p, sim.dist,
                  sim.dist_index, sim._dl, sim._di, sim.loc_feat, sim._lf)
        twin = copy.deepcopy(self, {id(o): o for o in shared if o is not None})
        # deepcopy copies numpy views as separate arrays: make the twin's views views of its own arrays again.
        ts, V = twin.sim, twin.sim.V
        if hasattr(ts, "cur"):
            ts.agv_loc, ts.pk_loc = ts.cur[:V], ts.cur[V:]
            ts.agv_tgt, ts.pk_tgt = ts.tgt[:V], ts.tgt[V:]
        first = O.AGENT_DIM * (1 + V + ts.P)   # where the order blocks start in an AGV observation row
        twin._buf_agv[:, first:] = ts.order_feat_out
        ts.order_feat_out = twin._buf_agv[:, first:]
        if hasattr(ts, "order_feat"):
            ts.order_feat = ts.order_feat_out
        twin.observing = observing
        return twin

    # ---------------------------------------------------------- observations
    def _agent_blocks(self) -> np.ndarray:
        self.sim.flush_rows()
        return self.sim.blk

    def _order_blocks(self) -> np.ndarray:
        return self.sim.order_feat

    def _obs(self) -> dict[str, np.ndarray]:
        sim = self.sim
        V = sim.V
        A = O.AGENT_DIM
        sim.flush_rows()
        blk = sim.blk
        flat = blk.reshape(1, -1)
        na = flat.shape[1]
        agv, pk = self._buf_agv, self._buf_pk
        agv[:, :A] = blk[:V]
        agv[:, A:A + na] = flat
        pk[:, :A] = blk[V:]
        pk[:, A:A + na] = flat
        pk[:, A + na:] = sim.order_feat.reshape(1, -1)
        return {"agv": agv.copy(), "picker": pk.copy()}

    def action_distances(self) -> ActionDistances:
        """Travel metres from each aisle point to each action's location (warehouse.envs.distances)."""
        if self._action_distances is not None:   # static per layout; EnvSpec.of asks at every policy reset
            return self._action_distances
        layout = self.layout
        di = np.asarray(layout.location_dist_index, dtype=np.int64)
        table = np.zeros((layout.dist_m.shape[0], layout.n_locations + 1))
        table[:, 1:] = np.asarray(layout.dist_m, dtype=np.float64)[:, di]
        rows, cols = layout.grid_shape
        position_of = np.full((rows, cols), -1, dtype=np.int64)
        rc = np.asarray(layout.location_cell, dtype=np.int64)
        position_of[rc[:, 0], rc[:, 1]] = di   # locations sharing a cell share its aisle point
        scale = (float(max(rows - 1, 1)), float(max(cols - 1, 1)))   # the obs holds normalised (row, col)
        self._action_distances = ActionDistances(normalised(table), position_of, {k: (0, 1, *scale) for k in KINDS})
        return self._action_distances

    def coordination(self) -> Coordination:
        """Per-action facts about the other kind, read from observations (warehouse.envs.ptg.coordination)."""
        if self._coordination is None:   # static per env, asked at every policy reset like action_distances()
            point = np.concatenate(([-1], np.asarray(self.layout.location_dist_index, dtype=np.int64)))
            self._coordination = Coordination(self.action_distances(), self.n_agents["agv"], self.n_agents["picker"],
                                              point, self.params.picker_speed / self.params.agv_speed)
        return self._coordination

    def manager_obs(self) -> np.ndarray:
        require_episode(self)
        blk = self._agent_blocks()
        orders = self._order_blocks()
        left = (self.sim.n_orders - self.sim.orders_done) / max(self.sim.n_orders, 1)
        return np.concatenate((blk.reshape(-1), orders.reshape(-1), [left])).astype(np.float32)

    def state(self) -> np.ndarray:
        require_episode(self)
        return self.manager_obs()

    # ------------------------------------------------------------------ masks
    def _masks(self) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        sim = self.sim
        m_agv = sim.agv_mask.copy()
        dec_agv = sim.agv_state == A_IDLE
        pk_idle = sim.pk_state == P_IDLE
        m_pk = np.zeros((sim.P, sim.L + 1), dtype=np.int8)
        if sim.n_pk_opts > 0:
            m_pk[pk_idle] = sim.pk_row
            dec_pk = pk_idle
        else:
            dec_pk = np.zeros(sim.P, dtype=bool)
        m_pk[:, 0] = 1
        return {"agv": m_agv, "picker": m_pk}, {"agv": dec_agv, "picker": dec_pk}

    # ----------------------------------------------------------------- output
    def _batch(self, elapsed: float, info: dict[str, Any]) -> StepBatch:
        sim = self.sim
        obs = self._obs() if self.observing else {}
        mask, deciding = self._masks()
        self.last_mask, self.last_deciding = mask, deciding   # the last step's, as TrainedPolicy.act reads them
        pen = TIME_PENALTY * elapsed / TIMESTEP_S
        reward = {"agv": np.subtract(sim.rew_agv, pen, dtype=np.float32),
                  "picker": np.subtract(sim.rew_pk, pen, dtype=np.float32)}
        info.update(time_s=sim.t, elapsed_s=elapsed, lines_picked=sim.lines_done,
                    orders_done=sim.orders_done, truncated=self.truncated)
        if self.done:
            info["episode"] = self.episode_summary()
        return StepBatch(obs=obs, mask=mask, reward=reward,
                         deciding=deciding, done=self.done, elapsed_s=elapsed, info=info)

    # ---------------------------------------------------------------- metrics
    def pick_rate(self) -> float:
        require_episode(self)
        t = self.sim.t
        return 3600.0 * self.sim.lines_done / t if t > 0 else 0.0

    def episode_summary(self) -> dict[str, Any]:
        """Per-episode metrics (what `warehouse run` reports)."""
        require_episode(self)
        sim = self.sim
        T = max(sim.t, 1e-9)
        # as spent by the clock: a truncated episode's walks and picks in progress were booked in full when they
        # started (a picker busy 1.43 of a 10 s episode), its queued AGVs' waits not at all
        ahead = sim.booked_ahead()
        pick_s, walk_s = sim.pk_pick_s - ahead["pick_s"], sim.pk_walk_s - ahead["walk_s"]
        agv_wait_s = sim.agv_wait_s - ahead["wait_s"]
        picker_m, agv_m = sim.pk_dist_m - ahead["picker_m"], sim.agv_dist_m - ahead["agv_m"]
        return {
            "pick_rate": self.pick_rate(),
            "lines": int(sim.lines_done),
            "orders": int(sim.orders_done),
            "duration_s": float(sim.t),
            "steps": int(self.steps),
            "truncated": bool(self.truncated),
            "picker_utilisation": float(pick_s.sum() / (sim.P * T)),
            "picker_busy_fraction": float((pick_s.sum() + walk_s.sum()) / (sim.P * T)),
            "agv_wait_s_per_line": float(agv_wait_s.sum() / max(sim.lines_done, 1)),
            "agv_wait_s_mean": float(agv_wait_s.mean()),
            "picker_distance_m": float(picker_m.mean()),
            "agv_distance_m": float(agv_m.mean()),
            "picker_distance_m_total": float(picker_m.sum()),
            "agv_distance_m_total": float(agv_m.sum()),
            "replenishments": int(sim.replenishments),
            "replenish_wait_s": float(sim.blocked_wait_s - ahead["block_s"].sum()),
            "invalid_actions": int(self.invalid_actions),   # as GTP's episode totals
        }

    # ------------------------------------------------------------ rendering
    def render(self, mode: str | None = None):
        require_episode(self)
        from warehouse.envs.ptg import render as R
        mode = mode or self.render_mode or "rgb_array"   # as on GTP
        if mode == "ansi":
            return R.render_ansi(self)
        if mode == "rgb_array":
            return R.render_rgb(self)
        raise ValueError(f"unknown render mode {mode!r} (rgb_array or ansi)")
