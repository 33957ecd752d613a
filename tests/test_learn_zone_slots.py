"""Zone-slot worker actors (``zone_slot_actor``): a worker's outputs are places within its assigned zone."""

from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from resume_check import assert_resume_is_exact  # noqa: E402
from warehouse.compile import load_layout  # noqa: E402
from warehouse.envs.gtp.env import GtpEnv  # noqa: E402
from warehouse.experiments.row_names import variant_of  # noqa: E402
from warehouse.learn.checkpoint import load_checkpoint  # noqa: E402
from warehouse.learn.config import TrainConfig  # noqa: E402
from warehouse.learn.manager import restrict_to_zone, zone_slots  # noqa: E402
from warehouse.learn.model import EnvSpec, Learner  # noqa: E402
from warehouse.learn.networks import DistanceActor, SlotActor, masked_log_probs  # noqa: E402
from warehouse.learn.policy import load_policy  # noqa: E402

GTP_TINY = Path(__file__).resolve().parents[1] / "tests" / "data" / "layouts" / "valid" / "gtp_tiny.json"


def test_slots_number_each_zones_locations_in_action_order_after_the_unzoned_actions():
    action_zone = np.array([-1, 2, 0, 0, 2, 1, 0, 2, 2])
    slots, n = zone_slots(action_zone)
    np.testing.assert_array_equal(slots, [0, 1, 1, 2, 2, 1, 3, 3, 4])
    assert n == 5                                   # the no-op and the widest zone's 4 places


def test_inside_a_zone_every_action_has_a_slot_of_its_own_on_the_shipped_gtp_layouts():
    for name in ("gtp/small", "gtp/large"):
        env = GtpEnv(load_layout(name))
        for k in env.kinds:
            zone = np.asarray(env.action_zone[k])
            slots, n = zone_slots(zone)
            assert n == (zone < 0).sum() + np.bincount(zone[zone >= 0]).max()
            for z in range(env.n_zones + 1):
                inside = restrict_to_zone(np.ones((1, zone.size), bool), zone, np.array([z]), keep_noop=True)[0]
                assert len(set(slots[inside].tolist())) == inside.sum()   # one action per slot, no-op included


def test_the_k_th_rack_of_every_gtp_block_is_one_slot_and_at_one_place_in_its_block():
    env = GtpEnv(load_layout("gtp/small"))
    zone = np.asarray(env.action_zone["agv"])
    slots, _ = zone_slots(zone)
    cells = np.asarray(env._loc_cell)           # the cell of action a (delivery cells, then racks) is cells[a - 1]
    C = env.grid_shape[1]
    for z in range(env.n_zones):
        acts = np.flatnonzero(zone == z)
        rc = np.stack(divmod(cells[acts - 1], C), -1)
        offsets = rc - rc.min(0)                  # the rack's place inside its block
        if z == 0:
            reference = {int(s): tuple(o) for s, o in zip(slots[acts], offsets)}
        assert {int(s): tuple(o) for s, o in zip(slots[acts], offsets)} == reference


def test_a_slot_actor_shares_one_output_unit_among_the_actions_of_a_slot_and_learns_through_it():
    slots, n = zone_slots(np.array([-1, 0, 0, 1, 1, 1]))
    actor = SlotActor(members=2, sizes=[4, 8], slot_of_action=slots)
    assert actor.net.weights[-1].shape == (2, 8, n)
    x = torch.randn(2, 5, 4)
    logits = actor(x)
    assert logits.shape == (2, 5, 6)
    torch.testing.assert_close(logits[..., 1], logits[..., 3])           # slot 1 of zones 0 and 1
    torch.testing.assert_close(logits[..., 2], logits[..., 4])
    mask = torch.tensor([True, False, False, True, True, True])           # zone 1 and the no-op
    logp = masked_log_probs(logits, mask)
    out = actor.net(x)                                                    # the zone's places: slots 0, 1, 2, 3
    torch.testing.assert_close(logp[..., [0, 3, 4, 5]], torch.log_softmax(out, -1))
    logp[..., 5].sum().backward()                                         # a gradient reaches the last layer
    grad = actor.net.weights[-1].grad
    assert grad.abs().sum() > 0 and torch.isfinite(grad).all()


def test_a_distance_actor_with_slots_spreads_its_plain_logits_before_the_distance_terms():
    table = np.array([[0.0, 0.2, 0.9, 0.4], [0.0, 0.7, 0.1, 0.3]], np.float32)
    slots, n = zone_slots(np.array([-1, 0, 1, 1]))
    actor = DistanceActor(members=1, obs_dim=3, n_actions=4, hidden=(8,), table_shape=table.shape,
                          slot_of_action=slots)
    actor.set_table(table)
    assert actor.n_logits == n == 3
    x = torch.cat([torch.randn(1, 2, 3), torch.tensor([[[0.0], [1.0]]])], -1)   # rows at positions 0 and 1
    out = actor.head(torch.relu(actor.trunk(x[..., :-1])))
    plain, gates = out[..., :n][..., slots], out[..., n:]
    d = torch.from_numpy(table)
    want = plain + gates[..., 0:1] * d + gates[..., 1:2] * d.sqrt() + gates[..., 2:3] * d * d
    torch.testing.assert_close(actor(x), want)


