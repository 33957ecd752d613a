"""TSP solver: exact against brute force, heuristic gap at 10 stops, aisle routings."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from warehouse.heuristics import tsp


def manhattan(rng, m):
    p = rng.integers(0, 40, size=(m, 2)).astype(float)
    return np.abs(p[:, None, :] - p[None, :, :]).sum(-1)


def brute(D, stops, start, end, closed):
    return min(tsp.route_length(D, perm, start, end, closed) for perm in itertools.permutations(stops))


VARIANTS = [(0, None, False), (0, 8, False), (0, None, True), (None, None, False), (None, None, True)]


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("exact_max", [8, 0])
def test_against_brute_force(variant, exact_max):
    rng = np.random.default_rng(0)
    start, end, closed = variant
    for _ in range(12):
        D = manhattan(rng, 9)
        stops = list(range(1, 7))
        order = tsp.solve(D, stops, start, end, closed, exact_max=exact_max)
        assert sorted(order.tolist()) == stops
        got = tsp.route_length(D, order, start, end, closed)
        best = brute(D, stops, start, end, closed)
        if exact_max:
            assert got == pytest.approx(best)
        else:
            assert got <= best * 1.10 + 1e-9


def test_heuristic_within_half_percent_at_ten_stops():
    rng = np.random.default_rng(1)
    gaps = []
    for _ in range(60):
        D = manhattan(rng, 12)
        stops = list(range(1, 11))
        for start, end, closed in ((0, None, False), (0, 11, False), (0, None, True)):
            h = tsp.route_length(D, tsp.solve(D, stops, start, end, closed, exact_max=0), start, end, closed)
            e = tsp.route_length(D, tsp.solve(D, stops, start, end, closed, exact_max=10), start, end, closed)
            assert h >= e - 1e-9
            gaps.append(h / e - 1)
    assert np.mean(gaps) < 0.005


def test_asymmetric_and_degenerate_inputs():
    D = np.array([[0, 1, 2], [1, 0, 1], [2, 1, 0]], float)
    assert tsp.solve(D, []).size == 0
    assert tsp.solve(D, [2], start=0).tolist() == [2]
    assert tsp.solve(D, [0, 1, 2], start=0).tolist() == [1, 2]   # start removed from stops
    assert tsp.solve(D, [1, 1, 2], start=0).tolist() == [1, 2]   # duplicates removed
    with pytest.raises(ValueError, match="square"):
        tsp.solve(np.zeros((2, 3)), [0, 1])
    with pytest.raises(ValueError, match="must lie in"):
        tsp.solve(D, [5])
    Dinf = D.copy()
    Dinf[0, 2] = Dinf[2, 0] = Dinf[1, 2] = Dinf[2, 1] = np.inf
    with pytest.raises(ValueError, match="unreachable"):
        tsp.solve(Dinf, [1, 2], start=0)


def test_forty_stops_is_a_valid_permutation_and_beats_nearest_neighbour():
    rng = np.random.default_rng(2)
    D = manhattan(rng, 42)
    stops = list(range(1, 41))
    order = tsp.solve(D, stops, start=0, closed=True)
    assert sorted(order.tolist()) == stops
    assert tsp.route_length(D, order, 0, closed=True) <= tsp.route_length(D, stops, 0, closed=True)


def test_aisle_routings_visit_every_stop():
    from warehouse.envs.ptg.testing import aisle_ascii, ptg_from_ascii
    from warehouse.heuristics import aisle_routing as ar
    lay = ptg_from_ascii(aisle_ascii(4, 6), n_agvs=1, n_pickers=1)
    rng = np.random.default_rng(3)
    for _ in range(10):
        stops = rng.choice(np.arange(lay.n_delivery, lay.n_locations), size=9, replace=False)
        for fn in (ar.sshape_order, ar.largest_gap_order):
            order = fn(lay, stops, start_loc=0)
            assert sorted(order.tolist()) == sorted(stops.tolist())
        # S-shape: aisles visited in monotone order.
        a = lay.location_aisle[ar.sshape_order(lay, stops, start_loc=0)]
        assert np.all(np.diff(a) >= 0) or np.all(np.diff(a) <= 0)


def test_route_on_layout_matches_exact_order_length():
    from warehouse.envs.ptg.testing import aisle_ascii, ptg_from_ascii
    from warehouse.heuristics import aisle_routing as ar
    lay = ptg_from_ascii(aisle_ascii(4, 6), n_agvs=1, n_pickers=1, levels=2)
    rng = np.random.default_rng(4)

    def length(order):
        seq = np.concatenate(([0], order, [0]))
        return float(lay.location_distance(seq[:-1], seq[1:]).sum())

    for _ in range(10):
        stops = rng.choice(np.arange(1, lay.n_locations), size=6, replace=False)
        best = min(length(np.array(p)) for p in itertools.permutations(stops))
        got = ar.route(lay, stops, start_loc=0, end_loc=0)
        assert sorted(got.tolist()) == sorted(stops.tolist())
        assert length(got) == pytest.approx(best)
        for m in ("sshape", "largest_gap"):
            assert length(ar.route(lay, stops, 0, 0, method=m)) >= best - 1e-9
    with pytest.raises(ValueError, match="routing"):
        ar.route(lay, [1, 2], method="zigzag")


def test_asymmetric_matrix_heuristic_is_exactly_evaluated():
    rng = np.random.default_rng(5)
    for _ in range(15):
        D = manhattan(rng, 9) + rng.integers(0, 15, size=(9, 9)) * (rng.random((9, 9)) < 0.5)
        np.fill_diagonal(D, 0)
        stops = list(range(1, 7))
        for start, end in ((0, None), (0, 8)):
            best = brute(D, stops, start, end, False)
            exact = tsp.route_length(D, tsp.solve(D, stops, start, end), start, end)
            assert exact == pytest.approx(best)
            h = tsp.route_length(D, tsp.solve(D, stops, start, end, exact_max=0), start, end)
            assert best - 1e-9 <= h <= best * 1.25
