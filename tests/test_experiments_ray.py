"""Sweeps on a real local Ray instance (loopback only) agree with the process pool."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from warehouse.run_files import read_progress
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


def test_relative_out_and_layout_paths_are_the_drivers_on_ray(local_ray, tmp_path, monkeypatch):
    # a Ray worker starts in the folder its cluster started in: a relative --out went there, and a relative
    # layout path was not found (every run failed) though the driver's checks had found it
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "wh.json").write_text(Path(GTP_TINY).read_text())
    monkeypatch.chdir(tmp_path)
    grid = Grid(algos=("cta",), layouts=("mine/wh.json",), seeds=(0,), episodes=2)
    res = run_sweep(grid, "rel", backend="ray", echo=None)
    assert res.summary()["done"] == 1, res.summary_text()
    assert (tmp_path / "rel/wh/cta/seed_0/final.json").is_file()


def test_an_unreachable_or_missing_ray_cluster_is_one_clear_error(monkeypatch):
    # ray.init retried an address with nothing behind it for minutes; a missing cluster was a 27-line traceback
    import socket

    from warehouse.errors import WarehouseError
    from warehouse.experiments import sweep

    with socket.socket() as probe:   # a port nothing listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]

    class NoCluster:
        def init(self, **kwargs):
            raise ConnectionError("Could not find any running Ray instance. Please specify the one to connect to")

    with pytest.raises(WarehouseError, match=rf"--ray-address 127.0.0.1:{port}: cannot reach a Ray cluster there"):
        sweep._connect_ray(NoCluster(), f"127.0.0.1:{port}")
    with pytest.raises(WarehouseError, match=r"--ray-address auto: Could not find any running Ray instance.*"
                                             r"ray start --head"):
        sweep._connect_ray(NoCluster(), "auto")
