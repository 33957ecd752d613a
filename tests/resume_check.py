"""The resume check the learner tests share: a run trained in one go equals one stopped and resumed."""

import csv

import torch

from warehouse.learn.checkpoint import load_checkpoint
from warehouse.learn.config import TrainConfig
from warehouse.learn.trainer import train


def assert_resume_is_exact(tmp_path, base: dict, **train_kwargs) -> None:
    """Train ``base`` for 4 episodes into tmp_path/full, and for 2 then resumed to 4 into tmp_path/part;
    the final model state dicts and every episode's pick rate must be equal."""
    train(TrainConfig(episodes=4, **base), tmp_path / "full", **train_kwargs)
    train(TrainConfig(episodes=2, **base), tmp_path / "part", **train_kwargs)
    assert train(TrainConfig(episodes=4, **base), tmp_path / "part", **train_kwargs)["episodes"] == 4   # resumed from 2
    a, b = (load_checkpoint(tmp_path / run / "checkpoints" / "latest.pt")["model"] for run in ("full", "part"))
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    rates = [[r["pick_rate"] for r in csv.DictReader(open(tmp_path / run / "progress.csv", newline=""))]
             for run in ("full", "part")]
    assert len(rates[0]) == 4 and rates[0] == rates[1]
