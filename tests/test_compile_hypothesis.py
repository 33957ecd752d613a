"""Property tests: random valid layouts compile; random mutations only ever raise WarehouseError."""

from __future__ import annotations

import copy
import json

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from warehouse.compile import compile_spec
from warehouse.errors import WarehouseError
from warehouse.spec import spec_from_dict

SCHEMA = "../../schemas/layout.schema.json"


def _orders(n_items, gtp, draw):
    if gtp:
        release = {"mode": "queue", "size": draw(st.integers(1, n_items))}
    else:
        release = draw(st.sampled_from([
            {"mode": "static", "orders": 20},
            {"mode": "poisson", "rate_per_hour": 60.0},
            {"mode": "queue", "size": 1},
        ]))
    lines = {"distribution": "fixed", "value": 1} if gtp else draw(st.sampled_from([   # gtp: one shelf a request
        {"distribution": "fixed", "value": 1},
        {"distribution": "shifted_poisson", "mean": 3.0},
        {"distribution": "negative_binomial", "mean": 4.0, "dispersion": 2.0},
        {"distribution": "geometric", "mean": 2.0},
        {"distribution": "empirical", "values": [1, 2, 4], "weights": [3, 2, 1]},
    ]))
    popularity = draw(st.sampled_from([
        {"model": "uniform"},
        {"model": "zipf", "alpha": 1.1, "assignment": "nearest_depot"},
        {"model": "abc", "classes": [{"share_of_items": 0.2, "share_of_picks": 0.8},
                                     {"share_of_items": 0.8, "share_of_picks": 0.2}]},
    ]))
    return {"lines_per_order": lines, "popularity": popularity, "release": release}


@st.composite
def gtp_layouts(draw):
    geom = {
        "rack_rows": draw(st.integers(1, 4)), "rack_columns": draw(st.integers(1, 5)),
        "column_length": draw(st.integers(1, 9)), "column_width": draw(st.integers(1, 2)),
        "highway_width": draw(st.integers(1, 3)), "delivery_rows": draw(st.integers(1, 4)),
    }
    n_items = geom["rack_rows"] * geom["rack_columns"] * geom["column_length"] * geom["column_width"]
    return {
        "$schema": SCHEMA, "name": "random-gtp", "paradigm": "gtp", "geometry": geom,
        "partitions": {"by": "rack_block"},
        "workers": {"agv": {"count": draw(st.integers(1, 6))}, "picker": {"count": draw(st.integers(1, 4))}},
        "time_model": {"kind": "steps", "episode_steps": draw(st.integers(1, 600))},
        "orders": _orders(n_items, True, draw),
    }


@st.composite
def ptg_layouts(draw):
    n_sections = draw(st.integers(1, 3))
    sections = []
    for i in range(n_sections):
        lps = draw(st.integers(1, 12))
        levels = draw(st.integers(1, 3))
        bays = -(-lps // levels)
        middles = draw(st.lists(st.integers(1, bays - 1), unique=True, max_size=2)) if bays > 1 else []
        sections.append({
            "name": f"s{i}", "aisles": draw(st.integers(1, 5)), "locations_per_side": lps, "levels": levels,
            "location_pitch_m": draw(st.sampled_from([0.8, 1.0, 1.5])),
            "aisle_spacing_m": draw(st.sampled_from([2.0, 2.5, 3.0])), "aisle_width_m": 1.0,
            "cross_aisle_width_m": draw(st.sampled_from([1.0, 2.0, 3.5])),
            "cross_aisles": {"middle_after_bays": middles},
        })
        if sections[-1]["aisles"] >= 2:
            sections[-1]["one_way"] = draw(st.sampled_from(["none", "alternating"]))
    connectors = [{"between": [f"s{i}", f"s{i + 1}"], "length_m": draw(st.sampled_from([0.5, 2.0, 7.3]))}
                  for i in range(n_sections - 1)]
    depots = [{"section": f"s{draw(st.integers(0, n_sections - 1))}", "side": draw(st.sampled_from(["front", "back"]))}]
    depots[0]["aisle"] = draw(st.integers(0, sections[int(depots[0]["section"][1:])]["aisles"] - 1))
    fewest = min(s["locations_per_side"] for s in sections)
    partitions = draw(st.sampled_from([
        {"by": "aisle", "segments": draw(st.integers(1, fewest)), "aisles_per_zone": draw(st.integers(1, 3))},
        {"by": "section"},
    ]))
    n_items = sum(2 * s["aisles"] * s["locations_per_side"] for s in sections)
    return {
        "$schema": SCHEMA, "name": "random-ptg", "paradigm": "ptg",
        "geometry": {"sections": sections, "connectors": connectors, "depots": depots},
        "partitions": partitions,
        "workers": {"agv": {"count": draw(st.integers(1, 6)), "speed_m_s": 2.0},
                    "picker": {"count": draw(st.integers(1, 4)), "speed_m_s": 1.3, "pick_time_s": 8.0}},
        "time_model": {"kind": "event", "episode_orders": 20},
        "orders": _orders(n_items, False, draw),
    }


layouts = st.one_of(gtp_layouts(), ptg_layouts())


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(layouts)
def test_random_valid_layouts_compile(doc):
    L = compile_spec(spec_from_dict(doc))
    assert L.n_items > 0 and L.n_delivery >= 1
    assert np.isfinite(L.dist_m).all()
    assert L.location_zone[L.n_delivery:].max() < L.n_zones
    assert (L.location_zone[: L.n_delivery] == L.n_zones).all()
    assert L.location_node.min() >= 0


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-5, 10**4) | st.floats(-1e3, 1e6, allow_nan=False)
    | st.text(max_size=6) | st.sampled_from(["s0", "s1", "front", "back", "explicit", "aisle", "queue", "fixed"]),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3),
    max_leaves=6,
)


@st.composite
def mutated(draw):
    doc = copy.deepcopy(draw(layouts))
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        path = draw(st.sampled_from(paths))
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        action = draw(st.sampled_from(["delete", "replace", "add"]))
        if action == "delete":
            del parent[path[-1]]
        elif action == "replace":
            parent[path[-1]] = draw(json_values)
        elif isinstance(parent, dict):
            parent[draw(st.sampled_from(["offset_m", "zones", "segments", "x", "count", "at"]))] = draw(json_values)
        else:
            parent.append(draw(json_values))
    return doc


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutations_never_crash_the_compiler(doc):
    json.dumps(doc)   # still plain JSON
    try:
        compile_spec(spec_from_dict(doc))
    except WarehouseError as err:
        assert err.problems and all(p.message for p in err.problems)
