"""Spec layer: read a layout JSON file, validate it (schema, then semantic checks) and
return a typed, frozen :class:`LayoutSpec`. Every failure is a WarehouseError whose
Problems name the file, a JSON pointer and a rule id, best match first."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from jsonschema.exceptions import best_match, relevance

from warehouse.errors import Problem, WarehouseError
from warehouse.spec import build, semantic
from warehouse.spec.jsonio import pointer, read_json
from warehouse.spec.schemas import LAYOUT_SCHEMA, ORDERS_SCHEMA, load_schema, validator
from warehouse.spec.semantic import Where, check, place_sections
from warehouse.spec.types import (
    CountDistribution,
    Depot,
    EventTimeModel,
    GtpGeometry,
    LayoutSpec,
    OrderProfile,
    Partitions,
    PtgGeometry,
    Section,
    StepTimeModel,
    WorkerKind,
)

__all__ = [
    "CountDistribution",
    "Depot",
    "EventTimeModel",
    "GtpGeometry",
    "LayoutSpec",
    "OrderProfile",
    "Partitions",
    "PtgGeometry",
    "Section",
    "StepTimeModel",
    "WorkerKind",
    "load_schema",
    "load_spec",
    "place_sections",
    "schema_problems",
    "spec_from_dict",
]


def schema_problems(doc: Any, schema_name: str, label: str, prefix: str = "") -> list[Problem]:
    """Schema violations of ``doc``, best match first, then by relevance."""
    errors = list(validator(schema_name).iter_errors(doc))
    if not errors:
        return []
    best = best_match(errors)
    rest = sorted((e for e in errors if e is not best), key=relevance)
    out = []
    for err in [best, *rest]:
        # Descend into the sub-error best_match itself would report for oneOf/anyOf groups.
        shown = best_match([err]) if err.context else err
        msg = shown.message
        if len(msg) > 300:
            msg = msg[:297] + "..."
        out.append(Problem(label, prefix + pointer(shown.absolute_path), msg, f"schema:{shown.validator}"))
    return out


def _resolve_orders(doc: dict, path: Path | None, label: str) -> tuple[dict, dict | None, Where]:
    ref = doc["orders"]
    if isinstance(ref, dict):
        return ref, None, Where(layout=label, orders=label, orders_prefix="/orders")
    base = path.parent if path is not None else Path.cwd()
    orders_path = base / ref
    orders_label = str(orders_path)
    if not orders_path.is_file():
        raise WarehouseError([Problem(label, "/orders", f"order profile file {ref!r} not found (looked for "
                                                        f"{orders_path.resolve()}: the path is relative to the "
                                                        "layout file's folder)", "orders-file-missing")])
    raw_orders = read_json(orders_path)
    problems = schema_problems(raw_orders, ORDERS_SCHEMA, orders_label)
    if problems:
        raise WarehouseError(problems)
    return raw_orders, raw_orders, Where(layout=label, orders=orders_label, orders_prefix="")


def spec_from_dict(doc: Any, *, label: str | None = None, path: str | Path | None = None) -> LayoutSpec:
    """Validate a parsed layout document. ``path`` (the file it came from) resolves a
    relative order-profile path (without it: the current directory) and labels errors."""
    if label is None:
        label = str(path) if path is not None else "<layout>"
    problems = schema_problems(doc, LAYOUT_SCHEMA, label)
    if problems:
        raise WarehouseError(problems)
    path = Path(path) if path is not None else None
    raw_orders, orders_file_doc, where = _resolve_orders(doc, path, label)
    spec = LayoutSpec(
        name=doc["name"],
        description=doc.get("description", ""),
        paradigm=doc["paradigm"],
        geometry=build.geometry(doc["paradigm"], doc["geometry"]),
        partitions=build.partitions(doc["partitions"]),
        workers={k: build.worker_kind(doc["workers"][k]) for k in ("agv", "picker")},
        time_model=build.time_model(doc["time_model"]),
        orders=build.order_profile(raw_orders, default_name=f"{doc['name']}-orders"),
        path=str(path) if path is not None else "",
        orders_path=where.orders if orders_file_doc is not None else "",
    )
    problems = check(spec, doc, orders_file_doc, where)
    if problems:
        raise WarehouseError(problems)
    resolved = spec.resolved()
    return dataclasses.replace(spec, source_hash=build.canonical_hash(resolved),
                               behaviour_hash=build.behaviour_hash(resolved))


def order_profile_problems(path: str | Path) -> list[Problem]:
    """The problems of an order-profile file on its own: its schema, then what is wrong with it whatever layout
    uses it (ABC shares that do not sum to 1, a mean below a distribution's smallest count, ...). The checks
    against a layout's sizes come when a layout names the file."""
    label = str(path)
    raw = read_json(path)
    problems = schema_problems(raw, ORDERS_SCHEMA, label)
    if problems:
        return problems
    where = Where(layout=label, orders=label, orders_prefix="")
    profile = build.order_profile(raw, default_name=Path(path).stem)
    return semantic.profile_problems(profile, where) + semantic.source_note_problems(raw, "", where,
                                                                                      file_is_orders=True)


def load_spec(path: str | Path) -> LayoutSpec:
    """Read, validate and type the layout file at ``path``."""
    doc = read_json(path)
    return spec_from_dict(doc, label=str(path), path=path)


def where_of(spec: LayoutSpec) -> Where:
    """Error locations for problems found after the spec layer (e.g. by the compiler)."""
    label = spec.path or "<layout>"
    if spec.orders_path:
        return Where(layout=label, orders=spec.orders_path, orders_prefix="")
    return Where(layout=label, orders=label, orders_prefix="/orders")
