"""Record an episode of a policy as frames or a GIF, with no display.

    record_episode("gtp/small", "cta", seed=0, path="run.gif", max_steps=200)

Any env whose ``render("rgb_array")`` returns a uint8 [H, W, 3] frame works, GTP
and PTG alike (paradigm dispatch through ``warehouse.envs.registry.make_env``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from warehouse.atomic import atomic_write
from warehouse.envs.api import policy_actions


@dataclass
class Episode:
    frames: list[np.ndarray]                         # uint8 [H, W, 3]: the reset state, then steps
    info: dict[str, Any] = field(default_factory=dict)  # the last step's info (with "episode" at the end)


def play_episode(layout, policy, *, seed: int = 0, max_steps: int | None = None, every: int = 1,
                 scale: int = 1, env_kwargs: dict | None = None) -> Episode:
    """One episode of ``policy`` (name or Policy) on ``layout`` (anything make_env takes, or
    a ready env): frames of the reset state, then every ``every`` steps and the last one."""
    from warehouse.envs.registry import make_env
    from warehouse.heuristics import make_policy

    kw = dict(env_kwargs or {})
    if max_steps is not None:
        kw["max_steps"] = max_steps
    env = layout if hasattr(layout, "step") else make_env(layout, **kw)
    if isinstance(policy, str):
        policy = make_policy(policy, paradigm=getattr(env, "paradigm", None))
    batch = env.reset(seed=seed)
    policy.reset(env, seed=seed)
    frames = [env.render("rgb_array")]
    t = 0
    while not batch.done and (max_steps is None or t < max_steps):
        batch = env.step(policy_actions(policy, batch))
        t += 1
        if t % every == 0 or batch.done:
            frames.append(env.render("rgb_array"))
    if scale > 1:
        frames = [np.repeat(np.repeat(f, scale, axis=0), scale, axis=1) for f in frames]
    return Episode(frames=frames, info=dict(batch.info))


def episode_frames(layout, policy, **kwargs) -> list[np.ndarray]:
    """The frames of :func:`play_episode`."""
    return play_episode(layout, policy, **kwargs).frames


def save_gif(frames: list[np.ndarray], path: str | Path, *, fps: float = 10.0,
             max_frames: int | None = None) -> Path:
    """Write ``frames`` as an animated GIF, atomically; with ``max_frames`` an evenly
    spaced subset (first and last included) keeps long episodes small."""
    from PIL import Image

    if not frames:
        raise ValueError("no frames to save")
    if max_frames is not None and len(frames) > max_frames:
        keep = np.unique(np.linspace(0, len(frames) - 1, max_frames).round().astype(int))
        frames = [frames[i] for i in keep]
    path = Path(path)
    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    atomic_write(path, lambda fh: images[0].save(fh, format="GIF", save_all=True, append_images=images[1:],
                                                 duration=max(1, int(1000 / fps)), loop=0, optimize=False),
                 make_parents=True)
    return path


def record_episode(layout, policy, seed: int, path: str | Path, max_steps: int | None = None, *,
                   every: int = 1, fps: float = 10.0, scale: int = 1, max_frames: int | None = None) -> Episode:
    """Run one episode of ``policy`` on ``layout`` and write it to ``path`` as a GIF.
    Returns the episode (frames as played, and the final info)."""
    episode = play_episode(layout, policy, seed=seed, max_steps=max_steps, every=every, scale=scale)
    save_gif(episode.frames, path, fps=fps, max_frames=max_frames)
    return episode
