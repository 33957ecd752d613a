"""Training from an expert: its blocks are its own episodes, the actors learn its moves, runs resume, errors."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import torch

from resume_check import assert_resume_is_exact
from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.errors import WarehouseError
from warehouse.heuristics.coordinated_nearest import CoordinatedNearest
from warehouse.learn.checkpoint import load_checkpoint
from warehouse.learn.config import TrainConfig
from warehouse.learn.model import Learner
from warehouse.learn.trainer import Trainer, episode_seed, train

PTG_TINY = Path(__file__).parent / "data" / "layouts" / "valid" / "ptg_tiny.json"


def factory():
    return PTGEnv(load_layout(str(PTG_TINY)), n_orders=6)


def base_config(algo: str, **extra) -> dict:
    cfg = dict(layout=str(PTG_TINY), algo=algo, seed=0, envs=2, lr=3e-3, progress=False, tensorboard=False,
               threads=1, final_window=2, checkpoint_every=1, distance_features=True, expert="coordinated",
               zone_distance_features=algo.startswith("h"))
    cfg.update(extra)
    return cfg


def expert_rate(seed: int) -> float:
    env, policy = factory(), CoordinatedNearest()
    b = env.reset(seed=seed)
    policy.reset(env, seed)
    while not b.done:
        b = env.step(policy.act(b.obs, b.mask))
    return env.pick_rate()


def progress(run: Path) -> list[dict]:
    return list(csv.DictReader(open(run / "progress.csv", newline="")))


@pytest.mark.parametrize("algo", ["iac", "seac", "hseac"])
def test_the_expert_plays_its_blocks_and_then_the_learners_play(tmp_path, algo):
    train(TrainConfig(episodes=6, expert_episodes=3, **base_config(algo)), tmp_path / "run", env_factory=factory)
    rates = [float(r["pick_rate"]) for r in progress(tmp_path / "run")]
    expert = [expert_rate(episode_seed(0, e)) for e in range(6)]
    # Blocks of 2 episodes: the blocks starting at episodes 0 and 2 are the expert's, move for move (a learner
    # deviating once, a zone its manager sampled or a location its actor sampled, changes the episode).
    assert rates[:4] == expert[:4]
    assert rates[4:] != expert[4:]


def agreement(model: Learner, states, rng) -> float:
    """Share of the expert's moves that the model's greedy policy makes in the same states."""
    same = total = 0
    for obs, mask, deciding, mobs, want in states:
        step = model.act(obs, mask, deciding, lambda e: mobs, rng, greedy=True)
        for k, moves in want.items():
            e, i = step.rows[k]
            same += int((step.actions[k][e, i] == moves[e, i]).sum())
            total += e.size
    return same / total


@pytest.mark.parametrize("algo", ["iac", "hseac"])
def test_imitation_moves_the_greedy_policy_towards_the_expert(tmp_path, algo):
    cfg = base_config(algo, envs=4, episodes=24, expert_episodes=24, lr=3e-3)
    trainer = Trainer(TrainConfig(**cfg), tmp_path / "run", env_factory=factory)
    before = {k: v.clone() for k, v in trainer.model.state_dict().items()}
    # Held-out states: an expert episode on a seed that training never plays.
    env, expert = factory(), CoordinatedNearest()
    b = env.reset(seed=12345)
    expert.reset(env, 12345)
    states = []
    while not b.done:
        moves = expert.act(b.obs, b.mask)
        states.append(({k: b.obs[k][None] for k in env.kinds}, {k: b.mask[k][None] != 0 for k in env.kinds},
                       {k: b.deciding[k][None] for k in env.kinds}, env.manager_obs(), {k: moves[k][None] for k in env.kinds}))
        b = env.step(moves)
    rng = np.random.default_rng(0)
    start = agreement(trainer.model, states, rng)
    trainer.run()
    assert any(not torch.equal(before[k], v) for k, v in trainer.model.state_dict().items())
    end = agreement(trainer.model, states, rng)
    # Without the imitation loss (plain RL from the same start) both end at 0.64 on these 33 decisions.
    assert end > start + 0.1 and end > 0.72, (start, end)
    rows = progress(tmp_path / "run")
    assert all(float(r["pick_rate"]) > 0 for r in rows)


def test_training_from_an_expert_resumes_exactly(tmp_path):
    # 4 episodes in blocks of 2; the first block is the expert's: the resumed run crosses into the learners' block.
    assert_resume_is_exact(tmp_path, base_config("hseac", expert_episodes=2), env_factory=factory)


def test_expert_options_name_what_to_fix(tmp_path):
    with pytest.raises(WarehouseError, match="--expert NAME"):
        TrainConfig(layout="x", expert_episodes=5)
    with pytest.raises(WarehouseError, match="env-workers 0"):
        TrainConfig(layout="x", expert="coordinated", env_workers=2)
    with pytest.raises(WarehouseError, match="expert_episodes must be >= 0"):
        TrainConfig(layout="x", expert="coordinated", expert_episodes=-1)
    with pytest.raises(WarehouseError, match="--expert nosuch: unknown policy 'nosuch'"):
        Trainer(TrainConfig(**base_config("iac", expert="nosuch", episodes=2, expert_episodes=2)), tmp_path / "a",
                env_factory=factory)
    with pytest.raises(WarehouseError, match="--expert cta: policy 'cta' does not support 'ptg'"):
        Trainer(TrainConfig(**base_config("iac", expert="cta", episodes=2, expert_episodes=2)), tmp_path / "b",
                env_factory=factory)


def test_expert_passes_take_that_many_gradient_steps_per_imitation_batch(tmp_path):
    train(TrainConfig(episodes=4, expert_episodes=2, expert_passes=3, **base_config("iac")), tmp_path / "run",
          env_factory=factory)
    rows = progress(tmp_path / "run")
    imitation_updates, all_updates = int(rows[1]["updates"]), int(rows[-1]["updates"])
    assert 0 < imitation_updates < all_updates
    state = load_checkpoint(tmp_path / "run" / "checkpoints" / "latest.pt")["optimizer"]["state"]
    steps = {int(s["step"]) for s in state.values()}
    assert steps == {3 * imitation_updates + (all_updates - imitation_updates)}
    with pytest.raises(WarehouseError, match="expert_passes must be >= 1"):
        TrainConfig(layout="x", expert="coordinated", expert_passes=0)
