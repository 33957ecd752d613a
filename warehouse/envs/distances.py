"""Travel distance from where an agent stands to each of its actions' locations.

An env that offers ``action_distances()`` lets a learner score every candidate
location by how far it is (``TrainConfig.distance_features``). A network that
reads locations only as coordinates in an observation has to learn "near" for
each of hundreds of output units on its own; a greedy nearest-location rule
alone makes FM's pick rate on PTG Medium, where the plain learners stall 15%
below it (docs/learners.md).

The position is read from the agent's own raw observation (its row and column,
scaled back to grid indices), so stored observations need nothing new and a
saved policy rebuilds its table from the env's layout.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass
class ActionDistances:
    """``table[position, action]``: travel distance in [0, 1] (divided by the largest); the no-op's is 0.

    ``position_of[row, col]`` is the position id of a grid cell (-1 where no agent can stand);
    ``fields[kind] = (row_index, col_index, row_scale, col_scale)`` says where a kind's raw
    observation holds the agent's own cell: ``row = round(obs[row_index] * row_scale)``.
    """

    table: np.ndarray
    position_of: np.ndarray
    fields: dict[str, tuple[int, int, float, float]]

    def positions(self, kind: str, obs: np.ndarray) -> np.ndarray:
        """Raw observations [N, obs_dim] of ``kind`` -> position ids int64 [N]."""
        ri, ci, rs, cs = self.fields[kind]
        R, C = self.position_of.shape
        row = np.clip(np.rint(obs[:, ri] * rs), 0, R - 1).astype(np.int64)
        col = np.clip(np.rint(obs[:, ci] * cs), 0, C - 1).astype(np.int64)
        pos = self.position_of[row, col]
        if (pos < 0).any():
            j = int(np.flatnonzero(pos < 0)[0])
            raise ValueError(f"{kind} observation {j}: cell ({row[j]}, {col[j]}) has no distance row")
        return pos

    def meta(self) -> dict[str, Any]:
        """What a checkpoint's spec keeps (the table itself travels in the model's state dict)."""
        return {"table_shape": list(self.table.shape), "position_of": self.position_of.tolist(),
                "fields": {k: list(v) for k, v in self.fields.items()}}


def normalised(table: np.ndarray) -> np.ndarray:
    """Distances divided by the largest finite one; unreachable = 1; float32."""
    t = np.asarray(table, dtype=np.float64)
    finite = np.isfinite(t)
    top = t[finite].max() if finite.any() else 1.0
    return np.where(finite, t / max(top, 1e-9), 1.0).astype(np.float32)
