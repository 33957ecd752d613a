"""The sweep engine: grid, process pool, failures, resume after a killed sweep, CLI."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import warehouse
from warehouse.cli import main
from warehouse.errors import WarehouseError
from warehouse.episode_seeds import episode_seed
from warehouse.experiments.run_folder import is_finished
from warehouse.experiments.run_spec import layout_key
from warehouse.run_files import read_progress
from warehouse.experiments.sweep import Grid, parse_seeds, run_sweep

SRC = str(Path(warehouse.__file__).resolve().parents[1])


def synthetic_grid(**kw) -> Grid:
    base = {"algos": ("fm", "iac"), "layouts": ("ptg/small",), "seeds": (0, 1), "episodes": 12, "runner": "synthetic"}
    base.update(kw)
    return Grid(**base)


TIMING_COLUMNS = ("wall_s", "sps")


def folder_results(out: Path) -> dict[str, tuple[list, float]]:
    """run key -> (progress rows without timing columns, pick_rate_final)."""
    res = {}
    for final in sorted(out.rglob("final.json")):
        run = final.parent
        rows = [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in read_progress(run / "progress.csv")]
        res[run.relative_to(out).as_posix()] = (rows, json.loads(final.read_text())["pick_rate_final"])
    return res


def start_slow_sweep(out: Path, *, episodes: int, sleep_s: float, stdout) -> subprocess.Popen:
    """A synthetic 4-seed sweep in its own process group (so a test can signal it as `timeout` would),
    slowed to ``sleep_s`` per episode so it can be caught mid-way."""
    cmd = [sys.executable, "-m", "warehouse", "sweep", "--algos", "iac", "--layouts", "ptg/small",
           "--seeds", "0-3", "--episodes", str(episodes), "--out", str(out), "--runner", "synthetic",
           "--workers", "2", "--set", f"sleep_s={sleep_s}"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (SRC, os.environ.get("PYTHONPATH")) if p)}
    return subprocess.Popen(cmd, cwd=out.parent, env=env, start_new_session=True, stdout=stdout,
                            stderr=subprocess.PIPE)


def test_parse_seeds_and_grid_order():
    assert parse_seeds("0-4") == (0, 1, 2, 3, 4)
    assert parse_seeds("3, 0,5-6,3") == (3, 0, 5, 6)
    for bad in ("", "a", "4-2", "1-"):
        with pytest.raises(WarehouseError):
            parse_seeds(bad)
    keys = [s.key for s in synthetic_grid(layouts=("layouts/ptg/small.json", "gtp_large")).specs()]
    assert keys[:3] == ["ptg_small/fm/seed_0", "ptg_small/iac/seed_0", "gtp_large/fm/seed_0"]
    assert keys[-1] == "gtp_large/iac/seed_1" and len(keys) == 8
    with pytest.raises(WarehouseError, match="unknown algo"):
        Grid(algos=("dqn",), layouts=("x",), seeds=(0,), episodes=1)


def test_layout_keys_and_episode_seeds():
    assert layout_key("layouts/gtp/large.json") == layout_key("gtp/large") == layout_key("gtp_large") == "gtp_large"
    seeds = {episode_seed(s, e) for s in range(5) for e in range(100)}
    assert len(seeds) == 500          # no episode shared between runs of neighbouring seeds
    assert episode_seed(3, 7) == episode_seed(3, 7)


def test_pool_and_serial_give_identical_run_folders(tmp_path):
    grid = synthetic_grid()
    a = run_sweep(grid, tmp_path / "pool", workers=2, echo=None)
    b = run_sweep(grid, tmp_path / "serial", workers=1, echo=None)
    assert a.ok and b.ok and a.summary() == {"done": 4, "skipped": 0, "failed": 0, "interrupted": 0}
    assert folder_results(tmp_path / "pool") == folder_results(tmp_path / "serial")
    run = tmp_path / "pool" / "ptg_small" / "iac" / "seed_1"
    assert {"config.json", "progress.csv", "final.json", "spec.json", "log.txt"} <= {p.name for p in run.iterdir()}
    assert len(read_progress(run / "progress.csv")) == 12
    manifest = json.loads((tmp_path / "pool" / "sweep.json").read_text())
    assert manifest["grid"]["seeds"] == [0, 1] and len(manifest["runs"]) == 4
    assert manifest["invocations"][-1]["summary"] == {"done": 4, "skipped": 0, "failed": 0, "interrupted": 0}
    # A rerun does nothing but skip.
    again = run_sweep(grid, tmp_path / "pool", workers=2, echo=None)
    assert again.summary() == {"done": 0, "skipped": 4, "failed": 0, "interrupted": 0}
    assert len(json.loads((tmp_path / "pool" / "sweep.json").read_text())["invocations"]) == 2


def test_a_failing_run_is_reported_and_does_not_stop_the_others(tmp_path):
    grid = synthetic_grid(options={"fail_seeds": [1]})
    res = run_sweep(grid, tmp_path, workers=2, echo=None)
    assert res.summary() == {"done": 2, "skipped": 0, "failed": 2, "interrupted": 0}
    assert {o.key for o in res.failed} == {"ptg_small/fm/seed_1", "ptg_small/iac/seed_1"}
    err = (tmp_path / "ptg_small/iac/seed_1/error.txt").read_text()
    assert "Traceback" in err and "synthetic failure of seed 1" in err
    assert "FAILED" in res.summary_text()
    # Fixed: the failed runs resume from their partial progress and finish; error.txt is kept aside.
    fixed = run_sweep(synthetic_grid(), tmp_path, workers=2, echo=None)
    assert fixed.summary() == {"done": 2, "skipped": 2, "failed": 0, "interrupted": 0}
    assert not (tmp_path / "ptg_small/iac/seed_1/error.txt").exists()
    assert (tmp_path / "ptg_small/iac/seed_1/error.previous.txt").exists()
    ref = run_sweep(synthetic_grid(), tmp_path / "ref", workers=1, echo=None)
    assert ref.ok
    res_all = folder_results(tmp_path)
    assert {k: v for k, v in res_all.items() if not k.startswith("ref/")} == folder_results(tmp_path / "ref")


def test_an_extended_run_that_fails_is_not_reported_finished_with_its_old_figure(tmp_path):
    # extending a finished run kept its final.json, so a failure (or a kill) left it "finished" at the shorter
    # run's score in the report, while its curve showed the longer one
    from warehouse.experiments import report

    short = synthetic_grid(algos=("iac",), seeds=(0,), episodes=12)
    assert run_sweep(short, tmp_path, workers=1, echo=None).ok
    folder = tmp_path / "ptg_small/iac/seed_0"
    old = json.loads((folder / "final.json").read_text())
    longer = synthetic_grid(algos=("iac",), seeds=(0,), episodes=30, options={"fail_seeds": [0]})
    assert run_sweep(longer, tmp_path, workers=1, echo=None).summary()["failed"] == 1
    assert not (folder / "final.json").exists()
    assert json.loads((folder / "final.previous.json").read_text()) == old   # kept, not lost
    (rec,) = report.build_report([tmp_path], reps=50).records
    assert rec.status == "failed" and rec.score is None


def test_workers_with_a_ray_address_is_refused_before_anything_is_written(tmp_path, capsys):
    # --workers was ignored without a word on Ray
    args = ["sweep", "--algos", "fm", "--layouts", "ptg/small", "--seeds", "0", "--episodes", "1",
            "--out", str(tmp_path / "out"), "--workers", "2", "--ray-address", "local"]
    assert main(args) == 1
    assert "--workers sizes the local process pool" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_refused_extension_leaves_the_finished_run_finished(tmp_path):
    # final.json was set aside before the runner's own checks: a refused extension lost the finished run
    from warehouse.experiments.sweep import execute_run

    layout = tmp_path / "wh.json"
    data = json.loads(Path(GTP_TINY).read_text())
    layout.write_text(json.dumps(data))
    grid = Grid(algos=("cta",), layouts=(str(layout),), seeds=(0,), episodes=2)
    assert run_sweep(grid, tmp_path / "out", workers=1, echo=None).ok
    folder = tmp_path / "out/wh/cta/seed_0"
    data["workers"]["agv"]["count"] += 1
    layout.write_text(json.dumps(data))
    (spec,) = Grid(algos=("cta",), layouts=(str(layout),), seeds=(0,), episodes=3).specs()
    outcome = execute_run(spec.to_dict(), str(folder))
    assert outcome["status"] == "failed" and "changed since the run was made" in outcome["error"]
    assert (folder / "final.json").exists() and not (folder / "final.previous.json").exists()


def test_a_custom_runners_failed_extension_is_not_reported_finished(tmp_path, monkeypatch):
    # the built-in runners set final.json aside themselves; a custom one's failed extension kept the old final
    from warehouse.experiments import report

    (tmp_path / "my_runner.py").write_text(
        "from warehouse.experiments.run_folder import final_summary, write_json_atomic\n"
        "def run(spec, run_dir):\n"
        "    if spec.episodes > 2:\n"
        "        raise RuntimeError('cannot extend')\n"
        "    final = final_summary([100.0] * spec.episodes, algo=spec.algo, layout=spec.layout_key, seed=spec.seed)\n"
        "    write_json_atomic(run_dir / 'final.json', final)\n"
        "    (run_dir / 'progress.csv').write_text('episode,pick_rate\\n1,100\\n2,100\\n')\n"
        "    return final\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    grid = Grid(algos=("fm",), layouts=("ptg/small",), seeds=(0,), episodes=2, runner="my_runner:run")
    assert run_sweep(grid, tmp_path / "out", workers=1, echo=None).ok
    longer = Grid(algos=("fm",), layouts=("ptg/small",), seeds=(0,), episodes=4, runner="my_runner:run")
    assert run_sweep(longer, tmp_path / "out", workers=1, echo=None).summary()["failed"] == 1
    folder = tmp_path / "out/ptg_small/fm/seed_0"
    assert not (folder / "final.json").exists() and (folder / "final.previous.json").exists()
    assert all(r.status != "done" for r in report.build_report([tmp_path / "out"], reps=50).records)


def test_a_policy_plugin_cannot_take_a_learners_name(monkeypatch):
    from warehouse import heuristics
    from warehouse.experiments.run_spec import RunSpec, known_algos
    from warehouse.experiments.runners import learner_runner, resolve_runner

    monkeypatch.setattr(heuristics, "_REGISTRY", dict(heuristics._REGISTRY))
    heuristics.register_policy("iac", "warehouse.heuristics.random_policy:RandomPolicy", paradigms=("gtp",))
    assert known_algos().count("iac") == 1
    assert resolve_runner(RunSpec(algo="iac", layout="gtp/small", seed=0, episodes=1)) is learner_runner


def test_a_rerun_of_runs_on_a_layout_that_is_no_file_is_skipped(tmp_path):
    # the edited-layout check loaded every finished run's layout, and a synthetic run's need be no file
    grid = Grid(algos=("iac",), layouts=("my_toy_world",), seeds=(0,), episodes=3, runner="synthetic")
    assert run_sweep(grid, tmp_path, workers=1, echo=None).ok
    assert run_sweep(grid, tmp_path, workers=1, echo=None).summary()["skipped"] == 1


def test_another_spelling_of_the_same_layout_extends_its_runs(tmp_path, monkeypatch):
    # the runner compared the layout as spelt: ptg/small's runs refused layouts/ptg/small.json
    monkeypatch.chdir(Path(__file__).resolve().parents[1])   # the repository: layouts/ptg/small.json
    out = tmp_path / "out"
    assert run_sweep(Grid(algos=("fm",), layouts=("ptg/small",), seeds=(0,), episodes=1), out, workers=1,
                     echo=None).ok
    longer = Grid(algos=("fm",), layouts=("layouts/ptg/small.json",), seeds=(0,), episodes=2)
    res = run_sweep(longer, out, workers=1, echo=None)
    assert res.summary()["done"] == 1, res.summary_text()


def test_cli_exit_status_and_dry_run(tmp_path, capsys):
    out = tmp_path / "cli"
    args = ["sweep", "--algos", "fm,iac", "--layouts", "ptg/small", "--seeds", "0-1", "--episodes", "5",
            "--out", str(out), "--runner", "synthetic", "--workers", "1"]
    assert main(args + ["--dry-run"]) == 0
    assert capsys.readouterr().out.count("new") == 4
    assert main(args + ["--set", "fail_seeds=[0]"]) == 3
    assert main(args) == 0
    assert "2 done, 2 skipped" in capsys.readouterr().out
    assert main(args + ["--dry-run"]) == 0
    assert capsys.readouterr().out.count("finished") == 4


def test_a_second_sweep_on_the_same_folder_is_refused(tmp_path):
    import fcntl
    tmp_path.mkdir(exist_ok=True)
    with open(tmp_path / ".sweep.lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        with pytest.raises(WarehouseError, match="another sweep"):
            run_sweep(synthetic_grid(), tmp_path, workers=1, echo=None)


def test_resume_after_a_killed_sweep_matches_an_uninterrupted_one(tmp_path):
    out = tmp_path / "killed"
    proc = start_slow_sweep(out, episodes=20, sleep_s=0.1, stdout=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:
            # the same "finished" as the checks after the kill: a runner's final.json can precede the sweep's stamp
            finished = [p for p in out.rglob("final.json") if is_finished(p.parent)]
            # a partial run far from its end: the one beside the first to finish was one episode from its own, and
            # on a loaded machine it finished before the kill (a second of episodes to spare now)
            partial = [p for p in out.rglob("progress.csv")
                       if not (p.parent / "final.json").exists() and 3 <= len(read_progress(p)) <= 10]
            if finished and partial:
                break
            if proc.poll() is not None:
                pytest.fail(f"sweep ended before it could be killed: {proc.stderr.read().decode()}")
            time.sleep(0.01)
        else:
            pytest.fail("sweep made no progress")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    # Finished = final.json says done: the kill may fall between a runner's own final.json and the sweep's
    # "done" stamp on it, and such a run is rerun, not skipped.
    done_before = {p.parent.relative_to(out).as_posix() for p in out.rglob("final.json") if is_finished(p.parent)}
    partial_before = {p.parent.relative_to(out).as_posix(): p.read_text() for p in out.rglob("progress.csv")
                      if not is_finished(p.parent)}
    assert done_before and partial_before

    grid = Grid(algos=("iac",), layouts=("ptg/small",), seeds=(0, 1, 2, 3), episodes=20, runner="synthetic")
    res = run_sweep(grid, out, workers=2, echo=None)
    assert res.ok
    assert {o.key for o in res.outcomes if o.status == "skipped"} == done_before
    assert {o.key for o in res.outcomes if o.status == "done"} == {s.key for s in grid.specs()} - done_before
    for key, text in partial_before.items():   # resumed, not restarted: the old rows are kept as they were
        kept = [ln for ln in text.splitlines(keepends=True) if ln.endswith("\n")]
        assert (out / key / "progress.csv").read_text().startswith("".join(kept))
    ref = tmp_path / "ref"
    assert run_sweep(grid, ref, workers=1, echo=None).ok
    assert folder_results(out) == folder_results(ref)


def test_ray_backend_without_ray_says_how_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)   # makes `import ray` raise ImportError
    with pytest.raises(WarehouseError, match=r"pip install .*\[distributed\]"):
        run_sweep(synthetic_grid(), tmp_path, backend="ray", echo=None)



def test_finished_runs_are_reported_without_starting_a_backend(tmp_path, monkeypatch):
    # each finished run was sent to the backend, which only read its final.json: on Ray a task per run (about
    # 18 s for a small rerun against 3 s locally)
    from warehouse.experiments import sweep

    grid = synthetic_grid()
    first = run_sweep(grid, tmp_path, workers=2, echo=None)
    assert first.ok and first.count("done") == len(grid.specs())
    sent: list[int] = []

    def counting_backend(jobs, *args):
        sent.append(len(jobs))
        return sweep._run_serial(jobs)

    monkeypatch.setattr(sweep, "_run_ray", counting_backend)
    monkeypatch.setattr(sweep, "_run_pool", counting_backend)
    said: list[str] = []
    again = run_sweep(grid, tmp_path, backend="ray", echo=said.append)
    assert again.summary() == {"done": 0, "skipped": len(grid.specs()), "failed": 0, "interrupted": 0}
    assert sent == [] and said[0].endswith("already finished), nothing left to run")
    # one run left unfinished: only it goes to the backend, and every run is reported in the grid's order
    victim = tmp_path / grid.specs()[1].key
    (victim / "final.json").unlink()
    lines: list[str] = []
    mixed = run_sweep(grid, tmp_path, workers=2, echo=lines.append)
    assert sent == [1] and lines[0].endswith("(3 already finished), backend local, 1 worker(s)")
    assert mixed.summary() == {"done": 1, "skipped": len(grid.specs()) - 1, "failed": 0, "interrupted": 0}
    assert [o.key for o in mixed.outcomes] == [s.key for s in grid.specs()]
    assert sum(line.startswith("[") for line in lines) == len(grid.specs())

GTP_TINY = str(Path(__file__).parent / "data" / "layouts" / "valid" / "gtp_tiny.json")
PTG_TINY = str(Path(__file__).parent / "data" / "layouts" / "valid" / "ptg_tiny.json")


def test_heuristic_runs_resume_from_their_partial_episodes(tmp_path):
    grid = Grid(algos=("cta", "random"), layouts=(GTP_TINY,), seeds=(3,), episodes=6)
    ref = run_sweep(grid, tmp_path / "ref", workers=1, echo=None)
    assert ref.ok
    run = tmp_path / "ref" / "gtp_tiny" / "cta" / "seed_3"
    rows = read_progress(run / "progress.csv")
    assert [int(r["episode"]) for r in rows] == [1, 2, 3, 4, 5, 6]
    assert len({r["episode_seed"] for r in rows}) == 6
    final = json.loads((run / "final.json").read_text())
    assert final["pick_rate_final"] == pytest.approx(sum(float(r["pick_rate"]) for r in rows) / 6)
    # Simulate a run killed during episode 4: three rows and a torn fourth, no final.json.
    shutil.copytree(tmp_path / "ref", tmp_path / "cut")
    cut = tmp_path / "cut" / "gtp_tiny" / "cta" / "seed_3"
    lines = (cut / "progress.csv").read_text().splitlines(keepends=True)
    (cut / "progress.csv").write_text("".join(lines[:4]) + lines[4][:7])
    (cut / "final.json").unlink()
    res = run_sweep(grid, tmp_path / "cut", workers=1, echo=None)
    assert res.summary() == {"done": 1, "skipped": 1, "failed": 0, "interrupted": 0}
    assert folder_results(tmp_path / "cut") == folder_results(tmp_path / "ref")


def test_sigterm_stops_the_sweep_cleanly_and_a_rerun_finishes(tmp_path):
    out = tmp_path / "term"
    proc = start_slow_sweep(out, episodes=30, sleep_s=0.03, stdout=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not any(len(read_progress(p)) >= 3 for p in out.rglob("progress.csv")):
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGTERM)          # like `timeout` does: the whole group
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["invocations"][-1]["interrupted"] is True
    assert not list(out.rglob("final.json")) or len(list(out.rglob("final.json"))) < 4
    grid = Grid(algos=("iac",), layouts=("ptg/small",), seeds=(0, 1, 2, 3), episodes=30, runner="synthetic")
    assert run_sweep(grid, out, workers=2, echo=None).ok
    ref = tmp_path / "ref"
    assert run_sweep(grid, ref, workers=1, echo=None).ok
    assert folder_results(out) == folder_results(ref)


@pytest.mark.parametrize("algos, interrupted", [("iac", 2), ("cta,iac", 1)])
def test_a_stopped_sweep_counts_the_learners_that_checkpointed(tmp_path, algos, interrupted):
    # the pool waited for its learners to checkpoint, then reported "0 of 2 runs reported" and no interrupted run;
    # beside a heuristic, whose worker died of its SIGTERM and broke the pool, the learner got a second SIGTERM
    # and stopped without its checkpoint
    pytest.importorskip("torch")
    out = tmp_path / "runs"
    cmd = [sys.executable, "-m", "warehouse", "sweep", "--algos", algos, "--layouts", GTP_TINY, "--seeds",
           "0-1" if algos == "iac" else "0", "--episodes", "20000", "--out", str(out), "--workers", "2",
           "--set", "envs=1", "--set", "tensorboard=false"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (SRC, os.environ.get("PYTHONPATH")) if p)}
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and sum(len(read_progress(p)) >= 2 for p in out.rglob("progress.csv")) < 2:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGTERM)   # the driver alone: it stops its workers, which checkpoint
    stdout, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err.decode()
    summary = json.loads((out / "sweep.json").read_text())["invocations"][-1]["summary"]
    assert summary["interrupted"] == interrupted, (summary, stdout.decode())
    learners = list(out.glob("gtp_tiny/iac/seed_*"))
    assert len(learners) == interrupted
    for run in learners:   # one signal: finished the episodes in flight and saved, not stopped on a second
        assert (run / "checkpoints/latest.pt").is_file()
        assert "signal 2: finishing the episodes in flight" in (run / "log.txt").read_text()


def test_more_episodes_extend_finished_runs_and_fewer_skip_them(tmp_path):
    short = Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(1,), episodes=3)
    long = Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(1,), episodes=5)
    assert run_sweep(short, tmp_path / "ext", workers=1, echo=None).ok
    assert run_sweep(long, tmp_path / "ext", workers=1, echo=None).summary()["done"] == 1
    assert run_sweep(short, tmp_path / "ext", workers=1, echo=None).summary()["skipped"] == 1
    assert run_sweep(long, tmp_path / "ref", workers=1, echo=None).ok
    assert folder_results(tmp_path / "ext") == folder_results(tmp_path / "ref")


def test_learner_runs_through_the_sweep_and_resume_from_their_checkpoint(tmp_path):
    pytest.importorskip("torch")
    grid = Grid(algos=("hiac",), layouts=(GTP_TINY,), seeds=(0,), episodes=2, options={"envs": 1, "tensorboard": False})
    res = run_sweep(grid, tmp_path, workers=1, echo=None)
    assert res.ok, res.summary_text()
    run = tmp_path / "gtp_tiny" / "hiac" / "seed_0"
    assert (run / "checkpoints" / "latest.pt").is_file()
    assert json.loads((run / "config.json").read_text())["threads"] == 1    # the sweep's default
    more = Grid(algos=("hiac",), layouts=(GTP_TINY,), seeds=(0,), episodes=3, options={"envs": 1, "tensorboard": False})
    assert run_sweep(more, tmp_path, workers=1, echo=None).summary()["done"] == 1
    assert [r["episode"] for r in read_progress(run / "progress.csv")] == ["1", "2", "3"]
    assert json.loads((run / "final.json").read_text())["episodes"] == 3
    with pytest.raises(WarehouseError, match="unknown option"):
        Grid(algos=("hiac",), layouts=(GTP_TINY,), seeds=(0,), episodes=2, options={"learning_rate": 1.0})


def test_read_progress_drops_only_a_torn_last_line(tmp_path):
    p = tmp_path / "progress.csv"
    p.write_text("episode,pick_rate,loss\n1,10.0,\n2,11.0,0.5\n3,1")
    assert read_progress(p) == [{"episode": "1", "pick_rate": "10.0", "loss": ""},
                                {"episode": "2", "pick_rate": "11.0", "loss": "0.5"}]
    p.write_text("episode,pick_rate\n1,10.0\n2\n")
    assert read_progress(p) == [{"episode": "1", "pick_rate": "10.0"}]
    assert read_progress(tmp_path / "missing.csv") == []


def test_a_heuristic_run_refuses_to_resume_under_a_different_config(tmp_path):
    grid = Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(0,), episodes=2)
    assert run_sweep(grid, tmp_path, workers=1, echo=None).ok
    (tmp_path / "gtp_tiny/cta/seed_0/final.json").unlink()
    other = Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(0,), episodes=2,
                 options={"env_kwargs": {"max_steps": 50}})
    res = run_sweep(other, tmp_path, workers=1, echo=None)
    assert res.summary()["failed"] == 1 and "different config (options changed)" in res.failed[0].error


def test_a_crashing_worker_fails_only_its_own_run(tmp_path):
    grid = synthetic_grid(algos=("iac",), seeds=(0, 1, 2), episodes=10, options={"crash_seeds": [1], "sleep_s": 0.01})
    res = run_sweep(grid, tmp_path, workers=2, echo=None)
    assert {o.key: o.status for o in res.outcomes} == {
        "ptg_small/iac/seed_0": "done", "ptg_small/iac/seed_1": "failed", "ptg_small/iac/seed_2": "done"}
    assert "worker process died (also when retried alone)" in res.failed[0].error
    assert (tmp_path / "ptg_small/iac/seed_1/error.txt").exists()
    ref = run_sweep(synthetic_grid(algos=("iac",), seeds=(0, 2), episodes=10), tmp_path / "ref", workers=1, echo=None)
    assert ref.ok
    assert {k: v for k, v in folder_results(tmp_path).items() if not k.startswith("ref/")} == \
        folder_results(tmp_path / "ref")


def test_a_heuristic_with_options_on_its_name_is_its_own_row_in_a_folder_safe_folder(tmp_path, capsys):
    # "rollout:candidates=1" is CN move for move; "...=2" tries more: two rows, and no colon in any folder name
    # (Windows refuses one). The comma inside the options does not split the algo list.
    out = tmp_path / "opts"
    args = ["sweep", "--algos", "coordinated,rollout:candidates=2,horizon_s=300", "Rollout:candidates=1",
            "--layouts", PTG_TINY, "--seeds", "0-1", "--episodes", "2", "--out", str(out), "--workers", "1"]
    assert main(args) == 0
    folders = sorted(p.relative_to(out).as_posix() for p in out.glob("*/*/seed_*"))
    assert folders == [f"ptg_tiny/{a}/seed_{s}" for a in ("coordinated", "rollout_candidates=1",
                                                           "rollout_candidates=2,horizon_s=300") for s in (0, 1)]
    spec = json.loads((out / "ptg_tiny" / "rollout_candidates=1" / "seed_0" / "spec.json").read_text())
    assert spec["algo"] == "rollout:candidates=1"
    finals = {a: [json.loads((out / "ptg_tiny" / a / f"seed_{s}" / "final.json").read_text())["pick_rate_final"]
                  for s in (0, 1)] for a in ("coordinated", "rollout_candidates=1", "rollout_candidates=2,horizon_s=300")}
    assert finals["rollout_candidates=1"] == finals["coordinated"]
    assert finals["rollout_candidates=2,horizon_s=300"] != finals["coordinated"]
    capsys.readouterr()
    assert main(["report", str(out)]) == 0
    table = capsys.readouterr().out
    assert "Rollout(candidates=1)" in table and "Rollout(candidates=2,horizon_s=300)" in table


@pytest.mark.parametrize("algos, words", [
    (("rollout:cand=2",), ["'cand'", "candidates"]),
    (("iac:lr=1",), ["--set KEY=VALUE"]),
    (("nosuch:x=1",), ["unknown algo", "nosuch:x=1"]),
])
def test_bad_options_on_a_name_fail_before_any_run(tmp_path, algos, words):
    with pytest.raises(WarehouseError) as err:
        Grid(algos=algos, layouts=(PTG_TINY,), seeds=(0,), episodes=1)
    assert all(w in str(err.value) for w in words), str(err.value)


@pytest.mark.parametrize("layouts, algos, options, words", [
    (("ptg/nosuch",), ("fm",), {}, ["--layouts ptg/nosuch", "nor a shipped layout"]),
    ((GTP_TINY,), ("cta", "fm"), {}, ["fm on", "does not support 'gtp'"]),
    ((GTP_TINY,), ("iac",), {"lr": "abc"}, ["iac on", "lr must be a number", "'abc'"]),
    ((GTP_TINY,), ("hiac",), {"envs": 0}, ["hiac on", "envs must be >= 1"]),
    ((GTP_TINY,), ("cta", "iac"), {"env_kwargs": {"max_steps": 20}}, ["env_kwargs", "learners"]),
])
def test_a_cell_that_would_fail_every_seed_fails_before_any_run(tmp_path, layouts, algos, options, words):
    with pytest.raises(WarehouseError) as err:
        Grid(algos=algos, layouts=layouts, seeds=(0, 1), episodes=1, options=options)
    assert all(w in str(err.value) for w in words), str(err.value)


def test_two_algos_that_would_share_a_folder_are_refused():
    with pytest.raises(WarehouseError, match="share the run folder"):
        synthetic_grid(algos=("fm:w=a b", "fm:w=a_b"))


def test_a_mixed_grids_heuristic_runs_extend_in_a_heuristics_only_sweep(tmp_path):
    # they recorded the learners' --set options, and a heuristics-only rerun was refused both with them
    # ("unknown option(s) envs") and without them ("made with other options ... envs: 2 -> None")
    out = tmp_path / "sw"
    mixed = Grid(algos=("cta", "iac"), layouts=(GTP_TINY,), seeds=(0,), episodes=2,
                 options={"envs": 2})
    assert run_sweep(mixed, out, workers=1, echo=None).ok
    cta = json.loads((out / "gtp_tiny/cta/seed_0/spec.json").read_text())
    iac = json.loads((out / "gtp_tiny/iac/seed_0/spec.json").read_text())
    assert cta["options"] == {} and iac["options"] == {"envs": 2}   # what each runner reads
    longer = Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(0,), episodes=3)
    res = run_sweep(longer, out, workers=1, echo=None)
    assert res.ok and res.summary()["done"] == 1
    # a folder from before, whose heuristic spec and config hold the learner's option too, is still this grid's:
    # skipped when finished, and extended (through the runner's own config check) when asked for more
    for name in ("spec.json", "config.json"):
        path = out / "gtp_tiny/cta/seed_0" / name
        path.write_text(json.dumps({**json.loads(path.read_text()), "options": {"envs": 2}}))
    assert run_sweep(longer, out, workers=1, echo=None).summary()["skipped"] == 1
    longest = Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(0,), episodes=4)
    res = run_sweep(longest, out, workers=1, echo=None)
    assert res.ok and res.summary()["done"] == 1, res.summary_text()


def test_a_rerun_after_the_layout_file_was_edited_is_refused(tmp_path):
    # resizing a fleet by editing the layout and rerunning the sweep skipped the finished run with its old figures
    layout = tmp_path / "mine.json"
    data = json.loads(Path(PTG_TINY).read_text())
    layout.write_text(json.dumps(data))
    if "orders" in data and isinstance(data["orders"], str):   # keep a relative orders path resolvable
        shutil.copytree(Path(PTG_TINY).parent / Path(data["orders"]).parent, tmp_path / Path(data["orders"]).parent)
    out = tmp_path / "sw"
    grid = Grid(algos=("fm",), layouts=(str(layout),), seeds=(0,), episodes=2)
    assert run_sweep(grid, out, workers=1, echo=None).ok
    data["workers"]["agv"]["count"] += 1
    layout.write_text(json.dumps(data))
    with pytest.raises(WarehouseError, match=rf"mine/fm/seed_0 \(the layout {re.escape(str(layout))} changed since"):
        run_sweep(Grid(algos=("fm",), layouts=(str(layout),), seeds=(0,), episodes=2), out, workers=1, echo=None)


def test_a_renamed_layout_keeps_its_finished_runs_and_an_older_record_compares_the_source_hash(tmp_path):
    # a rename or a reworded description refused every finished run on the layout, though the simulator reads neither
    layout = tmp_path / "mine.json"
    data = json.loads(Path(GTP_TINY).read_text())
    layout.write_text(json.dumps(data))
    out = tmp_path / "sw"
    grid = Grid(algos=("cta",), layouts=(str(layout),), seeds=(0,), episodes=2)
    assert run_sweep(grid, out, workers=1, echo=None).ok
    layout.write_text(json.dumps({**data, "name": "renamed", "description": "reworded"}))
    assert run_sweep(grid, out, workers=1, echo=None).summary()["skipped"] == 1
    longer = Grid(algos=("cta",), layouts=(str(layout),), seeds=(0,), episodes=3)   # its runner's resume check too
    res = run_sweep(longer, out, workers=1, echo=None)
    assert res.ok and res.summary()["done"] == 1, res.summary_text()
    # a folder from before the behaviour hash was recorded: its source hash covers the name, so a rename refuses
    config = out / "mine/cta/seed_0/config.json"
    config.write_text(json.dumps({k: v for k, v in json.loads(config.read_text()).items() if k != "behaviour_hash"}))
    layout.write_text(json.dumps({**data, "name": "renamed-again", "description": "reworded"}))
    with pytest.raises(WarehouseError, match=r"mine/cta/seed_0 \(the layout .* changed since"):
        run_sweep(longer, out, workers=1, echo=None)


def test_two_layout_files_with_one_name_are_refused_before_any_run(tmp_path):
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        shutil.copy(GTP_TINY, tmp_path / folder / "wh.json")
    with pytest.raises(WarehouseError, match=r"would share the run folder 'wh' \(named by the file\)"):
        Grid(algos=("cta",), layouts=(str(tmp_path / "a/wh.json"), str(tmp_path / "b/wh.json")), seeds=(0,), episodes=1)
    with pytest.raises(WarehouseError, match="would share the run folder 'gtp_small'"):
        Grid(algos=("cta",), layouts=("gtp/small", "gtp_small"), seeds=(0,), episodes=1)   # one file twice


@pytest.mark.parametrize("env_kwargs, words", [
    ({"agv_count": 6}, r"env_kwargs on .*unknown GTP parameter\(s\): \['agv_count'\]"),   # failed every seed
    ("{n_agvs:6}", r"env_kwargs must be a JSON object"),   # a quoting slip: was a TypeError inside each run
])
def test_bad_env_kwargs_fail_before_any_run(tmp_path, env_kwargs, words):
    with pytest.raises(WarehouseError, match=words):
        Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(0, 1), episodes=1, options={"env_kwargs": env_kwargs})


def test_a_rerun_with_other_options_is_refused_before_anything_is_rewritten(tmp_path):
    out = tmp_path / "sw"
    first = Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(0,), episodes=2)
    assert run_sweep(first, out, workers=1, echo=None).ok
    spec_file = out / "gtp_tiny" / "cta" / "seed_0" / "spec.json"
    before = spec_file.read_text()
    other = Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(0,), episodes=2,
                 options={"env_kwargs": {"max_steps": 20}})
    # the finished run would have been skipped and its old figures reported as the new options'
    with pytest.raises(WarehouseError, match=r"made with other options or another layout: gtp_tiny/cta/seed_0 "
                                             r"\(env_kwargs: None -> "):
        run_sweep(other, out, workers=1, echo=None)
    assert spec_file.read_text() == before
    longer = Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(0,), episodes=3)   # more episodes extend it
    assert run_sweep(longer, out, workers=1, echo=None).ok


@pytest.mark.parametrize("damage", [b"\xff\xfe not utf-8", b"[1]", b'{"format": 1, "invoc'])
def test_damaged_run_files_are_read_as_missing_and_a_damaged_manifest_is_kept_aside(tmp_path, damage):
    # a non-UTF-8 final.json was a UnicodeDecodeError, "[1]" an AttributeError, and a torn sweep.json was
    # replaced with its earlier invocations lost
    out = tmp_path / "sw"
    grid = synthetic_grid(seeds=(0,), algos=("iac",))
    assert run_sweep(grid, out, workers=1, echo=None).ok
    final = out / "ptg_small/iac/seed_0/final.json"
    final.write_bytes(damage)
    (out / "sweep.json").write_bytes(damage)
    res = run_sweep(grid, out, workers=1, echo=None)   # the run is rerun (resumed), not a traceback
    assert res.ok and json.loads(final.read_text())["status"] == "done"
    kept = list(out.glob("sweep.json.damaged-*"))
    assert len(kept) == 1 and kept[0].read_bytes() == damage
    assert len(json.loads((out / "sweep.json").read_text())["invocations"]) == 1


def test_a_policy_plugin_is_sweepable_in_worker_processes(tmp_path, monkeypatch, capsys):
    # a register_policy call is not seen by the pool's spawned workers, and the grid refused any name but the
    # built-in heuristics; a plugin (entry-point group warehouse.policies) is read by every process
    import importlib

    from warehouse import heuristics

    plugins = tmp_path / "plugins"
    (plugins / "mine_policy-0.1.dist-info").mkdir(parents=True)
    (plugins / "mine_policy-0.1.dist-info" / "METADATA").write_text("Metadata-Version: 2.1\nName: mine-policy\n"
                                                                    "Version: 0.1\n")
    (plugins / "mine_policy-0.1.dist-info" / "entry_points.txt").write_text(   # a broken one first: skipped
        f"[{heuristics.ENTRY_POINT_GROUP}]\nbroken = mine_policy:Unnamed\nmine = mine_policy:NoNoopRandom\n")
    (plugins / "mine_policy.py").write_text(
        "from warehouse.heuristics.random_policy import RandomPolicy\n\n\n"
        "class NoNoopRandom(RandomPolicy):\n    paradigms = ('gtp',)\n\n"
        "    def __init__(self):\n        super().__init__(include_noop=False)\n\n\n"
        "class Unnamed(RandomPolicy):\n    pass\n")
    monkeypatch.syspath_prepend(str(plugins))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(plugins), os.environ.get("PYTHONPATH", "")]))
    importlib.invalidate_caches()
    monkeypatch.setattr(heuristics, "_plugins_loaded", False)
    monkeypatch.setattr(heuristics, "_REGISTRY", dict(heuristics._REGISTRY))
    assert "broken" not in heuristics.policy_names() and "mine" in heuristics.policy_names()
    assert "policy plugin 'broken' (mine_policy:Unnamed) skipped" in capsys.readouterr().err
    grid = Grid(algos=("mine", "random"), layouts=(GTP_TINY,), seeds=(0, 1), episodes=2)
    res = run_sweep(grid, tmp_path / "out", workers=2, echo=None)
    assert res.summary() == {"done": 4, "skipped": 0, "failed": 0, "interrupted": 0}, res.summary_text()
    mine, rand = (folder_results(tmp_path / "out" / f"gtp_tiny/{a}") for a in ("mine", "random"))
    assert mine and mine != rand   # its own moves, not the random policy's
