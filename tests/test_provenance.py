"""A learner run records the code that made each stretch of it (warehouse.provenance)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

import warehouse
from warehouse import provenance
from warehouse.provenance import UNRECORDED, code_changes, code_record, extend_history, git_state

sys.path.insert(0, str(Path(__file__).resolve().parent))

A = {"warehouse": "0.1.0", "git_commit": "a" * 40, "git_uncommitted": None, "python": "3.12.0", "numpy": "2.0",
     "torch": "2.13.0"}
B = {**A, "git_commit": "b" * 40}


def test_a_fresh_run_starts_one_segment_and_a_resume_on_the_same_code_keeps_it():
    started = extend_history(None, A, 0)
    assert started == [{"from_episode": 0, **A}]
    assert extend_history(started, A, 96) == started


def test_a_resume_on_other_code_adds_a_segment_from_the_episode_it_resumed_at():
    history = extend_history(extend_history(None, A, 0), B, 96)
    assert [h["from_episode"] for h in history] == [0, 96]
    assert [h["git_commit"] for h in history] == [A["git_commit"], B["git_commit"]]
    # and back again: a third segment, not a merge with the first
    assert [h["git_commit"][0] for h in extend_history(history, A, 200)] == ["a", "b", "a"]


def test_a_segment_from_the_resume_point_on_is_dropped():
    # code B resumed at episode 4 and died before its next checkpoint; the run resumes at 4 again on A
    history = extend_history(extend_history(None, A, 0), B, 4)
    assert extend_history(history, A, 4) == [{"from_episode": 0, **A}]
    assert [h["from_episode"] for h in extend_history(history, B, 4)] == [0, 4]


@pytest.mark.parametrize("history", [None, "damaged", [], [1, "x"], [{"from_episode": "0"}]])
def test_a_run_from_before_the_record_resumed_starts_with_an_unknown_segment(history):
    got = extend_history(history, A, 64)
    assert got[0] == UNRECORDED
    assert got[1] == {"from_episode": 64, **A}


def test_the_note_names_what_changed_and_only_that():
    assert code_changes(A, {**A, "torch": "2.14.0"}) == "torch 2.13.0 -> 2.14.0"
    assert code_changes(A, B) == f"git_commit {'a' * 12} -> {'b' * 12}"
    # a record of an older form: the key it has and this one lacks is named too, never an empty list
    assert code_changes({**A, "older_key": False}, A) == "older_key False -> None"


def _git(root: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(root), *args], check=True, capture_output=True, text=True).stdout


def _checkout(root: Path) -> Path:
    package = root / "warehouse"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("x = 1\n")
    (root / "notes.txt").write_text("not code\n")
    _git(root, "init", "-q")
    _git(root, "add", ".")
    _git(root, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "one")
    return package


def test_git_state_reads_the_checkouts_commit_and_its_uncommitted_code(tmp_path):
    package = _checkout(tmp_path)
    commit = _git(tmp_path, "rev-parse", "HEAD").strip()
    assert git_state(package) == (commit, None)
    (tmp_path / "notes.txt").write_text("edited\n")             # not code
    (tmp_path / ".gitignore").write_text("warehouse/*.so\n")
    (package / "_core.so").write_bytes(b"built")                # ignored: a build output
    assert git_state(package) == (commit, None)
    (package / "__init__.py").write_text("x = 2\n")
    first = git_state(package)
    (package / "__init__.py").write_text("x = 3\n")             # another edit of the same commit
    second = git_state(package)
    assert first[0] == second[0] == commit and None not in (first[1], second[1]) and first[1] != second[1]
    (package / "new_module.py").write_text("y = 1\n")           # a module not yet added counts too
    assert git_state(package)[1] not in (None, second[1])


def test_an_installed_copy_inside_another_git_tree_records_no_commit(tmp_path):
    # a venv's site-packages/warehouse inside some repository: that repository's commit is not this code's
    _checkout(tmp_path)
    nested = tmp_path / "venv" / "lib" / "site-packages" / "warehouse"
    nested.mkdir(parents=True)
    assert git_state(nested) == (None, None)
    assert git_state(tmp_path / "elsewhere" / "warehouse") == (None, None)


def test_a_missing_git_records_no_commit(tmp_path, monkeypatch):
    package = _checkout(tmp_path)
    assert git_state(package)[0] is not None
    monkeypatch.setattr(provenance.subprocess, "run", _raise_oserror)
    assert git_state(package) == (None, None)
    assert code_record()["git_commit"] is None and code_record()["warehouse"] == warehouse.__version__


def _raise_oserror(*args, **kwargs):
    raise FileNotFoundError("git")


def test_a_run_records_its_code_and_a_resume_on_other_code_says_so(tmp_path, monkeypatch, capsys):
    pytest.importorskip("torch")
    from test_learn_train import run_toy, toy_config

    monkeypatch.setattr("warehouse.learn.trainer.code_record", lambda: dict(A))
    run_toy(toy_config("iac", episodes=4), tmp_path)
    assert json.loads((tmp_path / "config.json").read_text())["code_history"] == [{"from_episode": 0, **A}]
    run_toy(toy_config("iac", episodes=6), tmp_path)   # resumed on the same code: nothing to say
    assert "other code" not in capsys.readouterr().err
    assert len(json.loads((tmp_path / "config.json").read_text())["code_history"]) == 1

    monkeypatch.setattr("warehouse.learn.trainer.code_record", lambda: dict(B))
    run_toy(toy_config("iac", episodes=8), tmp_path)
    history = json.loads((tmp_path / "config.json").read_text())["code_history"]
    assert [(h["from_episode"], h["git_commit"][0]) for h in history] == [(0, "a"), (6, "b")]
    err = capsys.readouterr().err
    assert "resumes at episode 6 and it was trained before it by other code (git_commit aaaaaaaaaaaa -> bbbbbbbbbbbb)" in err

    (tmp_path / "config.json").write_text("{damaged")   # the earlier record is lost: said so, not "other code"
    run_toy(toy_config("iac", episodes=10), tmp_path)
    history = json.loads((tmp_path / "config.json").read_text())["code_history"]
    assert history == [UNRECORDED, {"from_episode": 8, **B}]
    assert "the code of its episodes before it is not recorded" in capsys.readouterr().err


GTP_TINY = str(Path(__file__).parent / "data" / "layouts" / "valid" / "gtp_tiny.json")


def test_a_sweep_says_when_the_finished_runs_it_reports_were_made_by_other_code(tmp_path, monkeypatch):
    from warehouse.experiments.sweep import Grid, run_sweep

    grid = Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(0, 1), episodes=2)
    monkeypatch.setattr("warehouse.experiments.runners.code_record", lambda: dict(A))
    assert run_sweep(grid, tmp_path, workers=1, echo=None).ok
    finals = sorted(tmp_path.glob("*/cta/seed_*/final.json"))
    assert len(finals) == 2 and all(json.loads(f.read_text())["code"] == A for f in finals)

    def rerun_said(now):
        monkeypatch.setattr(provenance, "code_record", lambda: dict(now))
        said: list[str] = []
        assert run_sweep(grid, tmp_path, workers=1, echo=said.append).summary()["skipped"] == 2
        return [line for line in said if line.startswith("note:")]

    assert rerun_said(A) == []   # the same code: nothing to say
    assert rerun_said(B) == [f"note: of the 2 finished runs, 2 were made, wholly or in part, by other code (the "
                             f"first: git_commit {'a' * 12} -> {'b' * 12}); their figures are reported as they were, "
                             "not rerun: remove their folders to rerun them on this code"]
    # an installed copy (no commit) cannot tell a checkout's commits apart: it compares versions only
    assert rerun_said({**B, "git_commit": None}) == []
    final = json.loads(finals[0].read_text())
    del final["code"]
    finals[0].write_text(json.dumps(final))   # a run from before the record
    said = rerun_said(B)[0]
    assert "1 was made, wholly or in part, by other code" in said and "1 has episodes whose code is not recorded" in said


def test_a_learner_run_partly_made_by_other_code_or_by_unrecorded_code_is_counted(tmp_path):
    def run(name, history):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "config.json").write_text(json.dumps({"code_history": history}))
        return folder

    now = dict(B)
    resumed_on_b = run("resumed", [{"from_episode": 0, **A}, {"from_episode": 96, **B}])
    from_before = run("before", [UNRECORDED, {"from_episode": 8, **B}])
    all_b = run("all_b", [{"from_episode": 0, **B}])
    assert provenance.other_code_note([all_b], now) is None
    note = provenance.other_code_note([resumed_on_b, from_before, all_b], now)
    assert note.startswith("note: of the 3 finished runs, 1 was made, wholly or in part, by other code (git_commit")
    assert "1 has episodes whose code is not recorded" in note


def test_a_runs_recorded_code_is_every_segment_of_a_learner_and_the_finishing_code_of_a_heuristic(tmp_path):
    (tmp_path / "final.json").write_text(json.dumps({"status": "done"}))
    history = [{"from_episode": 0, **A}, {"from_episode": 6, **B}]
    (tmp_path / "config.json").write_text(json.dumps({"code_history": history}))
    assert provenance.recorded_code(tmp_path) == history
    (tmp_path / "config.json").write_text("{damaged")
    assert provenance.recorded_code(tmp_path) is None
    (tmp_path / "final.json").write_text(json.dumps({"status": "done", "code": A}))
    assert provenance.recorded_code(tmp_path) == [A]


def test_the_torch_version_does_not_depend_on_whether_this_process_imported_torch(monkeypatch):
    version = code_record()["torch"]
    monkeypatch.delitem(sys.modules, "torch", raising=False)
    assert code_record()["torch"] == version


def test_git_state_does_not_rewrite_the_index(tmp_path):
    # git diff refreshes a stat-dirty index (racing a user's git add in parallel sweep workers); diff-index must not
    package = _checkout(tmp_path)
    index = tmp_path / ".git" / "index"
    before = index.read_bytes()
    import os
    import time
    later = time.time() + 5
    os.utime(package / "__init__.py", (later, later))   # stat-dirty, same content
    assert git_state(package)[1] is None
    assert index.read_bytes() == before
