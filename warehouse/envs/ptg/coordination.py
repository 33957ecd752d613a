"""What a PTG worker can tell from its observation about the other kind, per action (coordination features).

A PTG pick needs a picker and an AGV at the same location, so a good choice weighs the other
kind's travel, not only one's own (``benchmarks/probe_ptg_coordination.py``: two greedy rules
built on exactly these quantities add about 3% to FM's pick rate). Per candidate location a:

* an AGV sees ``nearest_picker[a]``: the walk of the nearest picker to a, from where that
  picker stands or is walking to (its target; the current location when idle);
* a picker sees ``wait[a]``: how long it would wait at a for the AGV heading there, in the
  metres it could have walked meanwhile: ``max(0, agv_travel * picker_speed / agv_speed - own_walk)``,
  0 where no busy AGV is headed. ``own_walk + wait`` is when the pick could start.

Both are in the units of ``ActionDistances.table`` (divided by the largest distance) and clipped
to [0, 1]. They are computed from the raw observation alone (every agent block holds each
agent's current and target cells and its busy flag), so stored transitions replay them and a
saved policy rebuilds them from its checkpoint. An AGV's travel is measured from the last
location it reached, so a moving AGV's is an overestimate by the part already done.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from warehouse.envs.distances import ActionDistances
from warehouse.envs.ptg import observations as O

CUR, TGT, BUSY = 0, 2, 4   # offsets of the fields inside an agent block (observations.AGENT_FIELDS)


@dataclass
class Coordination:
    distances: ActionDistances
    n_agvs: int
    n_pickers: int
    action_point: np.ndarray      # int64 [n_actions]: the distance-table row of each action's location (-1: no-op)
    picker_per_agv_m: float       # picker metres walked while an AGV travels one metre (picker / AGV speed)

    def __post_init__(self) -> None:
        # one action at each aisle point (the table is [point, action]: a point-to-point distance is a column)
        self._point_action = np.zeros(self.distances.table.shape[0], np.int64)
        has = self.action_point >= 0
        self._point_action[self.action_point[has]] = np.flatnonzero(has)
        block = O.AGENT_DIM * (1 + np.arange(self.n_agvs + self.n_pickers))   # every agent's block, after one's own
        self._cell_columns = block[:, None, None] + np.array([[CUR, CUR + 1], [TGT, TGT + 1]])
        self._agv_busy_columns = block[:self.n_agvs] + BUSY

    def meta(self) -> dict[str, Any]:
        return {"n_agvs": self.n_agvs, "n_pickers": self.n_pickers, "action_point": self.action_point.tolist(),
                "picker_per_agv_m": self.picker_per_agv_m}

    @classmethod
    def from_meta(cls, meta: dict[str, Any], distances: ActionDistances) -> "Coordination":
        return cls(distances, int(meta["n_agvs"]), int(meta["n_pickers"]),
                   np.asarray(meta["action_point"], np.int64), float(meta["picker_per_agv_m"]))

    def _block_positions(self, kind: str, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position ids [N, V + P] of every agent block's current and target cells."""
        _, _, rs, cs = self.distances.fields[kind]
        cells = obs[:, self._cell_columns]                                  # [N, V + P, 2 fields, (row, col)]
        R, C = self.distances.position_of.shape
        row = np.clip(np.rint(cells[..., 0] * rs).astype(np.int64), 0, R - 1)
        col = np.clip(np.rint(cells[..., 1] * cs).astype(np.int64), 0, C - 1)
        pos = self.distances.position_of[row, col]
        if (pos < 0).any():
            raise ValueError(f"{kind} observation: an agent block holds a cell with no distance row")
        return pos[..., 0], pos[..., 1]

    def channel(self, kind: str, obs: np.ndarray) -> np.ndarray:
        """Raw observations [N, obs_dim] of ``kind`` -> float32 [N, n_actions] (the no-op's is 0)."""
        table = self.distances.table
        V, P = self.n_agvs, self.n_pickers
        if kind == "agv":
            stands = self._block_positions(kind, obs)[1][:, V:]                          # [N, P]
            out = table[stands].min(1) if P else np.zeros((len(obs), table.shape[1]), np.float32)
        elif kind == "picker":
            own = table[self.distances.positions(kind, obs)]                             # [N, A]
            cur, tgt = (p[:, :V] for p in self._block_positions(kind, obs))              # [N, V]
            n, v = np.nonzero(obs[:, self._agv_busy_columns] > 0.5)                     # busy AGVs head to tgt
            travel = table[cur[n, v], self._point_action[tgt[n, v]]] * self.picker_per_agv_m
            by_point = np.full((len(obs), len(self._point_action) + 1), np.inf)          # last column: the no-op's
            np.minimum.at(by_point, (n, tgt[n, v]), travel)
            agv_m = by_point[:, self.action_point]                                       # [N, A]
            out = np.where(np.isfinite(agv_m), np.maximum(agv_m - own, 0.0), 0.0)
        else:
            raise ValueError(f"no coordination features for kind {kind!r}")
        out = np.clip(out, 0.0, 1.0).astype(np.float32)
        out[:, 0] = 0.0
        return out
