"""Compiler: paper counts, TA-RWARE's grid cell by cell, PTG geometry, distances, npz, cache."""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from warehouse.compile import (
    CellType,
    CompiledLayout,
    compile_file,
    compile_spec,
    load_compiled,
    load_layout,
    save_compiled,
)
from warehouse.errors import WarehouseError
from warehouse.spec import spec_from_dict

REPO = Path(__file__).resolve().parents[1]
VALID = REPO / "tests/data/layouts/valid"

# name: (grid, item locations, zones, delivery locations, pickers, agvs)
PAPER = {
    "gtp/small": ((25, 22), 160, 10, 10, 4, 8),
    "gtp/large": ((45, 30), 448, 28, 14, 7, 14),
    "ptg/small": (None, 200, 4, 1, 4, 8),
    "ptg/medium": (None, 400, 10, 1, 6, 12),
    "ptg/large": (None, 1276, 22, 1, 8, 16),
    "ptg/disjoint": (None, 1392, 24, 1, 4, 16),
}
ALL_LAYOUTS = sorted(
    [p for p in (REPO / "layouts").rglob("*.json") if p.parent.name != "orders"] + sorted(VALID.glob("*.json"))
)


@pytest.fixture(scope="module")
def compiled():
    return {name: compile_file(REPO / "layouts" / f"{name}.json") for name in PAPER}


@pytest.mark.parametrize("name", sorted(PAPER))
def test_paper_counts(compiled, name):
    grid, items, zones, delivery, pickers, agvs = PAPER[name]
    L = compiled[name]
    if grid is not None:
        assert L.grid_shape == grid
    assert (L.n_items, L.n_zones, L.n_delivery) == (items, zones, delivery)
    assert (L.workers["picker"]["count"], L.workers["agv"]["count"]) == (pickers, agvs)
    if name.startswith("ptg"):
        assert L.episode == {"kind": "event", "orders": 80, "max_time_s": None}
        assert L.workers["picker"]["speed_m_s"] == 1.3 and L.workers["agv"]["depot_time_s"] == 30.0
    else:
        assert L.episode == {"kind": "steps", "step_s": 5.0, "max_steps": 500}
        assert L.orders["release"]["size"] == {"gtp/small": 20, "gtp/large": 60}[name]


def _tarware_pattern(shelf_rows, shelf_columns, column_height=8):
    """TA-RWARE's _make_layout_from_params, restated: highway / goal / item cells."""
    lanes, bottom, width = 2, 2, 2
    rows = lanes + (column_height + lanes) * shelf_rows + bottom + 1
    cols = lanes + (width + lanes) * shelf_columns
    ys = {i + j for i in range(0, rows, column_height + lanes) for j in range(lanes)}
    xs = {i + j for i in range(0, cols, width + lanes) for j in range(lanes)}
    highway = np.array([[x in xs or y in ys or y >= rows - 1 - bottom for x in range(cols)] for y in range(rows)])
    goals = [(rows - 1, x) for x in range(cols) if x not in xs]
    items = [(y, x) for x in range(cols) for y in range(rows) if not highway[y, x] and (y, x) not in goals]
    return highway, goals, items


@pytest.mark.parametrize("name,shape", [("gtp/small", (2, 5)), ("gtp/large", (4, 7))])
def test_gtp_grid_matches_tarware_cell_by_cell(compiled, name, shape):
    L = compiled[name]
    highway, goals, items = _tarware_pattern(*shape)
    assert L.grid_shape == highway.shape
    np.testing.assert_array_equal(L.highway, highway)
    expected = np.where(highway, CellType.HIGHWAY, CellType.RACK)
    for r, c in goals:
        expected[r, c] = CellType.DELIVERY
    np.testing.assert_array_equal(L.cell_type, expected)
    # Action order: goals, then items column-major (TA-RWARE action_id_to_coords_map).
    assert [tuple(x) for x in L.location_cell[: L.n_delivery]] == goals
    assert [tuple(x) for x in L.location_cell[L.n_delivery:]] == items
    assert L.n_locations + 1 == {"gtp/small": 171, "gtp/large": 463}[name]
    # Every cell is a node (AGVs drive under shelves); locations stand on their own cells.
    assert L.n_nodes == highway.size
    np.testing.assert_array_equal(L.node_cell[L.location_node], L.location_cell[:, 0] * L.grid_shape[1] + L.location_cell[:, 1])


