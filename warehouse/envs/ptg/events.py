"""The event-driven PTG core: state in arrays, time in simulated seconds.

Workers move between *locations* (delivery first, then items; see CompiledLayout);
travel takes ``shortest-path metres / speed``. The congestion model
(docs/ptg.md): every item location is a single server with a FIFO queue of AGVs;
only the AGV at the head of the queue can be picked, and only by the one picker
that targets the location. Aisles themselves are uncongested; delivery
locations serve any number of AGVs at once.

Life cycle of an AGV: IDLE (deciding) -> TRAVEL -> QUEUED at an item location
(waiting for its turn and a picker) -> PICKED (a picker works on it) -> IDLE at
that location; when its order is complete it travels to a delivery location ->
DEPOT (handling) -> the order is delivered, the AGV takes the next unassigned
order and is IDLE again, or RETIRED when none is left.

A picker: IDLE -> WALK to a location -> WAIT there until an AGV needing it is at
the head of the queue -> PICK -> IDLE at that location.
"""

from __future__ import annotations

import heapq
from collections import deque

import numpy as np

from warehouse.compile.compiled import CompiledLayout
from warehouse.envs.ptg.params import PTGParams

# AGV states
A_IDLE, A_TRAVEL, A_QUEUED, A_PICKED, A_DEPOT, A_RETIRED = range(6)
# Picker states
P_IDLE, P_WALK, P_WAIT, P_PICK = range(4)
# Event kinds
E_AGV_ARRIVE, E_PICKER_ARRIVE, E_PICK_DONE, E_DEPOT_DONE, E_ORDER_RELEASE = range(5)

# (busy, waiting) observation flags by state
AGV_FLAGS = ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (1.0, 0.0), (1.0, 0.0), (0.0, 0.0))
PICKER_FLAGS = ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (1.0, 0.0))
REWARD_PICK = 0.1      # picker, per item picked onto an AGV
REWARD_RECEIVE = 0.1   # AGV, per item received
REWARD_DELIVER = 0.1   # AGV, per order delivered


def pick_time_is_random(p: PTGParams) -> bool:
    """Does a pick's time carry noise (a draw from the generator per pick with a base time > 0)?"""
    return p.noise != "none" and p.noise_cv > 0


def pick_factor(p: PTGParams, rng: np.random.Generator) -> float:
    """One draw of a noisy pick's time over its base (``p.noise`` not none): normal 1 + cv z (the pick
    time is clamped at 0), lognormal with mean 1, or uniform with the given cv. The native rollout
    tries draw through this function too, so their picks take what the env's would."""
    cv = p.noise_cv
    if p.noise == "normal":
        return 1.0 + cv * float(rng.standard_normal())
    if p.noise == "lognormal":
        s2 = np.log1p(cv * cv)
        return float(np.exp(np.sqrt(s2) * rng.standard_normal() - 0.5 * s2))
    half = cv * np.sqrt(3.0)  # uniform with the given cv
    return float(rng.uniform(1.0 - half, 1.0 + half))


