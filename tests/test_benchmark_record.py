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


@pytest.mark.parametrize("opening", ["# python benchmarks/bench_y.py --seed 1", "# PYTHONPATH=. python benchmarks/bench_y.py",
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
