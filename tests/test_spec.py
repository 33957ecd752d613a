"""Spec layer: typed frozen dataclasses, defaults, hashing, and every invalid example."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from warehouse.errors import WarehouseError
from warehouse.spec import (
    GtpGeometry,
    LayoutSpec,
    PtgGeometry,
    load_spec,
    spec_from_dict,
)

REPO = Path(__file__).resolve().parents[1]
VALID = REPO / "tests/data/layouts/valid"
INVALID = REPO / "tests/data/layouts/invalid"
EXPECTED = json.loads((INVALID / "expected.json").read_text())


def test_gtp_tiny_spec_is_typed_and_frozen():
    spec = load_spec(VALID / "gtp_tiny.json")
    assert isinstance(spec, LayoutSpec) and isinstance(spec.geometry, GtpGeometry)
    assert spec.geometry.highway_width == 2 and spec.geometry.delivery_rows == 3   # defaults filled in
    assert spec.workers["agv"].count == 2 and spec.orders.release.size == 4
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.name = "other"
    with pytest.raises(TypeError):
        GtpGeometry(1, 1, 1, 1)   # keyword-only


def test_ptg_spec_resolves_relative_order_file():
    spec = load_spec(REPO / "layouts/ptg/large.json")
    assert isinstance(spec.geometry, PtgGeometry)
    assert spec.orders.name == "ptg-paper-5-lines"
    assert spec.orders.lines_per_order.mean == 5.0 and spec.orders.release.orders == 80
    assert spec.orders_path.endswith("ptg-paper-5-lines.json")
    s = spec.geometry.sections[0]
    assert (s.aisles, s.locations_per_side, s.levels, s.bays) == (22, 29, 2, 15)


def test_hash_ignores_comments_and_notes_but_not_values():
    doc = json.loads((VALID / "ptg_tiny.json").read_text())
    base = spec_from_dict(doc).source_hash
    doc2 = json.loads(json.dumps(doc))
    doc2["$comment"] = "a note"
    doc2["workers"]["agv"]["source"] = {"speed_m_s": "somewhere"}
    assert spec_from_dict(doc2).source_hash == base
    doc2["geometry"]["sections"][0]["levels"] = 2        # the default, spelt out
    assert spec_from_dict(doc2).source_hash == base
    doc2["workers"]["agv"]["speed_m_s"] = 1.5
    assert spec_from_dict(doc2).source_hash != base


def test_behaviour_hash_ignores_names_and_description_but_not_values():
    doc = json.loads((VALID / "ptg_tiny.json").read_text())
    base = spec_from_dict(doc)
    relabelled = json.loads(json.dumps(doc))
    relabelled["name"], relabelled["description"] = "another-name", "another description"
    if isinstance(relabelled.get("orders"), dict):
        relabelled["orders"]["name"] = "another-orders"
    again = spec_from_dict(relabelled)
    assert again.behaviour_hash == base.behaviour_hash and again.source_hash != base.source_hash
    relabelled["workers"]["picker"]["count"] += 1
    assert spec_from_dict(relabelled).behaviour_hash != base.behaviour_hash
    assert len(base.behaviour_hash) == 64 and base.behaviour_hash != base.source_hash


def _with_comments_everywhere(node):
    """``node`` with a "$comment" in every object but the source-note maps (their keys name fields)."""
    if isinstance(node, dict):
        return {**{k: v if k == "source" else _with_comments_everywhere(v) for k, v in node.items()},
                "$comment": "a note"}
    if isinstance(node, list):
        return [_with_comments_everywhere(v) for v in node]
    return node


@pytest.mark.parametrize("name", ["ptg/small", "gtp/small", "examples/ptg-three-zones-building",
                                  "examples/ptg-one-way-abc", "examples/gtp-wide-highways"])
def test_a_comment_in_every_object_loads_and_changes_no_hash(name, tmp_path):
    # the schema took a $comment in pick_time_noise, and the loader then died on Noise(**noise)
    from warehouse.compile.cache import resolve_layout_path

    path = resolve_layout_path(name)
    doc = json.loads(path.read_text())
    commented = _with_comments_everywhere(doc)
    if isinstance(doc.get("orders"), str):   # the profile file, commented too, beside the layout
        orders = path.parent / doc["orders"]
        (tmp_path / doc["orders"]).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / doc["orders"]).write_text(json.dumps(_with_comments_everywhere(json.loads(orders.read_text()))))
        commented["orders"] = doc["orders"]
    (tmp_path / "commented.json").write_text(json.dumps(commented))
    assert load_spec(tmp_path / "commented.json").source_hash == load_spec(path).source_hash


def test_embedded_and_file_orders_hash_alike(tmp_path):
    doc = json.loads((REPO / "layouts/ptg/small.json").read_text())
    orders = json.loads((REPO / "layouts/orders/ptg-paper-5-lines.json").read_text())
    embedded = dict(doc, orders={k: v for k, v in orders.items() if k != "$schema"})
    assert spec_from_dict(embedded).source_hash == load_spec(REPO / "layouts/ptg/small.json").source_hash


def test_invalid_folder_has_enough_cases():
    files = sorted(p.name for p in INVALID.glob("*.json") if p.name != "expected.json")
    assert len(files) >= 15
    assert sorted(EXPECTED) == files


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_invalid_layout_reports_pointer_and_rule(name):
    from warehouse.compile import compile_file
    with pytest.raises(WarehouseError) as info:
        compile_file(INVALID / name)
    first = info.value.problems[0]
    assert (first.pointer, first.rule) == (EXPECTED[name]["pointer"], EXPECTED[name]["rule"]), first.message
    assert first.message
    assert str(first).startswith(str(INVALID / name) + "::")


def test_a_missing_order_profile_names_the_absolute_path_it_looked_for():
    bad = INVALID / "orders_file_missing.json"
    with pytest.raises(WarehouseError) as err:
        load_spec(bad)
    ref = json.loads(bad.read_text())["orders"]
    message = str(err.value)
    assert str((bad.parent / ref).resolve()) in message and "relative to the layout file's folder" in message


def test_an_unnamed_depot_whose_default_name_is_taken_is_pointed_at_as_a_whole():
    # depot 0 named "depot_1" and depot 1 unnamed: the refusal pointed at /geometry/depots/1/name, not in the file
    doc = json.loads((VALID / "ptg_tiny.json").read_text())
    section = doc["geometry"]["sections"][0]["name"]
    doc["geometry"]["depots"] = [{"section": section, "name": "depot_1"}, {"section": section, "aisle": 1}]
    with pytest.raises(WarehouseError) as err:
        spec_from_dict(doc)
    (problem,) = [p for p in err.value.problems if p.rule == "duplicate-name"]
    assert problem.pointer == "/geometry/depots/1" and "a depot without a name is called depot_<its index>" in \
        problem.message
