"""The JSON Schemas themselves: valid draft 2020-12, documented, shipped, self-consistent."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from jsonschema import Draft202012Validator

from warehouse.spec.schemas import SCHEMA_FILES, load_schema, registry, validator

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p for p in (REPO / "layouts").rglob("*.json"))


@pytest.mark.parametrize("name", SCHEMA_FILES)
def test_schema_is_valid_2020_12(name):
    schema = load_schema(name)
    Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["$id"].endswith(name)
    # The copy in the source tree is the one loaded (editable install fallback or package data).
    assert json.loads((REPO / "schemas" / name).read_text()) == schema


def _schema_nodes(node, path=""):
    """Every object of a schema with its path, except what an ``if`` holds (it only tests properties)."""
    if isinstance(node, dict):
        yield path, node
        for key, sub in node.items():
            if key != "if":
                yield from _schema_nodes(sub, f"{path}/{key}")
    elif isinstance(node, list):
        for i, sub in enumerate(node):
            yield from _schema_nodes(sub, f"{path}/{i}")


def _properties(schema):
    for path, node in _schema_nodes(schema):
        for key, sub in node.get("properties", {}).items():
            yield f"{path}/properties/{key}", sub


@pytest.mark.parametrize("name", SCHEMA_FILES)
def test_every_property_has_a_description(name):
    missing = [p for p, sub in _properties(load_schema(name)) if not (isinstance(sub, dict) and sub.get("description"))]
    assert not missing, missing


@pytest.mark.parametrize("name", SCHEMA_FILES)
def test_every_object_takes_a_comment_and_source_notes_as_docs_layouts_says(name):
    # docs/layouts.md: "Two extra keys are allowed in every object"; depots, zones, workers, noise and others
    # refused them as "Additional properties are not allowed"
    lacking = [path for path, node in _schema_nodes(load_schema(name)) if node.get("additionalProperties") is False
               and not {"$comment", "source"} <= set(node.get("properties", {}))]
    assert not lacking, lacking


def test_registry_resolves_orders_schema_offline():
    orders_id = load_schema("orders.schema.json")["$id"]
    assert registry().get_or_retrieve(orders_id).value.contents["title"] == "Warehouse order profile"


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(REPO)))
def test_shipped_files_carry_schema_and_validate(path):
    doc = json.loads(path.read_text())
    assert "$schema" in doc
    name = "orders.schema.json" if "orders.schema" in doc["$schema"] else "layout.schema.json"
    assert (path.parent / doc["$schema"]).resolve() == (REPO / "schemas" / name).resolve()
    assert not list(validator(name).iter_errors(doc))


def test_packaged_schemas_win_over_the_source_tree(tmp_path, monkeypatch):
    from warehouse import data_files
    from warehouse.spec import schemas
    package, source = tmp_path / "package", tmp_path / "source"
    (package / "schemas").mkdir(parents=True)
    (source / "schemas").mkdir(parents=True)
    (package / "schemas" / "layout.schema.json").write_text('{"title": "packaged copy"}')
    (source / "schemas" / "layout.schema.json").write_text('{"title": "source copy"}')
    (source / "schemas" / "orders.schema.json").write_text('{"title": "source orders"}')
    monkeypatch.setattr(data_files.resources, "files", lambda package_name: package)
    monkeypatch.setattr(data_files, "SOURCE_TREE", source)
    assert json.loads(schemas._schema_text("layout.schema.json"))["title"] == "packaged copy"
    # Absent from the package (editable install): the source tree's copy.
    assert json.loads(schemas._schema_text("orders.schema.json"))["title"] == "source orders"
