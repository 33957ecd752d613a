"""Follow Me (FM): AGVs grouped with a picker follow it (paper, Heuristic Solutions).

* AGV ``v`` belongs to picker ``v % n_pickers``'s group.
* The group's open orders are concatenated into one list of stops (item
  location, AGV) and ordered by a TSP route (open path) from the picker's
  position; the route is recomputed whenever a new order joins the group and
  otherwise consumed in order.
* An idle AGV heads to its first stop on the group route, so the group's AGVs
  wait at the picks ahead of the picker (AGVs are faster than pickers); with a
  complete order it goes to the nearest delivery location and, with its next
  order, rejoins the group.
* A free picker walks to the next stop on the route once its AGV is at it or on
  its way there (when the AGV is being dispatched in this very step, the picker
  waits for the 0 s follow-up decision). Stops whose AGV is still bound for
  another stop (after a re-plan) are passed over until it arrives.

Reads the env's state through the ``PTGEnv`` it was reset with.
"""

from __future__ import annotations

import numpy as np

from warehouse.envs.ptg.events import A_IDLE, P_IDLE
from warehouse.heuristics.aisle_routing import check_routing, route


class FollowMe:
    def __init__(self, *, routing: str = "tsp"):
        self.routing = check_routing(routing)
        self.env = None

    def reset(self, env, seed: int | None = None) -> None:
        if getattr(env, "paradigm", None) != "ptg":
            raise ValueError("FM needs a PTG env (warehouse.envs.ptg.PTGEnv)")
        self.env = env
        lay = env.layout
        V, P = env.n_agents["agv"], env.n_agents["picker"]
        self.group_of_agv = np.arange(V) % P
        self.members = [np.flatnonzero(self.group_of_agv == g) for g in range(P)]
        self.routes: list[list[tuple[int, int]]] = [[] for _ in range(P)]
        self.known_orders: list[set[int]] = [set() for _ in range(P)]
        dep = np.arange(lay.n_delivery)
        items = np.arange(lay.n_locations)
        self.nearest_depot = dep[np.argmin(lay.location_distance(items[:, None], dep[None, :]), axis=1)]

    def _refresh(self, g: int) -> list[tuple[int, int]]:
        sim = self.env.sim
        r = self.routes[g]
        need = sim.agv_need
        orders = {int(sim.agv_order[v]) for v in self.members[g]
                  if sim.agv_order[v] >= 0 and sim.agv_remaining[v] > 0}
        if not orders <= self.known_orders[g]:
            stops = [(int(l), int(v)) for v in self.members[g] for l in np.flatnonzero(need[v])]
            p = int(sim.pk_tgt[g]) if sim.pk_tgt[g] >= 0 else int(sim.pk_loc[g])
            order = route(self.env.layout, [l for l, _ in stops], p, None, self.routing)
            rank = {l: i for i, l in enumerate(order.tolist())}
            r = sorted(stops, key=lambda s: (rank[s[0]], s[1]))
            self.routes[g] = r
            self.known_orders[g] = orders
        else:
            r = [s for s in r if need[s[1], s[0]]]
            self.routes[g] = r
        return r

    def act(self, obs, mask) -> dict[str, np.ndarray]:
        env, sim = self.env, self.env.sim
        V, P = env.n_agents["agv"], env.n_agents["picker"]
        a_agv = np.zeros(V, dtype=np.int64)
        a_pk = np.zeros(P, dtype=np.int64)
        idle_agv = np.flatnonzero(sim.agv_state == A_IDLE)
        idle_pk = sim.pk_state == P_IDLE
        groups = set(self.group_of_agv[idle_agv].tolist()) | set(np.flatnonzero(idle_pk).tolist())
        for g in sorted(groups):
            r = self._refresh(g)
            for v in idle_agv[self.group_of_agv[idle_agv] == g]:
                v = int(v)
                if sim.agv_remaining[v] == 0:
                    a_agv[v] = int(self.nearest_depot[int(sim.agv_loc[v])]) + 1
                    continue
                for l, u in r:
                    if u == v:
                        a_agv[v] = l + 1
                        break
            if idle_pk[g]:
                row = sim.pk_row
                for l, u in r:
                    if sim.agv_state[u] == A_IDLE:
                        break  # its AGV is dispatched now: go there once the AGV is on its way
                    if sim.agv_tgt[u] == l:
                        if row[l + 1]:  # legal: our AGV targets it and no picker does
                            a_pk[g] = l + 1
                        break
                    # Its AGV is still bound for an earlier stop: take the next one meanwhile.
        return {"agv": a_agv, "picker": a_pk}
