"""Uniformly random valid actions (any ArrayEnv): a floor for comparisons."""

from __future__ import annotations

import numpy as np


class RandomPolicy:
    """Each agent picks uniformly among the actions its mask allows (no-op included)."""

    def __init__(self, *, include_noop: bool = True):
        self.include_noop = include_noop
        self._rng = np.random.default_rng()

    def reset(self, env, seed: int | None = None) -> None:
        self._rng = np.random.default_rng(seed)

    def act(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        out = {}
        for kind, m in mask.items():
            if not self.include_noop and m.shape[-1] > 1:
                m = m.copy()
                m[..., 0] = ~m[..., 1:].any(axis=-1)
            # argmax of uniform keys over the allowed actions is a uniform choice among them
            # (the no-op is always allowed, so every row has a positive key)
            keys = self._rng.random(m.shape, dtype=np.float32)
            keys *= m
            out[kind] = keys.argmax(axis=-1)
        return out
