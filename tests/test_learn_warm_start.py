"""--init-from: a run starts from another run's networks (and nothing else of it); misfits are refused by name."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.errors import WarehouseError
from warehouse.learn.checkpoint import load_checkpoint
from warehouse.learn.config import TrainConfig
from warehouse.learn.trainer import Trainer, train

PTG_TINY = Path(__file__).parent / "data" / "layouts" / "valid" / "ptg_tiny.json"


def factory():
    return PTGEnv(load_layout(str(PTG_TINY)), n_orders=6)


def config(algo: str = "hseac", **extra) -> TrainConfig:
    cfg = dict(layout=str(PTG_TINY), algo=algo, seed=0, envs=2, lr=3e-3, progress=False, tensorboard=False,
               threads=1, final_window=2, checkpoint_every=1, distance_features=True, episodes=4,
               zone_distance_features=algo.startswith("h"))
    cfg.update(extra)
    return TrainConfig(**cfg)


@pytest.fixture(scope="module")
def source(tmp_path_factory) -> Path:
    """A short hseac run taught by CN, so its weights are far from any fresh init."""
    run = tmp_path_factory.mktemp("source") / "run"
    train(config(expert="coordinated", expert_episodes=4), run, env_factory=factory)
    return run / "checkpoints" / "latest.pt"


def weights(trainer: Trainer) -> dict[str, torch.Tensor]:
    return {k: v.clone() for k, v in trainer.model.state_dict().items()}


def test_the_run_starts_from_the_source_networks_and_nothing_else(tmp_path, source):
    src = load_checkpoint(source)
    warm = Trainer(config(seed=7, init_from=str(source)), tmp_path / "warm", env_factory=factory)
    cold = Trainer(config(seed=7), tmp_path / "cold", env_factory=factory)
    try:
        got, fresh = weights(warm), weights(cold)
        assert got.keys() == src["model"].keys()
        assert all(torch.equal(got[k], src["model"][k]) for k in got)        # observation statistics included
        assert any(not torch.equal(fresh[k], src["model"][k]) for k in got)  # so the copy is not a coincidence
        assert (warm.episodes, warm.updates, warm.env_steps) == (0, 0, 0)
        assert not warm.opt.state_dict()["state"]                             # Adam starts fresh
    finally:
        warm.close(), cold.close()


def test_a_warm_run_is_deterministic_and_resumes_as_itself(tmp_path, source):
    """The same warm start twice gives the same episodes; resuming it does not take the source's weights again."""
    train(config(episodes=4, init_from=str(source)), tmp_path / "a", env_factory=factory)
    train(config(episodes=4, init_from=str(source)), tmp_path / "b", env_factory=factory)
    a, b = load_checkpoint(tmp_path / "a/checkpoints/latest.pt"), load_checkpoint(tmp_path / "b/checkpoints/latest.pt")
    assert a["pick_rates"] == b["pick_rates"]
    assert all(torch.equal(a["model"][k], b["model"][k]) for k in a["model"])
    assert any(not torch.equal(a["model"][k], load_checkpoint(source)["model"][k]) for k in a["model"])  # it trained
    resumed = Trainer(config(episodes=6, init_from=str(source)), tmp_path / "a", env_factory=factory)
    try:
        assert resumed.episodes == 4
        assert all(torch.equal(resumed.model.state_dict()[k], a["model"][k]) for k in a["model"])
    finally:
        resumed.close()


@pytest.mark.parametrize("change, named", [
    (dict(algo="hiac"), "algo (there: 'hseac', here: 'hiac')"),
    (dict(worker_hidden=(32, 32)), "worker_hidden"),
    (dict(coordination_features=True), "coordination_features"),
    (dict(zone_slot_actor=True), "zone_slot_actor (there: False, here: True)"),
])
def test_networks_that_do_not_fit_are_refused_by_the_option(tmp_path, source, change, named):
    with pytest.raises(WarehouseError) as err:
        Trainer(config(init_from=str(source), **change), tmp_path / "run", env_factory=factory)
    assert "--init-from" in str(err.value) and named in str(err.value)
    assert not (tmp_path / "run" / "checkpoints").exists()


def test_a_corrupt_or_missing_source_gets_the_checkpoint_error(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    for path, words in ((bad, "not a readable warehouse checkpoint"), (tmp_path / "none.pt", "no such checkpoint")):
        with pytest.raises(WarehouseError, match=words):
            Trainer(config(init_from=str(path)), tmp_path / "run", env_factory=factory)
