"""Record an episode of a policy as frames or a GIF, with no display.

    record_episode("gtp/small", "cta", seed=0, path="run.gif", max_steps=200)

Any env whose ``render("rgb_array")`` returns a uint8 [H, W, 3] frame works
(paradigm dispatch through ``warehouse.envs.registry.make_env``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def episode_frames(layout, policy, *, seed: int = 0, max_steps: int | None = None, every: int = 1,
                   scale: int = 1, env_kwargs: dict | None = None) -> list[np.ndarray]:
    """Frames (uint8 [H, W, 3]) of one episode: the reset state, then every ``every`` steps."""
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
        batch = env.step(policy.act(batch.obs, batch.mask))
        t += 1
        if t % every == 0 or batch.done:
            frames.append(env.render("rgb_array"))
    if scale > 1:
        frames = [np.repeat(np.repeat(f, scale, axis=0), scale, axis=1) for f in frames]
    return frames


def save_gif(frames: list[np.ndarray], path: str | Path, *, fps: float = 10.0) -> Path:
    from PIL import Image

    if not frames:
        raise ValueError("no frames to save")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    tmp = path.with_name(f".{path.name}.tmp")
    images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                   duration=max(1, int(1000 / fps)), loop=0, optimize=False)
    tmp.replace(path)
    return path


def record_episode(layout, policy, seed: int, path: str | Path, max_steps: int | None = None, *,
                   every: int = 1, fps: float = 10.0, scale: int = 1) -> Path:
    """Run one episode of ``policy`` (name or Policy) on ``layout`` and write it as a GIF."""
    frames = episode_frames(layout, policy, seed=seed, max_steps=max_steps, every=every, scale=scale)
    return save_gif(frames, path, fps=fps)
