"""Display-free rendering of the GTP env: an RGB numpy frame or ANSI-free text.

Frame: ``CELL`` pixels per grid cell, uint8 [rows*CELL, cols*CELL, 3].
Colours: highway light grey, rack cell (empty) beige, shelf brown, requested
shelf red, delivery cell green, AGV blue (dark when loaded), picker orange
(a picker sharing a cell with an AGV is drawn as a small inset).
Text: one character per cell: ``.`` highway, ``x`` shelf, ``X`` requested shelf,
``_`` empty rack, ``G`` delivery, ``A``/``L`` AGV empty/loaded, ``P`` picker,
``B`` picker and AGV on one cell.
"""

from __future__ import annotations

import numpy as np

from warehouse.compile.compiled import CellType

CELL = 12
_COL = {
    "blocked": (40, 40, 40), "highway": (225, 225, 225), "rack": (235, 222, 190),
    "shelf": (150, 105, 60), "requested": (210, 50, 50), "delivery": (90, 180, 90),
    "agv": (40, 90, 220), "agv_loaded": (20, 30, 120), "picker": (245, 150, 20),
}


def _cell_colours(env) -> np.ndarray:
    R, C = env.grid_shape
    ct = env.layout.cell_type
    img = np.empty((R, C, 3), dtype=np.uint8)
    img[:] = _COL["highway"]
    img[ct == CellType.BLOCKED] = _COL["blocked"]
    img[ct == CellType.RACK] = _COL["rack"]
    img[ct == CellType.DELIVERY] = _COL["delivery"]
    core = env.core
    flat = img.reshape(-1, 3)
    for cell, shelf in core.shelf_at_cell.items():
        flat[cell] = _COL["requested"] if core.requested[shelf] else _COL["shelf"]
    return img


def render_rgb(env) -> np.ndarray:
    C = env.grid_shape[1]
    base = _cell_colours(env)
    img = np.repeat(np.repeat(base, CELL, axis=0), CELL, axis=1)
    core = env.core
    m = CELL // 6
    for i in range(core.n):
        r, c = divmod(core.pos[i], C)
        y, x = r * CELL, c * CELL
        if core.kind[i] == 0:
            col = _COL["agv_loaded"] if core.carrying[i] >= 0 else _COL["agv"]
            img[y + m:y + CELL - m, x + m:x + CELL - m] = col
            # heading: a light notch on the side the AGV faces
            dr, dc = ((-1, 0), (0, 1), (1, 0), (0, -1))[core.head[i]]
            cy, cx = y + CELL // 2 + dr * (CELL // 2 - 2 * m), x + CELL // 2 + dc * (CELL // 2 - 2 * m)
            img[cy - m:cy + m, cx - m:cx + m] = (255, 255, 255)
        else:
            shared = core.agv_at.get(core.pos[i]) is not None
            k = 3 * m if shared else m + 1
            img[y + k:y + CELL - k, x + k:x + CELL - k] = _COL["picker"]
    return img


def render_ansi(env) -> str:
    R, C = env.grid_shape
    ct = env.layout.cell_type.ravel()
    chars = np.full(R * C, ".", dtype="<U1")
    chars[ct == CellType.BLOCKED] = "#"
    chars[ct == CellType.RACK] = "_"
    chars[ct == CellType.DELIVERY] = "G"
    core = env.core
    for cell, shelf in core.shelf_at_cell.items():
        chars[cell] = "X" if core.requested[shelf] else "x"
    for i in core.agvs:
        chars[core.pos[i]] = "L" if core.carrying[i] >= 0 else "A"
    for i in core.pickers:
        chars[core.pos[i]] = "B" if core.agv_at.get(core.pos[i]) is not None else "P"
    lines = ["".join(chars[r * C:(r + 1) * C]) for r in range(R)]
    return "\n".join(lines) + f"\nstep {env.steps}  deliveries {env.episode_stats()['deliveries']}\n"
