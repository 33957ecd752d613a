"""A command that routes or simulates says so on stderr when the C++ core cannot be imported (the usual case:
``python -m warehouse`` inside a source checkout, whose warehouse/ holds no build), since everything then runs
in pure Python several times slower; a command that neither routes nor simulates stays quiet."""

import importlib
import json
import sys
from pathlib import Path

import pytest

from warehouse.cli import main

TINY_GTP = Path(__file__).parent / "data" / "layouts" / "valid" / "gtp_tiny.json"


@pytest.fixture
def without_core(monkeypatch):
    # None in sys.modules makes `import warehouse._core` raise ImportError, as in a checkout without a build
    monkeypatch.setitem(sys.modules, "warehouse._core", None)


def test_a_simulating_command_without_the_core_warns_and_names_the_fix(without_core, capsys):
    assert main(["bench", str(TINY_GTP), "--episodes", "1", "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["steps"] > 0   # the warning goes to stderr: machine-read output stays parseable
    assert err.count("warning: warehouse bench: the C++ core warehouse._core is not importable") == 1
    assert "scripts/dev_install.sh" in err and "pure Python" in err


def test_a_simulating_command_with_the_core_does_not_warn(capsys):
    importlib.import_module("warehouse._core")   # built with the package: a missing extension fails here, not skips
    assert main(["bench", str(TINY_GTP), "--episodes", "1", "--json"]) == 0
    assert "warehouse._core" not in capsys.readouterr().err


def test_a_command_that_only_reads_the_layout_does_not_warn_without_the_core(without_core, capsys):
    assert main(["validate", str(TINY_GTP)]) == 0
    assert capsys.readouterr().err == ""

