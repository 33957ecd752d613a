"""How runs are named in tables and plots: a run's row (its algo plus a ``+suffix`` for each option that makes it
another variant: ``hseac+dist``, ``fm+env(n_agvs=3)``), the labels rows and layouts print with (``HSEAC +dist``,
``PTG Small``), which rows are heuristics', and the order rows and columns come in (the paper's first)."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from typing import Any, Protocol

from warehouse.experiments.run_spec import LEARNERS, algo_name, is_heuristic
from warehouse.learn.config import TrainConfig

ALGO_ORDER: tuple[str, ...] = ("fm", "pdm", "cta", "nearest", "coordinated", "rollout", "random") + LEARNERS
LAYOUT_ORDER: tuple[str, ...] = ("ptg_small", "ptg_medium", "ptg_large", "ptg_disjoint", "gtp_small", "gtp_large")
ALGO_LABEL = {"fm": "FM", "pdm": "PDM", "cta": "CTA", "nearest": "NL", "coordinated": "CN", "rollout": "Rollout",
              "random": "Random", "iac": "IAC", "snac": "SNAC", "seac": "SEAC", "hiac": "HIAC", "hsnac": "HSNAC", "hseac": "HSEAC"}


class Named(Protocol):
    """What ``heuristic_rows`` reads of a run (``report.RunRecord`` has it)."""

    algo: str


def _policy_label(spec: str) -> str:
    """``coordinated`` -> ``CN``; ``rollout:candidates=2`` -> ``Rollout(candidates=2)``: a heuristic with other options
    is another row."""
    name, _, options = spec.partition(":")
    return ALGO_LABEL.get(name, name.upper()) + (f"({options})" if options else "")


def _options_suffix(name: str, options: dict) -> str:
    """``env(n_agvs=3,n_orders=6)``: scalars as written, anything else as compact JSON."""
    def shown(v: Any) -> str:
        return v if isinstance(v, str) else json.dumps(v, sort_keys=True, separators=(",", ":"))
    return f"{name}(" + ",".join(f"{k}={shown(options[k])}" for k in sorted(options)) + ")"


def _expert_suffix(spec: str) -> str:
    """``coordinated`` -> ``fromCN``; ``rollout:candidates=2`` -> ``fromRollout(candidates=2)``."""
    return "from" + _policy_label(spec)


# Learner options that make a run a different row of the table ("hseac+dist"), so that runs with
# and without them never pool into one cell: (config field, test of its value that marks the
# variant, suffix or a function of the value giving it, the learners it applies to: "all", "h" or
# "flat"). A config.json without the field has the config's default, which is never a variant.
VARIANT_FLAGS: tuple[tuple[str, Callable[[Any], bool], str | Callable[[Any], str], str], ...] = (
    ("distance_features", lambda v: v is True, "dist", "all"),
    ("distance_prior", lambda v: bool(v), "prior", "all"),         # the distance gates start at -prior
    ("coordination_features", lambda v: v is True, "coord", "all"),  # PTG: the other kind's travel per action
    ("coordination_prior", lambda v: bool(v), "cprior", "all"),     # the coordination gates start at -prior
    ("zone_distance_features", lambda v: v is True, "zone", "h"),
    ("zone_coordination_features", lambda v: v is True, "zonecoord", "h"),
    ("zone_slot_actor", lambda v: v is True, "slots", "h"),        # workers' outputs are places within a zone
    ("goal_noop", lambda v: v is False, "nowait", "h"),            # workers given a zone must move (the paper's goals)
    ("worker_noop", lambda v: v is False, "nowait", "flat"),       # deciding workers must move
    ("time_limit_bootstrap", lambda v: v is True, "tlb", "all"),   # bootstrapped at episode caps, not terminal
    ("gae_successors", lambda v: bool(v), lambda v: f"gae{v}", "all"),   # GAE sums carried across updates
    # the manager's entropy bonus: its value names the row (0.001 and 0.01 learn differently, session 34)
    ("manager_entropy_coef", lambda v: v != TrainConfig.manager_entropy_coef, lambda v: f"ment{v:g}", "h"),
    ("expert", lambda v: bool(v), _expert_suffix, "all"),            # imitated a heuristic first
    ("init_from", lambda v: bool(v), "warm", "all"),                  # started from another run's networks
    ("lookahead", lambda v: bool(v), lambda v: "lookahead" + _policy_label(v).removeprefix("Rollout"), "all"),
    # the lookahead gates start at +prior; its value names the row: runs of one planner at priors 80 and 2,000 differ
    ("lookahead_prior", lambda v: bool(v), lambda v: f"lprior{v:g}", "all"),
    ("lookahead_base_z", lambda v: bool(v), lambda v: f"lbase{v:g}", "all"),   # CN's move scores a bar of v SEs
    # a heuristic run on an env changed by the sweep's env_kwargs (another fleet, other speeds) is another
    # warehouse than its layout's: its own row, never set beside the paper's figure for the layout
    ("options", lambda v: isinstance(v, dict) and bool(v.get("env_kwargs")),
     lambda v: _options_suffix("env", v["env_kwargs"]), "all"),
    # likewise a heuristic with constructor options (routing=sshape) is another policy than the paper's
    ("options", lambda v: isinstance(v, dict) and bool(v.get("policy_kwargs")),
     lambda v: _options_suffix("policy", v["policy_kwargs"]), "all"),
)


def variant_of(algo: str, config: dict) -> str:
    """``algo`` plus a ``+suffix`` for each variant option set in the run's config.json."""
    kind = "h" if algo.startswith("h") else "flat"
    suffixes = [suffix(config[name]) if callable(suffix) else suffix for name, marks, suffix, applies in VARIANT_FLAGS
                if name in config and marks(config[name]) and applies in ("all", kind)]
    return "+".join([algo, *suffixes])


