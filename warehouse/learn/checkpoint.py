"""Checkpoints: plain tensors and primitive containers only, written atomically.

Layout of a checkpoint (``torch.load(path, weights_only=True)`` reads it):

    format      "warehouse-learn-checkpoint"
    version     1
    config      TrainConfig.to_dict()
    env_spec    EnvSpec.to_dict()
    model       Learner.state_dict()
    optimizer   Adam state_dict()
    rng         {"torch": ByteTensor, "sampler": numpy PCG64 state (a dict of ints)}
    counters    {"episodes", "env_steps", "updates", "wall_s", ...}
    pick_rates  [float] one per finished episode (final.json needs the last 50)

Checkpoints are taken at episode boundaries only, where no macro action is in
flight, so nothing of the envs' state needs saving: every episode's env seed
is derived from (seed, episode index) and ``reset(seed)`` reseeds the env's
generator.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from warehouse.atomic import atomic_write
from warehouse.errors import Problem, WarehouseError

FORMAT = "warehouse-learn-checkpoint"
VERSION = 1
REQUIRED = ("config", "env_spec", "model", "optimizer", "rng", "counters", "pick_rates")
# Config fields added after version 1 was fixed, with the value that reproduces a run saved before them:
# such runs credited the manager jointly (eq. 1 as one reward) with the workers' entropy coefficient.
LEGACY_CONFIG = {"manager_credit": lambda c: "joint", "manager_entropy_coef": lambda c: c.get("entropy_coef", 0.01),
                 "manager_head_obs": lambda c: False, "entropy_schedule": lambda c: "constant",
                 "lr_schedule": lambda c: "constant"}


def save_checkpoint(path: str | Path, payload: dict[str, Any]) -> None:
    """torch.save through warehouse.atomic: a temp file in the same folder, fsync, rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"format": FORMAT, "version": VERSION, **payload}
    atomic_write(path, lambda fh: torch.save(data, fh))


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Load and check a checkpoint; anything else raises WarehouseError with the reason."""
    path = Path(path)

    def fail(message: str) -> WarehouseError:
        return WarehouseError([Problem(file=str(path), pointer="", message=message, rule="checkpoint")])

    if path.is_dir():   # a run folder given for its checkpoint
        inside = path / "checkpoints" / "latest.pt"
        raise fail("is a folder, not a checkpoint file" + (f"; its run's checkpoint is {inside}" if inside.is_file()
                                                           else ""))
    if not path.is_file():
        raise fail("no such checkpoint file")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated, corrupt, pickled objects, not a torch file at all
        raise fail(f"not a readable warehouse checkpoint: {_load_failure_reason(path, exc)}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise fail(f"not a warehouse learner checkpoint (expected format {FORMAT!r})")
    if data.get("version") != VERSION:
        raise fail(f"checkpoint version {data.get('version')!r} is not supported (expected {VERSION})")
    missing = [k for k in REQUIRED if k not in data]
    if missing:
        raise fail(f"checkpoint lacks {', '.join(missing)}")
    if isinstance(data["config"], dict):
        for name, value in LEGACY_CONFIG.items():
            data["config"].setdefault(name, value(data["config"]))
    return data


def _load_failure_reason(path: Path, exc: Exception) -> str:
    """What a failed torch.load means for a warehouse user, without torch's advice to load with
    weights_only=False: that would run code from the file, and no warehouse checkpoint needs it."""
    text = " ".join(str(exc).split())
    if "Unsupported global" in text:
        named = text.split("GLOBAL", 1)[1].split()[0] if "GLOBAL" in text else "an object"
        return (f"it pickles {named}, which a warehouse checkpoint never holds (only tensors and plain values), "
                "so it was written by another program")
    if path.stat().st_size == 0:
        return "the file is empty"
    with path.open("rb") as fh:
        zipped = fh.read(2) == b"PK"  # torch.save's archive is a zip file
    if zipped:
        # a run keeps one checkpoint (checkpoints/latest.pt, written atomically): a torn one was damaged later
        return ("the torch archive is truncated or corrupt (the trainer writes it atomically, so it was damaged "
                "after it was written); restore it from a copy or train the run again")
    return f"the file is corrupt or not a torch checkpoint at all ({type(exc).__name__} while reading it)"
