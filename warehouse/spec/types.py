"""Typed, frozen views of a validated layout (all defaults filled in)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

KW = {"frozen": True, "kw_only": True}


# ---- orders -------------------------------------------------------------------------------

@dataclass(**KW)
class CountDistribution:
    distribution: str                 # fixed | shifted_poisson | negative_binomial | geometric | empirical
    value: int | None = None
    mean: float | None = None
    shift: int = 1
    dispersion: float | None = None
    values: tuple[int, ...] = ()
    weights: tuple[float, ...] = ()
    max: int | None = None


@dataclass(**KW)
class AbcClass:
    name: str
    share_of_items: float
    share_of_picks: float


@dataclass(**KW)
class Popularity:
    model: str                        # uniform | zipf | abc
    alpha: float | None = None
    classes: tuple[AbcClass, ...] = ()
    assignment: str = "random"        # random | nearest_depot


@dataclass(**KW)
class Release:
    mode: str                         # static | queue | poisson
    orders: int | None = None
    size: int | None = None
    rate_per_hour: float | None = None
    initial: int = 0


@dataclass(**KW)
class Replenishment:
    probability_per_pick: float
    duration_s: float


@dataclass(**KW)
class OrderProfile:
    name: str
    lines_per_order: CountDistribution
    units_per_line: CountDistribution
    popularity: Popularity
    release: Release
    replenishment: Replenishment | None = None


# ---- geometry -----------------------------------------------------------------------------

@dataclass(**KW)
class GtpGeometry:
    rack_rows: int
    rack_columns: int
    column_length: int
    column_width: int
    highway_width: int = 2
    delivery_rows: int = 3
    cell_size_m: float = 1.0


@dataclass(**KW)
class CrossAisles:
    front: bool = True
    back: bool = True
    middle_after_bays: tuple[int, ...] = ()


@dataclass(**KW)
class Section:
    name: str
    aisles: int
    locations_per_side: int
    levels: int = 2
    location_pitch_m: float = 1.0
    aisle_spacing_m: float = 2.5
    aisle_width_m: float = 1.25
    cross_aisle_width_m: float = 2.0
    cross_aisles: CrossAisles = field(default_factory=CrossAisles)
    one_way: str = "none"
    offset_m: float | None = None

    @property
    def bays(self) -> int:
        """Bays per aisle side (the last may hold fewer than ``levels`` locations)."""
        return -(-self.locations_per_side // self.levels)

    @property
    def n_items(self) -> int:
        return self.aisles * 2 * self.locations_per_side

    def row_profile(self) -> list[tuple[str, int, float]]:
        """The section's rows front to back: (kind, index, height_m); kind is "front",
        "back", "middle" (index = which middle cross aisle) or "bay" (index = bay)."""
        rows: list[tuple[str, int, float]] = []
        if self.cross_aisles.front:
            rows.append(("front", 0, self.cross_aisle_width_m))
        middles = set(self.cross_aisles.middle_after_bays)
        m = 0
        for bay in range(self.bays):
            if bay in middles:
                rows.append(("middle", m, self.cross_aisle_width_m))
                m += 1
            rows.append(("bay", bay, self.location_pitch_m))
        if self.cross_aisles.back:
            rows.append(("back", 0, self.cross_aisle_width_m))
        return rows

    def cross_aisle_span(self, which: str) -> tuple[float, float] | None:
        """(top, bottom) in metres from the section's top edge of its front/back cross aisle."""
        y = 0.0
        for kind, _, h in self.row_profile():
            if kind == which:
                return (y, y + h)
            y += h
        return None

    @property
    def width_m(self) -> float:
        return self.aisles * self.aisle_spacing_m


@dataclass(**KW)
class Connector:
    between: tuple[str, str]
    at: str = "front"
    length_m: float = 1.0


@dataclass(**KW)
class Depot:
    name: str
    section: str
    side: str = "front"
    aisle: int = 0


@dataclass(**KW)
class PtgGeometry:
    sections: tuple[Section, ...]
    connectors: tuple[Connector, ...] = ()
    depots: tuple[Depot, ...] = ()
    wall_m: float = 0.5
    depot_depth_m: float = 1.0


