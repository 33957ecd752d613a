"""Values a layout may hold but a warehouse rarely has: notes, not errors, for the units slips a first-time
author makes (aisle spacing in centimetres, a pick time in minutes, a walking speed in km/h). The schema's
bounds catch only the absurd (1e308 m); these ranges are what real sites report, kept wide, so a note means
"check the units", never "this is wrong". GTP workers' speeds and handling times are noted too: the GTP
simulator moves a worker one cell a step and never reads them."""

from __future__ import annotations

from warehouse.errors import Problem
from warehouse.spec import types as T
from warehouse.spec.semantic import Where

RULE = "unusual-value"

# (field, low, high, what it is, the slip a value outside most likely is)
_WORKER_RANGES = {
    "picker": (("speed_m_s", 0.3, 3.0, "a person's walking speed", "km/h instead of m/s?"),
               ("pick_time_s", 1.0, 300.0, "seconds per order-line", "minutes instead of seconds?"),
               ("depot_time_s", 0.0, 3600.0, "seconds at a depot", "minutes instead of seconds?")),
    "agv": (("speed_m_s", 0.1, 5.0, "an AGV's speed", "km/h instead of m/s?"),
            ("pick_time_s", 1.0, 300.0, "seconds per order-line", "minutes instead of seconds?"),
            ("depot_time_s", 0.0, 3600.0, "seconds at a depot", "minutes instead of seconds?")),
}
_SECTION_RANGES = (("aisle_spacing_m", 1.0, 20.0, "metres between aisle centres", "centimetres instead of metres?"),
                   ("aisle_width_m", 0.5, 10.0, "metres of aisle width", "centimetres instead of metres?"),
                   ("location_pitch_m", 0.2, 10.0, "metres per storage location", "centimetres instead of metres?"),
                   ("cross_aisle_width_m", 0.5, 20.0, "metres of cross-aisle width", "centimetres instead of metres?"))
_GTP_IGNORED = ("speed_m_s", "pick_time_s", "pick_time_per_unit_s", "depot_time_s")


def unusual_values(spec: T.LayoutSpec, where: Where) -> list[Problem]:
    """Notes on the values of a valid layout that lie outside what warehouses report, and on the ones the
    simulator ignores; [] for an ordinary layout."""
    out: list[Problem] = []

    def check(pointer: str, value: float | None, low: float, high: float, what: str, slip: str) -> None:
        if value is not None and not low <= value <= high:
            out.append(where.at(pointer, f"{value:g} is unusual for {what} (the usual range is {low:g} to {high:g}); "
                                         f"{slip}", RULE))

    gtp = isinstance(spec.geometry, T.GtpGeometry)
    for kind, ranges in _WORKER_RANGES.items():
        worker = spec.workers[kind]
        if gtp:
            given = [f for f in _GTP_IGNORED if getattr(worker, f) not in (None, 0.0)]
            if given:
                out.append(where.at(f"/workers/{kind}", f"GTP moves a worker one cell a step and never reads "
                                                        f"{', '.join(given)}; the step length (time_model.step_s) "
                                                        "sets the pace", RULE))
            continue
        for name, low, high, what, slip in ranges:
            check(f"/workers/{kind}/{name}", getattr(worker, name), low, high, what, slip)
    if gtp:
        check("/geometry/cell_size_m", spec.geometry.cell_size_m, 0.3, 5.0, "metres per grid cell",
              "centimetres instead of metres?")
        check("/time_model/step_s", spec.time_model.step_s, 0.5, 60.0, "seconds per step",
              "minutes or milliseconds instead of seconds?")
    else:
        for i, section in enumerate(spec.geometry.sections):
            for name, low, high, what, slip in _SECTION_RANGES:
                check(f"/geometry/sections/{i}/{name}", getattr(section, name), low, high, what, slip)
    return out
