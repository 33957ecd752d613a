"""Partitions: the zone of every item location."""

from __future__ import annotations

import numpy as np

from warehouse.errors import Problem
from warehouse.spec.semantic import Where
from warehouse.spec.types import LayoutSpec


def assign(spec: LayoutSpec, built: dict, where: Where) -> tuple[np.ndarray, list[str], list[Problem]]:
    """Returns (item_zone int32 [n_items], zone names, problems)."""
    p = spec.partitions
    n = built["item_cells"].shape[0]
    if p.by == "rack_block":
        g = spec.geometry
        br, bc = built["item_block"][:, 0], built["item_block"][:, 1]
        # TA-RWARE's rack groups appear in item order (column-major): block column outer, block row inner.
        zone = bc * g.rack_rows + br
        names = [f"block_r{r}_c{c}" for c in range(g.rack_columns) for r in range(g.rack_rows)]
        return zone.astype(np.int32), names, []
    if p.by == "section":
        return built["item_section"].astype(np.int32), [s.name for s in spec.geometry.sections], []
    if p.by == "aisle":
        zone = np.empty(n, dtype=np.int32)
        names: list[str] = []
        for si, s in enumerate(spec.geometry.sections):
            first = sum(t.aisles for t in spec.geometry.sections[:si])
            mine = built["item_section"] == si
            local = built["item_aisle"][mine] - first
            group = local // p.aisles_per_zone
            # Equal runs of locations along the aisle side (a bay may straddle two segments).
            segment = built["item_along"][mine] * p.segments // s.locations_per_side
            n_groups = -(-s.aisles // p.aisles_per_zone)
            zone[mine] = len(names) + group * p.segments + segment
            for gi in range(n_groups):
                lo, hi = gi * p.aisles_per_zone, min(s.aisles, (gi + 1) * p.aisles_per_zone) - 1
                label = f"{s.name}/aisle{first + lo}" if lo == hi else f"{s.name}/aisles{first + lo}-{first + hi}"
                names += [label if p.segments == 1 else f"{label}/seg{k}" for k in range(p.segments)]
        return zone, names, []
    return _explicit(spec, built, where)


def _explicit(spec: LayoutSpec, built: dict, where: Where):
    n = built["item_cells"].shape[0]
    zone = np.full(n, -1, dtype=np.int32)
    problems: list[Problem] = []
    for zi, z in enumerate(spec.partitions.zones):
        mask = np.zeros(n, dtype=bool)
        for a, b in z.items:
            mask[a:b] = True
        if z.aisles:
            mask |= np.isin(built["item_aisle"], z.aisles)
        for r, c in z.blocks:
            mask |= (built["item_block"][:, 0] == r) & (built["item_block"][:, 1] == c)
        clash = np.flatnonzero(mask & (zone >= 0))
        if clash.size:
            other = spec.partitions.zones[zone[clash[0]]].name
            problems.append(where.at(f"/partitions/zones/{zi}",
                                     f"zone {z.name!r} overlaps zone {other!r}: {clash.size} item location(s) in both "
                                     f"(first: item {clash[0]})", "partition-overlap"))
        zone[mask & (zone < 0)] = zi
    missing = np.flatnonzero(zone < 0)
    if missing.size:
        r, c = built["item_cells"][missing[0]]
        problems.append(where.at("/partitions/zones",
                                 f"partitions do not cover every item location: {missing.size} in no zone "
                                 f"(first: item {missing[0]} at row {r}, col {c})", "partition-uncovered"))
    return zone, [z.name for z in spec.partitions.zones], problems
