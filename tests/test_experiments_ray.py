"""Sweeps on a real local Ray instance (loopback only) agree with the process pool."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from warehouse.experiments.runners import read_progress
from warehouse.experiments.sweep import Grid, run_sweep

ray = pytest.importorskip("ray", reason="ray is an optional extra: pip install '.[distributed]'")


@pytest.fixture(scope="module")
def local_ray():
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False,
             _node_ip_address="127.0.0.1", configure_logging=False)
    try:
        yield
    finally:
        ray.shutdown()


def _finals(out):
    """run key -> (pick_rate_final, per-episode pick rates)."""
    return {p.parent.relative_to(out).as_posix(): (json.loads(p.read_text())["pick_rate_final"],
                                                   [r["pick_rate"] for r in read_progress(p.parent / "progress.csv")])
            for p in out.rglob("final.json")}


GTP_TINY = str(Path(__file__).parent / "data" / "layouts" / "valid" / "gtp_tiny.json")


def test_ray_and_pool_give_the_same_metrics_and_failures_stay_local(local_ray, tmp_path):
    # A real cheap runner: the CTA heuristic on the tiny GTP layout, 3 episodes per seed.
    grid = Grid(algos=("cta",), layouts=(GTP_TINY,), seeds=(0, 1), episodes=3)
    on_ray = run_sweep(grid, tmp_path / "ray", backend="ray", echo=None)
    in_pool = run_sweep(grid, tmp_path / "pool", workers=2, echo=None)
    assert on_ray.summary() == in_pool.summary() == {"done": 2, "skipped": 0, "failed": 0, "interrupted": 0}
    assert _finals(tmp_path / "ray") == _finals(tmp_path / "pool") and len(_finals(tmp_path / "ray")) == 2
    assert ray.is_initialized()   # a connection the caller made is left to the caller

    again = run_sweep(grid, tmp_path / "ray", backend="ray", echo=None)
    assert again.summary() == {"done": 0, "skipped": 2, "failed": 0, "interrupted": 0}

    bad = Grid(algos=("iac",), layouts=("gtp_small",), seeds=(0, 1), episodes=8, runner="synthetic",
               options={"fail_seeds": [1]})
    res = run_sweep(bad, tmp_path / "bad", backend="ray", echo=None)
    assert res.summary() == {"done": 1, "skipped": 0, "failed": 1, "interrupted": 0}
    assert "synthetic failure" in (tmp_path / "bad/gtp_small/iac/seed_1/error.txt").read_text()
