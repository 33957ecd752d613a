"""Physical parameters of a PTG episode, read from a CompiledLayout.

The layout's ``workers`` / ``time_model`` / ``orders`` blocks (schemas/layout.schema.json)
carry the numbers; anything missing falls back to the defaults below, which are the
calibration of FACTS §4 (picker 1.3 m/s, AGV 2.0 m/s, 8 s per order-line, 30 s at the
depot, 80 orders per episode).
"""

from __future__ import annotations

import math

from dataclasses import dataclass
from typing import Any

from warehouse.compile.compiled import CompiledLayout
from warehouse.option_values import as_declared
from warehouse.spec.types import noise_problem

DEFAULTS = {
    "picker_speed_m_s": 1.3,
    "agv_speed_m_s": 2.0,
    "pick_time_s": 8.0,
    "pick_time_per_unit_s": 0.0,
    "depot_time_s": 30.0,
    "episode_orders": 80,
}
TIMESTEP_S = 5.0          # one "timestep" of the paper's -0.01 penalty = 5 simulated seconds
IDLE_TICK_S = 5.0         # time that passes when every worker waits and nothing is pending
DEFAULT_MAX_TIME_S = 24 * 3600.0


@dataclass(frozen=True)
class PTGParams:
    n_agvs: int
    n_pickers: int
    agv_speed: float
    picker_speed: float
    pick_s: float
    pick_unit_s: float
    noise: str              # none | normal | lognormal | uniform
    noise_cv: float
    depot_s: float
    episode_orders: int
    max_time_s: float
    agv_start: str          # depot | random
    picker_start: str


def _get(block: Any, key: str, default=None):
    if block is None:
        return default
    if isinstance(block, dict):
        v = block.get(key, default)
    else:
        v = getattr(block, key, default)
    return default if v is None else v


def params_from_layout(layout: CompiledLayout, **overrides) -> PTGParams:
    """Resolve a PTG episode's parameters; keyword overrides win (tests, calibration)."""
    w = layout.workers or {}
    agv = _get(w, "agv", {}) or {}
    pk = _get(w, "picker", {}) or {}
    tm = layout.time_model or {}
    noise = _get(pk, "pick_time_noise", {}) or {}
    ep = layout.episode or {}
    values = {
        "n_agvs": int(_get(agv, "count", 0)),
        "n_pickers": int(_get(pk, "count", 0)),
        "agv_speed": float(_get(agv, "speed_m_s", DEFAULTS["agv_speed_m_s"])),
        "picker_speed": float(_get(pk, "speed_m_s", DEFAULTS["picker_speed_m_s"])),
        "pick_s": float(_get(pk, "pick_time_s", _get(agv, "pick_time_s", DEFAULTS["pick_time_s"]))),
        "pick_unit_s": float(_get(pk, "pick_time_per_unit_s", DEFAULTS["pick_time_per_unit_s"])),
        "noise": str(_get(noise, "distribution", "none")),
        "noise_cv": float(_get(noise, "cv", 0.0)),
        "depot_s": float(_get(agv, "depot_time_s", _get(pk, "depot_time_s", DEFAULTS["depot_time_s"]))),
        "episode_orders": int(_get(tm, "episode_orders", _get(ep, "orders", DEFAULTS["episode_orders"]))),
        "max_time_s": float(_get(tm, "max_time_s", _get(ep, "max_time_s", DEFAULT_MAX_TIME_S))),
        "agv_start": str(_get(agv, "start", "depot")),
        "picker_start": str(_get(pk, "start", "depot")),
    }
    unknown = set(overrides) - set(values)
    if unknown:
        raise TypeError(f"unknown PTG parameter(s): {sorted(unknown)}; known: {sorted(values)}, and the env's own "
                        "n_orders, order_profile, max_steps, render_mode, masked_actions")
    for key, value in overrides.items():   # an override arrives as the caller typed it: take it as the layout's type
        if value is not None:
            values[key] = as_declared(key, type(values[key]), value)
    if values["n_agvs"] < 1 or values["n_pickers"] < 1:
        raise ValueError(f"a PTG layout needs at least one AGV and one picker, got "
                         f"{values['n_agvs']} AGVs and {values['n_pickers']} pickers")
    if values["noise"] not in ("none", "normal", "lognormal", "uniform"):
        raise ValueError(f"unknown pick-time noise {values['noise']!r}")
    # finite too: pick_s=inf played a 2-step episode of infinite duration, agv_speed=inf instant travel
    for key in ("agv_speed", "picker_speed", "max_time_s"):
        if not 0 < values[key] < math.inf:
            raise ValueError(f"{key} must be a finite number > 0, got {values[key]}")
    for key in ("pick_s", "pick_unit_s", "depot_s", "noise_cv"):
        if not 0 <= values[key] < math.inf:
            raise ValueError(f"{key} must be a finite number >= 0, got {values[key]}")
    if overrides.get("noise_cv") and values["noise"] == "none":   # it was ignored without a word
        raise ValueError(f"noise_cv={values['noise_cv']:g} changes nothing while the pick-time noise is 'none'; "
                         "give the distribution too (noise=lognormal, normal or uniform)")
    if values["episode_orders"] < 1:
        raise ValueError(f"episode_orders must be >= 1, got {values['episode_orders']}")
    for key in ("agv_start", "picker_start"):
        if values[key] not in ("depot", "random"):
            raise ValueError(f"{key} must be 'depot' or 'random', got {values[key]!r}")
    problem = noise_problem(values["noise"], values["noise_cv"])
    if problem:   # the layout's own noise passed the spec's check; this is an override's
        raise ValueError(problem)
    return PTGParams(**values)
