"""Observation vectors of the GTP env, built by one gather per kind.

Every step writes one flat *source* vector:

    [agent segments ... | rack pairs ...]

where an AGV's segment is ``(carrying, carrying_requested, loading, row, col,
target_row, target_col)`` (7 values), a picker's ``(row, col, target_row,
target_col)`` (4), and each rack location contributes ``(occupied, requested)``
in zone order (TA-RWARE's rack-section order). A missing target reads (0, 0).
Each observation is a fixed index pattern into that vector, precomputed once:

partial (TA-RWARE's default, the paper's):
  AGV    = own segment (7) + every other agent's (row, col, target_row, target_col) (4 each)
           + all rack pairs                 -> 7 + 4 (n - 1) + 2 n_items  (Small 371, Large 983)
  picker = own segment (4) + every other agent's segment (7 per AGV, 4 per picker)
                                            -> 7 n_agv + 4 n_pickers       (Small 72, Large 126)
global:
  any    = own segment + every other agent's segment + all rack pairs (Small 392, Large 1022)
state()  = all segments in agent order + all rack pairs (same length as global).
manager  = every agent's (row, col, target_row, target_col) + every AGV's
           (carrying, requested, loading) + all rack pairs (the paper's O^m).
"""

from __future__ import annotations

import numpy as np


class ObsLayout:
    """Index patterns for one (n_agvs, n_pickers, n_items) configuration."""

    def __init__(self, n_agvs: int, n_pickers: int, n_items: int, rack_order: np.ndarray, mode: str):
        if mode not in ("partial", "global"):
            raise ValueError(f"observation mode must be 'partial' or 'global', got {mode!r}")
        n = n_agvs + n_pickers
        seg_len = [7] * n_agvs + [4] * n_pickers
        seg_off = np.concatenate([[0], np.cumsum(seg_len)]).astype(np.int64)
        self.n_agents_len = int(seg_off[-1])
        self.size = self.n_agents_len + 2 * n_items
        rack = np.arange(self.n_agents_len, self.size)
        segs = [np.arange(seg_off[i], seg_off[i + 1]) for i in range(n)]
        loc4 = [s[-4:] for s in segs]  # (row, col, target_row, target_col) of each agent
        # Where each piece of data is written in the source vector.
        self.status_idx = np.concatenate([segs[i][:3] for i in range(n_agvs)]).reshape(n_agvs, 3)
        self.pos_idx = np.stack([s[0:2] for s in loc4])      # [n, 2]
        self.target_idx = np.stack([s[2:4] for s in loc4])   # [n, 2]
        self.rack_order = np.asarray(rack_order, dtype=np.int64)  # item index at each rack slot

        def other(i, parts):
            return [parts[j] for j in range(n) if j != i]

        if mode == "partial":
            agv = [np.concatenate([segs[i], *other(i, loc4), rack]) for i in range(n_agvs)]
            pick = [np.concatenate([segs[i], *other(i, segs)]) for i in range(n_agvs, n)]
        else:
            agv = [np.concatenate([segs[i], *other(i, segs), rack]) for i in range(n_agvs)]
            pick = [np.concatenate([segs[i], *other(i, segs), rack]) for i in range(n_agvs, n)]
        self.gather = {
            "agv": np.stack(agv),
            "picker": np.stack(pick) if pick else np.zeros((0, len(agv[0]) if mode == "global" else
                                                           self.n_agents_len - 4), dtype=np.int64),
        }
        self.state_idx = np.concatenate([*segs, rack])
        self.manager_idx = np.concatenate([*loc4, *[segs[i][:3] for i in range(n_agvs)], rack])
        self.dim = {k: int(v.shape[1]) for k, v in self.gather.items()}

    def field_table(self, n_agvs: int, n_pickers: int, n_items: int) -> list[tuple[str, int, int, str]]:
        """(vector, start, length, content) rows for every observation vector (docs/gtp.md)."""
        rows = []
        n = n_agvs + n_pickers
        agv_own = "own (carrying, carrying_requested, loading, row, col, target_row, target_col)"
        pick_own = "own (row, col, target_row, target_col)"
        racks = "per rack location, zone order: (occupied, requested)"
        d_agv, d_pick = self.dim["agv"], self.dim["picker"]
        if d_agv == 7 + 4 * (n - 1) + 2 * n_items:  # partial
            rows += [("agv", 0, 7, agv_own),
                     ("agv", 7, 4 * (n - 1), ("each other agent (AGVs then pickers, self skipped): "
                                               "(row, col, target_row, target_col)")),
                     ("agv", 7 + 4 * (n - 1), 2 * n_items, racks),
                     ("picker", 0, 4, pick_own),
                     ("picker", 4, d_pick - 4, ("each other agent, self skipped: AGV 7 values as own AGV "
                                                "block, picker 4 values"))]
        else:
            rows += [(k, 0, 7 if k == "agv" else 4, agv_own if k == "agv" else pick_own) for k in ("agv", "picker")]
            rows += [(k, 7 if k == "agv" else 4, self.n_agents_len - (7 if k == "agv" else 4),
                      "each other agent, self skipped (7 per AGV, 4 per picker)") for k in ("agv", "picker")]
            rows += [(k, self.n_agents_len, 2 * n_items, racks) for k in ("agv", "picker")]
        rows += [("state", 0, self.n_agents_len, "every agent in order (7 per AGV, 4 per picker)"),
                 ("state", self.n_agents_len, 2 * n_items, racks),
                 ("manager", 0, 4 * n, "every agent: (row, col, target_row, target_col)"),
                 ("manager", 4 * n, 3 * n_agvs, "every AGV: (carrying, carrying_requested, loading)"),
                 ("manager", 4 * n + 3 * n_agvs, 2 * n_items, racks)]
        return rows