def algo_label(algo: str) -> str:
    """``hseac`` -> ``HSEAC``; a variant ``hseac+dist`` -> ``HSEAC +dist``; ``rollout:horizon_s=300`` ->
    ``Rollout(horizon_s=300)``."""
    base, *suffixes = split_variant(algo)
    return " ".join([_policy_label(base), *("+" + s for s in suffixes)])


def split_variant(algo: str) -> list[str]:
    """``fm+env(x=1e+20)+dist`` -> ``["fm", "env(x=1e+20)", "dist"]``: on each ``+`` outside parentheses."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(algo):
        depth += (ch == "(") - (ch == ")")
        if ch == "+" and depth == 0:
            parts.append(algo[start:i])
            start = i + 1
    return parts + [algo[start:]]


def is_heuristic_row(algo: str) -> bool:
    """Whether a table row is a heuristic's, its variants included (``fm+env(n_agvs=3)`` is FM on another fleet:
    no gain over FM, and a flat line in the curves)."""
    return is_heuristic(split_variant(algo)[0])


def heuristic_rows(records: Iterable[Named]) -> set[str]:
    """The rows of heuristic runs: by what each run recorded (``RunRecord.heuristic``: a policy plugin's runs
    stay heuristics on a machine without the plugin), else by name."""
    return {r.algo for r in records if getattr(r, "heuristic", False) or is_heuristic_row(r.algo)}


def layout_label(layout: str) -> str:
    """``ptg_small`` -> ``PTG Small``."""
    head, _, rest = layout.partition("_")
    if head in ("ptg", "gtp") and rest:
        name, *variant = rest.split("_")     # ptg_medium_lr1e-3 -> PTG Medium lr1e-3
        return " ".join([head.upper(), name.title(), *variant])
    return layout


def ordered(values: Iterable[str], order: tuple[str, ...]) -> list[str]:
    """In ``order``; a variant (``base+suffix``, ``base:options``) right after its base; the unknown last, by name."""
    def key(v: str) -> tuple[int, str]:
        base = algo_name(v.split("+", 1)[0])
        return (order.index(base) if base in order else len(order), "" if v == base else v)
    return sorted(set(values), key=key)


def ordered_layouts(values: Iterable[str]) -> list[str]:
    """The paper's columns first, then others: PTG before GTP (as in the paper), by name."""
    known = [v for v in LAYOUT_ORDER if v in set(values)]
    rest = sorted(set(values) - set(known), key=lambda k: ({"ptg": 0, "gtp": 1}.get(k.split("_", 1)[0], 2), k))
    return known + rest
