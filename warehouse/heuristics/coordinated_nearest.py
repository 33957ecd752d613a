"""Coordinated Nearest (CN): NL with picker-AGV coordination, the strongest PTG heuristic shipped.

A PTG pick needs a picker and an AGV at the same place, so each side weighs the other's travel:

* an AGV with item lines left goes to the line that minimises its own travel plus ``weight``
  times the walk of the nearest picker to it (from the picker's target, or where it stands
  when free); with its order complete it goes to the nearest delivery location, as NL does;
* a free picker goes where the pick can start soonest: the location among those its mask
  allows whose ``max(own arrival, arrival of the AGV headed there)`` is earliest. Pickers
  deciding in one step never choose the same location.

Without the coordination (``weight=0, soonest_pick=False``) it is NL move for move (tested).
The default ``weight=2`` was the best of 1, 2, 3 and 5 on seeds 1000-1019 of PTG Medium and
Large (Medium 1,258 / 1,273 / 1,268 / 1,266; Large 1,194 / 1,219 / 1,216 / 1,212), seeds that
no reported figure uses.
On FM's own 100 episodes it adds +3.6% to FM on PTG Medium and +3.9% on PTG Large
(``benchmarks/results/ptg_coordination_probe.txt``). It reads the simulator's state through
the ``PTGEnv`` it was reset with, as FM and PDM do; the learners' coordination features
(``warehouse.envs.ptg.coordination``) carry the same two numbers from observations alone.
"""

from __future__ import annotations

import numpy as np

from warehouse.heuristics.nearest import NearestLocation


class CoordinatedNearest(NearestLocation):
    def __init__(self, weight: float = 2.0, soonest_pick: bool = True) -> None:
        super().__init__()
        if not np.isfinite(weight) or weight < 0:
            raise ValueError(f"weight (metres of picker walk per metre of AGV travel) must be >= 0, got {weight}")
        self.weight, self.soonest_pick = float(weight), bool(soonest_pick)

    def act(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        if self.env is None:
            raise RuntimeError("call reset(env, seed) before act()")
        cur, V = self.env.sim.cur, self.env.n_agents["agv"]
        m_agv, m_pk = np.asarray(mask["agv"]) != 0, np.asarray(mask["picker"]) != 0
        agv = np.zeros(V, np.int64)
        walk = None   # computed once, when some AGV has item lines to choose from
        for v in np.flatnonzero(m_agv[:, 1:].any(1)).tolist():
            valid = m_agv[v, 1:]
            if walk is None and valid[self.env.layout.n_delivery:].any():
                walk = self.picker_walk()
            score = self.agv_scores(v, valid, walk)
            if score is None:                                    # delivering: NL's choice, the nearest depot
                score = np.where(valid, self._from[int(cur[v])], np.inf)
            agv[v] = int(np.argmin(score)) + 1
        picker = self._soonest_picks(m_pk) if self.soonest_pick else self.nearest(m_pk, cur[V:], unique=True)
        return {"agv": agv, "picker": picker}

    def picker_walk(self) -> np.ndarray:
        """[L] metres from each location to the nearest picker (from its target, or where it stands)."""
        sim = self.env.sim
        return self._from[np.where(sim.pk_tgt >= 0, sim.pk_tgt, sim.pk_loc)].min(0)

    def agv_scores(self, v: int, valid: np.ndarray, picker_walk: np.ndarray) -> np.ndarray | None:
        """AGV ``v``'s score per location (lower is better, inf where ``valid`` [L] is False); None
        when it has no item line to choose (delivering, or nothing to do)."""
        if not valid[self.env.layout.n_delivery:].any():        # locations 0..n_delivery-1 are delivery points
            return None
        return np.where(valid, self._from[int(self.env.sim.cur[v])] + self.weight * picker_walk, np.inf)

    def agv_there(self) -> np.ndarray:
        """[L] when an AGV headed to each location is there (now, where none is headed)."""
        sim = self.env.sim
        there = np.full(sim.L, np.inf)
        headed = sim.agv_tgt >= 0
        np.minimum.at(there, sim.agv_tgt[headed], np.maximum(sim.agv_arrive_t[headed], sim.t))
        return np.where(np.isfinite(there), there, sim.t)

    def pick_starts(self, p: int, valid: np.ndarray, agv_there: np.ndarray) -> np.ndarray:
        """Picker ``p``'s pick start time per location (inf where ``valid`` [L] is False)."""
        sim = self.env.sim
        arrive = sim.t + self._from[int(sim.cur[self.env.n_agents["agv"] + p])] / sim.p.picker_speed
        return np.where(valid, np.maximum(arrive, agv_there), np.inf)

    def _soonest_picks(self, m: np.ndarray) -> np.ndarray:
        there = self.agv_there()
        actions = np.zeros(m.shape[0], np.int64)
        taken = np.zeros(self.env.sim.L, bool)
        for p in np.flatnonzero(m[:, 1:].any(1)).tolist():
            valid = m[p, 1:] & ~taken
            if not valid.any():
                continue
            loc = int(np.argmin(self.pick_starts(p, valid, there)))
            actions[p] = loc + 1
            taken[loc] = True
        return actions
