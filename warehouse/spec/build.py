"""Validated JSON -> typed spec (defaults filled in), and back to canonical JSON."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from typing import Any

from warehouse.spec import types as T

# Limits that keep a compile cheap; a layout beyond them is almost surely a typo.
MAX_CELLS = 4_000_000
MAX_ITEMS = 50_000
# Distance-matrix side (distinct location nodes): 10,000 -> 400 MB of float32.
MAX_LOCATION_NODES = 10_000


def _fields(cls, raw: dict, **overrides) -> dict:
    ints = {f.name for f in dataclasses.fields(cls) if f.type in ("int", "int | None")}
    names = {f.name for f in dataclasses.fields(cls)}
    # JSON Schema's "integer" takes 1.0: the spec holds it as the int the compiler indexes with
    out = {k: int(v) if k in ints and isinstance(v, float) and v.is_integer() else v
           for k, v in raw.items() if k in names}
    out.update(overrides)
    return out


def count_distribution(raw: dict | None) -> T.CountDistribution:
    if raw is None:
        return T.CountDistribution(distribution="fixed", value=1)
    return T.CountDistribution(**_fields(
        T.CountDistribution, raw,
        values=tuple(raw.get("values", ())), weights=tuple(float(w) for w in raw.get("weights", ())),
    ))


def order_profile(raw: dict, default_name: str) -> T.OrderProfile:
    pop = raw["popularity"]
    classes = tuple(
        T.AbcClass(name=c.get("name", "ABCDEFGHIJKLMNOPQRSTUVWXYZ"[i % 26]),
                   share_of_items=float(c["share_of_items"]), share_of_picks=float(c["share_of_picks"]))
        for i, c in enumerate(pop.get("classes", ()))
    )
    rep = raw.get("replenishment")
    return T.OrderProfile(
        name=raw.get("name", default_name),
        lines_per_order=count_distribution(raw["lines_per_order"]),
        units_per_line=count_distribution(raw.get("units_per_line")),
        popularity=T.Popularity(**_fields(T.Popularity, pop, classes=classes)),
        release=T.Release(**_fields(T.Release, raw["release"])),
        replenishment=T.Replenishment(**_fields(T.Replenishment, rep)) if rep is not None else None,
    )


def geometry(paradigm: str, raw: dict) -> T.Geometry:
    if paradigm == "gtp":
        return T.GtpGeometry(**_fields(T.GtpGeometry, raw))
    sections = tuple(
        T.Section(**_fields(
            T.Section, s,
            cross_aisles=T.CrossAisles(**_fields(
                T.CrossAisles, s.get("cross_aisles", {}),
                middle_after_bays=tuple(sorted(s.get("cross_aisles", {}).get("middle_after_bays", ()))),
            )),
        ))
        for s in raw["sections"]
    )
    connectors = tuple(
        T.Connector(**_fields(T.Connector, c, between=tuple(c["between"]))) for c in raw.get("connectors", ())
    )
    depots = tuple(
        T.Depot(**_fields(T.Depot, d, name=d.get("name", f"depot_{i}"))) for i, d in enumerate(raw["depots"])
    )
    return T.PtgGeometry(**_fields(T.PtgGeometry, raw, sections=sections, connectors=connectors, depots=depots))


def partitions(raw: dict) -> T.Partitions:
    zones = []
    for z in raw.get("zones", ()):
        items = tuple((i, i + 1) if isinstance(i, int) else (int(i[0]), int(i[1])) for i in z.get("items", ()))
        zones.append(T.ExplicitZone(
            name=z["name"], items=items, aisles=tuple(z.get("aisles", ())),
            blocks=tuple((int(b[0]), int(b[1])) for b in z.get("blocks", ())),
        ))
    return T.Partitions(**_fields(T.Partitions, raw, zones=tuple(zones)))


def worker_kind(raw: dict) -> T.WorkerKind:
    noise = raw.get("pick_time_noise")
    return T.WorkerKind(**_fields(
        T.WorkerKind, raw, pick_time_noise=T.Noise(**_fields(T.Noise, noise)) if noise else T.Noise(),
    ))


def time_model(raw: dict) -> T.TimeModel:
    if raw["kind"] == "steps":
        return T.StepTimeModel(**_fields(T.StepTimeModel, raw))
    return T.EventTimeModel(**_fields(T.EventTimeModel, raw))


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def spec_to_dict(spec: T.LayoutSpec) -> dict[str, Any]:
    out = _plain(spec)
    for key in ("source_hash", "behaviour_hash", "path", "orders_path"):
        out.pop(key, None)
    return out


# Names and descriptions label a layout for people; the simulator never reads them.
_LABELS = (("name",), ("description",), ("orders", "name"))


def behaviour_hash(resolved: dict[str, Any]) -> str:
    """The canonical hash of what the simulator sees: ``resolved`` without its labels, so renaming a layout or
    rewording its description leaves finished runs on it valid (``source_hash`` covers the labels too)."""
    plain = json.loads(json.dumps(resolved))
    for path in _LABELS:
        holder = plain
        for key in path[:-1]:
            holder = holder.get(key, {})
        holder.pop(path[-1], None)
    return canonical_hash(plain)


def canonical_hash(resolved: dict[str, Any]) -> str:
    text = json.dumps(resolved, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
