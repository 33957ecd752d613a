"""A command that compiles, routes or simulates says so on stderr when the C++ core is not there whole (the usual
case: ``python -m warehouse`` inside a source checkout, whose warehouse/ holds no build), since everything then runs
in pure Python, more slowly; a build that fails to load or lacks parts is told apart from a missing one, and a command
that does none of that stays quiet."""

import importlib
import importlib.abc
import json
import sys
import types
from pathlib import Path

import pytest

from warehouse import native_core
from warehouse.cli import main

TINY_GTP = Path(__file__).parent / "data" / "layouts" / "valid" / "gtp_tiny.json"


@pytest.fixture
def without_core(monkeypatch):
    # None in sys.modules makes `import warehouse._core` raise ModuleNotFoundError, as in a checkout without a build
    monkeypatch.setitem(sys.modules, "warehouse._core", None)


class _RefusingFinder(importlib.abc.MetaPathFinder):
    """Finds warehouse._core and fails to load it, as a build for another Python or with a missing library does."""

    def __init__(self, error: ImportError):
        self.error = error

    def find_spec(self, fullname, path=None, target=None):
        if fullname == "warehouse._core":
            raise self.error
        return None


def _core_that_fails(monkeypatch, error: ImportError) -> None:
    monkeypatch.delitem(sys.modules, "warehouse._core", raising=False)
    monkeypatch.setattr(sys, "meta_path", [_RefusingFinder(error), *sys.meta_path])


def test_a_simulating_command_without_the_core_warns_and_names_the_fix(without_core, capsys):
    assert main(["bench", str(TINY_GTP), "--episodes", "1", "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["steps"] > 0   # the warning goes to stderr: machine-read output stays parseable
    assert err.count("warning: warehouse bench: the C++ core warehouse._core is not in") == 1
    assert "scripts/dev_install.sh" in err and "pure Python" in err


def test_a_simulating_command_with_the_core_does_not_warn(capsys):
    importlib.import_module("warehouse._core")   # built with the package: a missing extension fails here, not skips
    assert native_core.problem() is None
    assert main(["bench", str(TINY_GTP), "--episodes", "1", "--json"]) == 0
    assert "warehouse._core" not in capsys.readouterr().err


def test_every_name_the_check_asks_for_is_in_the_built_core():
    core = importlib.import_module("warehouse._core")
    assert [name for name in native_core.NAMES if not hasattr(core, name)] == []


def test_a_core_that_fails_to_load_is_told_apart_from_a_missing_one(monkeypatch):
    _core_that_fails(monkeypatch, ImportError("undefined symbol: _ZN5Eigen"))
    problem = native_core.problem()
    assert "fails to load (undefined symbol: _ZN5Eigen)" in problem and "Rebuild it" in problem
    assert "holds no build" not in problem


def test_a_core_missing_a_library_it_needs_fails_to_load_rather_than_is_missing(monkeypatch):
    _core_that_fails(monkeypatch, ModuleNotFoundError("No module named 'libfoo'", name="libfoo"))
    problem = native_core.problem()
    assert "fails to load" in problem and "libfoo" in problem


def test_a_core_built_from_older_sources_names_what_it_lacks(monkeypatch):
    stale = types.ModuleType("warehouse._core")
    real = importlib.import_module("warehouse._core")
    for name in native_core.NAMES:
        if name != "GtpBatch":
            setattr(stale, name, getattr(real, name))
    monkeypatch.setitem(sys.modules, "warehouse._core", stale)
    problem = native_core.problem()
    assert "lacks GtpBatch (a build of older sources)" in problem and "Rebuild it" in problem


def test_a_command_that_neither_compiles_nor_simulates_does_not_warn_without_the_core(without_core, tmp_path, capsys):
    main(["report", str(tmp_path), "-o", str(tmp_path / "report")])   # an empty folder: its own error, if any
    assert "warehouse._core" not in capsys.readouterr().err
