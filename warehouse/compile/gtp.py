"""GTP rack-block grid in TA-RWARE's geometry.

TA-RWARE (_make_layout_from_params) with highway width w, column length h and width cw:
rows = w + (h + w) * rack_rows + delivery_rows, cols = w + (cw + w) * rack_columns.
A row is a highway if it is in the top border, in the w rows after each block row, or
in the delivery band; a column likewise. Shelf cells are the rest; goals sit in the last
row under every non-highway column. Items are numbered column-major (col outer, row
inner), exactly TA-RWARE's action order after the goals.
"""

from __future__ import annotations

import numpy as np

from warehouse.compile.compiled import CellType
from warehouse.spec.types import GtpGeometry


def grid_shape(g: GtpGeometry) -> tuple[int, int]:
    rows = g.highway_width + (g.column_length + g.highway_width) * g.rack_rows + g.delivery_rows
    cols = g.highway_width + (g.column_width + g.highway_width) * g.rack_columns
    return rows, cols


def build(g: GtpGeometry) -> dict:
    rows, cols = grid_shape(g)
    w = g.highway_width
    r = np.arange(rows)
    c = np.arange(cols)
    hw_row = (r < w) | ((r - w) % (g.column_length + w) >= g.column_length) | (r >= rows - g.delivery_rows)
    hw_col = (c < w) | ((c - w) % (g.column_width + w) >= g.column_width)
    highway = hw_row[:, None] | hw_col[None, :]

    cell_type = np.where(highway, CellType.HIGHWAY, CellType.RACK).astype(np.int8)
    goal_cols = np.flatnonzero(~hw_col)
    cell_type[rows - 1, goal_cols] = CellType.DELIVERY

    item_c, item_r = np.nonzero((cell_type == CellType.RACK).T)   # column-major: col outer, row inner
    block_row = (item_r - w) // (g.column_length + w)
    block_col = (item_c - w) // (g.column_width + w)
    return {
        "cell_type": cell_type,
        "row_pitch_m": np.full(rows, g.cell_size_m),
        "col_pitch_m": np.full(cols, g.cell_size_m),
        "passable": np.ones((rows, cols), dtype=bool),
        "one_way": None,
        "delivery_cells": np.stack([np.full(goal_cols.size, rows - 1), goal_cols], axis=1),
        "item_cells": np.stack([item_r, item_c], axis=1),
        "item_level": np.zeros(item_r.size, dtype=np.int8),
        "item_aisle": np.full(item_r.size, -1, dtype=np.int32),
        "item_section": np.zeros(item_r.size, dtype=np.int32),
        "item_block": np.stack([block_row, block_col], axis=1),
        "highway": highway,
        "item_stand_cells": None,   # workers stand on the shelf cell itself
        "meta": {"rack_blocks": [g.rack_rows, g.rack_columns]},
    }


def unserved_items(cell_type: np.ndarray, highway: np.ndarray, item_cells: np.ndarray) -> np.ndarray:
    """Indices of items whose shelf cell touches no highway cell: pickers (and loaded AGVs,
    which keep to highways) could never get there."""
    padded = np.pad(highway, 1, constant_values=False)
    r, c = item_cells[:, 0] + 1, item_cells[:, 1] + 1
    touches = padded[r - 1, c] | padded[r + 1, c] | padded[r, c - 1] | padded[r, c + 1]
    return np.flatnonzero(~touches)