def test_a_slot_learner_acts_inside_its_zones_and_its_prior_gate_is_the_one_after_the_slots():
    env = GtpEnv(load_layout("gtp/small"))
    spec = EnvSpec.of(env)
    model = Learner(TrainConfig(algo="hseac", zone_slot_actor=True, distance_features=True, distance_prior=50.0), spec)
    for k in env.kinds:
        actor = model.workers[k].actor
        assert actor.n_logits == zone_slots(np.asarray(spec.action_zone[k]))[1] < env.n_actions[k]
        assert torch.all(actor.head.biases[-1][..., actor.n_logits] == -50.0)
    plain = Learner(TrainConfig(algo="hseac", zone_slot_actor=True), spec)
    assert all(isinstance(plain.workers[k].actor, SlotActor) for k in env.kinds)
    slot = {k: zone_slots(np.asarray(spec.action_zone[k]))[0] for k in env.kinds}
    rng, b, acted = np.random.default_rng(0), env.reset(seed=2), 0
    for _ in range(80):
        obs = {k: b.obs[k][None] for k in env.kinds}
        mask = {k: (b.mask[k] != 0)[None] for k in env.kinds}
        step = plain.act(obs, mask, {k: b.deciding[k][None] for k in env.kinds}, lambda e: env.manager_obs(), rng)
        for k in env.kinds:
            for row, i in enumerate(step.rows[k][1].tolist()):
                a, z = step.actions[k][0, i], step.zones[k][0, i]
                assert mask[k][0, i, a] and (a == 0 or env.action_zone[k][a] == z)
                acted += 1
            if step.rows[k][1].size:   # the rows it acted on: one logit per slot, whatever the zone
                x = torch.from_numpy(plain.normalise_worker(k, step.obs_rows[k]))   # [N, d]
                agents = torch.from_numpy(step.rows[k][1])
                with torch.no_grad():   # every agent's network on every row, then each row's own agent's
                    every = plain.workers[k].actor(x.unsqueeze(0).expand(env.n_agents[k], -1, -1))
                    logits = every[agents, torch.arange(len(agents))].numpy()
                for s in range(1, slot[k].max() + 1):
                    same = logits[:, slot[k] == s]
                    np.testing.assert_array_equal(same, np.repeat(same[:, :1], same.shape[1], 1))
        b = env.step({k: step.actions[k][0] for k in env.kinds})
    assert acted > 40


def test_flat_learners_keep_per_location_outputs_and_the_flag_names_its_own_row():
    spec = EnvSpec.of(GtpEnv(load_layout(str(GTP_TINY))))
    flat = Learner(TrainConfig(algo="iac", zone_slot_actor=True), spec)
    assert not isinstance(flat.workers["agv"].actor, SlotActor)
    assert variant_of("hseac", {"zone_slot_actor": True}) == "hseac+slots"
    assert variant_of("hseac", {"zone_slot_actor": False}) == "hseac"
    assert variant_of("iac", {"zone_slot_actor": True}) == "iac"


def test_training_with_zone_slots_resumes_exactly_and_the_checkpoint_plays(tmp_path):
    base = dict(layout=str(GTP_TINY), algo="hsnac", seed=0, envs=2, lr=1e-3, progress=False, tensorboard=False,
                threads=1, final_window=2, checkpoint_every=1, zone_slot_actor=True)
    assert_resume_is_exact(tmp_path, base)
    ckpt = tmp_path / "full" / "checkpoints" / "latest.pt"
    policy = load_policy(ckpt)   # rebuilt from the checkpoint alone
    env = GtpEnv(load_layout(str(GTP_TINY)))
    assert isinstance(policy.model.workers["agv"].actor, SlotActor)
    trained = load_checkpoint(ckpt)["model"]
    assert all(torch.equal(policy.model.state_dict()[k], trained[k]) for k in trained)

    def episode():   # a whole evaluation episode through the policy interface the heuristics use
        policy.reset(env, seed=3)
        b, moves, actions = env.reset(seed=3), 0, []
        while not b.done:
            act = policy.act(b.obs, b.mask)
            for k in env.kinds:
                assert all(b.mask[k][i, a] for i, a in enumerate(act[k]))
                moves += int((act[k][b.deciding[k]] > 0).sum())
            actions.append({k: act[k].copy() for k in env.kinds})
            b = env.step(act)
        return moves, actions

    moves, first = episode()
    assert moves > 0
    _, again = episode()
    assert all(np.array_equal(x[k], y[k]) for x, y in zip(first, again) for k in env.kinds)   # same seed, same play
