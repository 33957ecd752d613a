"""A path the CLI cannot create or open is exit status 1 with the path named, not a traceback."""
from pathlib import Path

import pytest

from warehouse.cli import main

GTP_TINY = str(Path(__file__).parent / "data" / "layouts" / "valid" / "gtp_tiny.json")


@pytest.mark.parametrize("command", [
    ["train", GTP_TINY, "--algo", "iac", "--episodes", "1", "--no-progress", "--no-tensorboard", "--out"],
    ["sweep", "--algos", "cta", "--layouts", GTP_TINY, "--seeds", "0", "--episodes", "1", "--workers", "1", "--out"],
    ["run", GTP_TINY, "--policy", "cta", "--episodes", "1", "-q", "--out"],
])
def test_an_out_folder_that_is_a_file_is_named(tmp_path, capsys, command):
    taken = tmp_path / "taken"
    taken.write_text("someone's notes")
    assert main([*command, str(taken)]) == 1
    err = capsys.readouterr().err
    assert f"{taken}: is a file where a folder is needed" in err and "Traceback" not in err
    assert taken.read_text() == "someone's notes"


def test_an_out_folder_under_a_file_is_named(tmp_path, capsys):
    (tmp_path / "taken").write_text("")
    out = tmp_path / "taken" / "run"
    assert main(["train", GTP_TINY, "--algo", "iac", "--episodes", "1", "--no-progress", "--out", str(out)]) == 1
    assert str(out) in capsys.readouterr().err


def test_an_os_error_without_a_path_keeps_its_traceback(monkeypatch):
    import warehouse.cli.validate_cmd as validate_cmd

    def broken(args):
        raise OSError("a bug, not a path")

    monkeypatch.setattr(validate_cmd, "run", broken)
    with pytest.raises(OSError, match="a bug"):
        main(["validate", GTP_TINY])


def test_run_checks_its_out_folder_before_the_episodes_and_writes_its_summary_last(tmp_path, capsys, monkeypatch):
    # a bad --out failed only after every episode had run; a kill between the three writes left an old
    # summary.json beside new episodes
    import warehouse.cli.run_cmd as run_cmd
    from warehouse.experiments import evaluate as evaluate_mod
    played, real_evaluate = [], evaluate_mod.evaluate

    def counting(*args, **kwargs):
        played.append(1)
        return real_evaluate(*args, **kwargs)

    monkeypatch.setattr(evaluate_mod, "evaluate", counting)
    (tmp_path / "taken").write_text("")
    assert main(["run", GTP_TINY, "--policy", "cta", "--episodes", "2", "-q", "--out", str(tmp_path / "taken" / "x")]) == 1
    assert not played
    out = tmp_path / "out"
    assert main(["run", GTP_TINY, "--policy", "cta", "--episodes", "1", "-q", "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"episodes.csv", "episodes.json", "summary.json"}

    def killed(path, text, **kwargs):   # the process dies at its first write
        raise KeyboardInterrupt

    monkeypatch.setattr(run_cmd, "atomic_write_text", killed)
    assert main(["run", GTP_TINY, "--policy", "cta", "--episodes", "1", "-q", "--out", str(out), "--seed", "5"]) == 130
    assert not (out / "summary.json").exists()   # no summary: the folder does not claim to be one run's


@pytest.mark.parametrize("flag, argv", [
    ("--fps", ["render", "ptg/small", "-o", "x.gif", "--fps", "0"]),
    ("--max-frames", ["render", "ptg/small", "-o", "x.gif", "--max-frames", "0"]),
    ("--dpi", ["render", "ptg/small", "-o", "x.png", "--dpi", "0"]),
    ("--max-steps", ["run", "gtp/small", "--max-steps", "0"]),
    ("--workers", ["sweep", "--algos", "cta", "--layouts", "gtp/small", "--seeds", "0", "--episodes", "1", "--out", "s",
                   "--workers", "0"]),
])
def test_counts_below_one_are_usage_errors_before_any_work(flag, argv, tmp_path, capsys, monkeypatch):
    # render --fps 0 played the whole episode, then died on a ZeroDivisionError; run --max-steps 0 printed the
    # GTP env's whole parameter record
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2 and f"argument {flag}: must be at least 1, got 0" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
