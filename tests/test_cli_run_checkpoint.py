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


def test_run_with_a_corrupt_checkpoint_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "model.pt"
    bad.write_bytes(b"not a checkpoint")
    assert main(["run", str(GTP_TINY), "--policy", str(bad), "--episodes", "1"]) == 1
    err = capsys.readouterr().err
    assert "model.pt" in err and "Traceback" not in err
