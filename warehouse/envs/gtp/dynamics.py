"""TA-RWARE's step, phase by phase, on plain per-agent state.

Agents are indexed AGVs first, then pickers (the order TA-RWARE processes them
in, which matters: a picker sees this step's request of the AGV it waits for).
A step runs:

1. ``assign``: idle agents take their new target (plan a path); busy agents
   request the next micro action of their path (turn / forward / toggle load).
2. ``resolve_moves``: RWARE conflict resolution on the graph of intended moves
   (each occupied cell points at the cell its agent wants): a cycle of three or
   more moves together, a head-on swap does not move, a chain ending at a
   standing agent does not move, otherwise the longest chain into a free cell
   moves. Then TA-RWARE's clash rules (an agent never enters a cell occupied at
   the start of the step; head-on meetings count a clash and re-plan around
   agents; pickers and AGVs may share a rack cell).
3. ``resolve_stuck``: an agent that has not moved for more than
   ``stuck_threshold`` steps re-plans around agents; after more than
   ``stuck_release`` steps it gives up (becomes idle) and counts as stuck.
4. ``execute``: moves, turns, loads and unloads. A load or unload needs a picker
   on the cell at the start of the step and rewards that picker.
5. ``deliver``: an AGV on a delivery cell carrying a requested shelf delivers it
   (no picker needed); the request is replaced by a uniformly drawn shelf that is
   neither requested nor carried. With ``delivery_lag`` (default, TA-RWARE's order
   of updates) the cells checked are where AGVs stood at the start of the step, so
   a delivery registers in the step after the AGV arrives.

Per-agent state is kept in Python lists: with 12-21 agents, list indexing beats
numpy scalar access; the observation and mask builders vectorise over it.
Paths are stored reversed (next cell last) so that a move is a ``pop()``.
"""

from __future__ import annotations

import numpy as np

from warehouse.envs.gtp.types import (
    AGV,
    FORWARD,
    LEFT,
    MODE_AGV_FREE,
    MODE_AGV_LOADED,
    MODE_PICKER,
    NOOP,
    PICKER,
    RIGHT,
    TOGGLE,
    GtpParams,
)

# _TURN[heading][wanted heading] -> micro action (clockwise headings UP, RIGHT, DOWN, LEFT).
# A half turn is two right turns, as in TA-RWARE.
_TURN = [[(FORWARD, LEFT, RIGHT, RIGHT)[(h - t) % 4] for t in range(4)] for h in range(4)]


