"""Heuristic policies behind the ``Policy`` interface, looked up by name.

``make_policy("cta")`` / ``make_policy("random")``; other paradigms plug theirs in
with ``register_policy(name, factory, paradigms=("ptg",))``. A factory takes
keyword arguments and returns an object with ``reset(env, seed)`` and
``act(obs, mask) -> actions``.

A name may carry the factory's options, so that a command line can set them:
``make_policy("rollout:candidates=2,horizon_s=300")``. Values are JSON where they parse
(numbers, true/false, null), plain strings otherwise.
"""

from __future__ import annotations

import importlib
import inspect
import types
import typing
from collections.abc import Callable
from typing import Any

from warehouse.option_values import EXPECTED, as_declared, option_value

_REGISTRY: dict[str, tuple[Callable[..., Any] | str, tuple[str, ...]]] = {
    "cta": ("warehouse.heuristics.cta:ClosestTaskAssignment", ("gtp",)),
    "random": ("warehouse.heuristics.random_policy:RandomPolicy", ("gtp", "ptg")),
    "fm": ("warehouse.heuristics.follow_me:FollowMe", ("ptg",)),
    "pdm": ("warehouse.heuristics.pick_dont_move:PickDontMove", ("ptg",)),
    "nearest": ("warehouse.heuristics.nearest:NearestLocation", ("ptg",)),
    "coordinated": ("warehouse.heuristics.coordinated_nearest:CoordinatedNearest", ("ptg",)),
    "rollout": ("warehouse.heuristics.rollout:RolloutCN", ("ptg",)),
}


# Other packages add policies under this entry-point group: ``name = "module:Class"``, the class naming the
# layouts it plays in a ``paradigms`` attribute. Every process reads them, so a sweep's worker processes and
# Ray tasks know them too, where a ``register_policy`` call made in the driver alone is not seen.
ENTRY_POINT_GROUP = "warehouse.policies"
_plugins_loaded = False


def _load_plugins() -> None:
    """Register the installed policy plugins, once per process. A broken one is skipped with a line on stderr:
    the registry is read while every command's parser is built, so it must not stop `warehouse validate`."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    import sys
    from importlib.metadata import entry_points

    for entry in entry_points(group=ENTRY_POINT_GROUP):
        if entry.name in _REGISTRY:
            continue   # the built-in names stay the built-in policies
        try:
            paradigms = tuple(getattr(entry.load(), "paradigms", ()))
            if not paradigms or not set(paradigms) <= {"gtp", "ptg"}:
                raise ValueError(f"it must name the layouts it plays in a 'paradigms' attribute, ('gtp',), "
                                 f"('ptg',) or both; got {paradigms!r}")
        except Exception as exc:  # noqa: BLE001 - any import failure of someone else's package
            print(f"warehouse: policy plugin {entry.name!r} ({entry.value}) skipped: {type(exc).__name__}: {exc}",
                  file=sys.stderr)
            continue
        _REGISTRY[entry.name] = (entry.value, paradigms)


def register_policy(name: str, factory: Callable[..., Any] | str, *, paradigms: tuple[str, ...]) -> None:
    """Register ``factory`` (a callable or a ``"module:attr"`` string) under ``name``, in this process (see
    ``ENTRY_POINT_GROUP`` for policies a sweep's worker processes should see too)."""
    _REGISTRY[name] = (factory, tuple(paradigms))


def policy_names(paradigm: str | None = None) -> list[str]:
    _load_plugins()
    return sorted(n for n, (_, p) in _REGISTRY.items() if paradigm is None or paradigm in p)


def split_policy_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """``"rollout:candidates=2,horizon_s=300"`` -> ``("rollout", {"candidates": 2, "horizon_s": 300})``."""
    name, colon, rest = spec.partition(":")
    options: dict[str, Any] = {}
    if not colon:
        return name, options
    for pair in rest.split(","):
        key, eq, value = pair.partition("=")
        if not eq or not key.strip():
            raise ValueError(f"policy {spec!r}: options are NAME:KEY=VALUE,KEY=VALUE, got {pair!r}")
        options[key.strip()] = option_value(value)
    return name, options


def make_policy(name: str, *, paradigm: str | None = None, **kwargs: Any):
    """The heuristic ``name`` (options after a colon: ``split_policy_spec``), built with ``kwargs`` on top."""
    name, options = split_policy_spec(name)
    kwargs = {**options, **kwargs}
    _load_plugins()
    if name not in _REGISTRY:
        raise ValueError(f"unknown policy {name!r}; known: {', '.join(policy_names())}")
    factory, paradigms = _REGISTRY[name]
    if paradigm is not None and paradigm not in paradigms:
        raise ValueError(f"policy {name!r} does not support {paradigm!r} layouts (only {', '.join(paradigms)})")
    if isinstance(factory, str):
        module, attr = factory.split(":")
        factory = getattr(importlib.import_module(module), attr)
    try:
        bound = inspect.signature(factory).bind(**kwargs)
    except TypeError:
        known = [p for p in inspect.signature(factory).parameters if p not in ("self", "args", "kwargs")]
        unknown = sorted(set(kwargs) - set(known))
        raise ValueError(f"policy {name!r} has no option {', '.join(map(repr, unknown)) or repr(sorted(kwargs))}; "
                         f"its options: {', '.join(known) or 'none'}") from None
    bound.arguments.update(_typed_options(name, factory, dict(bound.arguments)))
    return factory(*bound.args, **bound.kwargs)


def _typed_options(name: str, factory: Callable[..., Any], options: dict[str, Any]) -> dict[str, Any]:
    """Options as the types the factory's signature names (``option_values.as_declared``), so that
    ``rollout:candidates=two`` is refused by its option's name instead of by an ``int()`` deep inside."""
    try:
        hints = typing.get_type_hints(factory.__init__ if inspect.isclass(factory) else factory)
    except Exception:  # noqa: BLE001 - a hint that does not resolve: leave the checks to the factory
        return options
    typed = dict(options)
    for key, value in options.items():
        allowed = typing.get_args(hints[key]) if typing.get_origin(hints.get(key)) in (types.UnionType, typing.Union) \
            else (hints.get(key),)
        if value is None and type(None) in allowed:
            continue
        kind = next((t for t in allowed if t in EXPECTED), None)
        if kind is not None:
            typed[key] = as_declared(f"policy {name!r}: option {key}", kind, value)
    return typed


__all__ = ["ENTRY_POINT_GROUP", "make_policy", "policy_names", "register_policy", "split_policy_spec"]
