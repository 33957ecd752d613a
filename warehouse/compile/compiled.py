"""The compiled form of a layout: what every environment and heuristic consumes.

This module is the contract between the compile layer and everything below it.
Coordinates are always (row, col) with row 0 at the top; a flat cell index is
``row * cols + col``. Locations are indexed delivery-first: locations
``0 .. n_delivery-1`` are delivery (goal / depot) locations, then the item
locations follow. Environments expose actions as ``0 = no-op`` and action
``a >= 1`` = location ``a - 1``; TA-RWARE uses exactly this order (no-op, goals,
racks).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

FORMAT_VERSION = 1


class CellType(enum.IntEnum):
    """What occupies a grid cell."""

    BLOCKED = 0   # wall or structure: nobody stands here
    HIGHWAY = 1   # aisle / corridor: traversable by every kind
    RACK = 2      # storage. GTP: a shelf cell (AGVs drive under it). PTG: a rack face, not traversable
    DELIVERY = 3  # GTP goal cell or PTG depot: traversable
    OTHER = 4     # idle / charging cell: traversable


@dataclass(frozen=True, eq=False)
class CompiledLayout:
    """A layout compiled to arrays. Built by ``warehouse.compile.compile_spec``.

    Graph: nodes are traversable cells (HIGHWAY, DELIVERY, OTHER, and GTP RACK
    cells). ``csr_*`` is the directed adjacency in CSR form, 4-connected, edge
    lengths in metres (``row_pitch_m`` / ``col_pitch_m`` between cell centres).
    One-way aisles simply omit the reverse edge.
    """

    name: str
    paradigm: str                   # "gtp" or "ptg"
    source_hash: str                # sha256 of the canonical JSON of the resolved spec
    grid_shape: tuple[int, int]     # (rows, cols)
    cell_type: np.ndarray           # int8 [rows, cols], CellType values
    row_pitch_m: np.ndarray         # float64 [rows], height of each grid row in metres
    col_pitch_m: np.ndarray         # float64 [cols], width of each grid column in metres
    node_cell: np.ndarray           # int32 [n_nodes], flat cell index of each node
    cell_node: np.ndarray           # int32 [rows*cols], node of each cell or -1
    csr_indptr: np.ndarray          # int32 [n_nodes+1]
    csr_indices: np.ndarray         # int32 [n_edges]
    csr_length_m: np.ndarray        # float64 [n_edges]
    # Locations (delivery first, then items).
    n_delivery: int
    location_cell: np.ndarray       # int32 [n_locations, 2], (row, col) of the location itself
    location_node: np.ndarray       # int32 [n_locations], node where a worker stands to serve it
    location_zone: np.ndarray       # int32 [n_locations], zone id; item zones 0..n_zones-1, delivery = n_zones
    location_level: np.ndarray      # int8 [n_locations], storage level (0 for GTP / delivery)
    location_aisle: np.ndarray      # int32 [n_locations], global PTG aisle index, -1 for GTP / delivery
    location_section: np.ndarray    # int32 [n_locations], PTG section index, 0 for GTP
    zone_names: tuple[str, ...]     # [n_zones] names of the item zones (partitions)
    # GTP only (empty arrays for PTG): cells that pickers and loaded AGVs may use.
    highway: np.ndarray             # bool [rows, cols]
    # Distances in metres between location nodes: dist_m[i, j] for location_node order
    # deduplicated: location_dist_index[l] indexes rows/cols of dist_m. inf = unreachable.
    location_dist_index: np.ndarray  # int32 [n_locations]
    dist_m: np.ndarray               # float32 [n_unique_location_nodes, n_unique_location_nodes]
    workers: dict[str, Any] = field(default_factory=dict)      # resolved worker block of the spec
    time_model: dict[str, Any] = field(default_factory=dict)   # resolved time model of the spec
    orders: dict[str, Any] = field(default_factory=dict)       # resolved order profile
    episode: dict[str, Any] = field(default_factory=dict)      # episode settings (steps, orders, ...)
    meta: dict[str, Any] = field(default_factory=dict)         # free-form: geometry parameters, source path
    behaviour_hash: str = ""        # source_hash without names and description ("" from older .npz files)

    @property
    def n_locations(self) -> int:
        return int(self.location_node.shape[0])

    @property
    def n_items(self) -> int:
        return self.n_locations - self.n_delivery

    @property
    def n_zones(self) -> int:
        return len(self.zone_names)

    @property
    def n_nodes(self) -> int:
        return int(self.node_cell.shape[0])

    @property
    def n_edges(self) -> int:
        return int(self.csr_indices.shape[0])

    def location_distance(self, a: np.ndarray | int, b: np.ndarray | int) -> np.ndarray:
        """Shortest-path distance in metres between locations ``a`` and ``b`` (broadcasting)."""
        ia = self.location_dist_index[a]
        ib = self.location_dist_index[b]
        return self.dist_m[ia, ib]
