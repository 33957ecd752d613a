"""Display-free rendering of the PTG env: an RGB numpy frame, text, and GIF recording.

Frame: ``CELL`` pixels per grid cell, uint8 [rows*CELL, cols*CELL, 3]. Colours:
aisles light grey, rack faces beige, a rack face with an open order-line darker,
one with an AGV waiting at it red, depot green, walls dark. AGVs are blue squares
(dark blue once their order is complete), pickers orange diamonds; a worker on its
way is drawn part-way along the straight line between its locations' aisle cells
(by elapsed travel time), not along its path.

Text (``ansi``): ``.`` aisle, ``_`` rack, ``o`` open line, ``W`` AGV waiting at the
rack face, ``D`` depot, ``#`` wall; workers at their aisle cell: ``A`` AGV, ``P``
picker, ``B`` both; then a status line.
"""

from __future__ import annotations

import numpy as np

from warehouse.compile.compiled import CellType
from warehouse.envs.ptg.events import A_RETIRED

CELL = 10
_COL = {
    "blocked": (45, 45, 50), "aisle": (228, 228, 224), "rack": (232, 218, 186),
    "open": (190, 150, 90), "waiting": (210, 60, 50), "depot": (80, 170, 90),
    "agv": (40, 90, 220), "agv_full": (15, 30, 110), "picker": (245, 140, 20),
}


def _loc_rc(env, locs: np.ndarray) -> np.ndarray:
    lay = env.layout
    cells = lay.node_cell[lay.location_node[locs]]
    return np.stack(np.divmod(cells, lay.grid_shape[1]), axis=1).astype(float)


def _positions(env, cur, tgt, dep_t, arr_t) -> np.ndarray:
    """Interpolated (row, col) of workers between current and target aisle cells."""
    t = env.sim.t
    p0 = _loc_rc(env, cur)
    tt = np.where(tgt < 0, cur, tgt)
    p1 = _loc_rc(env, tt)
    span = np.maximum(arr_t - dep_t, 1e-9)
    frac = np.clip((t - dep_t) / span, 0.0, 1.0)
    frac = np.where(tgt < 0, 0.0, frac)
    return p0 + (p1 - p0) * frac[:, None]


def _base(env) -> np.ndarray:
    lay = env.layout
    sim = env.sim
    ct = lay.cell_type
    img = np.empty(ct.shape + (3,), dtype=np.uint8)
    img[:] = _COL["aisle"]
    img[ct == CellType.BLOCKED] = _COL["blocked"]
    img[ct == CellType.RACK] = _COL["rack"]
    img[ct == CellType.DELIVERY] = _COL["depot"]
    open_locs = np.flatnonzero(sim.agv_need.any(axis=0))
    if open_locs.size:
        rc = lay.location_cell[open_locs]
        img[rc[:, 0], rc[:, 1]] = _COL["open"]
    waiting = np.flatnonzero(sim.loc_queue_len > 0)
    if waiting.size:
        rc = lay.location_cell[waiting]
        img[rc[:, 0], rc[:, 1]] = _COL["waiting"]
    return img


def render_rgb(env) -> np.ndarray:
    sim = env.sim
    img = np.repeat(np.repeat(_base(env), CELL, axis=0), CELL, axis=1)
    H, W = img.shape[:2]
    m = CELL // 5
    agv = _positions(env, sim.agv_loc, sim.agv_tgt, sim.agv_depart_t, sim.agv_arrive_t)
    full = env.sim.agv_complete()
    for v in range(sim.V):
        if sim.agv_state[v] == A_RETIRED:
            continue
        y, x = (agv[v] * CELL).round().astype(int)
        col = _COL["agv_full"] if full[v] else _COL["agv"]
        img[max(y + m, 0):min(y + CELL - m, H), max(x + m, 0):min(x + CELL - m, W)] = col
    pk = _positions(env, sim.pk_loc, sim.pk_tgt, sim.pk_depart_t, sim.pk_arrive_t)
    half = CELL // 2
    yy, xx = np.mgrid[0:CELL, 0:CELL]
    diamond = (np.abs(yy - half + 0.5) + np.abs(xx - half + 0.5)) <= half - 1
    for p in range(sim.P):
        y, x = (pk[p] * CELL).round().astype(int)
        ys, xs = slice(max(y, 0), min(y + CELL, H)), slice(max(x, 0), min(x + CELL, W))
        d = diamond[: ys.stop - ys.start, : xs.stop - xs.start]
        img[ys, xs][d] = _COL["picker"]
    return img


def render_ansi(env) -> str:
    lay = env.layout
    sim = env.sim
    R, C = lay.grid_shape
    ct = lay.cell_type
    chars = np.full((R, C), ".", dtype="<U1")
    chars[ct == CellType.BLOCKED] = "#"
    chars[ct == CellType.RACK] = "_"
    chars[ct == CellType.DELIVERY] = "D"
    for sel, ch in ((sim.agv_need.any(axis=0), "o"), (sim.loc_queue_len > 0, "W")):
        locs = np.flatnonzero(sel)
        if locs.size:
            rc = lay.location_cell[locs]
            chars[rc[:, 0], rc[:, 1]] = ch
    at = {}
    for kind, locs in (("A", sim.agv_loc[sim.agv_order >= 0]), ("P", sim.pk_loc)):
        for rc in _loc_rc(env, locs).astype(int):
            key = (int(rc[0]), int(rc[1]))
            at[key] = "B" if at.get(key, kind) != kind else kind
    for (r, c), ch in at.items():
        chars[r, c] = ch
    lines = ["".join(row) for row in chars]
    lines.append(f"t={sim.t:.1f}s  lines {sim.lines_done}/{sim.lines_total}  orders {sim.orders_done}/{sim.n_orders}"
                 f"  pick rate {env.pick_rate():.1f}/h")
    return "\n".join(lines) + "\n"
