"""LayoutSpec -> CompiledLayout."""

from __future__ import annotations

import json

import numpy as np

from warehouse.compile import graph, gtp, ptg, zones
from warehouse.compile.compiled import CellType, CompiledLayout
from warehouse.errors import WarehouseError
from warehouse.spec import where_of
from warehouse.spec.build import MAX_LOCATION_NODES, spec_to_dict
from warehouse.spec.types import GtpGeometry, LayoutSpec, StepTimeModel


def _json_ready(value):
    """Plain JSON types only, so that a save/load round trip gives equal values."""
    return json.loads(json.dumps(value, allow_nan=False))


def compile_spec(spec: LayoutSpec) -> CompiledLayout:
    """Compile a validated spec. Raises WarehouseError for problems only the grid reveals
    (unreachable item locations, a building in parts, more agents than start cells, partitions that do not
    cover or overlap)."""
    where = where_of(spec)
    is_gtp = isinstance(spec.geometry, GtpGeometry)
    built = gtp.build(spec.geometry) if is_gtp else ptg.build(spec.geometry)
    cell_type = built["cell_type"]
    rows, cols = cell_type.shape

    problems = []
    if is_gtp:
        bad = gtp.unserved_items(cell_type, built["highway"], built["item_cells"])
        if bad.size:
            r, c = built["item_cells"][bad[0]]
            problems.append(where.at("/geometry/column_width",
                                     f"{bad.size} item location(s) touch no highway, so no picker can reach them "
                                     f"(first: row {r}, col {c}); columns wider than 2 hide inner shelves",
                                     "unreachable-location"))
        # the env places every agent on its own highway or delivery cell at reset (TA-RWARE's rule)
        starts = int(((built["highway"] | (cell_type == CellType.DELIVERY)) & (cell_type != CellType.BLOCKED)).sum())
        agents = {kind: spec.workers[kind].count for kind in ("agv", "picker")}
        if sum(agents.values()) > starts:
            problems.append(where.at("/workers", f"{agents['agv']} AGVs and {agents['picker']} pickers need a cell "
                                                 f"each to start on, and the grid has {starts} highway and "
                                                 "delivery cells; use fewer agents or a larger grid",
                                     "too-many-agents"))
    item_zone, zone_names, zone_problems = zones.assign(spec, built, where)
    problems += zone_problems
    if problems:
        raise WarehouseError(problems)

    node_cell, cell_node, indptr, indices, lengths = graph.grid_graph(
        built["passable"], built["row_pitch_m"], built["col_pitch_m"], built["one_way"])

    delivery = built["delivery_cells"].astype(np.int32)
    items = built["item_cells"].astype(np.int32)
    stand = items if built["item_stand_cells"] is None else built["item_stand_cells"].astype(np.int32)
    n_delivery = delivery.shape[0]
    location_cell = np.concatenate([delivery, items]).reshape(-1, 2)
    stand_cells = np.concatenate([delivery, stand]).reshape(-1, 2)
    location_node = cell_node[stand_cells[:, 0] * cols + stand_cells[:, 1]].astype(np.int32)
    n_zones = len(zone_names)

    unique_nodes, dist_index = np.unique(location_node, return_inverse=True)
    if unique_nodes.size > MAX_LOCATION_NODES:
        gb = unique_nodes.size ** 2 * 4 / 1e9
        raise WarehouseError([where.at("/geometry", f"{unique_nodes.size} distinct location nodes would need a "
                                                    f"{gb:.1f} GB distance matrix (limit {MAX_LOCATION_NODES} nodes)",
                                       "grid-too-large")])
    dist = graph.distance_matrix(indptr, indices, lengths, unique_nodes, unique_nodes).astype(np.float32)

    # Every item location must be reachable from some delivery location and back.
    di = dist_index[:n_delivery]
    ii = dist_index[n_delivery:]
    out_ok = np.isfinite(dist[np.ix_(di, ii)])
    back_ok = np.isfinite(dist[np.ix_(ii, di)]).T
    served = (out_ok & back_ok).any(axis=0)
    if not served.all():
        bad = np.flatnonzero(~served)
        first = bad[0]
        r, c = items[first]
        if is_gtp:
            ptr = "/geometry"
        else:
            ptr = f"/geometry/sections/{int(built['item_section'][first])}"
        raise WarehouseError([where.at(ptr, f"{bad.size} item location(s) cannot be reached from a delivery location "
                                            f"and back (first: item {first} at row {r}, col {c}); check cross aisles, "
                                            f"connectors and one-way aisles", "unreachable-location")])

    # ... and every location from every other: an order (or a picker's walk) may join any two of them, and a
    # building in separate parts passed, to end in a traceback in the first heuristic that routes across them.
    apart = ~np.isfinite(dist[np.ix_(dist_index, dist_index)])
    if apart.any():
        a, b = (int(x) for x in np.argwhere(apart)[0])
        parts = len({row.tobytes() for row in ~apart})

        def named(loc: int) -> str:
            r, c = location_cell[loc]
            what = f"delivery location {loc}" if loc < n_delivery else f"item {loc - n_delivery}"
            return f"{what} (row {r}, col {c})"

        raise WarehouseError([where.at("/geometry", f"the warehouse falls into {parts} parts that cannot reach one "
                                                    f"another (first: {named(a)} cannot reach {named(b)}); join "
                                                    "the sections with connectors or cross aisles",
                                       "disconnected-locations")])

    resolved = spec_to_dict(spec)
    tm = spec.time_model
    if isinstance(tm, StepTimeModel):
        episode = {"kind": "steps", "step_s": tm.step_s, "max_steps": tm.episode_steps}
    else:
        episode = {"kind": "event", "orders": tm.episode_orders, "max_time_s": tm.max_time_s}
    meta = dict(built["meta"])
    meta.update({
        "geometry": resolved["geometry"],
        "partitions": resolved["partitions"],
        "description": spec.description,
        "source_path": spec.path,
        "orders_path": spec.orders_path,
    })
    if not is_gtp:
        meta["item_bay"] = built["item_bay"].tolist()
    return CompiledLayout(
        name=spec.name,
        paradigm=spec.paradigm,
        source_hash=spec.source_hash,
        behaviour_hash=spec.behaviour_hash,
        grid_shape=(int(rows), int(cols)),
        cell_type=np.ascontiguousarray(cell_type, dtype=np.int8),
        row_pitch_m=np.ascontiguousarray(built["row_pitch_m"], dtype=np.float64),
        col_pitch_m=np.ascontiguousarray(built["col_pitch_m"], dtype=np.float64),
        node_cell=node_cell,
        cell_node=cell_node,
        csr_indptr=indptr,
        csr_indices=indices,
        csr_length_m=lengths,
        n_delivery=int(n_delivery),
        location_cell=np.ascontiguousarray(location_cell, dtype=np.int32),
        location_node=location_node,
        location_zone=np.concatenate([np.full(n_delivery, n_zones, dtype=np.int32), item_zone]).astype(np.int32),
        location_level=np.concatenate([np.zeros(n_delivery, dtype=np.int8), built["item_level"]]).astype(np.int8),
        location_aisle=np.concatenate([np.full(n_delivery, -1), built["item_aisle"]]).astype(np.int32),
        location_section=np.concatenate([built.get("delivery_section", np.zeros(n_delivery)),
                                         built["item_section"]]).astype(np.int32),
        zone_names=tuple(zone_names),
        highway=np.ascontiguousarray(built["highway"], dtype=bool),
        location_dist_index=dist_index.astype(np.int32),
        dist_m=np.ascontiguousarray(dist, dtype=np.float32),
        workers=_json_ready(resolved["workers"]),
        time_model=_json_ready(resolved["time_model"]),
        orders=_json_ready(resolved["orders"]),
        episode=_json_ready(episode),
        meta=_json_ready(meta),
    )
