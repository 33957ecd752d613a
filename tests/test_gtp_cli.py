"""`warehouse run`, evaluate() and episode recording on GTP layouts."""

import json

import numpy as np
import pytest

from warehouse.cli import main
from warehouse.experiments.evaluate import evaluate, mean_ci, t_critical
from warehouse.render.episode import episode_frames, record_episode

TINY = "tests/data/layouts/valid/gtp_tiny.json"


def test_run_json_and_files(tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["run", TINY, "--policy", "cta", "--episodes", "3", "--seed", "4", "--json", "--out", str(out)]) == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out)
    for key in ("episodes", "pick_rate_mean", "pick_rate_ci95", "steps", "wall_seconds", "clashes_mean",
                "stucks_mean"):
        assert key in summary
    assert summary["episodes"] == 3 and summary["steps"] == 300
    assert "[3/3]" in cap.err
    rows = json.loads((out / "episodes.json").read_text())
    assert [r["seed"] for r in rows] == [4, 5, 6]
    csv = (out / "episodes.csv").read_text().splitlines()
    assert len(csv) == 4 and "pick_rate" in csv[0]
    assert json.loads((out / "summary.json").read_text())["pick_rate_mean"] == summary["pick_rate_mean"]


def test_run_text_and_env_options(capsys):
    assert main(["run", TINY, "--policy", "random", "--episodes", "2", "-q", "--env", "enforce_mask=false"]) == 0
    assert "pick rate" in capsys.readouterr().out


def test_run_rejects_bad_input(capsys):
    assert main(["run", "tests/data/layouts/valid/ptg_tiny.json", "--policy", "cta", "--episodes", "1", "-q"]) == 1
    assert "cta" in capsys.readouterr().err
    assert main(["run", TINY, "--policy", "nope", "--episodes", "1", "-q"]) == 1
    assert main(["run", TINY, "--episodes", "0"]) == 1


def test_evaluate_matches_cli_seeds():
    a = evaluate(TINY, "cta", episodes=2, seed=4)
    b = evaluate(TINY, "cta", episodes=2, seed=4)
    assert [e["pick_rate"] for e in a.episodes] == [e["pick_rate"] for e in b.episodes]
    s = a.summary()
    assert s["episodes"] == 2 and s["steps"] == 200


def test_t_interval():
    assert t_critical(1) == pytest.approx(12.706, abs=1e-3)
    assert t_critical(99) == pytest.approx(1.984, abs=1e-3)
    mean, hw, sd = mean_ci([1.0, 2.0, 3.0])
    assert mean == 2.0 and sd == 1.0 and hw == pytest.approx(4.303 / np.sqrt(3), abs=1e-3)
    named = mean_ci([1.0, 2.0, 3.0])   # named fields, so a caller cannot read the tuple as (mean, low, high)
    assert (named.mean, named.half_width, named.sd) == (mean, hw, sd)


def test_record_episode_gif(tmp_path):
    frames = episode_frames(TINY, "cta", seed=0, max_steps=5)
    assert len(frames) == 6 and frames[0].dtype == np.uint8 and frames[0].shape[2] == 3
    path = tmp_path / "run.gif"
    record_episode(TINY, "cta", 0, path, max_steps=5)
    from PIL import Image
    with Image.open(path) as im:
        assert im.n_frames == 6 and im.size == (frames[0].shape[1], frames[0].shape[0])
