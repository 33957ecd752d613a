"""Grid -> directed 4-connected graph (CSR, metres) and location distance matrices."""

from __future__ import annotations

import numpy as np


def grid_graph(
    passable: np.ndarray,
    row_pitch: np.ndarray,
    col_pitch: np.ndarray,
    one_way: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Nodes = passable cells in flat (row-major) order; edges between 4-neighbours,
    length = distance between cell centres. ``one_way`` (int8 [R, C]) forbids vertical
    moves against a cell's direction: +1 = only downwards (row increasing), -1 = only up.

    Returns node_cell, cell_node, indptr, indices, lengths.
    """
    rows, cols = passable.shape
    node_cell = np.flatnonzero(passable).astype(np.int32)
    cell_node = np.full(rows * cols, -1, dtype=np.int32)
    cell_node[node_cell] = np.arange(node_cell.size, dtype=np.int32)
    flat = np.arange(rows * cols, dtype=np.int64).reshape(rows, cols)

    src, dst, length = [], [], []
    # Horizontal pairs (r, c) - (r, c + 1): both directions.
    h = passable[:, :-1] & passable[:, 1:]
    a, b = flat[:, :-1][h], flat[:, 1:][h]
    lh = ((col_pitch[:-1] + col_pitch[1:]) / 2.0)[np.nonzero(h)[1]]
    src += [a, b]; dst += [b, a]; length += [lh, lh]
    # Vertical pairs (r, c) - (r + 1, c).
    v = passable[:-1, :] & passable[1:, :]
    if one_way is None:
        down = up = v
    else:
        top, bot = one_way[:-1, :], one_way[1:, :]
        down = v & (top != -1) & (bot != -1)
        up = v & (top != 1) & (bot != 1)
    lv = (row_pitch[:-1] + row_pitch[1:]) / 2.0
    for mask, forward in ((down, True), (up, False)):
        a, b = flat[:-1, :][mask], flat[1:, :][mask]
        lengths = lv[np.nonzero(mask)[0]]
        src.append(a if forward else b); dst.append(b if forward else a); length.append(lengths)

    src_n = cell_node[np.concatenate(src)]
    dst_n = cell_node[np.concatenate(dst)]
    lengths = np.concatenate(length).astype(np.float64)
    order = np.lexsort((dst_n, src_n))
    src_n, dst_n, lengths = src_n[order], dst_n[order], lengths[order]
    indptr = np.zeros(node_cell.size + 1, dtype=np.int32)
    np.cumsum(np.bincount(src_n, minlength=node_cell.size), out=indptr[1:])
    return node_cell, cell_node, indptr, np.ascontiguousarray(dst_n, dtype=np.int32), np.ascontiguousarray(lengths)


def distance_matrix(indptr: np.ndarray, indices: np.ndarray, lengths: np.ndarray,
                    sources: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Shortest-path metres from every source node to every target node (inf = unreachable)."""
    sources = np.ascontiguousarray(sources, dtype=np.int32)
    targets = np.ascontiguousarray(targets, dtype=np.int32)
    try:
        from warehouse import _core
    except ImportError:  # extension not built (e.g. a bare source checkout): same answer, slower
        return _scipy_distances(indptr, indices, lengths, sources, targets)
    return _core.distance_matrix(indptr, indices, lengths, sources, targets)


def _scipy_distances(indptr, indices, lengths, sources, targets):
    try:
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import dijkstra
    except ImportError as exc:  # pragma: no cover - only without both the extension and scipy
        raise RuntimeError("warehouse._core is not built and scipy is missing; run scripts/dev_install.sh") from exc
    n = indptr.size - 1
    graph = csr_matrix((lengths, indices, indptr), shape=(n, n))
    return dijkstra(graph, directed=True, indices=sources)[:, targets]
