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
            out[kind] = self._uniform_allowed(m)
        return out

    def _uniform_allowed(self, mask: np.ndarray) -> np.ndarray:
        """One uniform draw per row among its allowed columns: the allowed (row, col)
        positions come out of flatnonzero() row-major, so row i's choices are a contiguous run
        and one random offset into it picks the action. One draw per agent, not one
        per action: masks are wide (up to 1,277 locations) and mostly zero."""
        n, width = mask.shape
        flat = np.flatnonzero(mask.view(np.bool_) if mask.dtype == np.int8 else mask != 0)
        rows = flat // width
        counts = np.bincount(rows, minlength=n)
        if (counts == 0).any():
            raise ValueError("a mask row allows no action; the no-op (column 0) must always be allowed")
        starts = np.cumsum(counts) - counts
        picked = starts + np.minimum((self._rng.random(n) * counts).astype(np.int64), counts - 1)
        return flat[picked] - rows[picked] * width
