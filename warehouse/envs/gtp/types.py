"""Constants and parameters of the GTP (TA-RWARE) dynamics.

Everything tunable lives in :class:`GtpParams`, read from a CompiledLayout by
:func:`gtp_params`; the step code never holds magic numbers.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from warehouse.compile.compiled import CompiledLayout
from warehouse.option_values import as_declared

# Micro actions an agent executes in one step.
NOOP, LEFT, RIGHT, FORWARD, TOGGLE = 0, 1, 2, 3, 4

# Planner modes: which cells an agent may route through.
MODE_AGV_FREE = 0     # empty-handed AGV: every traversable cell (it drives under shelves)
MODE_AGV_LOADED = 1   # AGV carrying a shelf: highways and delivery cells
MODE_PICKER = 2       # picker robot: highways only (never delivery cells, nor a generated layout's last row)

AGV, PICKER = 0, 1    # agent kind codes in the per-agent arrays


@dataclass(frozen=True)
class GtpParams:
    """Counts and thresholds of one GTP scenario."""

    n_agvs: int
    n_pickers: int
    request_queue: int          # concurrently requested shelves
    max_steps: int = 500        # episode length in steps
    step_seconds: float = 5.0   # simulated seconds per step (pick rate = deliveries*3600/(5*steps))
    column_length: int = 8      # rack column length: sets the stuck release threshold
    stuck_threshold: int = 5    # steps without moving before a re-plan
    fixing_clash_steps: int = 4  # cool-down after a clash during which no new clash is counted
    delivery_lag: bool = True    # deliver from where AGVs stood at the step's start (TA-RWARE), not at its end

    @property
    def stuck_release(self) -> int:
        """An agent still stuck after more than this many steps is freed and counted stuck."""
        return self.stuck_threshold + self.column_length + 2


def _first(d: dict[str, Any], *keys: str) -> Any:
    for key in keys:
        cur: Any = d
        ok = True
        for part in key.split("."):
            if isinstance(cur, dict) and part in cur:
                cur = cur[part]
            else:
                ok = False
                break
        if ok and cur is not None:
            return cur
    return None


def gtp_params(layout: CompiledLayout, **overrides: Any) -> GtpParams:
    """Read the GTP scenario parameters from a compiled layout.

    Looks in ``layout.workers`` (AGV / picker counts), ``layout.episode`` (steps,
    requested shelves), ``layout.time_model`` (seconds per step) and
    ``layout.meta`` (rack column length). ``overrides`` win over the layout.
    """
    if layout.paradigm != "gtp":
        raise ValueError(
            f"layout {layout.name!r} has paradigm {layout.paradigm!r}; the GTP env needs a 'gtp' layout"
        )
    w, e, t, m = layout.workers or {}, layout.episode or {}, layout.time_model or {}, layout.meta or {}
    values = {
        "n_agvs": _first(w, "agv.count", "agvs.count", "n_agvs", "agvs", "agv"),
        "n_pickers": _first(w, "picker.count", "pickers.count", "n_pickers", "pickers", "picker"),
        "request_queue": _first(e, "request_queue", "requested", "concurrent_requests", "request_queue_size",
                             "orders.concurrent") or _first(layout.orders or {}, "release.size", "concurrent",
                                                            "request_queue", "concurrent_requests"),
        "max_steps": _first(e, "max_steps", "steps", "episode_steps") or _first(t, "episode_steps", "max_steps"),
        "step_seconds": _first(e, "step_s") or _first(t, "step_s", "step_seconds", "seconds_per_step"),
        "column_length": _first(m, "column_length", "geometry.column_length", "column_height",
                             "geometry.column_height"),
    }
    values = {k: v for k, v in values.items() if v is not None and not isinstance(v, dict)}
    known = {f.name for f in dataclasses.fields(GtpParams)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise TypeError(f"unknown GTP parameter(s): {unknown}; known: {sorted(known)}")
    values.update(overrides)
    missing = [k for k in ("n_agvs", "n_pickers", "request_queue") if k not in values]
    if missing:
        raise ValueError(f"layout {layout.name!r} lacks GTP parameters {missing}")
    ints = {"n_agvs", "n_pickers", "request_queue", "max_steps", "column_length",
            "stuck_threshold", "fixing_clash_steps"}
    # as_declared: int() would truncate 2.7 steps and bool() take "no" for true
    values = {k: as_declared(k, int if k in ints else bool if k == "delivery_lag" else float, v)
              for k, v in values.items()}
    p = GtpParams(**values)
    # 0 pickers is allowed in a layout built in code (the dynamics tests run AGVs alone), not as a setting: a
    # layout file is refused it (no-pickers), and TA-RWARE's AGV-only mode (AGVs that load alone) is not ours,
    # so n_pickers=0 played episodes of no delivery
    if overrides.get("n_pickers") == 0:
        raise ValueError("n_pickers=0: in a gtp warehouse an AGV loads and unloads a shelf only with a picker at the "
                         "rack, so no shelf would ever be delivered (TA-RWARE's AGV-only mode is not modelled)")
    lowest = {"n_agvs": 1, "n_pickers": 0, "request_queue": 1, "max_steps": 1, "column_length": 1,
              "stuck_threshold": 1, "fixing_clash_steps": 0}
    for name, low in lowest.items():
        if getattr(p, name) < low:   # stuck_threshold 0 or column_length -20 played episodes of 0 lines/h
            raise ValueError(f"layout {layout.name!r}: {name} must be >= {low}, got {getattr(p, name)}")
    if not 0 < p.step_seconds < math.inf:
        raise ValueError(f"step_seconds must be a finite number > 0, got {p.step_seconds}")
    if p.request_queue > layout.n_items:
        raise ValueError(f"layout {layout.name!r}: request_queue {p.request_queue} > {layout.n_items} shelves")
    return p