def test_gtp_zones_follow_tarware_rack_groups(compiled):
    L = compiled["gtp/small"]
    zone = L.location_zone[L.n_delivery:]
    cells = L.location_cell[L.n_delivery:]
    # Groups are numbered by first appearance in item order: block column outer, block row inner.
    first_seen = []
    for z in zone:
        if z not in first_seen:
            first_seen.append(z)
    assert first_seen == list(range(10))
    assert L.zone_names[:3] == ("block_r0_c0", "block_r1_c0", "block_r0_c1")
    for z in range(10):
        mine = cells[zone == z]
        assert len(mine) == 16 and np.ptp(mine[:, 0]) == 7 and np.ptp(mine[:, 1]) == 1
    assert (L.location_zone[: L.n_delivery] == 10).all()


def test_ptg_geometry_small(compiled):
    L = compiled["ptg/small"]
    items = slice(L.n_delivery, None)
    assert np.bincount(L.location_zone[items]).tolist() == [50] * 4
    assert set(L.location_level[items].tolist()) == {0, 1}
    assert (L.location_aisle[: L.n_delivery] == -1).all()
    assert np.bincount(L.location_aisle[items]).tolist() == [100, 100]
    # Item cells are racks; the node where a worker stands is the aisle cell beside it.
    r, c = L.location_cell[items].T
    assert (L.cell_type[r, c] == CellType.RACK).all()
    stand = L.node_cell[L.location_node[items]]
    assert (stand // L.grid_shape[1] == r).all() and (np.abs(stand % L.grid_shape[1] - c) == 1).all()
    # Aisle centres are 2.5 m apart, bays 1 m, cross aisles 2 m.
    x = np.concatenate([[0], np.cumsum(L.col_pitch_m)])
    centres = (x[:-1] + x[1:]) / 2
    assert np.diff(centres[[1, 4]]) == pytest.approx(2.5)
    assert sorted(set(L.row_pitch_m.tolist())) == [1.0, 2.0]
    # Depot -> first bay of aisle 0: 0.5 + 1 + 1 + 0.5 m straight down.
    depot, first = 0, L.n_delivery
    assert L.location_distance(depot, first) == pytest.approx(3.0)


def test_ptg_large_last_bay_holds_one_location(compiled):
    L = compiled["ptg/large"]
    items = slice(L.n_delivery, None)
    bays = np.asarray(L.meta["item_bay"])
    per_aisle_side = 29
    assert bays.max() == 14 and (bays == 14).sum() == 22 * 2
    assert (L.location_level[items][bays == 14] == 0).all()
    assert L.n_items == 22 * 2 * per_aisle_side


def test_ptg_disjoint_sections_joined_by_one_passage(compiled):
    L = compiled["ptg/disjoint"]
    items = slice(L.n_delivery, None)
    sec = L.location_section[items]
    assert np.bincount(sec).tolist() == [696, 696]
    assert np.isfinite(L.dist_m).all()
    # Cutting the passage leaves the frozen section unreachable.
    doc = json.loads((REPO / "layouts/ptg/disjoint.json").read_text())
    doc["geometry"].pop("connectors")
    with pytest.raises(WarehouseError) as info:
        compile_spec(spec_from_dict(doc, path=REPO / "layouts/ptg/disjoint.json"))
    assert info.value.problems[0].rule == "unreachable-location"
    assert info.value.problems[0].pointer == "/geometry/sections/1"


@pytest.mark.parametrize("path", ALL_LAYOUTS, ids=lambda p: str(p.relative_to(REPO)))
def test_dist_m_equals_scipy_dijkstra(path):
    L = compile_file(path)
    n = L.n_nodes
    graph = csr_matrix((L.csr_length_m, L.csr_indices, L.csr_indptr), shape=(n, n))
    nodes = np.unique(L.location_node)
    ref = dijkstra(graph, directed=True, indices=nodes)[:, nodes]
    np.testing.assert_allclose(L.dist_m, ref.astype(np.float32), rtol=1e-6)
    assert L.dist_m.dtype == np.float32
    np.testing.assert_array_equal(nodes[L.location_dist_index], L.location_node)
    # Edge lengths are distances between neighbouring cell centres.
    src = np.repeat(np.arange(n), np.diff(L.csr_indptr))
    a, b = L.node_cell[src], L.node_cell[L.csr_indices]
    cols = L.grid_shape[1]
    ra, ca, rb, cb = a // cols, a % cols, b // cols, b % cols
    assert (np.abs(ra - rb) + np.abs(ca - cb) == 1).all()
    want = np.where(ra == rb, (L.col_pitch_m[ca] + L.col_pitch_m[cb]) / 2, (L.row_pitch_m[ra] + L.row_pitch_m[rb]) / 2)
    np.testing.assert_allclose(L.csr_length_m, want)


def test_one_way_aisles_make_distances_asymmetric():
    doc = json.loads((VALID / "ptg_tiny.json").read_text())
    doc["geometry"]["sections"][0]["one_way"] = "alternating"
    L = compile_spec(spec_from_dict(doc))
    assert not np.allclose(L.dist_m, L.dist_m.T)
    assert np.isfinite(L.dist_m).all()
    two_way = compile_file(VALID / "ptg_tiny.json")
    assert L.n_edges < two_way.n_edges
    np.testing.assert_allclose(two_way.dist_m, two_way.dist_m.T)


def test_sections_with_different_depths_merge_rows():
    doc = json.loads((VALID / "ptg_tiny.json").read_text())
    doc["geometry"]["sections"] = [
        {"name": "a", "aisles": 2, "locations_per_side": 6, "cross_aisle_width_m": 2.0},
        {"name": "b", "aisles": 1, "locations_per_side": 3, "location_pitch_m": 1.5,
         "cross_aisles": {"middle_after_bays": [1]}},
    ]
    doc["geometry"]["connectors"] = [{"between": ["a", "b"], "length_m": 2.0}]
    doc["geometry"]["depots"] = [{"section": "a"}]
    L = compile_spec(spec_from_dict(doc))
    assert L.n_items == 2 * 2 * 6 + 2 * 3
    assert np.isfinite(L.dist_m).all()
    y = np.concatenate([[0], np.cumsum(L.row_pitch_m)])
    # Section b's bays are 1.5 m: its items sit at the top of their bay.
    b_items = L.location_cell[L.n_delivery:][L.location_section[L.n_delivery:] == 1]
    assert sorted(set((y[b_items[:, 0]] - 1.0).round(6).tolist())) == [2.0, 5.5]


def _assert_same(a: CompiledLayout, b: CompiledLayout):
    for f in dataclasses.fields(CompiledLayout):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y), f.name
        else:
            assert type(x) is type(y) and x == y, f.name


