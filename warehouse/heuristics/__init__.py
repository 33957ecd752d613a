"""Heuristic policies behind the ``Policy`` interface, looked up by name.

``make_policy("cta")`` / ``make_policy("random")``; other paradigms plug theirs in
with ``register_policy(name, factory, paradigms=("ptg",))``. A factory takes
keyword arguments and returns an object with ``reset(env, seed)`` and
``act(obs, mask) -> actions``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

_REGISTRY: dict[str, tuple[Callable[..., Any] | str, tuple[str, ...]]] = {
    "cta": ("warehouse.heuristics.cta:ClosestTaskAssignment", ("gtp",)),
    "random": ("warehouse.heuristics.random_policy:RandomPolicy", ("gtp", "ptg")),
    "fm": ("warehouse.heuristics.follow_me:FollowMe", ("ptg",)),
    "pdm": ("warehouse.heuristics.pick_dont_move:PickDontMove", ("ptg",)),
    "nearest": ("warehouse.heuristics.nearest:NearestLocation", ("ptg",)),
    "coordinated": ("warehouse.heuristics.coordinated_nearest:CoordinatedNearest", ("ptg",)),
    "rollout": ("warehouse.heuristics.rollout:RolloutCN", ("ptg",)),
}


def register_policy(name: str, factory: Callable[..., Any] | str, *, paradigms: tuple[str, ...]) -> None:
    """Register ``factory`` (a callable or a ``"module:attr"`` string) under ``name``."""
    _REGISTRY[name] = (factory, tuple(paradigms))


def policy_names(paradigm: str | None = None) -> list[str]:
    return sorted(n for n, (_, p) in _REGISTRY.items() if paradigm is None or paradigm in p)


def make_policy(name: str, *, paradigm: str | None = None, **kwargs: Any):
    if name not in _REGISTRY:
        raise ValueError(f"unknown policy {name!r}; known: {', '.join(policy_names())}")
    factory, paradigms = _REGISTRY[name]
    if paradigm is not None and paradigm not in paradigms:
        raise ValueError(f"policy {name!r} does not support {paradigm!r} layouts (only {', '.join(paradigms)})")
    if isinstance(factory, str):
        module, attr = factory.split(":")
        factory = getattr(importlib.import_module(module), attr)
    return factory(**kwargs)


__all__ = ["make_policy", "policy_names", "register_policy"]
