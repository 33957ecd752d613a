"""Every subcommand's --help renders (argparse formats help strings lazily, so a
stray '%' in one of them only fails when a user asks for help)."""

import pytest

from warehouse.cli import COMMANDS, build_parser, main


def test_top_level_help_lists_every_built_command(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    parser = build_parser()
    subparsers = next(a for a in parser._actions if a.dest == "command")
    assert set(subparsers.choices) == set(COMMANDS)
    for name in subparsers.choices:
        assert name in out


@pytest.mark.parametrize("name", [c for c in COMMANDS])
def test_subcommand_help_renders(name, capsys):
    parser = build_parser()
    subparsers = next(a for a in parser._actions if a.dest == "command")
    assert name in subparsers.choices, f"warehouse {name} is listed in COMMANDS but has no module"
    with pytest.raises(SystemExit) as exit_info:
        main([name, "--help"])
    assert exit_info.value.code == 0
    assert f"warehouse {name}" in capsys.readouterr().out


def test_unknown_command_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["no-such-command"])
    assert exit_info.value.code == 2


def test_key_value_options_parse_json_values_and_reject_bare_words():
    from warehouse.cli.options import parse_key_values
    from warehouse.errors import WarehouseError

    assert parse_key_values(["lr=1e-3", "name=fast", "flag=true", "hidden=[64,64]"], flag="--set") == {
        "lr": 1e-3, "name": "fast", "flag": True, "hidden": [64, 64]}
    with pytest.raises(WarehouseError, match="--env expects KEY=VALUE, got 'oops'"):
        parse_key_values(["oops"], flag="--env")


def seed_flag_commands() -> list[str]:
    """Commands whose --seed is an argparse flag of its own (train's is a TrainConfig field, checked by the config:
    test_learn_train's field checks)."""
    parser = build_parser()
    subparsers = next(a for a in parser._actions if a.dest == "command")
    return sorted(name for name, sub in subparsers.choices.items()
                  if name != "train" and any("--seed" in a.option_strings for a in sub._actions))


def test_the_seed_flag_is_found_on_the_commands_that_play_episodes():
    assert {"bench", "eval", "render", "run"} <= set(seed_flag_commands())


@pytest.mark.parametrize("name", seed_flag_commands())
@pytest.mark.parametrize("seed, words", [("-1", "must be at least 0 (numpy's seeds are non-negative), got -1"),
                                         ("x", "must be an integer, got 'x'")])
def test_a_bad_seed_is_a_usage_error_naming_the_flag(name, seed, words, capsys):
    # numpy's "expected non-negative integer" (a traceback from render) named no flag
    with pytest.raises(SystemExit) as exit_info:
        main([name, "anything", "--seed", seed])
    assert exit_info.value.code == 2
    assert f"argument --seed: {words}" in capsys.readouterr().err


@pytest.mark.parametrize("package, words", [("torch", "pip install torch==2.13.0"), ("ray", "[distributed] extra")])
def test_a_missing_optional_package_is_named_with_how_to_install_it(package, words, capsys, monkeypatch):
    from warehouse.cli import report_cmd

    def needs_it(args):
        raise ModuleNotFoundError(f"No module named {package!r}", name=f"{package}.something")

    monkeypatch.setattr(report_cmd, "run", needs_it)
    assert main(["report", "anywhere"]) == 1
    assert f"warehouse report needs {package}, which is not installed: " in capsys.readouterr().err
    # a module that is no optional extra is a bug: its traceback stays
    monkeypatch.setattr(report_cmd, "run", lambda args: __import__("no_such_module_anywhere"))
    with pytest.raises(ModuleNotFoundError):
        main(["report", "anywhere"])


class _Stream:
    """A stderr that is, or is not, a terminal."""

    def __init__(self, tty: bool):
        self.tty, self.parts = tty, []

    def isatty(self) -> bool:
        return self.tty

    def write(self, text: str) -> int:
        self.parts.append(text)
        return len(text)

    def flush(self) -> None:
        pass


