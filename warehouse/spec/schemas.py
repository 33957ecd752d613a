"""The JSON Schemas, loaded once into an in-memory registry (nothing is fetched).

Installed wheels carry the schemas in ``warehouse/schemas``; an editable install
falls back to the source tree's ``schemas/`` folder.
"""

from __future__ import annotations

import functools
import json
from typing import Any

from jsonschema import Draft202012Validator
from referencing import Registry, Resource

from warehouse.data_files import data_file

LAYOUT_SCHEMA = "layout.schema.json"
ORDERS_SCHEMA = "orders.schema.json"
SCHEMA_FILES = (LAYOUT_SCHEMA, ORDERS_SCHEMA)


def _schema_text(name: str) -> str:
    return data_file("schemas", name).read_text(encoding="utf-8")


@functools.cache
def load_schema(name: str) -> dict[str, Any]:
    """The parsed schema ``name`` (e.g. ``"layout.schema.json"``). Treat as read-only."""
    return json.loads(_schema_text(name))


@functools.cache
def registry() -> Registry:
    resources_ = [(load_schema(n)["$id"], Resource.from_contents(load_schema(n))) for n in SCHEMA_FILES]
    return Registry().with_resources(resources_)


@functools.cache
def validator(name: str) -> Draft202012Validator:
    return Draft202012Validator(load_schema(name), registry=registry())