Geometry = GtpGeometry | PtgGeometry


# ---- partitions, workers, time --------------------------------------------------------------

@dataclass(**KW)
class ExplicitZone:
    name: str
    items: tuple[tuple[int, int], ...] = ()    # half-open ranges; a single index i is (i, i + 1)
    aisles: tuple[int, ...] = ()
    blocks: tuple[tuple[int, int], ...] = ()


@dataclass(**KW)
class Partitions:
    by: str                                     # rack_block | aisle | section | explicit
    segments: int = 1
    aisles_per_zone: int = 1
    zones: tuple[ExplicitZone, ...] = ()


# A uniform time with its base as mean and this cv spans [0, 2 x base]; a larger cv would draw negative times.
UNIFORM_MAX_CV = 3.0 ** -0.5
# A normal factor 1 + cv z is clamped at 0 (a pick cannot take negative time); at cv 0.5 that moves the mean by
# 0.4% and the cv to 0.49, past it the clamp takes over (cv 1: mean +8%, cv 0.80), so it is refused there.
NORMAL_MAX_CV = 0.5


def noise_problem(distribution: str, cv: float) -> str | None:
    """What is wrong with a time's noise (distribution, cv), or None. The schema also bounds a layout's cv at 0;
    this says it again for values that do not come through the schema (env overrides)."""
    if not cv >= 0:
        return f"pick-time noise cv must be >= 0, got {cv}"
    if distribution == "uniform" and cv > UNIFORM_MAX_CV:
        return (f"uniform pick-time noise with cv {cv:g} would draw negative pick times: a uniform with its time as "
                f"mean has cv at most 1/sqrt(3) = {UNIFORM_MAX_CV:.3f}; use lognormal for more spread")
    if distribution == "normal" and cv > NORMAL_MAX_CV:
        return (f"normal pick-time noise with cv {cv:g} clamps too many draws at 0 s to keep its mean and cv (cv 1: "
                f"16% of picks take 0 s, the mean is 8% long and the cv 0.80); normal takes cv up to "
                f"{NORMAL_MAX_CV:g}; use lognormal for more spread")
    return None


@dataclass(**KW)
class Noise:
    distribution: str = "none"
    cv: float = 0.0


@dataclass(**KW)
class WorkerKind:
    count: int
    speed_m_s: float | None = None
    pick_time_s: float | None = None
    pick_time_per_unit_s: float = 0.0
    pick_time_noise: Noise = field(default_factory=Noise)
    depot_time_s: float | None = None
    start: str | None = None


@dataclass(**KW)
class StepTimeModel:
    kind: str = "steps"
    step_s: float = 5.0
    episode_steps: int = 500


@dataclass(**KW)
class EventTimeModel:
    kind: str = "event"
    episode_orders: int = 80
    max_time_s: float | None = None


TimeModel = StepTimeModel | EventTimeModel


@dataclass(**KW)
class LayoutSpec:
    """A validated layout. ``source_hash`` = sha256 of the canonical JSON of ``resolved()``; ``behaviour_hash`` the
    same without the names and the description, which the simulator never reads."""

    name: str
    description: str
    paradigm: str                               # gtp | ptg
    geometry: Geometry
    partitions: Partitions
    workers: dict[str, WorkerKind]              # "agv", "picker"
    time_model: TimeModel
    orders: OrderProfile
    source_hash: str = ""
    behaviour_hash: str = ""
    path: str = ""                              # the file it came from ("" if built in memory)
    orders_path: str = ""                       # the order file, "" when embedded

    @property
    def n_items(self) -> int:
        g = self.geometry
        if isinstance(g, GtpGeometry):
            return g.rack_rows * g.rack_columns * g.column_length * g.column_width
        return sum(s.n_items for s in g.sections)

    def resolved(self) -> dict[str, Any]:
        """Plain-JSON form of the spec with every default filled in (what the hash covers)."""
        from warehouse.spec.build import spec_to_dict
        return spec_to_dict(self)
