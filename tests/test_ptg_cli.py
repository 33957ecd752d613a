"""`warehouse run` / `warehouse render` on PTG layouts."""

from __future__ import annotations

import json

from warehouse.cli import main

TINY = "tests/data/layouts/valid/ptg_tiny.json"


def test_run_prints_ptg_metrics(capsys, tmp_path):
    assert main(["run", TINY, "--policy", "pdm", "--episodes", "3", "-q", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for label in ("pick rate", "picker utilisation", "AGV wait", "m / picker / episode", "m / AGV / episode"):
        assert label in out
    rows = json.loads((tmp_path / "episodes.json").read_text())
    assert len(rows) == 3 and all(r["orders"] > 0 for r in rows)


def test_run_json_fields(capsys):
    assert main(["run", TINY, "--policy", "fm", "--episodes", "2", "-q", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    for key in ("episodes", "pick_rate_mean", "pick_rate_ci95", "wall_seconds", "picker_utilisation_mean",
                "agv_wait_s_per_line_mean", "picker_distance_m_mean", "agv_distance_m_mean"):
        assert key in s
    assert s["episodes"] == 2


def test_run_without_a_policy_plays_the_paradigms_baseline(capsys):
    # the default was cta on every layout, which a PTG layout refuses
    assert main(["run", TINY, "--episodes", "1", "-q", "--json"]) == 0
    without = json.loads(capsys.readouterr().out)
    assert main(["run", TINY, "--policy", "fm", "--episodes", "1", "-q", "--json"]) == 0
    fm = json.loads(capsys.readouterr().out)
    assert without["policy"] == "fm" and without["pick_rate_mean"] == fm["pick_rate_mean"]


def test_run_rejects_gtp_only_policy(capsys):
    assert main(["run", TINY, "--policy", "cta", "--episodes", "1", "-q"]) == 1
    assert "cta" in capsys.readouterr().err


def test_render_gif(tmp_path, capsys):
    out = tmp_path / "run.gif"
    assert main(["render", TINY, "-o", str(out), "--policy", "pdm", "--max-frames", "20"]) == 0
    assert out.stat().st_size > 0 and "pick rate" in capsys.readouterr().out
