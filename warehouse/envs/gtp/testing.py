"""Hand-built GTP layouts for tests and benchmarks (no schema or compiler needed).

``layout_from_ascii`` turns a small character map into a CompiledLayout:

    ``.`` highway   ``x`` rack (shelf cell)   ``g`` delivery (goal)   ``#`` blocked

Locations follow the contract: delivery first, then items, each in TA-RWARE's
column-major order (column outer, row inner). Zones are the 4-connected groups
of rack cells, numbered in the order their first cell appears.
``tarware_ascii`` draws TA-RWARE's parametric warehouse.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from warehouse.compile.compiled import CellType, CompiledLayout
from warehouse.compile.graph import distance_matrix, grid_graph

_CHAR_TYPE = {".": CellType.HIGHWAY, "x": CellType.RACK, "g": CellType.DELIVERY, "#": CellType.BLOCKED}


def tarware_ascii(shelf_rows: int, shelf_columns: int, column_height: int = 8) -> list[str]:
    """TA-RWARE's grid: 2-lane highways around 2-wide rack columns, goals on the bottom row."""
    lanes, width, bottom = 2, 2, 2
    rows = lanes + (column_height + lanes) * shelf_rows + bottom + 1
    cols = lanes + (width + lanes) * shelf_columns
    hy = {i + j for i in range(0, rows, column_height + lanes) for j in range(lanes)}
    hx = {i + j for i in range(0, cols, width + lanes) for j in range(lanes)}
    out = []
    for r in range(rows):
        line = []
        for c in range(cols):
            if r == rows - 1 and c not in hx:
                line.append("g")
            elif c in hx or r in hy or r >= rows - 1 - bottom:
                line.append(".")
            else:
                line.append("x")
        out.append("".join(line))
    return out


def layout_from_ascii(
    rows: list[str],
    *,
    n_agvs: int,
    n_pickers: int,
    request_queue: int,
    max_steps: int = 500,
    column_length: int = 8,
    name: str = "ascii",
) -> CompiledLayout:
    grid = np.array([[int(_CHAR_TYPE[ch]) for ch in line] for line in rows], dtype=np.int8)
    R, C = grid.shape
    traversable = grid != CellType.BLOCKED
    node_cell, cell_node, indptr_a, indices_a, lengths_a = grid_graph(traversable, np.ones(R), np.ones(C))
    deliveries = [(r, c) for c in range(C) for r in range(R) if grid[r, c] == CellType.DELIVERY]
    items = [(r, c) for c in range(C) for r in range(R) if grid[r, c] == CellType.RACK]
    loc = np.array(deliveries + items, dtype=np.int32).reshape(-1, 2)
    # Zones: 4-connected groups of rack cells.
    zone_of = {}
    n_zones = 0
    for rc in items:
        if rc in zone_of:
            continue
        queue = deque([rc])
        zone_of[rc] = n_zones
        while queue:
            r, c = queue.popleft()
            for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1)):
                nb = (r + dr, c + dc)
                if 0 <= nb[0] < R and 0 <= nb[1] < C and grid[nb] == CellType.RACK and nb not in zone_of:
                    zone_of[nb] = n_zones
                    queue.append(nb)
        n_zones += 1
    zone = np.array([n_zones] * len(deliveries) + [zone_of[rc] for rc in items], dtype=np.int32)
    loc_node = cell_node[loc[:, 0] * C + loc[:, 1]]
    uniq, inv = np.unique(loc_node, return_inverse=True)
    dist = distance_matrix(indptr_a, indices_a, lengths_a, uniq, uniq).astype(np.float32)
    highway = grid == CellType.HIGHWAY
    return CompiledLayout(
        name=name, paradigm="gtp", source_hash="ascii", grid_shape=(R, C), cell_type=grid,
        row_pitch_m=np.ones(R), col_pitch_m=np.ones(C), node_cell=node_cell, cell_node=cell_node,
        csr_indptr=indptr_a, csr_indices=indices_a, csr_length_m=lengths_a,
        n_delivery=len(deliveries), location_cell=loc, location_node=loc_node.astype(np.int32),
        location_zone=zone, location_level=np.zeros(loc.shape[0], dtype=np.int8),
        location_aisle=np.full(loc.shape[0], -1, dtype=np.int32),
        location_section=np.zeros(loc.shape[0], dtype=np.int32),
        zone_names=tuple(f"zone{i}" for i in range(n_zones)), highway=highway,
        location_dist_index=inv.astype(np.int32), dist_m=dist,
        workers={"agv": {"count": n_agvs}, "picker": {"count": n_pickers}},
        time_model={"step_seconds": 5.0},
        episode={"steps": max_steps, "request_queue": request_queue},
        meta={"column_length": column_length},
    )


def set_state(env, *, agvs, pickers=(), requests=None, carrying=None):
    """Put agents where a test wants them; returns the fresh StepBatch (obs, masks).

    ``agvs`` / ``pickers``: ``(row, col, heading)`` per agent, heading 0 up, 1 right,
    2 down, 3 left. ``requests``: item indices whose (initial) shelves are requested.
    ``carrying``: {agv index: item index} shelves lifted off their rack onto the AGV.
    Every agent starts idle with no target; the episode clock is unchanged.
    """
    core = env.core
    C = env.grid_shape[1]
    agents = list(agvs) + list(pickers)
    if len(agents) != core.n:
        raise ValueError(f"need {core.n} agents, got {len(agents)}")
    if env._kernel is not None:
        cells = np.array([r * C + c for r, c, _ in agents], dtype=np.int32)
        heads = np.array([h for _, _, h in agents], dtype=np.int32)
        reqs = np.array(core.requests if requests is None else requests, dtype=np.int32)
        carry = carrying or {}
        env._kernel.set_state(cells, heads, reqs, np.array(list(carry.keys()), dtype=np.int32),
                              np.array(list(carry.values()), dtype=np.int32))
        return env._batch_cpp(done=False, info={}, elapsed=0.0)
    for i, (r, c, h) in enumerate(agents):
        core.pos[i] = r * C + c
        core.head[i] = h
        core.stuck_pos[i] = core.pos[i]
        core.stuck_count[i] = 0
        core.busy[i] = False
        core.target[i] = -1
        core.path[i] = []
        core.fixing[i] = 0
        core.req[i] = 0
        core.carrying[i] = -1
        core.delivered[i] = False
    if requests is not None:
        core.requests = [int(s) for s in requests]
        core.requested[:] = False
        core.requested[core.requests] = True
    for agv, item in (carrying or {}).items():
        cell = env.location_cell(env.n_delivery + item)
        shelf = core.shelf_at_cell.pop(cell)
        core.shelf_loc[shelf] = -1
        core.carrying[agv] = shelf
    core.end_step()
    zero = {k: np.zeros(v, dtype=np.float32) for k, v in env.n_agents.items()}
    return env._batch(zero, done=False, info={}, elapsed=0.0)


def item_at(env, row: int, col: int) -> int:
    """Item index of the rack location at (row, col)."""
    cell = row * env.grid_shape[1] + col
    return env.core.item_of_cell[cell]
