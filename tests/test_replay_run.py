"""benchmarks/replay_run.py: where a replay parts from a committed run, and the flags it replays with."""
import sys
from pathlib import Path

import pytest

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


def test_rows_pair_by_episode_and_compare_as_numbers():
    committed = rows(36.0, 31.5)
    replayed = [{**r, "pick_rate": r["pick_rate"].rstrip("0").rstrip(".")} for r in rows(36.0, 31.5)]   # 36, 31.5
    assert replayed[0]["pick_rate"] == "36"
    assert replayed_first(committed, list(reversed(replayed))) is None


def replayed_first(committed, replayed):
    return replay_run.first_difference(committed, replayed)[0]


def test_nothing_to_compare_is_an_error_not_a_match():
    with pytest.raises(ValueError, match="no column to compare"):
        replay_run.first_difference(rows(30.0), [])
    with pytest.raises(ValueError, match="no column to compare"):
        replay_run.first_difference(rows(30.0), [{"episode": "1", "other": "1"}])
    with pytest.raises(ValueError, match="the replay has episode 3"):
        replay_run.first_difference(rows(30.0, 31.0), rows(30.0, 31.0, 32.0))


def test_columns_only_one_side_has_are_not_compared():
    # a compacted committed copy keeps fewer columns than a fresh run writes
    fresh = [{**r, "loss_value": "0.5", "manager_entropy": "0.9"} for r in rows(30.0, 31.5)]
    episode, shown = replay_run.first_difference(rows(30.0, 31.5), fresh)
    assert episode is None and "manager_entropy" not in shown and "pick_rate" in shown


def test_a_training_field_the_replay_set_otherwise_is_named_and_bookkeeping_is_not():
    committed = {"algo": "hiac", "lr": 0.001, "distance_features": True, "episodes": 10000, "threads": 1,
                 "env_spec": {"n_zones": 10}, "code_history": [{"from_episode": 0, "git_commit": "a"}],
                 "torch": "2.12.0", "env_workers_resolved": 2}
    replayed = {"algo": "hiac", "lr": 0.001, "distance_features": False, "episodes": 64, "threads": 2,
                "env_spec": {"n_zones": 9}, "code_history": [{"from_episode": 0, "git_commit": "b"}],
                "torch": "2.13.0", "env_workers_resolved": 0}
    assert replay_run.config_differences(committed, replayed) == ["distance_features: True -> False"]


def test_the_replay_trains_the_runs_layout_algorithm_seed_envs_and_lr_plus_the_extra_flags():
    config = {"layout": "gtp/small", "algo": "hseac", "seed": 2, "envs": 32, "lr": 0.001}
    assert replay_run.train_flags(config, ["--distance-features"]) == [
        "gtp/small", "--algo", "hseac", "--seed", "2", "--envs", "32", "--lr", "0.001", "--distance-features"]
