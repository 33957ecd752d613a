"""Checks the schema cannot express. Each returns Problems located by JSON pointer."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from warehouse.errors import Problem
from warehouse.spec import types as T
from warehouse.spec.build import MAX_CELLS, MAX_ITEMS


@dataclass(frozen=True, kw_only=True)
class Where:
    """Where the parts of a spec came from, for error locations."""

    layout: str           # layout file label
    orders: str           # file holding the order profile (the layout itself when embedded)
    orders_prefix: str    # pointer of the order profile inside that file ("/orders" or "")

    def at(self, pointer: str, message: str, rule: str) -> Problem:
        return Problem(self.layout, pointer, message, rule)

    def at_orders(self, pointer: str, message: str, rule: str) -> Problem:
        return Problem(self.orders, self.orders_prefix + pointer, message, rule)


@dataclass(frozen=True, kw_only=True)
class Placement:
    """Left-to-right placement of PTG sections: gap_m[i] is the wall/passage width before
    section i (gap_m[0] = left margin), left_m[i] its left edge."""

    left_m: tuple[float, ...]
    gap_m: tuple[float, ...]
    passage: tuple[bool, ...]    # a connector runs through the gap before section i


def place_sections(geom: T.PtgGeometry) -> tuple[Placement, list[tuple[str, str, str]]]:
    """Place the sections; returns the placement and (pointer, message, rule) issues."""
    issues: list[tuple[str, str, str]] = []
    index = {s.name: i for i, s in enumerate(geom.sections)}
    length_before: dict[int, float] = {}
    for ci, c in enumerate(geom.connectors):
        if not all(n in index for n in c.between) or c.between[0] == c.between[1]:
            continue
        i, j = sorted(index[n] for n in c.between)
        if j != i + 1:
            continue
        if j in length_before and not math.isclose(length_before[j], c.length_m):
            issues.append((f"/geometry/connectors/{ci}/length_m",
                           (f"connectors between {geom.sections[i].name!r} and {geom.sections[j].name!r} share one "
                           f"wall and must have the same length ({length_before[j]} m vs {c.length_m} m)"),
                           "connector-length-conflict"))
            continue
        length_before[j] = c.length_m
    left, gaps, passage = [], [], []
    cursor = 0.0
    for i, s in enumerate(geom.sections):
        wanted = 0.0 if i == 0 else length_before.get(i, geom.wall_m)
        if s.offset_m is None:
            gap = wanted
        else:
            gap = s.offset_m - cursor
            if i in length_before and not math.isclose(gap, wanted, abs_tol=1e-9):
                issues.append((f"/geometry/sections/{i}/offset_m",
                               (f"section {s.name!r} at {s.offset_m} m leaves a {gap:g} m gap, but its connector "
                               f"is {wanted:g} m long"), "connector-length-conflict"))
                gap = wanted
            elif gap < wanted - 1e-9:
                prev = geom.sections[i - 1].name if i else None
                what = f"section {prev!r} ends at {cursor:g} m" + (f" (plus a {wanted:g} m wall)" if i else "")
                issues.append((f"/geometry/sections/{i}/offset_m",
                               f"section {s.name!r} starting at {s.offset_m:g} m overlaps: {what}", "section-overlap"))
                gap = wanted
        left.append(cursor + gap)
        gaps.append(gap)
        passage.append(i in length_before)
        cursor = cursor + gap + s.width_m
    return Placement(left_m=tuple(left), gap_m=tuple(gaps), passage=tuple(passage)), issues


def _ptg_geometry(geom: T.PtgGeometry, where: Where) -> list[Problem]:
    out: list[Problem] = []
    seen: dict[str, int] = {}
    for i, s in enumerate(geom.sections):
        base = f"/geometry/sections/{i}"
        if s.name in seen:
            out.append(where.at(f"{base}/name", f"section name {s.name!r} is already used by section {seen[s.name]}",
                                "duplicate-name"))
        seen.setdefault(s.name, i)
        if s.aisle_width_m >= s.aisle_spacing_m:
            out.append(where.at(f"{base}/aisle_width_m",
                                f"aisle width {s.aisle_width_m} m leaves no room for racks at {s.aisle_spacing_m} m "
                                "aisle spacing (must be smaller)", "aisle-width"))
        if s.one_way == "alternating" and (s.aisles < 2 or not (s.cross_aisles.front and s.cross_aisles.back)):
            out.append(where.at(f"{base}/one_way",
                                f"alternating one-way aisles need at least 2 aisles and both a front and a back cross "
                                f"aisle, or workers cannot get back (section {s.name!r} has {s.aisles} aisle(s), "
                                f"front={s.cross_aisles.front}, back={s.cross_aisles.back})", "one-way-dead-end"))
        for m in s.cross_aisles.middle_after_bays:
            if not 1 <= m <= s.bays - 1:
                out.append(where.at(f"{base}/cross_aisles/middle_after_bays",
                                    f"a middle cross aisle after {m} bays is outside the aisle (it has {s.bays} "
                                    f"bays; allowed 1..{s.bays - 1})", "cross-aisle-range"))
                break
    names = {s.name: s for s in geom.sections}
    order = {s.name: i for i, s in enumerate(geom.sections)}
    pairs: dict[tuple[int, int, str], int] = {}
    for ci, c in enumerate(geom.connectors):
        base = f"/geometry/connectors/{ci}"
        unknown = [k for k, n in enumerate(c.between) if n not in names]
        for k in unknown:
            out.append(where.at(f"{base}/between/{k}",
                                f"connector to section {c.between[k]!r}, which does not exist (sections: "
                                f"{', '.join(map(repr, names))})", "unknown-section"))
        if unknown:
            continue
        if c.between[0] == c.between[1]:
            out.append(where.at(f"{base}/between", f"connector joins section {c.between[0]!r} to itself",
                                "connector-self"))
            continue
        i, j = sorted(order[n] for n in c.between)
        if j != i + 1:
            out.append(where.at(f"{base}/between",
                                f"sections {c.between[0]!r} and {c.between[1]!r} are not neighbours (connectors go "
                                "through the wall between neighbouring sections)", "connector-not-adjacent"))
            continue
        key = (i, j, c.at)
        if key in pairs:
            out.append(where.at(base, f"duplicate connector: connector {pairs[key]} already joins these sections "
                                      f"at the {c.at}", "duplicate-connector"))
        pairs.setdefault(key, ci)
        spans = [names[n].cross_aisle_span(c.at) for n in c.between]
        missing = [n for n, sp in zip(c.between, spans, strict=True) if sp is None]
        if missing:
            out.append(where.at(f"{base}/at", f"section {missing[0]!r} has no {c.at} cross aisle for the connector",
                                "connector-misaligned"))
        elif min(spans[0][1], spans[1][1]) - max(spans[0][0], spans[1][0]) <= 1e-9:
            out.append(where.at(f"{base}/at",
                                f"the {c.at} cross aisles of {c.between[0]!r} ({spans[0][0]:g}-{spans[0][1]:g} m) and "
                                f"{c.between[1]!r} ({spans[1][0]:g}-{spans[1][1]:g} m) do not line up",
                                "connector-misaligned"))
    _, issues = place_sections(geom)
    out.extend(where.at(p, m, r) for p, m, r in issues)
    spots: dict[tuple[str, str, int], int] = {}
    depot_names: dict[str, int] = {}
    for di, d in enumerate(geom.depots):
        base = f"/geometry/depots/{di}"
        if d.name in depot_names:   # renders and results name depots: two of one name were told apart by nothing
            unnamed = d.name == f"depot_{di}"   # the name given to a depot without one
            out.append(where.at(base if unnamed else f"{base}/name",
                                f"depot name {d.name!r} is already used by depot {depot_names[d.name]}"
                                + (" (a depot without a name is called depot_<its index>)" if unnamed else ""),
                                "duplicate-name"))
        depot_names.setdefault(d.name, di)
        s = names.get(d.section)
        if s is None:
            out.append(where.at(f"{base}/section", f"depot in section {d.section!r}, which does not exist "
                                                   f"(sections: {', '.join(map(repr, names))})", "unknown-section"))
            continue
        if d.aisle >= s.aisles:
            out.append(where.at(f"{base}/aisle", f"aisle {d.aisle} does not exist in section {s.name!r} "
                                                 f"(it has {s.aisles} aisles, numbered 0 to {s.aisles - 1})",
                                "depot-aisle-range"))
            continue
        if s.cross_aisle_span(d.side) is None:
            out.append(where.at(f"{base}/side", f"depot is not on a walkable cell: section {s.name!r} has no "
                                                f"{d.side} cross aisle to attach it to", "depot-not-walkable"))
        key = (d.section, d.side, d.aisle)
        if key in spots:
            out.append(where.at(base, f"depot overlaps depot {spots[key]} (same section, side and aisle)",
                                "depot-overlap"))
        spots.setdefault(key, di)
    n_cols = sum(3 * s.aisles for s in geom.sections) + 2 * len(geom.sections)
    n_rows = max(len(s.row_profile()) for s in geom.sections) * len(geom.sections) + 2
    if n_cols * n_rows > MAX_CELLS:
        out.append(where.at("/geometry", f"layout too large (about {n_rows * n_cols} cells; limit {MAX_CELLS})",
                            "grid-too-large"))
    return out


def _gtp_geometry(g: T.GtpGeometry, where: Where) -> list[Problem]:
    rows = g.highway_width + (g.column_length + g.highway_width) * g.rack_rows + g.delivery_rows
    cols = g.highway_width + (g.column_width + g.highway_width) * g.rack_columns
    if rows * cols > MAX_CELLS:
        return [where.at("/geometry", f"grid of {rows} x {cols} cells is too large (limit {MAX_CELLS} cells)",
                         "grid-too-large")]
    return []


def _partitions(spec: T.LayoutSpec, where: Where) -> list[Problem]:
    p, out = spec.partitions, []
    gtp = spec.paradigm == "gtp"
    if (p.by == "rack_block" and not gtp) or (p.by in ("aisle", "section") and gtp):
        fits = "gtp" if p.by == "rack_block" else "ptg"
        out.append(where.at("/partitions/by", f"partitions by {p.by!r} only apply to {fits} layouts; this one is "
                                              f"{spec.paradigm}", "partition-paradigm"))
    for name in ("segments", "aisles_per_zone"):   # taken without a word and ignored by the other partitions
        if p.by != "aisle" and getattr(p, name) != 1:
            out.append(where.at(f"/partitions/{name}", f"{name} groups aisles into zones: it applies to partitions "
                                                       f"by 'aisle' only, not by {p.by!r}", "partition-segments"))
    if p.by == "aisle" and not gtp:
        fewest = min(s.locations_per_side for s in spec.geometry.sections)
        if p.segments > fewest:
            out.append(where.at("/partitions/segments", f"{p.segments} segments per aisle but an aisle side has "
                                                        f"only {fewest} item locations", "partition-segments"))
    n_items = spec.n_items
    n_aisles = 0 if gtp else sum(s.aisles for s in spec.geometry.sections)
    names: dict[str, int] = {}
    for zi, z in enumerate(p.zones if p.by == "explicit" else ()):
        base = f"/partitions/zones/{zi}"
        if z.name in names:
            out.append(where.at(f"{base}/name", f"zone name {z.name!r} is already used by zone {names[z.name]}",
                                "duplicate-name"))
        names.setdefault(z.name, zi)
        for k, (a, b) in enumerate(z.items):
            if a >= b or b > n_items:
                out.append(where.at(f"{base}/items/{k}", f"item range [{a}, {b}) is empty or beyond the "
                                                         f"{n_items} item locations", "partition-range"))
        if z.aisles and gtp:
            out.append(where.at(f"{base}/aisles", "gtp layouts have no aisles; use blocks or items",
                                "partition-paradigm"))
        for k, a in enumerate(z.aisles if not gtp else ()):
            if a >= n_aisles:
                out.append(where.at(f"{base}/aisles/{k}", f"aisle {a} does not exist (the layout has {n_aisles} "
                                                          f"aisles, numbered 0 to {n_aisles - 1} across its sections)",
                                    "partition-range"))
        if z.blocks and not gtp:
            out.append(where.at(f"{base}/blocks", "ptg layouts have no rack blocks; use aisles or items",
                                "partition-paradigm"))
        for k, (r, c) in enumerate(z.blocks if gtp else ()):
            g = spec.geometry
            if r >= g.rack_rows or c >= g.rack_columns:
                out.append(where.at(f"{base}/blocks/{k}", f"block [{r}, {c}] does not exist (blocks are "
                                                          f"{g.rack_rows} x {g.rack_columns})", "partition-range"))
        if not (z.items or z.aisles or z.blocks):
            out.append(where.at(base, f"zone {z.name!r} lists no items, aisles or blocks", "partition-empty"))
    return out


def _workers(spec: T.LayoutSpec, where: Where) -> list[Problem]:
    w, out = spec.workers, []
    if sum(k.count for k in w.values()) == 0:
        return [where.at("/workers", "zero workers: at least one agv and (for ptg) one picker are needed",
                         "zero-workers")]
    if w["agv"].count == 0:
        out.append(where.at("/workers/agv/count", "no AGVs: nothing can carry items to a delivery location",
                            "no-agvs"))
    if spec.paradigm == "gtp" and w["picker"].count == 0:   # validated, it then ran at 0 lines/h
        out.append(where.at("/workers/picker/count", "no pickers: in a gtp layout an AGV loads and unloads a shelf "
                                                     "only with a picker at the rack", "no-pickers"))
    if spec.paradigm == "ptg":
        if w["picker"].count == 0:
            out.append(where.at("/workers/picker/count", "no pickers: in a ptg layout only pickers take items "
                                                         "from item locations", "no-pickers"))
        for kind in ("agv", "picker"):
            noise = w[kind].pick_time_noise
            problem = T.noise_problem(noise.distribution, noise.cv)
            if problem:
                out.append(where.at(f"/workers/{kind}/pick_time_noise/cv", problem, "noise-cv"))
        for kind, needed in (("agv", ("speed_m_s",)), ("picker", ("speed_m_s", "pick_time_s"))):
            for name in needed:
                if w[kind].count and getattr(w[kind], name) is None:
                    out.append(where.at(f"/workers/{kind}", f"{kind} needs {name!r} in an event-driven (ptg) layout",
                                        "missing-parameter"))
    return out


def _distribution(d: T.CountDistribution, ptr: str, where: Where) -> list[Problem]:
    out = []
    if d.distribution in ("shifted_poisson", "negative_binomial", "geometric") and d.mean < d.shift:
        out.append(where.at_orders(f"{ptr}/mean", f"mean {d.mean} is below the smallest count (shift {d.shift})",
                                   "distribution-mean"))
    if d.distribution == "empirical":
        if len(d.values) != len(d.weights):
            out.append(where.at_orders(f"{ptr}/weights", f"{len(d.weights)} weights for {len(d.values)} values",
                                       "empirical-mismatch"))
        elif sum(d.weights) <= 0:
            out.append(where.at_orders(f"{ptr}/weights", "weights sum to zero", "empirical-mismatch"))
    low = {"fixed": d.value, "empirical": min(d.values) if d.values else None}.get(d.distribution, d.shift)
    if d.max is not None and low is not None and d.max < low:
        out.append(where.at_orders(f"{ptr}/max", f"max {d.max} is below the smallest count {low}",
                                   "distribution-max"))
    return out


def profile_problems(o: T.OrderProfile, where: Where) -> list[Problem]:
    """The problems an order profile has whatever layout uses it (``warehouse validate`` checks an order-profile
    file alone with these; a layout adds the checks against its own sizes)."""
    out = _distribution(o.lines_per_order, "/lines_per_order", where)
    out += _distribution(o.units_per_line, "/units_per_line", where)
    if o.popularity.model == "abc":
        for key in ("share_of_items", "share_of_picks"):
            total = sum(getattr(c, key) for c in o.popularity.classes)
            if not math.isclose(total, 1.0, abs_tol=1e-6):
                out.append(where.at_orders("/popularity/classes", f"ABC classes' {key} sum to {total:g}, not 1",
                                           "abc-shares"))
    return out


def _orders(spec: T.LayoutSpec, where: Where) -> list[Problem]:
    o = spec.orders
    out = profile_problems(o, where)
    n_items = spec.n_items
    if o.lines_per_order.distribution == "fixed" and o.lines_per_order.value > n_items:
        out.append(where.at_orders("/lines_per_order/value", f"{o.lines_per_order.value} lines per order but only "
                                                             f"{n_items} item locations", "lines-exceed-items"))
    r = o.release
    if spec.paradigm == "gtp":   # a request is one shelf: other counts validated and were ignored
        for name in ("lines_per_order", "units_per_line"):
            d = getattr(o, name)
            if not (d.distribution == "fixed" and d.value == 1):
                left_out = " (or left out)" if name == "units_per_line" else ""   # the schema requires lines
                out.append(where.at_orders(f"/{name}", f"a gtp request is one shelf, one order-line of one unit: "
                                                       f"{name} must be fixed 1{left_out}", "gtp-single-line"))
    if spec.paradigm == "gtp" and r.mode != "queue":   # it validated, then the env lacked 'request_queue'
        out.append(where.at_orders("/release/mode", f"a gtp layout keeps a queue of requested shelves (TA-RWARE's "
                                                    f"requests): release mode 'queue' with a size, not {r.mode!r}",
                                   "gtp-release-queue"))
    if r.mode == "queue" and r.size > n_items:
        out.append(where.at_orders("/release/size", f"queue of {r.size} concurrent requests is larger than the "
                                                    f"{n_items} item locations", "queue-exceeds-items"))
    tm = spec.time_model
    if isinstance(tm, T.EventTimeModel) and r.mode == "static" and r.orders < tm.episode_orders:
        out.append(where.at("/time_model/episode_orders",
                            f"the episode waits for {tm.episode_orders} orders but the static release has only "
                            f"{r.orders}", "episode-orders-exceed-release"))
    return out


def source_note_problems(node: Any, ptr: str, where: Where, file_is_orders: bool = False) -> list[Problem]:
    out = []
    if isinstance(node, dict):
        notes = node.get("source")
        if isinstance(notes, dict):
            for key in notes:
                if key not in node or key == "source":
                    out.append(Problem(where.orders if file_is_orders else where.layout, f"{ptr}/source/{key}",
                                       f"source note for {key!r}, which is not a field of this object",
                                       "source-unknown-field"))
        for k, v in node.items():
            if k != "source":
                out += source_note_problems(v, f"{ptr}/{k}", where, file_is_orders)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += source_note_problems(v, f"{ptr}/{i}", where, file_is_orders)
    return out


def check(spec: T.LayoutSpec, raw: dict, raw_orders: dict | None, where: Where) -> list[Problem]:
    """All semantic problems of a schema-valid layout, most fundamental first."""
    out: list[Problem] = []
    if spec.n_items > MAX_ITEMS:
        out.append(where.at("/geometry", f"{spec.n_items} item locations exceed the limit of {MAX_ITEMS}",
                            "grid-too-large"))
    if isinstance(spec.geometry, T.GtpGeometry):
        out += _gtp_geometry(spec.geometry, where)
    else:
        out += _ptg_geometry(spec.geometry, where)
    out += _workers(spec, where)
    out += _partitions(spec, where)
    out += _orders(spec, where)
    out += source_note_problems(raw, "", where)
    if raw_orders is not None:
        out += source_note_problems(raw_orders, "", where, file_is_orders=True)
    return out