class PTGSim:
    """Mutable simulation state of one episode plus the event queue."""

    def __init__(self, layout: CompiledLayout, params: PTGParams, max_lines: int):
        self.layout = layout
        self.p = params
        self.V = params.n_agvs
        self.P = params.n_pickers
        self.L = layout.n_locations
        self.n_delivery = layout.n_delivery
        self.K = max_lines
        self.dist = np.ascontiguousarray(layout.dist_m, dtype=np.float64)
        self.dist_index = np.asarray(layout.location_dist_index, dtype=np.int64)
        self.loc_feat = np.zeros((self.L + 1, 2), dtype=np.float32)  # set by the env
        self._lf: list = []                      # loc_feat as Python tuples (set_loc_feat)
        # Agent blocks of the observations (observations.py), one row per agent, AGVs first;
        # the order blocks live wherever the env points ``order_feat_out`` (its obs buffer).
        self.blk = np.zeros((self.V + self.P, 6), dtype=np.float32)
        self._dirty: set[int] = set()
        self.order_feat_out = np.zeros((self.V, 3 + 3 * self.K), dtype=np.float32)
        self._dl = self.dist.tolist()           # Python lists: fast scalar look-ups
        self._di = self.dist_index.tolist()

    def set_loc_feat(self, feat: np.ndarray) -> None:
        self.loc_feat = feat
        self._lf = [tuple(r) for r in feat.tolist()]

    def _row(self, i: int) -> None:
        """Mark agent ``i``'s observation block stale (``flush_rows`` refreshes it)."""
        self._dirty.add(i)

    def flush_rows(self) -> None:
        """Refresh the stale agent blocks from the state arrays.

        A Python loop over the few stale rows beats fancy-indexed numpy writes here.
        """
        if not self._dirty:
            return
        lf = self._lf
        V = self.V
        cur_all, tgt_all = self.cur.tolist(), self.tgt.tolist()
        for i in self._dirty:
            cur, tgt = cur_all[i], tgt_all[i]
            flags = AGV_FLAGS[self.agv_state[i]] if i < V else PICKER_FLAGS[self.pk_state[i - V]]
            self.blk[i] = (*lf[cur], *lf[cur if tgt < 0 else tgt], *flags)
        self._dirty.clear()

    # ------------------------------------------------------------------ reset
    def reset(self, orders_locs: list[np.ndarray], orders_units: list[np.ndarray],
              rng: np.random.Generator, agv_start: np.ndarray, picker_start: np.ndarray,
              release_t: np.ndarray | None = None, replenish: tuple[float, float] = (0.0, 0.0)) -> None:
        """Start an episode. ``release_t``: sorted seconds at which each order becomes
        available (default all 0); ``replenish``: (probability per pick, seconds blocked)."""
        V, P, L = self.V, self.P, self.L
        self.rng = rng
        self.t = 0.0
        self.heap: list = []
        self.seq = 0
        self.orders_locs = orders_locs
        self.orders_units = orders_units
        self.n_orders = len(orders_locs)
        self.next_order = 0
        self.orders_done = 0
        self.lines_total = int(sum(len(o) for o in orders_locs))
        self.lines_done = 0
        self.order_done_t = np.full(self.n_orders, np.nan)
        self.release_t = np.zeros(self.n_orders) if release_t is None else np.asarray(release_t, float)
        self.replenish_p, self.replenish_s = float(replenish[0]), float(replenish[1])
        self.loc_blocked_until = np.zeros(L)
        self.blocked_wait_s = 0.0
        self.replenishments = 0

        # Current / target location of every agent, AGVs first; the per-kind arrays are views.
        self.cur = np.concatenate((agv_start, picker_start)).astype(np.int32)
        self.tgt = np.full(V + P, -1, dtype=np.int32)
        self.agv_loc, self.pk_loc = self.cur[:V], self.cur[V:]
        self.agv_tgt, self.pk_tgt = self.tgt[:V], self.tgt[V:]
        self.agv_state = np.zeros(V, dtype=np.int8)
        self.agv_order = np.full(V, -1, dtype=np.int32)
        self.agv_remaining = np.zeros(V, dtype=np.int32)
        self.agv_need = np.zeros((V, L), dtype=bool)       # remaining lines by location
        self.agv_units = np.zeros((V, L), dtype=np.int32)
        self.agv_slot_loc = np.full((V, self.K), -1, dtype=np.int32)
        self.agv_slot_list: list[list[int]] = [[] for _ in range(V)]
        self.agv_depart_t = np.zeros(V)
        self.agv_arrive_t = np.zeros(V)
        self.agv_wait_since = np.zeros(V)

        self.pk_state = np.zeros(P, dtype=np.int8)
        self.pk_serving = np.full(P, -1, dtype=np.int32)
        self.pk_depart_t = np.zeros(P)
        self.pk_arrive_t = np.zeros(P)
        self.pk_work_from_t = np.zeros(P)   # the current pick: its work starts (after any replenishment wait)
        self.pk_done_t = np.zeros(P)        # and ends

        self.loc_agv_count = np.zeros(L, dtype=np.int32)   # AGVs targeting (travel/queued/picked)
        self.loc_picker = np.full(L, -1, dtype=np.int32)   # picker targeting the location
        self.loc_queue_len = np.zeros(L, dtype=np.int32)   # AGVs arrived and not yet served
        self.queues: dict[int, deque] = {}
        # Masks kept up to date by the event handlers (the env copies them out).
        self.agv_mask = np.zeros((V, L + 1), dtype=np.int8)
        self.agv_mask[:, 0] = 1
        self.pk_row = np.zeros(L + 1, dtype=np.int8)   # picker options, column 0 excluded
        self.n_pk_opts = 0
        # Order blocks of the observations (see observations.py), kept up to date too.
        self.order_feat = self.order_feat_out
        self.order_feat[:] = 0.0

        # Metrics.
        self.agv_wait_s = np.zeros(V)
        self.agv_dist_m = np.zeros(V)
        self.pk_pick_s = np.zeros(P)
        self.pk_walk_s = np.zeros(P)
        self.pk_dist_m = np.zeros(P)
        self.picks_by_picker = np.zeros(P, dtype=np.int64)

        # Per-step flags and reward accumulators (the env clears them).
        self.rew_agv = np.zeros(V)
        self.rew_pk = np.zeros(P)
        self.fresh = False

        for k in np.flatnonzero(self.release_t > 0):
            self._push(float(self.release_t[k]), E_ORDER_RELEASE, int(k))
        for v in range(V):
            self._assign_next_order(v)
        self._dirty = set(range(V + P))
        self.flush_rows()

    # ------------------------------------------------------------ primitives
    def travel_m(self, a: int, b: int) -> float:
        return self._dl[self._di[a]][self._di[b]]

    def _upd_pk(self, loc: int) -> None:
        new = 1 if (self.loc_agv_count[loc] > 0 and self.loc_picker[loc] < 0) else 0
        old = self.pk_row[loc + 1]
        if new != old:
            self.pk_row[loc + 1] = new
            self.n_pk_opts += 1 if new else -1

    def _agv_idle_mask(self, v: int) -> None:
        row = self.agv_mask[v]
        row[1:] = self.agv_need[v]
        if self.agv_remaining[v] == 0 and self.agv_order[v] >= 0:
            row[1:1 + self.n_delivery] = 1

    def _order_feat(self, v: int) -> None:
        f = self.order_feat[v]
        has = self.agv_order[v] >= 0
        rem = int(self.agv_remaining[v])
        f[0] = has
        f[1] = has and rem == 0
        f[2] = rem / self.K

    def _push(self, t: float, kind: int, agent: int) -> None:
        heapq.heappush(self.heap, (t, self.seq, kind, agent))
        self.seq += 1

    def _assign_next_order(self, v: int) -> bool:
        """Give AGV ``v`` the next released order; without one it waits (RETIRED, no order)."""
        if self.next_order >= self.n_orders or self.release_t[self.next_order] > self.t:
            self.agv_state[v] = A_RETIRED
            self.agv_order[v] = -1
            self.agv_mask[v, 1:] = 0
            self.order_feat[v] = 0.0
            return False
        k = self.next_order
        self.next_order += 1
        locs = self.orders_locs[k]
        self.agv_order[v] = k
        self.agv_need[v, locs] = True
        self.agv_units[v, locs] = self.orders_units[k]
        self.agv_remaining[v] = len(locs)
        self.agv_slot_loc[v, :] = -1
        self.agv_slot_loc[v, : len(locs)] = locs
        self.agv_slot_list[v] = locs.tolist()
        self.agv_state[v] = A_IDLE
        self._agv_idle_mask(v)
        slots = self.order_feat[v, 3:].reshape(self.K, 3)
        slots[:] = 0.0
        slots[: len(locs), 0] = 1.0
        slots[: len(locs), 1:] = self.loc_feat[locs]
        self._order_feat(v)
        return True

    def pick_duration(self, units: int) -> float:
        p = self.p
        base = p.pick_s + p.pick_unit_s * max(units - 1, 0)
        if not pick_time_is_random(p) or base <= 0:
            return base
        factor = pick_factor(p, self.rng)
        return max(0.0, base * factor) if p.noise == "normal" else base * factor

    # ---------------------------------------------------------------- actions
    def agv_go(self, v: int, loc: int) -> None:
        """Send idle AGV ``v`` to location ``loc`` (already validated)."""
        d = self.travel_m(int(self.agv_loc[v]), loc)
        self.agv_tgt[v] = loc
        self.agv_state[v] = A_TRAVEL
        self.agv_depart_t[v] = self.t
        self.agv_arrive_t[v] = self.t + d / self.p.agv_speed
        self.agv_dist_m[v] += d
        self.agv_mask[v, 1:] = 0
        if loc >= self.n_delivery:
            self.loc_agv_count[loc] += 1
            self._upd_pk(loc)
        self._row(v)
        self._push(self.agv_arrive_t[v], E_AGV_ARRIVE, v)

    def picker_go(self, p: int, loc: int) -> None:
        """Send idle picker ``p`` to item location ``loc`` (already validated)."""
        d = self.travel_m(int(self.pk_loc[p]), loc)
        dt = d / self.p.picker_speed
        self.pk_tgt[p] = loc
        self.pk_state[p] = P_WALK
        self.pk_depart_t[p] = self.t
        self.pk_arrive_t[p] = self.t + dt
        self.pk_dist_m[p] += d
        self.pk_walk_s[p] += dt
        self.loc_picker[loc] = p
        self._upd_pk(loc)
        self._row(self.V + p)
        self._push(self.pk_arrive_t[p], E_PICKER_ARRIVE, p)

    # ----------------------------------------------------------------- events
    def run_until_fresh(self) -> None:
        """Process events until one makes a decision necessary (``self.fresh``) or none is left.

        All events at the same instant are processed together.
        """
        heap = self.heap
        while heap:
            t = heap[0][0]
            while heap and heap[0][0] == t:
                _, _, kind, a = heapq.heappop(heap)
                self.t = t
                if kind == E_AGV_ARRIVE:
                    self._agv_arrive(a)
                elif kind == E_PICKER_ARRIVE:
                    self._picker_arrive(a)
                elif kind == E_PICK_DONE:
                    self._pick_done(a)
                elif kind == E_DEPOT_DONE:
                    self._depot_done(a)
                else:
                    self._order_released()
            if self.fresh or self.t >= self.p.max_time_s:
                return

    def _start_pick(self, p: int, v: int, loc: int) -> None:
        dur = self.pick_duration(int(self.agv_units[v, loc]))
        blocked = self.loc_blocked_until[loc] - self.t
        if blocked > 0:  # the location is being replenished: wait for it, then pick
            self.blocked_wait_s += blocked
            dur += blocked
        self.pk_state[p] = P_PICK
        self.pk_serving[p] = v
        self.agv_state[v] = A_PICKED
        self.agv_wait_s[v] += self.t - self.agv_wait_since[v]
        self.loc_queue_len[loc] -= 1
        self.pk_pick_s[p] += dur - max(blocked, 0.0)
        self.pk_work_from_t[p] = self.t + max(blocked, 0.0)
        self.pk_done_t[p] = self.t + dur
        self._row(v)
        self._row(self.V + p)
        self._push(self.t + dur, E_PICK_DONE, p)

    def _agv_arrive(self, v: int) -> None:
        loc = int(self.agv_tgt[v])
        self.agv_loc[v] = loc
        if loc < self.n_delivery:
            self.agv_state[v] = A_DEPOT
            self._row(v)
            self._push(self.t + self.p.depot_s, E_DEPOT_DONE, v)
            return
        q = self.queues.get(loc)
        if q is None:
            q = self.queues[loc] = deque()
        q.append(v)
        self.agv_state[v] = A_QUEUED
        self.agv_wait_since[v] = self.t
        self.loc_queue_len[loc] += 1
        self._row(v)
        p = int(self.loc_picker[loc])
        if len(q) == 1:
            if p >= 0 and self.pk_state[p] == P_WAIT:
                self._start_pick(p, v, loc)
            elif p < 0 and (self.pk_state == P_IDLE).any():
                self.fresh = True  # a waiting AGV is news to idle pickers

    def _picker_arrive(self, p: int) -> None:
        loc = int(self.pk_tgt[p])
        self.pk_loc[p] = loc
        q = self.queues.get(loc)
        if q and self.agv_state[q[0]] == A_QUEUED:
            self._start_pick(p, q[0], loc)
        else:
            self.pk_state[p] = P_WAIT
            self._row(self.V + p)

    def _pick_done(self, p: int) -> None:
        v = int(self.pk_serving[p])
        loc = int(self.pk_tgt[p])
        q = self.queues[loc]
        q.popleft()
        self.rew_pk[p] += REWARD_PICK
        self.rew_agv[v] += REWARD_RECEIVE
        self.picks_by_picker[p] += 1
        self.lines_done += 1
        if self.replenish_p > 0 and self.rng.random() < self.replenish_p:
            self.loc_blocked_until[loc] = self.t + self.replenish_s
            self.replenishments += 1
        self.agv_need[v, loc] = False
        self.agv_remaining[v] -= 1
        j = self.agv_slot_list[v].index(loc)
        self.agv_slot_list[v][j] = -1
        self.agv_slot_loc[v, j] = -1
        self.order_feat[v, 3 + 3 * j:6 + 3 * j] = 0.0
        self._order_feat(v)
        self.agv_state[v] = A_IDLE
        self.agv_tgt[v] = -1
        self._agv_idle_mask(v)
        self.loc_agv_count[loc] -= 1
        self.pk_state[p] = P_IDLE
        self.pk_tgt[p] = -1
        self.pk_serving[p] = -1
        self.loc_picker[loc] = -1
        self._upd_pk(loc)
        self._row(v)
        self._row(self.V + p)
        self.fresh = True

    def _depot_done(self, v: int) -> None:
        k = int(self.agv_order[v])
        self.rew_agv[v] += REWARD_DELIVER
        self.orders_done += 1
        self.order_done_t[k] = self.t
        self.agv_tgt[v] = -1
        if self._assign_next_order(v):
            self.fresh = True
        self._row(v)

    def _order_released(self) -> None:
        """An order arrived: the lowest-index AGV waiting for one takes it."""
        waiting = np.flatnonzero((self.agv_state == A_RETIRED) & (self.agv_order < 0))
        if waiting.size and self._assign_next_order(int(waiting[0])):
            self._row(int(waiting[0]))
            self.fresh = True

    # ------------------------------------------------------------------ views
    def booked_ahead(self) -> dict[str, np.ndarray]:
        """What the metrics hold that has not happened by ``t``, per agent: walks, travel and picks are booked
        in full when they start, and an AGV's wait when its pick starts. At an episode's end (a truncation
        above all) the walk and pick seconds and the distances still to come are to be taken off, and the waits
        of the AGVs still queued added (``wait_s`` is negative: time not yet booked); ``block_s`` is the replenishment
        wait still to come of a pick waiting out a block."""
        t = self.t
        walking = self.pk_state == P_WALK
        walk_s = np.where(walking, np.maximum(self.pk_arrive_t - t, 0.0), 0.0)
        picking = self.pk_state == P_PICK
        pick_s = np.where(picking, np.maximum(self.pk_done_t - np.maximum(self.pk_work_from_t, t), 0.0), 0.0)
        travelling = self.agv_state == A_TRAVEL
        agv_m = np.where(travelling, np.maximum(self.agv_arrive_t - t, 0.0), 0.0) * self.p.agv_speed
        queued = self.agv_state == A_QUEUED
        # a pick waiting out a replenishment booked the whole block when it started
        block_s = np.where(picking, np.maximum(self.pk_work_from_t - t, 0.0), 0.0)
        return {"pick_s": pick_s, "block_s": block_s, "walk_s": walk_s, "picker_m": walk_s * self.p.picker_speed,
                "agv_m": agv_m, "wait_s": np.where(queued, self.agv_wait_since - t, 0.0)}

    @property
    def all_done(self) -> bool:
        return self.orders_done >= self.n_orders

    def agv_complete(self) -> np.ndarray:
        """bool [V]: holds an order whose lines are all received."""
        return (self.agv_order >= 0) & (self.agv_remaining == 0)
