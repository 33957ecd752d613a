"""benchmarks/replay_run.py: where a replay parts from a committed run, and the flags it replays with."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import replay_run  # noqa: E402


def rows(*rates, entropy="1.0"):
    return [{"episode": str(i + 1), "env_steps": "500", "pick_rate": str(r), "entropy": entropy} for i, r in
            enumerate(rates)]


def test_the_first_row_that_differs_on_a_shared_column_is_where_the_replay_parts():
    committed = rows(30.0, 31.5, 33.0)
    assert replay_run.first_difference(committed, rows(30.0, 31.5, 33.0))[0] is None
    episode, shown = replay_run.first_difference(committed, rows(30.0, 31.5, 34.0))
    assert episode == 3 and "pick_rate 33.0 -> 34.0" in shown
    # an entropy that moves before any pick rate does counts: the networks already differ
    moved = rows(30.0, 31.5, 33.0)
    moved[1]["entropy"] = "1.000001"
    assert replay_run.first_difference(committed, moved)[0] == 2


def test_columns_only_one_side_has_are_not_compared():
    # a compacted committed copy keeps fewer columns than a fresh run writes
    fresh = [{**r, "loss_value": "0.5", "manager_entropy": "0.9"} for r in rows(30.0, 31.5)]
    episode, shown = replay_run.first_difference(rows(30.0, 31.5), fresh)
    assert episode is None and "manager_entropy" not in shown and "pick_rate" in shown


def test_a_training_field_the_replay_set_otherwise_is_named_and_bookkeeping_is_not():
    committed = {"algo": "hiac", "lr": 0.001, "distance_features": True, "episodes": 10000, "threads": 1,
                 "env_spec": {"n_zones": 10}}
    replayed = {"algo": "hiac", "lr": 0.001, "distance_features": False, "episodes": 64, "threads": 2,
                "env_spec": {"n_zones": 9}, "code_history": []}
    assert replay_run.config_differences(committed, replayed) == ["distance_features: True -> False"]


def test_the_replay_trains_the_runs_layout_algorithm_seed_envs_and_lr_plus_the_extra_flags():
    config = {"layout": "gtp/small", "algo": "hseac", "seed": 2, "envs": 32, "lr": 0.001}
    assert replay_run.train_flags(config, ["--distance-features"]) == [
        "gtp/small", "--algo", "hseac", "--seed", "2", "--envs", "32", "--lr", "0.001", "--distance-features"]