@pytest.mark.parametrize("name", sorted(PAPER))
def test_npz_round_trip_is_exact(compiled, tmp_path, name):
    out = tmp_path / "layout.npz"
    save_compiled(compiled[name], out)
    _assert_same(compiled[name], load_compiled(out))
    _assert_same(compiled[name], load_layout(out))
    with np.load(out, allow_pickle=False) as npz:
        meta = json.loads(str(npz["metadata"][0]))
    assert meta["format_version"] == 1 and meta["source_hash"] == compiled[name].source_hash
    assert meta["behaviour_hash"] == compiled[name].behaviour_hash and len(meta["behaviour_hash"]) == 64
    assert meta["counts"]["item_locations"] == compiled[name].n_items


def test_an_npz_from_before_the_behaviour_hash_loads_without_one(compiled, tmp_path):
    out = tmp_path / "older.npz"
    save_compiled(compiled["ptg/small"], out)
    with np.load(out, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(str(arrays["metadata"][0]))
    del meta["behaviour_hash"]
    arrays["metadata"] = np.array([json.dumps(meta)])
    np.savez(out, **arrays)
    older = load_compiled(out)
    assert older.behaviour_hash == "" and older.source_hash == compiled["ptg/small"].source_hash


def test_corrupt_or_foreign_npz_is_a_clear_error(tmp_path, compiled):
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, x=np.arange(3))
    truncated = tmp_path / "truncated.npz"
    save_compiled(compiled["gtp/small"], truncated)
    truncated.write_bytes(truncated.read_bytes()[:2000])
    old = tmp_path / "old.npz"
    save_compiled(compiled["gtp/small"], old)
    with np.load(old) as npz:
        arrays = dict(npz)
    meta = json.loads(str(arrays["metadata"][0]))
    meta["format_version"] = 99
    arrays["metadata"] = np.array([json.dumps(meta)])
    np.savez(old, **arrays)
    for path, words in ((junk, "not a zip"), (foreign, "no metadata"), (truncated, "not a readable"),
                        (old, "format version 99")):
        with pytest.raises(WarehouseError) as info:
            load_layout(path)
        assert words in str(info.value) and str(path) in str(info.value)


