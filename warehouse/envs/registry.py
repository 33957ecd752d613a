"""Env ids and paradigm dispatch.

``make_env(layout, **kw)`` builds the array env for any layout (path, shipped name,
.npz or CompiledLayout), dispatching on ``layout.paradigm``; other paradigms plug
in with ``register_paradigm("ptg", factory)``. ``make("gtp-small-v0")`` builds a
registered id; ``make_parallel`` wraps either in the PettingZoo face; ``make_vector``
steps N copies in lockstep (``workers="inproc"`` or ``"subprocess"``).

| id | layout |
|---|---|
| gtp-small-v0 | layouts/gtp/small.json (TA-RWARE Small: 8 AGVs, 4 pickers) |
| gtp-large-v0 | layouts/gtp/large.json (TA-RWARE Large: 14 AGVs, 7 pickers) |
| ptg-{small,medium,large,disjoint}-v0 | layouts/ptg/*.json (the paper's PTG configurations) |
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

_PARADIGMS: dict[str, Callable[..., Any] | str] = {
    "gtp": "warehouse.envs.gtp.env:GtpEnv",
    "ptg": "warehouse.envs.ptg.env:PTGEnv",
}

_IDS: dict[str, tuple[str, dict[str, Any]]] = {
    "gtp-small-v0": ("gtp/small", {}),
    "gtp-large-v0": ("gtp/large", {}),
    "gtp-small-global-v0": ("gtp/small", {"observation": "global"}),
    "gtp-large-global-v0": ("gtp/large", {"observation": "global"}),
    "ptg-small-v0": ("ptg/small", {}),
    "ptg-medium-v0": ("ptg/medium", {}),
    "ptg-large-v0": ("ptg/large", {}),
    "ptg-disjoint-v0": ("ptg/disjoint", {}),
}


def register_paradigm(paradigm: str, factory: Callable[..., Any] | str) -> None:
    """``factory(layout, **kw)`` (or ``"module:attr"``) builds the array env of ``paradigm``."""
    _PARADIGMS[paradigm] = factory


def register_env(env_id: str, layout: str, **kwargs: Any) -> None:
    """Name ``layout`` (a shipped name, a path) with env parameters ``kwargs`` as ``env_id`` for ``make``, as
    ``gymnasium.register`` does: ``register_env("ptg-small-3agv-v0", "ptg/small", n_agvs=3)``."""
    _IDS[env_id] = (layout, kwargs)


def env_ids() -> list[str]:
    return sorted(_IDS)


def _load(layout):
    from warehouse.compile import load_layout
    return load_layout(layout)


def make_env(layout, **kwargs: Any):
    layout = _load(layout)
    factory = _PARADIGMS.get(layout.paradigm)
    if factory is None:
        raise ValueError(f"no env registered for paradigm {layout.paradigm!r} (layout {layout.name!r}); "
                         f"known: {', '.join(sorted(_PARADIGMS))}")
    if isinstance(factory, str):
        module, attr = factory.split(":")
        factory = getattr(importlib.import_module(module), attr)
    return factory(layout, **kwargs)


def make(env_id: str, **kwargs: Any):
    if env_id not in _IDS:
        raise ValueError(f"unknown env id {env_id!r}; known: {', '.join(env_ids())}")
    layout, defaults = _IDS[env_id]
    return make_env(layout, **{**defaults, **kwargs})


def make_vector(env_id_or_layout, num_envs: int, *, workers: str = "inproc", autoreset: bool = True,
                **kwargs: Any):
    """A ``VectorEnv`` of ``num_envs`` copies of an env id or layout (in-process or subprocess workers)."""
    import functools

    from warehouse.envs.vector import VectorEnv
    if isinstance(env_id_or_layout, str) and env_id_or_layout in _IDS:
        make_fn = functools.partial(make, env_id_or_layout, **kwargs)
    else:
        make_fn = functools.partial(make_env, env_id_or_layout, **kwargs)
    return VectorEnv(make_fn, num_envs, workers=workers, autoreset=autoreset)


def make_parallel(env_id_or_layout, *, render_mode: str | None = None, **kwargs: Any):
    from warehouse.envs.parallel import ArrayParallelEnv
    if isinstance(env_id_or_layout, str) and env_id_or_layout in _IDS:
        env, name = make(env_id_or_layout, **kwargs), env_id_or_layout
    else:
        env = make_env(env_id_or_layout, **kwargs)
        name = env.layout.name
    return ArrayParallelEnv(env, render_mode=render_mode, name=name)
