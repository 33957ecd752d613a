"""GAE sums carried across updates (``gae_successors``): a decision closed near an update waits in the
next updates until its sum reaches that many later decisions of its agent, or its episode's end."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from test_learn_train import GTP_TINY, assert_same_params, params, pick_rates, run_toy, toy_config  # noqa: E402
from toy_env import ToyEnv  # noqa: E402
from warehouse.errors import WarehouseError  # noqa: E402
from warehouse.experiments import row_names  # noqa: E402
from warehouse.learn import trainer as trainer_module  # noqa: E402
from warehouse.learn.config import TrainConfig  # noqa: E402
from warehouse.learn.gae import link_chains, ready_rows  # noqa: E402
from warehouse.learn.trainer import Trainer  # noqa: E402


def test_ready_rows_waits_for_successors_or_the_episode_end():
    # stream 0: three decisions, none ended; stream 1: two, the second ends its episode;
    # stream 2: a decision, the episode's last (ends), then the next episode's first two.
    stream = np.array([0, 0, 0, 1, 1, 2, 2, 2])
    seq = np.array([1, 2, 3, 5, 6, 1, 2, 3])
    ends = np.array([0, 0, 0, 0, 1, 0, 1, 0], bool)
    nxt = link_chains(stream, seq)
    assert ready_rows(nxt, ends, 2).tolist() == [True, False, False, True, True, True, True, False]
    # Without the cut at the episode's end, stream 2's first decision would count the next episode's
    # decision as its second successor but end on a row that is not ready.
    assert ready_rows(nxt, ends, 3).tolist() == [False, False, False, True, True, True, True, False]
    assert ready_rows(nxt, ends, 0).all()


class UnevenToyEnv(ToyEnv):
    """The toy env with episodes of 20-56 steps by seed, half of them cut by a cap (truncated), the rest ending
    by themselves: in a lockstep block the envs' episodes end at different steps, as on PTG."""

    def reset(self, seed=None):
        self.episode_steps = 20 + (seed or 0) % 37
        self.cut = (seed or 0) % 2 == 0
        return super().reset(seed)

    def step(self, actions):
        batch = super().step(actions)
        if batch.done:
            batch.info["episode"] = {"truncated": self.cut}
        return batch


class TrainedRows:
    """Records, per update, each buffer's batch (held rows included), the actions and masks the losses got,
    and the observations the normalisers were updated with."""

    def __init__(self, trainer: Trainer, monkeypatch):
        self.batches: list[tuple[str, bool, dict]] = []
        self.loss_inputs: list[tuple[np.ndarray, np.ndarray]] = []
        self.normalised: list[dict[str, np.ndarray]] = []
        with_held = trainer._with_held

        def record(key, data, block_end):
            out = with_held(key, data, block_end)
            if out is not None:
                self.batches.append((key, block_end, out))
            return out
        trainer._with_held = record
        for name in ("worker_loss", "manager_head_loss"):
            loss = getattr(trainer_module, name)

            def counted(*args, _loss=loss, **kw):   # args[2], args[3]: the actions and masks after the selection
                self.loss_inputs.append((args[2].numpy().copy(), args[3].numpy().copy()))
                return _loss(*args, **kw)
            monkeypatch.setattr(trainer_module, name, counted)
        update_normalisers = trainer.model.update_normalisers

        def normalising(seen):
            self.normalised.append({k: v.copy() for k, v in seen.items()})
            return update_normalisers(seen)
        trainer.model.update_normalisers = normalising
        self.closed: list[tuple[str, int, int]] = []
        self.chain_ends: list[tuple[str, int, int]] = []
        for k in trainer.spec.kinds:
            self._wrap(trainer.bufs[k], k)
            if trainer.hbufs is not None:
                self._wrap(trainer.hbufs[k], f"goal/{k}")

    def _wrap(self, buf, key):
        take = buf.take

        def recording():
            data = take()
            if data is not None:
                self.closed += [(key, int(s), int(q)) for s, q in zip(data["stream"], data["seq"])]
                self.chain_ends += [(key, int(s), int(q)) for s, q in zip(data["stream"][data["ends"]],
                                                                          data["seq"][data["ends"]])]
            return data
        buf.take = recording

    def check(self, trainer: Trainer, need: int) -> None:
        """Each closed transition trained exactly once, and only once its sum reaches ``need`` later decisions
        or its episode's end; the losses and normalisers got exactly the ready rows; nothing left held."""
        trained, held_some = [], False
        for key, block_end, data in self.batches:
            train = data["train"]
            held_some |= not train.all()
            nxt = link_chains(data["stream"], data["seq"])
            for j in np.flatnonzero(train):
                trained.append((key, int(data["stream"][j]), int(data["seq"][j])))
                if block_end:
                    continue
                count, cur = 0, j   # walk the chain: `need` successors, or the episode's end first
                while not data["ends"][cur] and nxt[cur] >= 0 and count < need:
                    cur, count = nxt[cur], count + 1
                assert count >= need or data["ends"][cur], (key, j)
        assert held_some, "no update held a transition back: the test does not exercise the option"
        assert sorted(trained) == sorted(self.closed)   # each closed transition trained exactly once
        assert not trainer.held
        # A transition not marked as its chain's end (its episode's last, terminal or cut) has a successor.
        closed, ends = set(self.closed), set(self.chain_ends)
        assert all((key, s, q + 1) in closed for key, s, q in closed - ends)
        # The losses got the ready rows' actions and masks, in the order the batches were taken (a kind's
        # workers, then its goals; kinds and buffers with no ready row take no loss).
        expected = [(d["act"][d["train"]], d["mask"][d["train"]]) for _, _, d in self.batches if d["train"].any()]
        assert len(expected) == len(self.loss_inputs)
        for (act, mask), (got_act, got_mask) in zip(expected, self.loss_inputs):
            assert np.array_equal(act, got_act) and np.array_equal(mask, got_mask)
        # The workers' observation statistics saw each trained row once, held rows never.
        for k in trainer.spec.kinds:
            seen = np.concatenate([n[k] for n in self.normalised if k in n])
            rows = np.concatenate([d["obs"][d["train"]] for key, _, d in self.batches if key == k])
            assert np.array_equal(seen, rows)


