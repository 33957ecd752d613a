"""Static picture of a compiled layout: racks coloured by zone (matplotlib, no display)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from warehouse.compile.compiled import CellType, CompiledLayout

_BLOCKED = (0.38, 0.38, 0.42)
_WALK = (0.94, 0.94, 0.92)
_DELIVERY = (0.0, 0.0, 0.0)
_RACK = (0.6, 0.6, 0.6)
_OTHER = (0.75, 0.85, 1.0)


def zone_colours(n: int) -> np.ndarray:
    """n distinguishable RGB colours (tab20, then tab20b / tab20c, cycling)."""
    from matplotlib import colormaps
    base = np.concatenate([colormaps[m](np.arange(20))[:, :3] for m in ("tab20", "tab20b", "tab20c")])
    order = np.concatenate([np.arange(0, 20, 2), np.arange(1, 20, 2), np.arange(20, 60)])
    return base[order][np.arange(n) % 60]


def cell_colours(layout: CompiledLayout) -> np.ndarray:
    """RGB [rows, cols, 3]: walls dark, walkable light, delivery red, racks by zone."""
    ct = layout.cell_type
    rgb = np.empty(ct.shape + (3,))
    rgb[...] = _WALK
    rgb[ct == CellType.BLOCKED] = _BLOCKED
    rgb[ct == CellType.RACK] = _RACK
    rgb[ct == CellType.OTHER] = _OTHER
    rgb[ct == CellType.DELIVERY] = _DELIVERY
    items = slice(layout.n_delivery, None)
    cells = layout.location_cell[items]
    zone = np.full(ct.shape, -1)
    zone[cells[:, 0], cells[:, 1]] = layout.location_zone[items]
    # A bay spanning several grid rows keeps its items in the first; colour the rest alike.
    for r in range(1, ct.shape[0]):
        fill = (zone[r] < 0) & (ct[r] == CellType.RACK) & (ct[r - 1] == CellType.RACK)
        zone[r, fill] = zone[r - 1, fill]
    has = zone >= 0
    rgb[has] = zone_colours(max(layout.n_zones, 1))[zone[has]]
    return rgb


def draw_layout(layout: CompiledLayout, ax, *, labels: bool = True) -> None:
    """Draw onto a matplotlib Axes, in metres, row 0 at the top."""
    x = np.concatenate([[0.0], np.cumsum(layout.col_pitch_m)])
    y = np.concatenate([[0.0], np.cumsum(layout.row_pitch_m)])
    ax.pcolormesh(x, y, cell_colours(layout), shading="flat")
    ax.set_xlim(0, x[-1])
    ax.set_ylim(y[-1], 0)
    ax.set_aspect("equal")
    ax.set_xlabel("metres")
    xc, yc = (x[:-1] + x[1:]) / 2, (y[:-1] + y[1:]) / 2
    dl = layout.location_cell[: layout.n_delivery]
    ax.scatter(xc[dl[:, 1]], yc[dl[:, 0]], marker="*", s=30, c="gold", edgecolors="black", linewidths=0.3, zorder=3)
    if labels and 0 < layout.n_zones <= 60:
        cells = layout.location_cell[layout.n_delivery:]
        zone = layout.location_zone[layout.n_delivery:]
        size = max(3.0, min(7.0, 300.0 / max(layout.grid_shape)))
        for z, name in enumerate(layout.zone_names):
            mine = cells[zone == z]
            if mine.size:
                ax.text(xc[mine[:, 1]].mean(), yc[mine[:, 0]].mean(), name.split("/")[-1] if "/seg" not in name
                        else "/".join(name.split("/")[-2:]), ha="center", va="center", fontsize=size,
                        rotation=90 if np.ptp(yc[mine[:, 0]]) > 2 * np.ptp(xc[mine[:, 1]]) else 0, zorder=4)
    ax.set_title(f"{layout.name}: {layout.n_items} item locations, {layout.n_zones} zones, "
                 f"{layout.n_delivery} delivery locations", fontsize=9)


def render_layout(layout: CompiledLayout, *, labels: bool = True):
    """A matplotlib Figure (Agg canvas, no display needed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    width = float(layout.col_pitch_m.sum())
    height = float(layout.row_pitch_m.sum())
    scale = 12.0 / max(width, height)
    fig = Figure(figsize=(max(4.0, width * scale + 1.0), max(3.0, height * scale + 1.0)))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_layout(layout, ax, labels=labels)
    fig.tight_layout()
    return fig


def image_formats() -> set[str]:
    """The file suffixes matplotlib can save a drawing as (png, svg, pdf, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase
    return set(FigureCanvasBase.get_supported_filetypes())


def save_layout_image(layout: CompiledLayout, path: str | Path, *, dpi: int = 150, labels: bool = True) -> None:
    from warehouse.atomic import atomic_write
    fig = render_layout(layout, labels=labels)
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    atomic_write(path, lambda fh: fig.savefig(fh, dpi=dpi, format=fmt))


def rgb_array(layout: CompiledLayout, *, scale: int = 8) -> np.ndarray:
    """uint8 [rows*scale, cols*scale, 3] image of the grid (one block per cell, no matplotlib)."""
    rgb = (cell_colours(layout) * 255).astype(np.uint8)
    return np.repeat(np.repeat(rgb, scale, axis=0), scale, axis=1)
