import json
from pathlib import Path

from warehouse.cli import main

TINY = Path(__file__).parent / "data" / "layouts" / "valid"


def test_bench_counts_every_step_of_whole_gtp_episodes(capsys):
    assert main(["bench", str(TINY / "gtp_tiny.json"), "--episodes", "2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    from warehouse.compile import load_layout
    steps_per_episode = load_layout(TINY / "gtp_tiny.json").time_model["episode_steps"]
    assert result["steps"] == 2 * steps_per_episode
    assert result["steps_per_second"] > 0


def test_bench_unknown_policy_exits_1_with_the_known_names(capsys):
    assert main(["bench", str(TINY / "gtp_tiny.json"), "--policy", "nope"]) == 1
    err = capsys.readouterr().err
    assert "unknown policy 'nope'" in err and "cta" in err
