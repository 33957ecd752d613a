"""PTG parallel-aisle sections on a non-uniform grid.

Columns: per aisle three grid columns [rack-left, aisle, rack-right]; the rack columns are
(aisle_spacing - aisle_width) / 2 wide so aisle centres are aisle_spacing apart. Between
sections a wall column (BLOCKED), or a passage split into ~1 m columns that are walkable
only in the rows of the cross aisle the connector joins.
Rows: a depot row on top if a depot is at a front cross aisle; then every section's rows
(front cross aisle, one row per bay with middle cross aisles between, back cross aisle),
top-aligned. Sections with different row profiles are merged on the union of their row
boundaries, so a bay may span several grid rows: its items sit in the first of them.
Cross-aisle rows are HIGHWAY over the whole section width; rack cells are RACK (not
walkable) and hold ``levels`` locations each; a location's node is the aisle cell beside it.
"""

from __future__ import annotations

import math

import numpy as np

from warehouse.compile.compiled import CellType
from warehouse.spec.semantic import place_sections
from warehouse.spec.types import PtgGeometry, Section

_EPS = 1e-9


def _bounds(section: Section) -> tuple[np.ndarray, list[tuple[str, int, float]]]:
    profile = section.row_profile()
    heights = np.array([h for _, _, h in profile])
    return np.concatenate([[0.0], np.cumsum(heights)]), profile