def test_load_layout_caches_and_recompiles_corrupt_entries(tmp_path, monkeypatch):
    monkeypatch.setenv("WAREHOUSE_CACHE_DIR", str(tmp_path / "cache"))
    first = load_layout(REPO / "layouts/gtp/small.json")
    entries = list((tmp_path / "cache").glob("*.npz"))
    assert len(entries) == 1 and first.source_hash[:20] in entries[0].name
    again = load_layout(REPO / "layouts/gtp/small.json")
    _assert_same(first, again)
    entries[0].write_bytes(b"corrupt")
    fixed = load_layout(REPO / "layouts/gtp/small.json")
    _assert_same(first, fixed)
    assert load_compiled(entries[0]).source_hash == first.source_hash
    assert not [p for p in (tmp_path / "cache").iterdir() if p.name.endswith(".tmp")]


def test_load_layout_accepts_names_and_falls_back_without_cache(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("WAREHOUSE_CACHE_DIR", str(tmp_path / "file-not-dir"))
    (tmp_path / "file-not-dir").write_text("x")   # an unusable cache is skipped, not fatal
    for name in ("gtp/small", "gtp_small", "gtp-small.json"):
        assert load_layout(name).n_items == 160
    # but said, once: every run compiled the layout again without a word
    err = capsys.readouterr().err
    assert err.count("cannot write the compiled-layout cache") == 1 and "WAREHOUSE_CACHE_DIR" in err


def test_load_layout_default_cache_dir(tmp_path, monkeypatch):
    from warehouse.compile import cache_dir
    monkeypatch.delenv("WAREHOUSE_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_dir() == tmp_path / "warehouse"


def test_compile_is_fast():
    from warehouse.spec import load_spec
    compile_file(REPO / "layouts/ptg/large.json")   # warm imports
    spec = load_spec(REPO / "layouts/ptg/large.json")
    t = time.perf_counter()
    compile_spec(spec)
    assert time.perf_counter() - t < 0.5


def test_every_shipped_and_example_layout_compiles():
    for path in ALL_LAYOUTS:
        L = compile_file(path)
        assert L.n_items > 0 and L.n_delivery > 0 and np.isfinite(L.dist_m).all(), path
        assert (L.location_zone[L.n_delivery:] < L.n_zones).all()


def test_huge_layouts_are_refused_before_allocating():
    doc = json.loads((VALID / "gtp_tiny.json").read_text())
    doc["geometry"].update(rack_rows=20, rack_columns=30, column_length=20)   # 24,000 shelves
    with pytest.raises(WarehouseError) as info:
        compile_spec(spec_from_dict(doc))
    assert info.value.problems[0].rule == "grid-too-large"


def test_distances_come_from_the_core_when_built(monkeypatch):
    pytest.importorskip("warehouse._core")
    from warehouse.compile import graph

    def no_fallback(*args):
        raise AssertionError("scipy fallback used although warehouse._core is built")

    monkeypatch.setattr(graph, "_scipy_distances", no_fallback)
    assert np.isfinite(compile_file(VALID / "ptg_tiny.json").dist_m).all()


def test_integral_floats_for_integer_fields_compile_as_their_ints():
    # JSON Schema's "integer" takes 2.0; the compiler indexed arrays with it (an IndexError found by hypothesis)
    doc = json.loads((REPO / "layouts/gtp/small.json").read_text())
    as_float = json.loads(json.dumps(doc))
    for key in ("rack_rows", "rack_columns", "column_length"):
        as_float["geometry"][key] = float(doc["geometry"][key])
    a, b = compile_spec(spec_from_dict(doc)), compile_spec(spec_from_dict(as_float))
    assert a.grid_shape == b.grid_shape and np.array_equal(a.cell_type, b.cell_type) and a.n_items == b.n_items
