"""What a sweep's run is: a ``RunSpec`` (algo, layout, seed, episodes, options), the algorithm names a grid may
use, and the folder names a run gets (``<layout>/<algo>/seed_<s>``)."""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from warehouse.learn.config import ALGOS as ALGOS_LEARNED

LEARNERS: tuple[str, ...] = ALGOS_LEARNED


def heuristic_names() -> tuple[str, ...]:
    """The heuristics a grid may name: the built-in ones, the policy plugins and ``register_policy``'s, but for
    the learners' names (a plugin named iac would have taken `--algos iac` over)."""
    from warehouse.heuristics import policy_names
    return tuple(n for n in policy_names() if n not in LEARNERS)


def known_algos() -> tuple[str, ...]:
    return heuristic_names() + LEARNERS


PARADIGMS: tuple[str, ...] = ("ptg", "gtp")

# Characters a run folder's name cannot hold on some file system (Windows: a colon, as in "rollout:candidates=2").
_UNSAFE_IN_FOLDER = re.compile(r'[<>:"/\\|?*\s]')


def algo_name(algo: str) -> str:
    """The algorithm a grid entry names: a heuristic's options ride on its name after a colon
    (``rollout:candidates=2`` -> ``rollout``; ``warehouse.heuristics.split_policy_spec``)."""
    return algo.partition(":")[0]


def is_heuristic(algo: str) -> bool:
    return algo_name(algo) in heuristic_names()


def algo_folder(algo: str) -> str:
    """The run folder's name for an algo: ``rollout:candidates=2`` -> ``rollout_candidates=2``."""
    return _UNSAFE_IN_FOLDER.sub("_", algo)


@dataclass(frozen=True)
class RunSpec:
    """One cell of a sweep grid: what to run, not where."""

    algo: str
    layout: str                 # a layout name ("ptg/small", "ptg_small") or a path to a layout file
    seed: int
    episodes: int
    options: dict[str, Any] = field(default_factory=dict)   # runner-specific, JSON-able
    runner: str | None = None   # None: chosen from the algo; else a name or "module:function"

    @property
    def layout_key(self) -> str:
        return layout_key(self.layout)

    @property
    def key(self) -> str:
        """Relative run folder: ``<layout>/<algo>/seed_<s>`` (the algo made folder-safe: ``algo_folder``)."""
        return f"{self.layout_key}/{algo_folder(self.algo)}/seed_{self.seed}"

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunSpec:
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names})


def layout_key(layout: str) -> str:
    """Folder-safe layout id: ``layouts/ptg/small.json``, ``ptg/small`` and ``ptg_small`` -> ``ptg_small``."""
    p = Path(layout)
    stem = p.stem if p.suffix == ".json" else p.name
    parent = p.parent.name
    if parent in PARADIGMS:
        return f"{parent}_{stem}"
    return stem


def paradigm_of(key: str) -> str | None:
    """``ptg_small`` -> ``ptg``; None when the key does not say."""
    head = key.split("_", 1)[0].lower()
    return head if head in PARADIGMS else None