class GtpCore:
    """Mutable state and step phases of one GTP episode (no observations here)."""

    def __init__(self, *, params: GtpParams, planner, cols: int, loc_cell: list[int], n_delivery: int,
                 delivery_cells: frozenset, item_of_cell: dict[int, int], highway_flat: np.ndarray,
                 n_cells: int):
        self.p = params
        self.planner = planner
        self.cols = cols
        self.loc_cell = loc_cell
        self.n_delivery = n_delivery
        self.delivery_cells = delivery_cells
        self.delivery_order = {c: i for i, c in enumerate(loc_cell[:n_delivery])}
        self.item_of_cell = item_of_cell
        self.highway = highway_flat.tolist()
        self.n_cells = n_cells
        n = params.n_agvs + params.n_pickers
        self.n = n
        self.kind = [AGV] * params.n_agvs + [PICKER] * params.n_pickers
        self.agvs = range(params.n_agvs)
        self.pickers = range(params.n_agvs, n)
        # heading index -> flat-cell offset
        self._step_of = {-cols: 0, 1: 1, cols: 2, -1: 3}

    # -- episode start ------------------------------------------------------------------------
    def reset(self, cells: list[int], headings: list[int], requests: list[int], n_shelves: int) -> None:
        n = self.n
        self.pos = list(cells)
        self.head = list(headings)
        self.busy = [False] * n
        self.target = [-1] * n
        self.path: list[list[int]] = [[] for _ in range(n)]
        self.fixing = [0] * n
        self.stuck_pos = list(cells)
        self.stuck_count = [0] * n
        self.carrying = [-1] * n
        self.delivered = [False] * n
        self.req = [NOOP] * n
        # shelves: shelf s starts on item location s
        self.shelf_loc = np.arange(n_shelves, dtype=np.int64)             # item location or -1 (carried)
        self.shelf_at_cell = {self.loc_cell[self.n_delivery + s]: s for s in range(n_shelves)}
        self.requests = list(requests)                                    # queue of shelf ids (order kept)
        self.requested = np.zeros(n_shelves, dtype=bool)
        self.requested[self.requests] = True
        self._rebuild_occupancy()

    def _rebuild_occupancy(self) -> None:
        # Cell -> agent at the start of a step, per kind; the later agent wins a shared cell,
        # as in TA-RWARE's grid layers.
        pos = self.pos
        self.agv_at = {pos[i]: i for i in self.agvs}
        self.picker_at = {pos[i]: i for i in self.pickers}

    def mode(self, i: int) -> int:
        if self.kind[i] == PICKER:
            return MODE_PICKER
        return MODE_AGV_LOADED if self.carrying[i] >= 0 else MODE_AGV_FREE

    def _micro(self, i: int, nxt: int) -> int:
        return _TURN[self.head[i]][self._step_of[nxt - self.pos[i]]]

    def _occupied(self) -> np.ndarray:
        occ = np.zeros(self.n_cells, dtype=bool)
        occ[self.pos_start] = True
        return occ

    # -- phase 1 --------------------------------------------------------------------------------
    def assign(self, actions: list[int], counters: dict) -> None:
        busy, path, req, kind, pos = self.busy, self.path, self.req, self.kind, self.pos
        self.pos_start = list(pos)
        for i in range(self.n):
            req[i] = NOOP
            if self.fixing[i] > 0:
                self.fixing[i] -= 1
            if not busy[i]:
                self.target[i] = -1
                a = actions[i]
                if a:
                    loc = a - 1
                    planned = self.planner.plan(self.mode(i), pos[i], self.loc_cell[loc])
                    if planned:
                        path[i] = list(reversed(planned))
                        busy[i] = True
                        self.target[i] = loc
                        req[i] = self._micro(i, path[i][-1])
                        self.stuck_pos[i] = pos[i]
                        self.stuck_count[i] = 0
                continue
            p = path[i]
            if not p:
                if kind[i] == AGV:
                    req[i] = TOGGLE
                else:
                    busy[i] = False
            else:
                req[i] = self._micro(i, p[-1])
                counters["agv_dist" if kind[i] == AGV else "picker_dist"] += 1
            if len(p) == 1:
                last = p[0]
                if self.carrying[i] >= 0 and last in self.shelf_at_cell:
                    # returning to a rack cell that got filled meanwhile: give up
                    req[i] = NOOP
                    busy[i] = False
                if kind[i] == PICKER:
                    a = self.agv_at.get(last)
                    if a is None or req[a] != TOGGLE:
                        req[i] = NOOP  # wait next to the cell until the AGV is there, loading
                    else:
                        self.stuck_pos[i] = pos[i]
                        self.stuck_count[i] = 0

    # -- phase 2 --------------------------------------------------------------------------------
    def resolve_moves(self) -> int:
        n, pos, req, path = self.n, self.pos, self.req, self.path
        want = [path[i][-1] if req[i] == FORWARD else pos[i] for i in range(n)]
        # One node per occupied cell, represented by its AGV if it has one (TA-RWARE looks
        # the AGV layer up first); each representative points at the cell it wants.
        rep = {pos[i]: i for i in self.pickers}
        rep.update(self.agv_at)
        committed = set()
        root: dict[int, object] = {}
        depth: dict[int, int] = {}
        for start in rep.values():
            if start in root:
                continue
            trail = []
            on_trail = {}
            i = start
            while True:
                if i in root:
                    r, d = root[i], depth[i]
                    break
                if i in on_trail:  # a cycle closes at i
                    cyc = trail[on_trail[i]:]
                    r, d = ("cycle", tuple(cyc)), 0
                    for j in cyc:
                        root[j], depth[j] = r, 0
                    trail = trail[:on_trail[i]]
                    break
                on_trail[i] = len(trail)
                trail.append(i)
                t = want[i]
                if t == pos[i]:
                    continue_to = i  # self loop: a standing agent
                else:
                    continue_to = rep.get(t)
                if continue_to is None:  # free cell: a chain ends here
                    r, d = ("sink", t), 0
                    break
                i = continue_to
            for j in reversed(trail):
                d += 1
                root[j], depth[j] = r, d
        best: dict[object, int] = {}
        for i, r in root.items():
            if r[0] == "sink":
                b = best.get(r)
                if b is None or depth[i] > depth[b] or (depth[i] == depth[b] and i < b):
                    best[r] = i
            elif len(r[1]) != 2:  # a swap of two never moves; other cycles move together
                committed.update(r[1])
        for r, i in best.items():
            while True:
                committed.add(i)
                t = want[i]
                i = rep.get(t)
                if i is None:
                    break
        return self._clash_rules(want, committed)

    def _clash_rules(self, want: list[int], committed: set) -> int:
        n, pos, req, path, kind = self.n, self.pos, self.req, self.path, self.kind
        # Only agents whose (position, wanted cell) touch another agent's can meet a rule below,
        # whatever the rules change on the way; the pairs are visited in TA-RWARE's order.
        seen: dict[int, int] = {}
        for i in range(n):
            seen[pos[i]] = seen.get(pos[i], 0) + 1
            if want[i] != pos[i]:
                seen[want[i]] = seen.get(want[i], 0) + 1
        involved = [i for i in range(n) if seen[pos[i]] > 1 or seen[want[i]] > 1]
        clashes = 0
        if len(involved) > 1:
            fix = self.fixing
            for a in involved:
                for o in involved:
                    if a == o:
                        continue
                    a_new = path[a][-1] if req[a] == FORWARD else pos[a]
                    o_new = path[o][-1] if req[o] == FORWARD else pos[o]
                    if not (path[a] and (a_new == pos[o] or a_new == o_new)):
                        continue
                    if not self.highway[a_new] and kind[a] != kind[o]:
                        # pickers and AGVs may share a rack cell (one of each kind)
                        layer = self.picker_at if kind[a] == PICKER else self.agv_at
                        if layer.get(a_new, a) == a:
                            committed.add(a)
                            continue
                    if a_new == pos[o]:
                        req[a] = NOOP
                        # a clash: the other comes at us (or stays), and is not already fixing one
                        if (o_new == pos[a] or o_new == a_new) and req[o] not in (LEFT, RIGHT) and fix[o] == 0:
                            clashes += 1
                            fix[a] = self.p.fixing_clash_steps
                            repaired = self.planner.plan_around(self.mode(a), pos[a], path[a][0], self._occupied())
                            if repaired:
                                path[a] = list(reversed(repaired))
                            else:
                                fix[a] = 0
                    elif a_new == o_new and a_new != pos[a] and fix[a] == 0 and fix[o] == 0:
                        req[a] = NOOP  # both head for one free cell: this one waits
                        fix[a] = self.p.fixing_clash_steps
        for i in range(n):
            if i not in committed:
                req[i] = NOOP
        return clashes

    # -- phase 3 --------------------------------------------------------------------------------
    def resolve_stuck(self) -> int:
        pos, req, busy, path = self.pos, self.req, self.busy, self.path
        lo, hi = self.p.stuck_threshold, self.p.stuck_release
        stucks = 0
        for i in range(self.n):
            r = req[i]
            if not busy[i] or r == LEFT or r == RIGHT or (r == TOGGLE and pos[i] not in self.delivery_cells):
                continue
            if pos[i] == self.stuck_pos[i]:
                self.stuck_count[i] += 1
            else:
                self.stuck_count[i] = 0
                self.stuck_pos[i] = pos[i]
            count = self.stuck_count[i]
            if lo < count < hi:
                req[i] = NOOP
                if path[i]:
                    repaired = self.planner.plan_around(self.mode(i), pos[i], path[i][0], self._occupied())
                    if repaired:
                        path[i] = list(reversed(repaired))
                        if len(repaired) != 1:
                            self.stuck_count[i] = 0
                            self.stuck_pos[i] = pos[i]
                        continue
                else:
                    stucks += 1
                    busy[i] = False
                    self.stuck_count[i] = 0
            if self.stuck_count[i] > hi:
                stucks += 1
                self.stuck_count[i] = 0
                self.stuck_pos[i] = pos[i]
                req[i] = NOOP
                busy[i] = False
        return stucks

    # -- phase 4 --------------------------------------------------------------------------------
    def execute(self, reward: np.ndarray, counters: dict) -> None:
        pos, req, busy = self.pos, self.req, self.busy
        for i in range(self.n):
            r = req[i]
            if r == NOOP:
                continue
            if r == FORWARD:
                pos[i] = self.path[i].pop()
                counters["agv_moves" if self.kind[i] == AGV else "picker_moves"] += 1
            elif r == RIGHT:
                self.head[i] = (self.head[i] + 1) % 4
            elif r == LEFT:
                self.head[i] = (self.head[i] - 1) % 4
            elif r == TOGGLE:
                cell = pos[i]
                picker = self.picker_at.get(cell)  # present since the start of the step
                if self.carrying[i] < 0:
                    shelf = self.shelf_at_cell.get(cell)
                    if shelf is None:
                        busy[i] = False  # nothing to load here (any more)
                    elif picker is not None:
                        del self.shelf_at_cell[cell]
                        self.shelf_loc[shelf] = -1
                        self.carrying[i] = shelf
                        busy[i] = False
                        reward[picker] += 0.1
                        counters["loads"] += 1
                else:
                    if cell in self.delivery_cells or cell in self.shelf_at_cell:
                        busy[i] = False
                    elif not self.highway[cell] and picker is not None:
                        shelf = self.carrying[i]
                        self.shelf_at_cell[cell] = shelf
                        self.shelf_loc[shelf] = self.item_of_cell[cell]
                        self.carrying[i] = -1
                        self.delivered[i] = False
                        busy[i] = False
                        reward[picker] += 0.1
                        counters["unloads"] += 1

    # -- phase 5 --------------------------------------------------------------------------------
    def deliver(self, reward: np.ndarray, rng: np.random.Generator) -> int:
        pos = self.pos_start if self.p.delivery_lag else self.pos
        carrying = self.carrying
        at_goal = [(self.delivery_order[pos[i]], i) for i in self.agvs
                   if carrying[i] >= 0 and pos[i] in self.delivery_cells and self.requested[carrying[i]]]
        if not at_goal:
            return 0
        at_goal.sort()
        for _, i in at_goal:
            shelf = carrying[i]
            free = ~self.requested
            for j in self.agvs:
                if carrying[j] >= 0:
                    free[carrying[j]] = False
            candidates = np.flatnonzero(free)
            new = int(candidates[rng.integers(candidates.size)])
            self.requests[self.requests.index(shelf)] = new
            self.requested[shelf] = False
            self.requested[new] = True
            if not self.delivered[i]:
                self.delivered[i] = True
                reward[i] += 1.0
        return len(at_goal)

    def end_step(self) -> None:
        self._rebuild_occupancy()