@pytest.mark.parametrize("algo", ["iac", "hiac", "hseac"])
def test_every_transition_is_trained_once_after_its_successors(tmp_path, monkeypatch, algo):
    cfg = TrainConfig(layout=str(GTP_TINY), algo=algo, episodes=4, seed=0, envs=2, update_every=16, lr=1e-3,
                      progress=False, tensorboard=False, threads=1, checkpoint_every=1000, gae_successors=3)
    trainer = Trainer(cfg, tmp_path)
    rows = TrainedRows(trainer, monkeypatch)
    trainer.run()
    rows.check(trainer, 3)


@pytest.mark.parametrize("algo, bootstrap", [("hseac", True), ("hseac", False), ("seac", True)])
def test_episodes_ending_within_a_block_train_before_its_end(tmp_path, monkeypatch, algo, bootstrap):
    cfg = toy_config(algo, episodes=6, envs=3, update_every=15, gae_successors=3, checkpoint_every=1000,
                     time_limit_bootstrap=bootstrap)
    trainer = Trainer(cfg, tmp_path, env_factory=UnevenToyEnv)
    rows = TrainedRows(trainer, monkeypatch)
    trainer.run()
    rows.check(trainer, 3)
    # An episode that ended (terminal, or cut with bootstrapping) before the block's end had its last
    # transitions trained at the next update, not held to the block's end.
    mid_ends = [d["ends"] & d["train"] for _, block_end, d in rows.batches if not block_end]
    assert any(m.any() for m in mid_ends)
    assert all(not (d["ends"] & ~d["train"]).any() for _, _, d in rows.batches)


def test_holding_back_changes_what_is_learnt_and_resumes_exactly(tmp_path):
    run_toy(toy_config("hseac", episodes=8), tmp_path / "plain")
    full, part = tmp_path / "full", tmp_path / "part"
    run_toy(toy_config("hseac", episodes=8, gae_successors=2), full)
    assert any(not torch.equal(a, b) for a, b in zip(params(full / "checkpoints/latest.pt").values(),
                                                     params(tmp_path / "plain/checkpoints/latest.pt").values()))
    run_toy(toy_config("hseac", episodes=4, gae_successors=2), part)
    run_toy(toy_config("hseac", episodes=8, gae_successors=2), part)
    assert_same_params(params(full / "checkpoints/latest.pt"), params(part / "checkpoints/latest.pt"))
    assert pick_rates(full) == pick_rates(part)


@pytest.mark.parametrize("kw, named", [(dict(algo="hiac", manager_credit="joint"), "manager_credit=worker"),
                                       (dict(algo="iac", gae_successors=-1), ">= 0")])
def test_gae_successors_refuses_what_it_cannot_hold(kw, named):
    with pytest.raises(WarehouseError, match=named):
        TrainConfig(**{"gae_successors": 2, **kw})


def test_a_run_with_held_sums_is_its_own_row():
    assert row_names.variant_of("hiac", {"gae_successors": 4}) == "hiac+gae4"
    assert row_names.variant_of("iac", {"gae_successors": 0}) == "iac"
