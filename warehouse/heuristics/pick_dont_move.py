"""Pick, Don't Move (PDM): pickers own zones, AGVs roam (paper, Heuristic Solutions).

* Zones (the layout's partitions) are split into ``n_pickers`` contiguous groups;
  picker ``p`` owns group ``p``. With more pickers than zones the pickers are split
  over the zones instead, and a zone's pickers share it (one picker per zone left
  the others idle: 5 pickers on 3 zones picked what 3 did).
* An AGV visits its order's item locations in route order (TSP from where it is
  when the order starts to a delivery location, of several the one that makes the
  route shortest; ``routing`` picks an aisle routing instead), then goes to that one.
* A free picker serves the AGVs already waiting in its zones, the nearest first
  (shortest walk; ties: lower location id). With ``anticipate=True`` it also
  walks to AGVs still on their way into its zones (nearest first).

Reads the env's state through the ``PTGEnv`` it was reset with.
"""

from __future__ import annotations

import numpy as np

from warehouse.envs.ptg.events import A_IDLE, A_QUEUED, P_IDLE
from warehouse.heuristics.aisle_routing import check_routing, route
from warehouse.heuristics.zone_owners import zone_owners


class _AgvRouter:
    """Per-AGV route over its current order, computed when the order starts."""

    def __init__(self, env, routing: str):
        self.env = env
        self.routing = routing
        lay = env.layout
        V = env.n_agents["agv"]
        self.route: list[list[int]] = [[] for _ in range(V)]
        self.order_of_route = np.full(V, -1, dtype=np.int64)
        self.end_depot = np.full(V, -1, dtype=np.int64)   # where the planned route ends
        dep = np.arange(lay.n_delivery)
        items = np.arange(lay.n_locations)
        self.nearest_depot = dep[np.argmin(lay.location_distance(items[:, None], dep[None, :]), axis=1)]

    def next_target(self, v: int) -> int:
        """Location AGV ``v`` should head to now (it is idle)."""
        sim = self.env.sim
        cur = int(sim.agv_loc[v])
        k = int(sim.agv_order[v])
        if sim.agv_remaining[v] == 0:   # to the depot its route was planned to end at
            return int(self.end_depot[v]) if self.order_of_route[v] == k else int(self.nearest_depot[cur])
        if self.order_of_route[v] != k:
            self.route[v], self.end_depot[v] = self._plan(np.flatnonzero(sim.agv_need[v]), cur)
            self.order_of_route[v] = k
        r = self.route[v]
        need = sim.agv_need[v]
        while r and not need[r[0]]:
            r.pop(0)
        return r[0]

    def _plan(self, locs: np.ndarray, start: int) -> tuple[list[int], int]:
        """The order's visiting order and the depot it ends at, the shortest over the depots: the route was
        planned to end at the depot nearest the order's start, and the AGV then went to the one nearest its
        last stop (the same depot on every shipped layout, which has one)."""
        lay = self.env.layout
        best: tuple[float, list[int], int] | None = None
        for end in range(lay.n_delivery):
            order = route(lay, locs, start, end, self.routing).tolist()
            stops = [start, *order, end]
            length = float(lay.location_distance(np.array(stops[:-1]), np.array(stops[1:])).sum())
            if best is None or length < best[0]:
                best = (length, order, end)
        return best[1], best[2]


class PickDontMove:
    def __init__(self, *, routing: str = "tsp", anticipate: bool = False):
        self.routing = check_routing(routing)
        self.anticipate = anticipate
        self.env = None

    def reset(self, env, seed: int | None = None) -> None:
        if getattr(env, "paradigm", None) != "ptg":
            raise ValueError("PDM needs a PTG env (warehouse.envs.ptg.PTGEnv)")
        self.env = env
        lay = env.layout
        P = env.n_agents["picker"]
        self.owns_loc = zone_owners(lay.n_zones, P)[:, lay.location_zone]   # [picker, location]
        self.router = _AgvRouter(env, self.routing)
        self._di = lay.location_dist_index
        self._dist = lay.dist_m

    def act(self, obs, mask) -> dict[str, np.ndarray]:
        env, sim = self.env, self.env.sim
        a_agv = np.zeros(env.n_agents["agv"], dtype=np.int64)
        for v in np.flatnonzero(sim.agv_state == A_IDLE):
            a_agv[v] = self.router.next_target(int(v)) + 1
        a_pk = np.zeros(env.n_agents["picker"], dtype=np.int64)
        free = np.flatnonzero(sim.pk_state == P_IDLE)
        if free.size and sim.n_pk_opts:
            opts = sim.pk_row[1:].astype(bool)
            waiting = opts & (sim.loc_queue_len > 0)
            heads_waiting = np.flatnonzero(waiting)
            heads_waiting = heads_waiting[[sim.agv_state[sim.queues[int(l)][0]] == A_QUEUED
                                           for l in heads_waiting]] if heads_waiting.size else heads_waiting
            coming = np.flatnonzero(opts) if self.anticipate else np.zeros(0, dtype=np.int64)
            taken: set[int] = set()
            for p in free:
                p = int(p)
                for cand in (heads_waiting, coming):
                    mine = cand[self.owns_loc[p, cand]] if cand.size else cand
                    mine = [l for l in mine.tolist() if l not in taken]
                    if mine:
                        d = self._dist[self._di[int(sim.pk_loc[p])], self._di[mine]]
                        l = mine[int(np.argmin(d))]
                        taken.add(l)
                        a_pk[p] = l + 1
                        break
        return {"agv": a_agv, "picker": a_pk}