def build(g: PtgGeometry) -> dict:
    placement, _ = place_sections(g)
    sections = g.sections

    # ---- columns ----------------------------------------------------------------------
    col_pitch: list[float] = []
    gap_cols: list[tuple[int, int]] = []      # [start, stop) grid columns of the gap before section i
    sec_col0: list[int] = []
    for i, s in enumerate(sections):
        gap = placement.gap_m[i]
        start = len(col_pitch)
        if gap > _EPS:
            n = max(1, math.ceil(gap - 1e-6)) if placement.passage[i] else 1
            col_pitch += [gap / n] * n
        gap_cols.append((start, len(col_pitch)))
        sec_col0.append(len(col_pitch))
        rack = (s.aisle_spacing_m - s.aisle_width_m) / 2.0
        col_pitch += [rack, s.aisle_width_m, rack] * s.aisles
    cols = len(col_pitch)

    # ---- rows -------------------------------------------------------------------------
    profiles = [_bounds(s) for s in sections]
    depth = max(b[-1] for b, _ in profiles)
    breaks = np.unique(np.round(np.concatenate([b for b, _ in profiles]), 9))
    body_pitch = np.diff(breaks)
    body_mid = (breaks[:-1] + breaks[1:]) / 2.0
    top_depot = any(d.side == "front" for d in g.depots)
    by_name = {s.name: i for i, s in enumerate(sections)}
    bottom_depot = any(d.side == "back" and math.isclose(profiles[by_name[d.section]][0][-1], depth)
                       for d in g.depots)
    row0 = 1 if top_depot else 0
    row_pitch = np.concatenate([[g.depot_depth_m] if top_depot else [], body_pitch,
                                [g.depot_depth_m] if bottom_depot else []])
    rows = row_pitch.size

    cell_type = np.full((rows, cols), CellType.BLOCKED, dtype=np.int8)
    one_way = np.zeros((rows, cols), dtype=np.int8)

    item_r, item_c, stand_c, level, aisle_g, section_i, bay_i, along_i = [], [], [], [], [], [], [], []
    cross_rows: list[dict[str, np.ndarray]] = []
    aisle_offset = 0
    for si, s in enumerate(sections):
        bounds, profile = profiles[si]
        c0 = sec_col0[si]
        sc = slice(c0, c0 + 3 * s.aisles)
        inside = body_mid < bounds[-1]
        idx = np.searchsorted(bounds, body_mid, side="right") - 1
        kinds = np.array([k for k, _, _ in profile])
        grid_rows = np.flatnonzero(inside) + row0
        row_kind = kinds[idx[inside]]
        row_index = np.array([profile[j][1] for j in idx[inside]], dtype=np.int64)
        is_cross = row_kind != "bay"
        cell_type[grid_rows[is_cross], sc] = CellType.HIGHWAY
        bay_rows = grid_rows[~is_cross]
        aisle_cols = c0 + 3 * np.arange(s.aisles) + 1
        cell_type[np.ix_(bay_rows, aisle_cols)] = CellType.HIGHWAY
        cell_type[np.ix_(bay_rows, aisle_cols - 1)] = CellType.RACK
        cell_type[np.ix_(bay_rows, aisle_cols + 1)] = CellType.RACK
        if s.one_way == "alternating":
            direction = np.where(np.arange(s.aisles) % 2 == 0, 1, -1).astype(np.int8)
            one_way[np.ix_(bay_rows, aisle_cols)] = direction[None, :]
        cross_rows.append({k: grid_rows[row_kind == k] for k in ("front", "back")})

        # First grid row of every bay holds its items.
        bay_of_row = row_index[~is_cross]
        first = np.concatenate([[True], bay_of_row[1:] != bay_of_row[:-1]]) if bay_of_row.size else bay_of_row
        bay_first_row = bay_rows[first]                                   # indexed by bay
        k = np.arange(s.locations_per_side)
        a, side, kk = np.meshgrid(np.arange(s.aisles), np.arange(2), k, indexing="ij")
        a, side, kk = a.ravel(), side.ravel(), kk.ravel()
        bay = kk // s.levels
        item_r.append(bay_first_row[bay])
        item_c.append(c0 + 3 * a + 2 * side)
        stand_c.append(c0 + 3 * a + 1)
        level.append((kk % s.levels).astype(np.int8))
        aisle_g.append(aisle_offset + a)
        section_i.append(np.full(a.size, si))
        bay_i.append(bay)
        along_i.append(kk)
        aisle_offset += s.aisles

    # ---- passages ---------------------------------------------------------------------
    for c in g.connectors:
        i, j = sorted(by_name[n] for n in c.between)
        common = np.intersect1d(cross_rows[i][c.at], cross_rows[j][c.at])
        a, b = gap_cols[j]
        cell_type[np.ix_(common, np.arange(a, b))] = CellType.HIGHWAY

    # ---- depots -----------------------------------------------------------------------
    depot_cells, depot_section = [], []
    for d in g.depots:
        si = by_name[d.section]
        col = sec_col0[si] + 3 * d.aisle + 1
        if d.side == "front":
            row = 0
        else:
            row = int(cross_rows[si]["back"].max()) + 1
        cell_type[row, col] = CellType.DELIVERY
        depot_cells.append((row, col))
        depot_section.append(si)

    item_r = np.concatenate(item_r)
    passable = cell_type != CellType.BLOCKED
    passable &= cell_type != CellType.RACK
    return {
        "cell_type": cell_type,
        "row_pitch_m": row_pitch.astype(np.float64),
        "col_pitch_m": np.asarray(col_pitch, dtype=np.float64),
        "passable": passable,
        "one_way": one_way if one_way.any() else None,
        "delivery_cells": np.asarray(depot_cells, dtype=np.int64).reshape(-1, 2),
        "delivery_section": np.asarray(depot_section, dtype=np.int32),
        "item_cells": np.stack([item_r, np.concatenate(item_c)], axis=1),
        "item_level": np.concatenate(level),
        "item_aisle": np.concatenate(aisle_g).astype(np.int32),
        "item_section": np.concatenate(section_i).astype(np.int32),
        "item_bay": np.concatenate(bay_i),
        "item_along": np.concatenate(along_i),   # index along the aisle side, front to back
        "item_stand_cells": np.stack([item_r, np.concatenate(stand_c)], axis=1),
        "highway": np.zeros((0, 0), dtype=bool),
        "meta": {
            "sections": [
                {"name": s.name, "first_aisle": int(sum(t.aisles for t in sections[:i])), "aisles": s.aisles,
                 "bays": s.bays, "col0": sec_col0[i], "left_m": placement.left_m[i]}
                for i, s in enumerate(sections)
            ],
            "depots": [d.name for d in g.depots],
        },
    }
