"""Valid-action masks of the GTP env (TA-RWARE's rules), vectorised.

Columns: 0 no-op (always 1), 1..n_delivery delivery cells, then rack locations.

AGVs: delivery cells only while carrying; racks that are free (no shelf, no
loaded AGV standing there) while carrying; racks holding a requested shelf while
empty-handed. Racks that any AGV currently targets are masked for all AGVs.
Pickers: never delivery cells; only racks some AGV targets, minus racks another
picker already targets.
"""

from __future__ import annotations

import numpy as np


def build_masks(*, n_delivery: int, n_actions: int, carrying: np.ndarray, requested: np.ndarray,
                empty: np.ndarray, agv_targets: np.ndarray, picker_targets: np.ndarray) -> dict[str, np.ndarray]:
    """``*_targets`` are location indices (-1 = none); returns int8 masks per kind."""
    n_agv, n_pick = carrying.shape[0], picker_targets.shape[0]
    first_rack = 1 + n_delivery
    agv_racks = agv_targets[agv_targets >= n_delivery] - n_delivery
    pick_racks = picker_targets[picker_targets >= n_delivery] - n_delivery
    agv = np.zeros((n_agv, n_actions), dtype=np.int8)
    agv[:, 1:first_rack] = carrying[:, None]
    agv[:, first_rack:] = np.where(carrying[:, None], empty[None, :], requested[None, :])
    agv[:, first_rack + agv_racks] = 0
    agv[:, 0] = 1
    pick_row = np.zeros(n_actions, dtype=np.int8)
    pick_row[first_rack + agv_racks] = 1
    pick_row[first_rack + pick_racks] = 0
    pick_row[0] = 1
    picker = np.broadcast_to(pick_row, (n_pick, n_actions)).copy()
    return {"agv": agv, "picker": picker}
