"""benchmarks/plot_train_curves.py --sooner: the seed-by-seed test read from run folders, and its refusals."""
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EPISODES = 10


def make_run(folder: Path, algo: str, seed: int, reaches_at: int) -> Path:
    """A run whose pick rate is 0 until episode ``reaches_at`` and 1 from there on."""
    folder.mkdir(parents=True)
    (folder / "config.json").write_text(json.dumps({"algo": algo, "seed": seed}))
    rates = [0.0] * (reaches_at - 1) + [1.0] * (EPISODES - reaches_at + 1)
    (folder / "progress.csv").write_text("episode,pick_rate\n" + "".join(f"{i + 1},{r}\n" for i, r in enumerate(rates)))
    (folder / "final.json").write_text("{}")
    return folder


def plot(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    runs = [make_run(tmp_path / "fast" / f"seed_{s}", "hseac", s, e) for s, e in enumerate((2, 3, 4))]
    runs += [make_run(tmp_path / "slow" / f"seed_{s}", "iac", s, e) for s, e in enumerate((5, 6, 7))]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, str(ROOT / "benchmarks" / "plot_train_curves.py"), *map(str, runs),
                           "--smooth", "1", *args], capture_output=True, text=True, env=env, cwd=tmp_path)


def test_sooner_reads_each_runs_first_episode_and_counts_the_exact_p(tmp_path):
    done = plot(tmp_path, "--sooner", "hseac:iac@0.5", "--sooner-levels", "0.5,2")
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "hseac: s0:2, s1:3, s2:4 (median 3)" in out
    assert "iac: s0:5, s1:6, s2:7 (median 6)" in out
    assert "hseac first in 9 of 9 run pairs; one-sided exact Mann-Whitney p 0.050" in out
    # a level no run reaches: every run ties at "never", so the test says nothing (p 1)
    scan = [" ".join(line.split()) for line in out.splitlines()]
    assert "# 0.50 3 / 6 9 of 9 p 0.050" in scan
    assert "# 2.00 11 / 11 4.5 of 9 p 1.000" in scan


def test_sooner_defaults_to_the_slow_learners_final(tmp_path):
    out = plot(tmp_path, "--sooner", "hseac:iac").stdout
    # iac's final (mean of the last 50 episodes, here all 10) is 0.5: the smoothed=raw curves cross it at 1
    assert "reaches 0.50 (iac final)" in out


def test_sooner_refuses_what_it_cannot_test(tmp_path):
    unknown = plot(tmp_path, "--sooner", "hseac:snac")
    assert unknown.returncode != 0 and "no runs of 'snac'; the runs hold hseac, iac" in unknown.stderr
    bad = plot(tmp_path / "b", "--sooner", "hseac:iac@6x5")
    assert bad.returncode != 0 and "give pick rates separated by commas" in bad.stderr


def test_reach_levels_list_each_mean_curves_first_episode_at_each_level(tmp_path):
    done = plot(tmp_path, "--reach-levels", "0.3,0.5,2")
    assert done.returncode == 0, done.stderr
    rows = {line.split()[0]: line.split()[1:] for line in done.stdout.splitlines()[-3:]}
    # mean over seeds of 0/1 steps: hseac is 1/3 at episode 2, 2/3 at 3; iac 1/3 at 5, 2/3 at 6; neither reaches 2
    assert rows == {"level": ["0.3", "0.5", "2"], "iac": ["5", "6", "never"], "hseac": ["2", "3", "never"]}
    bad = plot(tmp_path / "b", "--reach-levels", "60;62")
    assert bad.returncode != 0 and "--reach-levels" in bad.stderr