@pytest.mark.parametrize("tty", [True, False])
def test_progress_rewrites_one_line_on_a_terminal_and_writes_lines_into_a_log(tty, monkeypatch):
    # into a file the carriage returns made every update one long line ("[1/2] pick rate 893.2[2/2] ...")
    from pathlib import Path
    gtp_tiny = Path(__file__).parent / "data" / "layouts" / "valid" / "gtp_tiny.json"
    stream = _Stream(tty)
    monkeypatch.setattr("sys.stderr", stream)
    assert main(["run", str(gtp_tiny), "--policy", "cta", "--episodes", "3"]) == 0
    text = "".join(stream.parts)
    if tty:
        assert text.count("\r") == 3 and text.count("\n") == 1
    else:
        assert "\r" not in text and [ln.split(" pick rate")[0] for ln in text.splitlines()] == ["[1/3]", "[2/3]", "[3/3]"]


@pytest.mark.parametrize("tty", [True, False])
def test_the_training_bar_does_the_same(tty, monkeypatch):
    from warehouse.learn.trainer import ProgressBar   # torch is a test dependency
    stream = _Stream(tty)
    monkeypatch.setattr("sys.stderr", stream)
    bar = ProgressBar(3, min_interval_s=0.0)
    for done in (1, 2, 3):
        bar.update(done, 50.0, 1000.0)
    bar.close()
    text = "".join(stream.parts)
    if tty:
        assert text.count("\r") == 3 and text.endswith("\n")
    else:   # a line at most every LOG_INTERVAL_S, and the last one
        assert "\r" not in text and text.count("\n") == 2 and "3/3 ep" in text.splitlines()[-1]


def test_stdout_closed_by_a_pager_stops_quietly():
    # `warehouse run ... --json | head -c 100` printed a BrokenPipeError traceback
    import subprocess
    import sys
    from pathlib import Path
    gtp_tiny = Path(__file__).parent / "data" / "layouts" / "valid" / "gtp_tiny.json"
    # `true` reads nothing and is gone before the run prints: its write finds the pipe closed
    done = subprocess.run(f"{sys.executable} -m warehouse run {gtp_tiny} --episodes 2 --json -q | true; "
                          "echo rc=${PIPESTATUS[0]}", shell=True, executable="/bin/bash", capture_output=True,
                          text=True, timeout=120)
    assert "rc=141" in done.stdout and "Traceback" not in done.stderr, done.stderr
    # the progress on stderr piped to a reader that quits, stdout to a file: the same quiet end
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        done = subprocess.run(f"{{ {sys.executable} -m warehouse run {gtp_tiny} --episodes 20 2>&1 >{tmp}/o; "
                              f"echo $? >{tmp}/rc; }} | true; cat {tmp}/rc", shell=True, executable="/bin/bash",
                              capture_output=True, text=True, timeout=120)
    assert done.stdout.strip() == "141", (done.stdout, done.stderr)


def test_a_broken_pipe_that_is_not_stdout_keeps_its_traceback(monkeypatch):
    # a dead env worker's pipe raises the same error: exiting 141 without a word would hide it
    from warehouse.cli import validate_cmd

    def worker_gone(args):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(validate_cmd, "run", worker_gone)
    with pytest.raises(BrokenPipeError):
        main(["validate", "anything.json"])


def test_run_says_how_many_episodes_its_caps_cut_short(capsys):
    # their partial pick rates were averaged in with no word
    assert main(["run", "ptg/small", "--policy", "fm", "--episodes", "2", "--max-steps", "40", "-q"]) == 0
    assert "truncated: 2 of 2 episodes stopped at the time or step cap" in capsys.readouterr().out
    assert main(["run", "ptg/small", "--policy", "fm", "--episodes", "1", "--json", "-q"]) == 0
    import json
    assert json.loads(capsys.readouterr().out)["truncated_episodes"] == 0


@pytest.mark.parametrize("args", [
    ["train", "gtp/small", "--out", ""],   # trained into the working directory
    ["run", "gtp/small", "--out", " "],    # ignored
    ["sweep", "--algos", "cta", "--layouts", "gtp/small", "--seeds", "0", "--episodes", "1", "--out", ""],
    ["report", "x", "-o", ""], ["compile", "gtp/small", "-o", ""], ["render", "gtp/small", "-o", ""],
    ["eval", "x.pt", "--out", ""],
])
def test_an_empty_output_path_is_a_usage_error(args, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(args)
    assert exit_info.value.code == 2 and "must not be empty" in capsys.readouterr().err
