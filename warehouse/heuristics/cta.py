"""CTA (Closest Task Assignment): TA-RWARE's GTP heuristic behind the Policy interface.

Every step:

1. each requested shelf (in request-queue order) without an AGV goes to the
   closest free AGV (idle, empty-handed, without a mission), by planned path length;
2. an AGV that has loaded its shelf goes to the closest delivery cell; after the
   delivery it takes the shelf to the closest free rack location no other mission
   targets; once it has unloaded there its mission ends;
3. pickers are statically partitioned over the rack sections (zones split into
   ``n_pickers`` contiguous groups; with more pickers than zones, a zone's pickers
   share it: ``heuristics.zone_owners``); each serves the rack locations that AGV
   missions (fetch or return) target inside its partition, first come first served
   (missions ordered by when they last changed state).

The policy reads the env's state (positions, carried shelves, requests, path
lengths) through the ``GtpEnv`` it was reset with; ``obs``/``mask`` are unused.
Path lengths come from the same planner the agents follow; an unreachable or
zero-length plan counts as length 0, as in TA-RWARE.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from warehouse.heuristics.zone_owners import zone_owners

PICKING, DELIVERING, RETURNING = 1, 2, 3


@dataclass
class _Mission:
    kind: int
    loc: int               # location index (action = loc + 1)
    at_location: bool = False


class ClosestTaskAssignment:
    def __init__(self):
        self.env = None

    def reset(self, env, seed: int | None = None) -> None:
        if getattr(env, "paradigm", None) != "gtp":
            raise ValueError("CTA needs a GTP env (warehouse.envs.gtp.GtpEnv)")
        self.env = env
        self.n_agvs = env.n_agents["agv"]
        self.n_pickers = env.n_agents["picker"]
        self.n_delivery = env.n_delivery
        owns = zone_owners(env.n_zones, self.n_pickers)[:, env.layout.location_zone]   # [picker, location]
        self.pickers_of_loc = [np.flatnonzero(owns[:, loc]).tolist() for loc in range(owns.shape[1])]
        self.agv_missions: OrderedDict[int, _Mission] = OrderedDict()
        self.agv_item: dict[int, int] = {}
        self.picker_missions: OrderedDict[int, _Mission] = OrderedDict()

    def act(self, obs=None, mask=None) -> dict[str, np.ndarray]:
        env = self.env
        if env is None:
            raise RuntimeError("call reset(env, seed) first")
        core = env.core
        n_agvs, nd = self.n_agvs, self.n_delivery
        pos, busy, carrying = core.pos, core.busy, core.carrying
        missions, items = self.agv_missions, self.agv_item

        # 1. requested shelves -> closest free AGV
        taken = set(items.values())
        for shelf in core.requests:
            if shelf in taken:
                continue
            free = [a for a in range(n_agvs) if not busy[a] and carrying[a] < 0 and a not in missions]
            if not free:
                break
            loc = int(core.shelf_loc[shelf])
            if loc < 0:
                continue  # being carried: not on a rack
            loc += nd
            dist = [env.path_length(a, loc) for a in free]
            agv = free[int(np.argmin(dist))]
            missions[agv] = _Mission(PICKING, loc)
            items[agv] = shelf
            taken.add(shelf)

        # 2. mission progress
        for agv in range(n_agvs):
            m = missions.get(agv)
            if m is not None and pos[agv] == env.location_cell(m.loc):
                m.at_location = True
            if m is None or busy[agv]:
                continue
            if m.kind == PICKING and m.at_location and carrying[agv] >= 0:
                dist = [env.path_length(agv, g) for g in range(nd)]
                del missions[agv]
                m = missions[agv] = _Mission(DELIVERING, int(np.argmin(dist)))
            if m.kind == DELIVERING and m.at_location and carrying[agv] >= 0:
                empty = np.flatnonzero(env.empty_racks()) + nd
                claimed = {x.loc for x in missions.values()}
                cands = [int(l) for l in empty if int(l) not in claimed]
                if cands:
                    dist = [env.path_length(agv, l) for l in cands]
                    del missions[agv]
                    m = missions[agv] = _Mission(RETURNING, cands[int(np.argmin(dist))])
            if m.kind == RETURNING and m.at_location and carrying[agv] < 0:
                del missions[agv]
                items.pop(agv, None)

        # 3. pickers serve the racks AGV missions target in their partition, FCFS
        pm = self.picker_missions
        for m in missions.values():
            if m.kind in (PICKING, RETURNING):
                # the closest free one of the location's pickers (its only one when there are no more pickers
                # than zones, TA-RWARE's partition), unless one already serves it
                free = [p for p in self.pickers_of_loc[m.loc] if p not in pm]
                if free and m.loc not in {x.loc for x in pm.values()}:
                    p = free[0] if len(free) == 1 else min(free, key=lambda q: env.path_length(n_agvs + q, m.loc))
                    pm[p] = _Mission(PICKING, m.loc)
        for p in range(self.n_pickers):
            m = pm.get(p)
            if m is not None and pos[n_agvs + p] == env.location_cell(m.loc):
                del pm[p]

        agv_act = np.zeros(n_agvs, dtype=np.int64)
        for agv, m in missions.items():
            if not busy[agv]:
                agv_act[agv] = m.loc + 1
        pick_act = np.zeros(self.n_pickers, dtype=np.int64)
        for p, m in pm.items():
            pick_act[p] = m.loc + 1
        return {"agv": agv_act, "picker": pick_act}
