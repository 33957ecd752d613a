"""benchmarks/record.py: the header every benchmark record opens with, and its atomic write."""
import importlib.util
import shlex
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def record(monkeypatch):
    spec = importlib.util.spec_from_file_location("record", ROOT / "benchmarks" / "record.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(sys, "argv", ["/somewhere/benchmarks/bench_x.py", "--out", "a b.txt"])
    return module


def test_the_command_line_can_be_pasted_back_into_a_shell(record, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", ".")
    line = record.command_line()
    assert line.startswith("# PYTHONPATH=. python ")
    assert shlex.split(line[2:])[1:] == ["python", "benchmarks/bench_x.py", "--out", "a b.txt"]
    monkeypatch.delenv("PYTHONPATH")
    assert record.command_line(["--seed", "3"]) == "# python benchmarks/bench_x.py --seed 3"


def test_the_machine_line_names_cores_python_and_imported_libraries(record):
    import os
    import platform

    import numpy
    line = record.machine_line("best of 3")
    assert line.startswith("# ") and line.endswith("; best of 3")
    assert f"{os.cpu_count()} cpus" in line and f"python {platform.python_version()}" in line
    assert f"numpy {numpy.__version__}" in line
    assert "networkx" not in line or "networkx" in sys.modules


def test_emit_prints_and_writes_the_same_text_and_appends_on_request(record, tmp_path, capsys):
    out = tmp_path / "r.txt"
    head = record.command_line()
    text = record.emit([head, "row 1"], out)
    assert text == f"{head}\nrow 1\n" and out.read_text() == text and capsys.readouterr().out == text
    record.emit("row 2", out, echo=False, append=True)
    assert out.read_text() == f"{head}\nrow 1\n\nrow 2\n" and capsys.readouterr().out == ""
    record.emit([head, "row 3"], out, echo=False)
    assert out.read_text() == f"{head}\nrow 3\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.txt"]


@pytest.mark.parametrize("opening", ["# python benchmarks/bench_y.py --seed 1", "# benchmarks/bench_y.py --seed 1", "# PYTHONPATH=. python benchmarks/bench_y.py",
                                     "# Notes written by hand", ""])
def test_a_script_does_not_rewrite_another_scripts_record_or_one_written_by_hand(record, tmp_path, opening):
    out = tmp_path / "r.txt"
    out.write_text(f"{opening}\nfigures\n")
    with pytest.raises(SystemExit, match="rewrites only its own records: give another --out"):
        record.emit([record.command_line(), "new"], out, echo=False)
    assert out.read_text() == f"{opening}\nfigures\n"   # untouched
    record.emit("appended", out, echo=False, append=True)   # appending loses nothing: allowed
    assert out.read_text() == f"{opening}\nfigures\n\nappended\n"
    with pytest.raises(SystemExit):   # a script whose name starts like the other's is another script
        out.write_text("# python benchmarks/bench_x.pyc\n")
        record.emit("x", out, echo=False)


@pytest.mark.parametrize("opening", ["# benchmarks/bench_x.py --out r.txt", "$ python benchmarks/bench_x.py",
                                     "# python benchmarks/bench_x.py --seed 2"])
def test_a_script_rewrites_its_own_records_in_every_header_form_it_has_written(record, tmp_path, opening):
    # the older records opened "# benchmarks/NAME.py ..." or "$ python ...": their own command was refused
    out = tmp_path / "r.txt"
    out.write_text(f"{opening}\nold figures\n")
    record.emit([record.command_line(), "new"], out, echo=False)
    assert out.read_text().endswith("\nnew\n") and "old figures" not in out.read_text()


def test_a_file_holding_several_records_is_only_appended_to(record, tmp_path):
    # e.g. ptg_rollout_try.txt: eight runs of one script, newest first; a rerun without --append dropped seven
    out = tmp_path / "r.txt"
    own = record.command_line()
    out.write_text(f"{own}\nfigures 2\n\n# benchmarks/bench_x.py --seed 1\nfigures 1\n")
    with pytest.raises(SystemExit, match=r"holds 2 records \(more open at lines 4\); rewriting it would lose them"):
        record.emit([own, "new"], out, echo=False)
    assert "figures 1" in out.read_text()
    record.emit([own, "new"], out, echo=False, append=True)
    assert out.read_text().count("figures") == 2 and out.read_text().endswith("new\n")


def committed_records() -> list[tuple[Path, str, int]]:
    """(file, the script its first line names, how many records it holds) for every committed record that
    opens with a script's command line."""
    spec = importlib.util.spec_from_file_location("record_check", ROOT / "benchmarks" / "record.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    found = []
    for path in sorted((ROOT / "benchmarks" / "results").glob("*.txt")):
        lines = path.read_text().split("\n")
        opened = module.OPENING.match(lines[0])
        if opened and (ROOT / opened.group(1)).is_file():
            found.append((path, opened.group(1), sum(1 for line in lines if module.OPENING.match(line))))
    return found


def test_every_committed_record_is_its_scripts_to_rewrite_or_append_to(record, monkeypatch):
    """A record's first line names the script that may rewrite it, so pasting the line back reproduces it."""
    found = committed_records()
    assert len(found) >= 60
    for path, script, records in found:
        monkeypatch.setattr(sys, "argv", [str(ROOT / script)])
        if records == 1:
            record.refuse_other_record(path)   # passes: SystemExit would name the file
        else:
            with pytest.raises(SystemExit, match=f"holds {records} records"):
                record.refuse_other_record(path)


def test_a_rewrite_keeps_the_notes_written_by_hand_below_the_new_figures(record, tmp_path, capsys):
    out = tmp_path / "r.txt"
    own = record.command_line()
    out.write_text(f"{own}\nfigures 1\n# Notes (by hand, today)\n# the runs were made on other code\n")
    record.emit([own, "figures 2"], out, echo=False)
    assert out.read_text() == f"{own}\nfigures 2\n# Notes (by hand, today)\n# the runs were made on other code\n"
    assert "notes by hand are kept" in capsys.readouterr().err
    # a record without such notes is rewritten whole, and an appended record does not repeat the notes
    plain = tmp_path / "plain.txt"
    plain.write_text(f"{own}\nfigures 1\n# a comment the script wrote\n")
    record.emit([own, "figures 2"], plain, echo=False)
    assert plain.read_text() == f"{own}\nfigures 2\n"
    record.emit([own, "figures 3"], out, echo=False, append=True)
    assert out.read_text().count("# Notes (by hand") == 1 and out.read_text().endswith("figures 3\n")
