"""benchmarks/results/compact_runs.sh: the small files of run folders copied, learner CSVs cut, sweep.json merged."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "compact_runs.sh"


def write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def compact(src: Path, dst: Path, tmp_path: Path) -> subprocess.CompletedProcess:
    # the script calls python3: put this interpreter first on PATH under that name
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir(exist_ok=True)
    link = bin_dir / "python3"
    if not link.exists():
        link.symlink_to(sys.executable)
    env = {"PATH": f"{bin_dir}:/usr/bin:/bin"}
    return subprocess.run(["sh", str(SCRIPT), str(src), str(dst)], capture_output=True, text=True, env=env, check=True)


def test_runs_are_copied_small_and_sweeps_merge_with_what_an_earlier_copy_kept(tmp_path):
    src, dst = tmp_path / "results" / "learn_x", tmp_path / "kept" / "learn_x"
    run = src / "ptg_medium" / "hseac" / "seed_0"
    write(run / "progress.csv", "episode,env_steps,pick_rate,loss,entropy,manager_entropy,steps_per_s\r\n"
                                "1,100,1200.5,0.3,1.1,0.9,500\r\n2,200,1210.0,0.2,1.0,0.8,510\r\n")
    write(run / "config.json", '{"algo": "hseac"}\n')
    write(run / "final.json", '{"pick_rate_final": 1205.2}\n')
    write(run / "checkpoints" / "latest.pt", "weights")
    write(run / "checkpoints" / "config.json", "{}")
    write(run / "tb" / "events.out", "tensorboard")
    flat = src / "ptg_medium" / "iac" / "seed_0"   # an IAC run: no manager, so no manager_entropy column
    write(flat / "progress.csv", "episode,env_steps,pick_rate,entropy\n1,100,1100.0,1.2\n")
    heuristic = src / "heuristics" / "fm"
    write(heuristic / "progress.csv", "episode,pick_rate\n1,1220.0\n")   # no entropy column: kept whole
    # an earlier copy kept a sweep whose own run folder is gone since
    write(dst / "sweep.json", json.dumps({"invocations": ["sweep A"], "runs": ["old/run"], "layout": "old"}))
    write(src / "sweep.json", json.dumps({"invocations": ["sweep A", "sweep B"], "runs": ["old/run", "new/run"],
                                          "layout": "new"}))
    compact(src, dst, tmp_path)

    kept = dst / "ptg_medium" / "hseac" / "seed_0"
    assert sorted(p.name for p in kept.iterdir()) == ["config.json", "final.json", "progress.csv"]
    assert (kept / "progress.csv").read_text() == ("episode,env_steps,pick_rate,entropy,manager_entropy\n"
                                                   "1,100,1200.5,1.1,0.9\n2,200,1210.0,1.0,0.8\n")
    assert (dst / "ptg_medium" / "iac" / "seed_0" / "progress.csv").read_text() == (
        "episode,env_steps,pick_rate,entropy,\n1,100,1100.0,1.2,\n")   # the manager column stays, empty
    assert (dst / "heuristics" / "fm" / "progress.csv").read_text() == "episode,pick_rate\n1,1220.0\n"
    sweep = json.loads((dst / "sweep.json").read_text())
    assert sweep == {"invocations": ["sweep A", "sweep B"], "runs": ["old/run", "new/run"], "layout": "new"}

    # a second copy after the source lost a run keeps what was copied, and merges the sweep once more without repeats
    shutil.rmtree(src / "ptg_medium" / "iac")
    write(src / "sweep.json", json.dumps({"invocations": ["sweep C"], "runs": ["newer/run"]}))
    compact(src, dst, tmp_path)
    assert (dst / "ptg_medium" / "iac" / "seed_0" / "progress.csv").exists()
    sweep = json.loads((dst / "sweep.json").read_text())
    assert sweep["invocations"] == ["sweep A", "sweep B", "sweep C"]
    assert sweep["runs"] == ["old/run", "new/run", "newer/run"]


def test_a_missing_source_copies_nothing_and_says_so(tmp_path):
    out = compact(tmp_path / "nowhere", tmp_path / "kept", tmp_path)
    assert "no such folder, nothing copied" in out.stderr and not (tmp_path / "kept").exists()
