"""`warehouse run LAYOUT --policy CHECKPOINT` evaluates a trained policy through the
same path as the heuristics, and agrees with `warehouse eval` on the same seeds."""

import json
from pathlib import Path

from warehouse.cli import main

GTP_TINY = Path(__file__).parent / "data" / "layouts" / "valid" / "gtp_tiny.json"


def test_run_with_a_checkpoint_matches_eval(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", str(GTP_TINY), "--algo", "iac", "--episodes", "2", "--envs", "2",
                 "--out", str(out), "--no-tensorboard", "--no-progress"]) == 0
    capsys.readouterr()
    checkpoint = out / "checkpoints" / "latest.pt"

    assert main(["run", str(GTP_TINY), "--policy", str(checkpoint), "--episodes", "3", "--json", "-q"]) == 0
    via_run = json.loads(capsys.readouterr().out)
    assert main(["eval", str(checkpoint), "--episodes", "3", "--out", str(tmp_path / "eval.json")]) == 0
    via_eval = json.loads(capsys.readouterr().out)

    assert via_run["episodes"] == via_eval["episodes"] == 3
    assert via_run["pick_rate_mean"] == via_eval["pick_rate_mean"]
    assert json.loads((tmp_path / "eval.json").read_text())["episodes"] == 3

    # greedy play: run had no --greedy, and render took no checkpoint ("unknown policy '...latest.pt'")
    assert main(["run", str(GTP_TINY), "--policy", str(checkpoint), "--greedy", "--episodes", "3", "--json", "-q"]) == 0
    greedy_run = json.loads(capsys.readouterr().out)
    assert main(["eval", str(checkpoint), "--greedy", "--episodes", "3"]) == 0
    assert greedy_run["pick_rate_mean"] == json.loads(capsys.readouterr().out)["pick_rate_mean"]
    gif = tmp_path / "episode.gif"
    assert main(["render", str(GTP_TINY), "--policy", str(checkpoint), "--greedy", "-o", str(gif),
                 "--max-frames", "5"]) == 0
    assert gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    assert f"{checkpoint} episode (seed 0) written to {gif}" in capsys.readouterr().out
    assert main(["run", str(GTP_TINY), "--policy", "cta", "--greedy", "--episodes", "1"]) == 1
    assert "--greedy is for trained checkpoints; 'cta' is a heuristic" in capsys.readouterr().err


def test_run_with_a_corrupt_checkpoint_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "model.pt"
    bad.write_bytes(b"not a checkpoint")
    assert main(["run", str(GTP_TINY), "--policy", str(bad), "--episodes", "1"]) == 1
    err = capsys.readouterr().err
    assert "model.pt" in err and "Traceback" not in err


def test_eval_finds_the_layout_from_another_folder_and_warns_of_an_edited_one(tmp_path, capsys, monkeypatch):
    # the layout is recorded as typed: eval from another folder failed with "no such file"
    (tmp_path / "work").mkdir()
    (tmp_path / "elsewhere").mkdir()
    layout = tmp_path / "work" / "wh.json"
    data = json.loads(GTP_TINY.read_text())
    layout.write_text(json.dumps(data))
    monkeypatch.chdir(tmp_path / "work")
    assert main(["train", "wh.json", "--algo", "iac", "--episodes", "2", "--envs", "2", "--out", "run",
                 "--no-progress", "--no-tensorboard"]) == 0
    ckpt = str(tmp_path / "work/run/checkpoints/latest.pt")
    capsys.readouterr()
    monkeypatch.chdir(tmp_path / "elsewhere")
    assert main(["eval", ckpt, "--episodes", "2"]) == 0
    out, err = capsys.readouterr()
    here = json.loads(out)
    assert here["layout_arg"] == str(layout) and "warning" not in err
    monkeypatch.chdir(tmp_path / "work")
    assert json.loads(capsys.readouterr().out or "{}") == {} and main(["eval", ckpt, "--episodes", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["pick_rate_mean"] == here["pick_rate_mean"]   # the same layout
    # edited since training (a longer episode keeps every size): evaluated, with a warning
    layout.write_text(json.dumps({**data, "time_model": {**data["time_model"], "episode_steps": 150}}))
    assert main(["eval", ckpt, "--episodes", "2"]) == 0
    assert "warning: the layout" in capsys.readouterr().err
    # gone from both places: the message says where it looked and what to pass
    layout.rename(tmp_path / "work" / "moved.json")
    assert main(["eval", ckpt, "--episodes", "2"]) == 1
    assert "trained on the layout 'wh.json', which is not found from" in capsys.readouterr().err
