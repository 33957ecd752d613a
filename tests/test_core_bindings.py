"""warehouse._core against scipy.sparse.csgraph, path validity, input rejection, GIL release."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra, shortest_path

from warehouse import _core


# --------------------------------------------------------------------------- helpers
LENGTHS = {
    "unit": None,  # all 1: BFS
    "real": "uniform",  # binary-heap Dijkstra
    "dyadic": np.array([0.625, 0.9375, 1.0, 1.5]),  # PTG pitches: Dial's buckets, quantum 1/16
    "decimal": np.array([0.0, 0.1, 0.3, 1.2]),  # Dial, quantum 0.1, zero lengths included
}


def grid_graph(rng, rows, cols, p_block=0.2, p_edge=0.85, weighted="real"):
    """Random directed 4-connected grid graph as (indptr, indices, lengths) int32/int32/float64."""
    free = rng.random((rows, cols)) >= p_block
    src, dst = [], []
    for r in range(rows):
        for c in range(cols):
            if not free[r, c]:
                continue
            for dr, dc in ((-1, 0), (0, -1), (0, 1), (1, 0)):
                nr, nc = r + dr, c + dc
                if 0 <= nr < rows and 0 <= nc < cols and free[nr, nc] and rng.random() < p_edge:
                    src.append(r * cols + c)
                    dst.append(nr * cols + nc)
    m = len(src)
    if weighted in (False, "unit"):
        lengths = np.ones(m)
    elif weighted in (True, "real"):
        lengths = rng.uniform(1.0, 4.0, m)
    else:
        lengths = rng.choice(LENGTHS[weighted], m)
    n = rows * cols
    # Build the CSR by hand: scipy would drop explicit zero lengths.
    order = np.lexsort((dst, src))
    src, dst, lengths = np.asarray(src)[order], np.asarray(dst, dtype=np.int32)[order], lengths[order]
    indptr = np.searchsorted(src, np.arange(n + 1)).astype(np.int32)
    mat = csr_matrix((lengths, dst, indptr), shape=(n, n))  # csgraph treats explicit zeros as edges
    return indptr, dst.astype(np.int32), lengths.astype(np.float64), mat


def path_length(mat, path):
    return float(sum(mat[path[i], path[i + 1]] for i in range(len(path) - 1)))


def split(nodes, offsets):
    return [nodes[offsets[i] : offsets[i + 1]] for i in range(len(offsets) - 1)]


@pytest.fixture(params=list(LENGTHS))
def graph(request):
    rng = np.random.default_rng(7 + list(LENGTHS).index(request.param))
    return grid_graph(rng, 9, 11, weighted=request.param)


# --------------------------------------------------------------------------- distance_matrix
def test_distance_matrix_matches_scipy(graph):
    indptr, indices, lengths, mat = graph
    n = len(indptr) - 1
    rng = np.random.default_rng(0)
    sources = rng.integers(0, n, 40).astype(np.int32)
    targets = rng.integers(0, n, 30).astype(np.int32)
    ref = dijkstra(mat, directed=True, indices=sources)[:, targets]
    for threads in (0, 1, 2):
        got = _core.distance_matrix(indptr, indices, lengths, sources, targets, threads)
        assert got.dtype == np.float64 and got.shape == (40, 30)
        np.testing.assert_allclose(got, ref, rtol=1e-12)


def test_distance_matrix_unit_lengths_scale():
    rng = np.random.default_rng(3)
    indptr, indices, _, mat = grid_graph(rng, 6, 6, weighted=False)
    lengths = np.full(len(indices), 2.5)
    all_nodes = np.arange(len(indptr) - 1, dtype=np.int32)
    got = _core.distance_matrix(indptr, indices, lengths, all_nodes, all_nodes)
    np.testing.assert_allclose(got, 2.5 * shortest_path(mat, unweighted=True), rtol=1e-12)


def test_distance_matrix_empty_sources():
    indptr = np.array([0, 1, 1], np.int32)
    indices = np.array([1], np.int32)
    lengths = np.array([1.0])
    out = _core.distance_matrix(indptr, indices, lengths, np.zeros(0, np.int32), np.array([0, 1], np.int32))
    assert out.shape == (0, 2)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 12),
    edges=st.lists(st.tuples(st.integers(0, 11), st.integers(0, 11), st.sampled_from([0.0, 1.0, 1.0, 2.0, 3.5])),
                   max_size=40),
)
def test_distance_matrix_hypothesis(n, edges):
    edges = [(a, b, w) for a, b, w in edges if a < n and b < n]
    order = sorted(range(len(edges)), key=lambda i: edges[i][0])
    src = np.array([edges[i][0] for i in order], dtype=np.int32)
    indices = np.array([edges[i][1] for i in order], dtype=np.int32)
    lengths = np.array([edges[i][2] for i in order], dtype=np.float64)
    indptr = np.searchsorted(src, np.arange(n + 1)).astype(np.int32)
    # Brute-force Bellman-Ford reference (parallel edges and self-loops allowed).
    ref = np.full((n, n), np.inf)
    np.fill_diagonal(ref, 0.0)
    for _ in range(n):
        for a, b, w in zip(src, indices, lengths):
            ref[:, b] = np.minimum(ref[:, b], ref[:, a] + w)
    nodes = np.arange(n, dtype=np.int32)
    np.testing.assert_allclose(_core.distance_matrix(indptr, indices, lengths, nodes, nodes), ref)


def aisle_graph(rng, n_junctions, mode):
    """Junctions joined by chains (aisles), some one-way, plus a dead-end spur and a loose cycle."""
    edges = []
    n = n_junctions

    def link(a, b, how):
        if how != 2:
            edges.append((a, b))
        if how != 1:
            edges.append((b, a))

    for _ in range(2 * n_junctions):
        a, b = rng.integers(0, n_junctions, 2)
        how = rng.choice(3, p=[0.7, 0.15, 0.15])
        prev = a
        for _ in range(rng.integers(0, 8)):
            link(prev, n, how)
            prev, n = n, n + 1
        link(prev, b, how)
    link(0, n, 0)
    link(n, n + 1, 1)
    n += 2
    for k in range(4):
        link(n + k, n + (k + 1) % 4, 0)
    n += 4
    src = np.array([e[0] for e in edges])
    dst = np.array([e[1] for e in edges], dtype=np.int32)
    lengths = np.ones(len(edges)) if mode == "unit" else rng.choice(LENGTHS["dyadic"], len(edges))
    order = np.lexsort((dst, src))
    src, dst, lengths = src[order], dst[order], lengths[order]
    indptr = np.searchsorted(src, np.arange(n + 1)).astype(np.int32)
    return indptr, dst, lengths, csr_matrix((lengths, dst, indptr), shape=(n, n))


@pytest.mark.parametrize("mode", ["unit", "dyadic"])
def test_distance_matrix_aisle_graphs(mode):
    # Many sources on two-neighbour chains: distance_matrix searches from the chain
    # junctions and combines; results must still equal scipy's.
    rng = np.random.default_rng(21)
    for _ in range(30):
        indptr, indices, lengths, mat = aisle_graph(rng, int(rng.integers(3, 10)), mode)
        n = len(indptr) - 1
        sources = rng.permutation(n).astype(np.int32)
        targets = rng.integers(0, n, n // 2 + 1).astype(np.int32)
        got = _core.distance_matrix(indptr, indices, lengths, sources, targets)
        ref = dijkstra(mat, directed=True, indices=sources)[:, targets]
        np.testing.assert_allclose(got, ref, rtol=1e-12)


# --------------------------------------------------------------------------- shortest_paths
def test_shortest_paths_valid_and_optimal(graph):
    indptr, indices, lengths, mat = graph
    n = len(indptr) - 1
    rng = np.random.default_rng(1)
    starts = rng.integers(0, n, 500).astype(np.int32)
    goals = rng.integers(0, 12, 500).astype(np.int32)  # many shared goals
    nodes, offsets = _core.shortest_paths(indptr, indices, lengths, starts, goals)
    assert nodes.dtype == np.int32 and offsets.dtype == np.int64 and offsets.shape == (501,)
    assert offsets[0] == 0 and offsets[-1] == len(nodes)
    dist = dijkstra(mat, directed=True)
    edges = csr_matrix((np.ones(len(indices), bool), indices, indptr), shape=mat.shape).toarray()
    for s, g, p in zip(starts, goals, split(nodes, offsets)):
        if np.isinf(dist[s, g]):
            assert len(p) == 0
            continue
        assert p[0] == s and p[-1] == g
        assert all(edges[p[i], p[i + 1]] for i in range(len(p) - 1)), "not an edge sequence"
        assert path_length(mat, p) == pytest.approx(dist[s, g], rel=1e-12)


def test_shortest_paths_threads_deterministic(graph):
    indptr, indices, lengths, _ = graph
    n = len(indptr) - 1
    rng = np.random.default_rng(2)
    starts = rng.integers(0, n, 300).astype(np.int32)
    goals = rng.integers(0, n, 300).astype(np.int32)
    a = _core.shortest_paths(indptr, indices, lengths, starts, goals, threads=1)
    b = _core.shortest_paths(indptr, indices, lengths, starts, goals, threads=2)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_shortest_paths_allowed_mask(graph):
    indptr, indices, lengths, mat = graph
    n = len(indptr) - 1
    rng = np.random.default_rng(4)
    allowed = (rng.random(n) < 0.75).astype(np.uint8)
    starts = rng.integers(0, n, 300).astype(np.int32)
    goals = rng.integers(0, n, 300).astype(np.int32)
    nodes, offsets = _core.shortest_paths(indptr, indices, lengths, starts, goals, allowed)
    same_as_bool = _core.shortest_paths(indptr, indices, lengths, starts, goals, allowed.astype(bool))
    np.testing.assert_array_equal(nodes, same_as_bool[0])
    coo = mat.tocoo()
    for s, g, p in zip(starts, goals, split(nodes, offsets)):
        # Reference: drop edges into disallowed nodes other than g, and out of disallowed nodes other than s.
        keep = (allowed[coo.col].astype(bool) | (coo.col == g)) & (allowed[coo.row].astype(bool) | (coo.row == s))
        sub = csr_matrix((coo.data[keep], (coo.row[keep], coo.col[keep])), shape=mat.shape)
        d = dijkstra(sub, directed=True, indices=[s])[0, g]
        if np.isinf(d):
            assert len(p) == 0
        else:
            assert p[0] == s and p[-1] == g
            assert all(allowed[v] for v in p[1:-1])
            assert path_length(mat, p) == pytest.approx(d, rel=1e-12)


# --------------------------------------------------------------------------- grid_paths
# Expected paths from pyastar2d 1.1.4 (what TA-RWARE's Warehouse.find_path calls), start kept.
TARWARE_GRID = [".#...###.#", "..#.#.....", "#...#....#", ".........#", "##......##", "........#.", "....#...##"]
TARWARE_CASES = [
    ((6, 0), (4, 0), [60, 50, 40]),
    ((0, 3), (1, 4), [3, 4, 14]),
    ((0, 8), (3, 0), [8, 18, 17, 16, 15, 25, 35, 34, 33, 32, 31, 30]),
    ((0, 7), (2, 4), [7, 17, 16, 15, 25, 24]),
    ((4, 5), (4, 1), [45, 44, 43, 42, 41]),
    ((5, 8), (3, 3), [58, 57, 47, 37, 36, 35, 34, 33]),
    ((2, 4), (5, 5), [24, 25, 35, 45, 55]),
    ((1, 2), (1, 4), [12, 13, 14]),
    ((2, 1), (4, 7), [21, 22, 23, 33, 43, 44, 45, 46, 47]),
    ((2, 1), (2, 2), [21, 22]),
    ((2, 2), (0, 1), [22, 21, 11, 1]),
    ((5, 5), (3, 1), [55, 45, 35, 34, 33, 32, 31]),
]


def parse(rows):
    return np.array([[ch != "#" for ch in row] for row in rows], dtype=np.uint8)


def test_grid_paths_plain_reproduces_tarware_pyastar2d():
    grid = parse(TARWARE_GRID)
    starts = np.array([c[0] for c in TARWARE_CASES], np.int32)
    goals = np.array([c[1] for c in TARWARE_CASES], np.int32)
    cells, offsets = _core.grid_paths(grid, starts, goals, turn_penalty=False, first_reached=False)
    assert [list(p) for p in split(cells, offsets)] == [c[2] for c in TARWARE_CASES]


def test_grid_paths_vs_pyastar2d_random():
    pyastar2d = pytest.importorskip("pyastar2d")
    rng = np.random.default_rng(11)
    for _ in range(40):
        rows, cols = rng.integers(2, 20, 2)
        grid = (rng.random((rows, cols)) > 0.3).astype(np.uint8)
        starts = np.stack([rng.integers(0, rows, 20), rng.integers(0, cols, 20)], 1).astype(np.int32)
        goals = np.stack([rng.integers(0, rows, 20), rng.integers(0, cols, 20)], 1).astype(np.int32)
        cells, offsets = _core.grid_paths(grid, starts, goals, False, False)
        for s, g, p in zip(starts, goals, split(cells, offsets)):
            w = np.where(grid > 0, 1.0, np.inf).astype(np.float32)
            w[tuple(s)] = w[tuple(g)] = 1.0
            ref = pyastar2d.astar_path(w, tuple(s), tuple(g), allow_diagonal=False)
            assert list(p) == ([] if ref is None else [int(r) * cols + int(c) for r, c in ref])


def count_turns(path):
    steps = np.diff(np.asarray(path, dtype=np.int64))
    return int(np.count_nonzero(steps[1:] != steps[:-1]))


@pytest.mark.parametrize("turn_penalty", [False, True])
@pytest.mark.parametrize("first_reached", [False, True])
def test_grid_paths_valid(turn_penalty, first_reached):
    rng = np.random.default_rng(5)
    rows, cols = 12, 15
    grid = (rng.random((rows, cols)) > 0.25).astype(np.uint8)
    starts = np.stack([rng.integers(0, rows, 200), rng.integers(0, cols, 200)], 1).astype(np.int32)
    goals = np.stack([rng.integers(0, rows, 200), rng.integers(0, cols, 200)], 1).astype(np.int32)
    cells, offsets = _core.grid_paths(grid, starts, goals, turn_penalty, first_reached)
    # BFS hop distances on the grid graph where start and goal are free.
    for s, g, p in zip(starts, goals, split(cells, offsets)):
        free = grid.astype(bool).copy()
        free[tuple(s)] = free[tuple(g)] = True
        indptr, indices, lengths, mat = grid_from_mask(free)
        hops = shortest_path(mat, unweighted=True, indices=[s[0] * cols + s[1]])[0, g[0] * cols + g[1]]
        if np.isinf(hops):
            assert len(p) == 0
            continue
        assert p[0] == s[0] * cols + s[1] and p[-1] == g[0] * cols + g[1]
        assert all(free.flat[v] for v in p)
        r, c = np.divmod(np.asarray(p), cols)
        assert np.all(np.abs(np.diff(r)) + np.abs(np.diff(c)) == 1)
        if not turn_penalty and not first_reached:
            assert len(p) - 1 == hops


def grid_from_mask(free):
    rows, cols = free.shape
    src, dst = [], []
    for r in range(rows):
        for c in range(cols):
            if free[r, c]:
                for dr, dc in ((-1, 0), (0, -1), (0, 1), (1, 0)):
                    nr, nc = r + dr, c + dc
                    if 0 <= nr < rows and 0 <= nc < cols and free[nr, nc]:
                        src.append(r * cols + c)
                        dst.append(nr * cols + nc)
    n = rows * cols
    mat = csr_matrix((np.ones(len(src)), (src, dst)), shape=(n, n))
    return mat.indptr.astype(np.int32), mat.indices.astype(np.int32), mat.data, mat


def test_grid_paths_turn_penalty_prefers_fewer_turns():
    grid = np.ones((6, 6), np.uint8)
    s, g = np.array([[0, 0]], np.int32), np.array([[5, 5]], np.int32)
    plain, _ = _core.grid_paths(grid, s, g, False, False)
    turned, _ = _core.grid_paths(grid, s, g, True, False)
    assert len(plain) == len(turned) == 11
    assert count_turns(turned) == 1 < count_turns(plain)


def test_grid_paths_first_reached_is_not_optimal():
    # Start (2,0) sits on a blocked cell (allowed); up is tried before right.
    grid = parse(["#.", "..", "#."])
    s, g = np.array([[2, 0]], np.int32), np.array([[0, 1]], np.int32)
    assert list(_core.grid_paths(grid, s, g, True, True)[0]) == [4, 2, 3, 1]  # 3 moves + 2 turns
    assert list(_core.grid_paths(grid, s, g, True, False)[0]) == [4, 5, 3, 1]  # 3 moves + 1 turn


def test_grid_paths_defaults_and_empty():
    grid = np.ones((3, 3), np.uint8)
    cells, offsets = _core.grid_paths(grid, np.zeros((0, 2), np.int32), np.zeros((0, 2), np.int32))
    assert len(cells) == 0 and list(offsets) == [0]
    walled = parse(["..#", "###", "..."])
    cells, offsets = _core.grid_paths(walled, np.array([[0, 0]], np.int32), np.array([[2, 2]], np.int32))
    assert list(offsets) == [0, 0]


# --------------------------------------------------------------------------- bad input
def _valid_graph():
    indptr = np.array([0, 1, 2, 2], np.int32)
    indices = np.array([1, 2], np.int32)
    lengths = np.array([1.0, 1.0])
    ids = np.array([0, 1], np.int32)
    return indptr, indices, lengths, ids


def _dm_variants():
    indptr, indices, lengths, ids = _valid_graph()
    base = dict(indptr=indptr, indices=indices, lengths=lengths, sources=ids, targets=ids)
    yield "indptr int64", {**base, "indptr": indptr.astype(np.int64)}
    yield "indptr float", {**base, "indptr": indptr.astype(float)}
    yield "indices int64", {**base, "indices": indices.astype(np.int64)}
    yield "lengths float32", {**base, "lengths": lengths.astype(np.float32)}
    yield "lengths int", {**base, "lengths": lengths.astype(np.int32)}
    yield "sources int64", {**base, "sources": ids.astype(np.int64)}
    yield "targets uint32", {**base, "targets": ids.astype(np.uint32)}
    yield "sources 2d", {**base, "sources": ids.reshape(1, 2)}
    yield "indptr 2d", {**base, "indptr": indptr.reshape(2, 2)}
    yield "indptr empty", {**base, "indptr": np.zeros(0, np.int32)}
    yield "noncontiguous", {**base, "sources": np.array([0, 9, 1, 9], np.int32)[::2]}
    yield "indptr[0] != 0", {**base, "indptr": np.array([1, 1, 2, 2], np.int32)}
    yield "indptr decreasing", {**base, "indptr": np.array([0, 2, 1, 2], np.int32)}
    yield "indptr last", {**base, "indptr": np.array([0, 1, 2, 3], np.int32)}
    yield "lengths size", {**base, "lengths": np.array([1.0])}
    yield "indices range", {**base, "indices": np.array([1, 3], np.int32)}
    yield "indices negative", {**base, "indices": np.array([-1, 2], np.int32)}
    yield "lengths negative", {**base, "lengths": np.array([1.0, -1.0])}
    yield "lengths nan", {**base, "lengths": np.array([1.0, np.nan])}
    yield "sources range", {**base, "sources": np.array([0, 3], np.int32)}
    yield "targets negative", {**base, "targets": np.array([-1], np.int32)}
    yield "threads negative", {**base, "threads": -1}
    yield "list input", {**base, "sources": [0, 1]}
    yield "byte-swapped", {**base, "indices": indices.astype(">i4")}


@pytest.mark.parametrize("case", list(_dm_variants()), ids=lambda c: c[0])
def test_distance_matrix_rejects(case):
    _, kwargs = case
    with pytest.raises(ValueError):
        _core.distance_matrix(**kwargs)


def _sp_variants():
    indptr, indices, lengths, ids = _valid_graph()
    base = dict(indptr=indptr, indices=indices, lengths=lengths, starts=ids, goals=ids)
    yield "starts int64", {**base, "starts": ids.astype(np.int64)}
    yield "goals float", {**base, "goals": ids.astype(float)}
    yield "length mismatch", {**base, "goals": np.array([0], np.int32)}
    yield "starts range", {**base, "starts": np.array([0, 5], np.int32)}
    yield "goals negative", {**base, "goals": np.array([0, -1], np.int32)}
    yield "allowed dtype", {**base, "allowed": np.ones(3, np.int32)}
    yield "allowed shape", {**base, "allowed": np.ones(4, np.uint8)}
    yield "allowed 2d", {**base, "allowed": np.ones((3, 1), np.uint8)}
    yield "allowed list", {**base, "allowed": [1, 1, 1]}
    yield "bad indptr", {**base, "indptr": np.array([0, 2, 1, 2], np.int32)}
    yield "threads negative", {**base, "threads": -2}


@pytest.mark.parametrize("case", list(_sp_variants()), ids=lambda c: c[0])
def test_shortest_paths_rejects(case):
    _, kwargs = case
    with pytest.raises(ValueError):
        _core.shortest_paths(**kwargs)


def _gp_variants():
    grid = np.ones((3, 4), np.uint8)
    rc = np.array([[0, 0], [2, 3]], np.int32)
    base = dict(passable=grid, starts=rc, goals=rc)
    yield "passable float", {**base, "passable": grid.astype(float)}
    yield "passable int32", {**base, "passable": grid.astype(np.int32)}
    yield "passable 1d", {**base, "passable": grid.ravel()}
    yield "passable noncontiguous", {**base, "passable": np.ones((4, 3), np.uint8).T}
    yield "starts int64", {**base, "starts": rc.astype(np.int64)}
    yield "starts (N,3)", {**base, "starts": np.zeros((2, 3), np.int32)}
    yield "goals 1d", {**base, "goals": np.zeros(4, np.int32)}
    yield "length mismatch", {**base, "goals": rc[:1]}
    yield "start row range", {**base, "starts": np.array([[3, 0], [0, 0]], np.int32)}
    yield "goal col negative", {**base, "goals": np.array([[0, 0], [0, -1]], np.int32)}


@pytest.mark.parametrize("case", list(_gp_variants()), ids=lambda c: c[0])
def test_grid_paths_rejects(case):
    _, kwargs = case
    with pytest.raises(ValueError):
        _core.grid_paths(**kwargs)


def test_equivalent_dtype_accepted():
    indptr, indices, lengths, ids = _valid_graph()
    tagged = indices.astype(np.dtype("int32", metadata={"unit": "node"}))
    np.testing.assert_array_equal(
        _core.distance_matrix(indptr, tagged, lengths, ids, ids), _core.distance_matrix(indptr, indices, lengths, ids, ids)
    )


def test_error_message_names_argument():
    indptr, indices, lengths, ids = _valid_graph()
    with pytest.raises(ValueError, match="sources"):
        _core.distance_matrix(indptr, indices, lengths, np.array([7], np.int32), ids)
    with pytest.raises(ValueError, match="lengths"):
        _core.distance_matrix(indptr, indices, lengths.astype(np.float32), ids, ids)


# --------------------------------------------------------------------------- GIL
def test_concurrent_calls_agree():
    rng = np.random.default_rng(9)
    indptr, indices, lengths, _ = grid_graph(rng, 60, 60, weighted=True)
    n = len(indptr) - 1
    sources = rng.integers(0, n, 200).astype(np.int32)
    targets = np.arange(0, n, 3, dtype=np.int32)
    expected = _core.distance_matrix(indptr, indices, lengths, sources, targets, 1)
    results = [None] * 4
    errors = []

    def work(i):
        try:
            results[i] = _core.distance_matrix(indptr, indices, lengths, sources, targets, 1)
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for r in results:
        np.testing.assert_array_equal(r, expected)


# --------------------------------------------------------------------------- the stub
def _doc_parameters(doc: str) -> list[str]:
    """Parameter names of pybind11's first signature line ``name(a: T, b: T = 0) -> R``."""
    line = doc.strip().splitlines()[0]
    inner, depth, start, names = line[line.index("(") + 1:], 0, 0, []
    for i, ch in enumerate(inner):
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            if depth == 0:
                names.append(inner[start:i])
                break
            depth -= 1
        elif ch == "," and depth == 0:
            names.append(inner[start:i])
            start = i + 1
    return [n.split(":")[0].split("=")[0].strip() for n in names if n.strip()]


def test_the_type_stub_names_every_binding_and_its_parameters():
    """warehouse/_core.pyi (what editors and type checkers read) lagged the module: pick_noise, replenish_p,
    replenish_s and play's draws= were missing."""
    import ast
    from pathlib import Path

    stub = ast.parse((Path(__file__).resolve().parents[1] / "warehouse" / "_core.pyi").read_text())
    checked = 0
    for node in stub.body:
        targets = [(node.name, node, getattr(_core, node.name))] if isinstance(node, ast.FunctionDef) else []
        if isinstance(node, ast.ClassDef):
            cls = getattr(_core, node.name)
            targets = [(f"{node.name}.{m.name}", m, getattr(cls, m.name)) for m in node.body
                       if isinstance(m, ast.FunctionDef)]
        for name, fn, bound in targets:
            stub_names = [a.arg for a in fn.args.args + fn.args.kwonlyargs]
            assert stub_names == _doc_parameters(bound.__doc__), name
            checked += 1
    assert checked >= 8
    # every binding is in the stub but the GTP env's own engine, which only warehouse.envs.gtp drives
    stubbed = {n.name for n in stub.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    assert {n for n in dir(_core) if not n.startswith("_")} - stubbed == {"GtpKernel", "GtpBatch"}
