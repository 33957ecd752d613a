"""Hand-built PTG layouts for tests and benchmarks (no schema or compiler needed).

``ptg_from_ascii`` turns a character map into a CompiledLayout:

    ``.`` aisle / cross aisle   ``r`` rack face   ``D`` depot   ``#`` blocked

Every rack cell gives ``levels`` item locations, served from the first aisle
cell next to it (left, right, up, down in that order). Cells are
``pitch_m`` metres apart. Locations: depots first (row-major), then items in
row-major order of their rack cell, level inner. ``location_aisle`` = index of
the serving cell's column among the columns that hold serving cells; zones =
aisles unless ``zone_of_aisle`` maps them.
"""

from __future__ import annotations

import numpy as np

from warehouse.compile.compiled import CellType, CompiledLayout
from warehouse.compile.graph import distance_matrix, grid_graph

_CHARS = {".": CellType.HIGHWAY, "r": CellType.RACK, "D": CellType.DELIVERY, "#": CellType.BLOCKED}


def ptg_from_ascii(rows: list[str], *, n_agvs: int, n_pickers: int, levels: int = 1,
                   pitch_m: float = 1.0, agv_speed: float = 2.0, picker_speed: float = 1.0,
                   pick_time_s: float = 8.0, depot_time_s: float = 30.0, episode_orders: int = 80,
                   lines_per_order: dict | None = None, zone_of_aisle: list[int] | None = None,
                   name: str = "ptg-ascii") -> CompiledLayout:
    grid = np.array([[int(_CHARS[ch]) for ch in line] for line in rows], dtype=np.int8)
    R, C = grid.shape
    trav = (grid == CellType.HIGHWAY) | (grid == CellType.DELIVERY)
    node_cell, cell_node, indptr, indices, lengths = grid_graph(trav, np.full(R, pitch_m), np.full(C, pitch_m))

    loc_cell, loc_node, loc_level = [], [], []
    depots = [(r, c) for r in range(R) for c in range(C) if grid[r, c] == CellType.DELIVERY]
    for r, c in depots:
        loc_cell.append((r, c))
        loc_node.append(cell_node[r * C + c])
        loc_level.append(0)
    n_delivery = len(depots)
    for r in range(R):
        for c in range(C):
            if grid[r, c] != CellType.RACK:
                continue
            serve = None
            for dr, dc in ((0, -1), (0, 1), (-1, 0), (1, 0)):
                rr, cc = r + dr, c + dc
                if 0 <= rr < R and 0 <= cc < C and grid[rr, cc] == CellType.HIGHWAY:
                    serve = rr * C + cc
                    break
            if serve is None:
                raise ValueError(f"rack cell ({r}, {c}) has no aisle cell next to it")
            for lv in range(levels):
                loc_cell.append((r, c))
                loc_node.append(cell_node[serve])
                loc_level.append(lv)
    loc_cell = np.asarray(loc_cell, dtype=np.int32)
    loc_node = np.asarray(loc_node, dtype=np.int32)
    serve_col = node_cell[loc_node] % C
    item_cols = np.unique(serve_col[n_delivery:])
    aisle = np.full(loc_node.size, -1, dtype=np.int32)
    aisle[n_delivery:] = np.searchsorted(item_cols, serve_col[n_delivery:])
    n_aisles = item_cols.size
    zmap = np.asarray(zone_of_aisle if zone_of_aisle is not None else range(n_aisles), dtype=np.int32)
    n_zones = int(zmap.max()) + 1
    zone = np.full(loc_node.size, n_zones, dtype=np.int32)
    zone[n_delivery:] = zmap[aisle[n_delivery:]]

    uniq, dist_index = np.unique(loc_node, return_inverse=True)
    dist = distance_matrix(indptr, indices, lengths, uniq, uniq)
    profile = {
        "lines_per_order": lines_per_order or {"distribution": "shifted_poisson", "mean": 5.0, "shift": 1},
        "popularity": {"model": "uniform"},
        "release": {"mode": "static", "orders": episode_orders},
    }
    return CompiledLayout(
        name=name, paradigm="ptg", source_hash="", grid_shape=(R, C), cell_type=grid,
        row_pitch_m=np.full(R, pitch_m), col_pitch_m=np.full(C, pitch_m),
        node_cell=node_cell, cell_node=cell_node, csr_indptr=indptr, csr_indices=indices,
        csr_length_m=lengths, n_delivery=n_delivery, location_cell=loc_cell,
        location_node=loc_node, location_zone=zone, location_level=np.asarray(loc_level, np.int8),
        location_aisle=aisle, location_section=np.zeros(loc_node.size, np.int32),
        zone_names=tuple(f"zone{z}" for z in range(n_zones)),
        highway=np.zeros((0, 0), dtype=bool),
        location_dist_index=dist_index.astype(np.int32), dist_m=dist.astype(np.float32),
        workers={"agv": {"count": n_agvs, "speed_m_s": agv_speed, "depot_time_s": depot_time_s},
                 "picker": {"count": n_pickers, "speed_m_s": picker_speed, "pick_time_s": pick_time_s}},
        time_model={"kind": "event", "episode_orders": episode_orders},
        orders=profile, episode={}, meta={"source": name},
    )


def aisle_ascii(aisles: int, bays: int, *, depot_col: int = 1) -> list[str]:
    """A block of ``aisles`` parallel vertical aisles, ``bays`` rack cells deep on both
    sides, front and back cross aisles, the depot below the front cross aisle."""
    cols = 3 * aisles + 1
    lines = ["." * cols]
    for _ in range(bays):
        row = []
        for c in range(cols):
            row.append("." if c % 3 == 1 else ("r" if c < cols - 1 or c % 3 != 0 else "#"))
        lines.append("".join(row)[:cols])
    lines.append("." * cols)
    depot = ["#"] * cols
    depot[depot_col] = "D"
    lines.append("".join(depot))
    return lines
