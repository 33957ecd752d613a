"""The env seed of each episode of a run, shared by training and the sweep's evaluation runners."""

from __future__ import annotations

import numpy as np


def episode_seed(run_seed: int, episode: int) -> int:
    """Env seed of episode ``episode`` (0-based) of a run seeded ``run_seed``, trained or evaluated.

    Derived through SeedSequence so runs with neighbouring seeds share no episodes
    (``run_seed + episode`` would make seed 0 and seed 1 evaluate 99 of the same 100).
    """
    return int(np.random.SeedSequence([int(run_seed), int(episode)]).generate_state(1, np.uint32)[0])
