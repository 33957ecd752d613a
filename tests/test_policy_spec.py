"""A policy name may carry its options ("rollout:candidates=2"): parsed, passed on, and refused with a clear error."""

from __future__ import annotations

import json

import pytest

from warehouse.cli import main
from warehouse.heuristics import make_policy, split_policy_spec
from warehouse.heuristics.rollout import RolloutCN

TINY = "tests/data/layouts/valid/ptg_tiny.json"


def test_split_parses_json_values_and_keeps_other_text_as_strings():
    assert split_policy_spec("fm") == ("fm", {})
    assert split_policy_spec("rollout:candidates=2,horizon_s=300.5") == ("rollout", {"candidates": 2, "horizon_s": 300.5})
    assert split_policy_spec("rollout:horizon_s=null") == ("rollout", {"horizon_s": None})
    assert split_policy_spec("x:mode=fast") == ("x", {"mode": "fast"})


def test_options_reach_the_factory_and_keyword_arguments_win():
    policy = make_policy("rollout:candidates=2,horizon_s=300", paradigm="ptg")
    assert isinstance(policy, RolloutCN) and (policy.candidates, policy.horizon_s) == (2, 300)
    assert make_policy("rollout:candidates=2", paradigm="ptg", candidates=4).candidates == 4


def test_options_take_their_parameters_types():
    policy = make_policy("rollout:candidates=2.0,horizon_s=300,weight=3", paradigm="ptg")
    assert type(policy.candidates) is int and type(policy.horizon_s) is float and type(policy.weight) is float
    assert make_policy("rollout:horizon_s=null", paradigm="ptg").horizon_s is None


@pytest.mark.parametrize("spec, words", [
    ("rollout:cand=2", ["'cand'", "candidates, weight, horizon_s"]),
    ("rollout:candidates", ["KEY=VALUE", "'candidates'"]),
    ("fm:x=1", ["'x'", "routing"]),
    ("rollout:candidates=0", ["candidates", ">= 1"]),
    ("rollout:candidates=two", ["option candidates must be an integer, got 'two'"]),
    ("rollout:candidates=2.5", ["option candidates must be an integer, got 2.5"]),
    ("rollout:horizon_s=soon", ["option horizon_s must be a number"]),
    ("coordinated:soonest_pick=1", ["option soonest_pick must be true or false, got 1"]),
    ("fm:routing=3", ["option routing must be a string, got 3"]),
    ("pdm:routing=s-shape", ["unknown routing 's-shape'", "tsp, sshape, largest_gap"]),   # was mid-episode
    ("fm:routing=S-shape", ["unknown routing 'S-shape'"]),
])
def test_bad_options_name_what_to_fix(spec, words):
    with pytest.raises(ValueError) as err:
        make_policy(spec, paradigm="ptg")
    for word in words:
        assert word in str(err.value)


def test_run_cli_takes_options_and_they_change_the_moves(tmp_path, capsys):
    """One candidate is CN move for move; three do better, so the option must have reached the planner."""
    rates = {}
    for spec in ("coordinated", "rollout:candidates=1", "rollout:candidates=3"):
        out = tmp_path / spec.replace(":", "_")
        assert main(["run", TINY, "--policy", spec, "--episodes", "3", "--quiet", "--out", str(out)]) == 0
        rates[spec] = json.loads((out / "summary.json").read_text())["pick_rate_mean"]
    assert rates["rollout:candidates=1"] == rates["coordinated"]
    assert rates["rollout:candidates=3"] > rates["coordinated"]
    assert main(["run", TINY, "--policy", "rollout:cand=2", "--episodes", "1", "--quiet"]) != 0
    assert "'cand'" in capsys.readouterr().err


def test_run_cli_names_why_a_policy_cannot_play_the_layout(tmp_path, capsys, monkeypatch):
    """A policy that refuses the env at reset (the native planner on an install without the C++ extension) gets an
    error, not a traceback, and writes nothing."""
    import warehouse.heuristics.rollout_native as rollout_native
    monkeypatch.setattr(rollout_native, "PtgRolloutModel", None)
    out = tmp_path / "out"
    code = main(["run", TINY, "--policy", "rollout:engine=native", "--episodes", "1", "--quiet", "--out", str(out)])
    assert code != 0
    assert "engine=native cannot play this episode: the C++ extension warehouse._core is not built" in capsys.readouterr().err
    assert not out.exists()
    assert main(["run", TINY, "--policy", "rollout:engine=auto", "--episodes", "1", "--quiet"]) == 0   # Python copies