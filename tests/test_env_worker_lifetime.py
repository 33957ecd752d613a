"""Env worker processes end with their parent: when it exits without closing them, and when it is killed."""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
GTP_TINY = REPO / "tests" / "data" / "layouts" / "valid" / "gtp_tiny.json"
POOLS = {
    # the trainer's pool: its workers ignore SIGTERM, so only "close" or EOF on their pipe ends them
    "trainer": ("from warehouse.envs.registry import make_env; from warehouse.learn.envpool import EnvPool; "
                "from warehouse.learn.model import EnvSpec; "
                f"pool = EnvPool(lambda: make_env({str(GTP_TINY)!r}), 3, EnvSpec.of, workers=3); procs = pool._procs"),
    "vector": ("from warehouse.envs.registry import make_vector; "
               f"pool = make_vector({str(GTP_TINY)!r}, 3, workers='subprocess'); procs = pool._procs"),
}


def python(code: str, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.run([sys.executable, "-c", code], env=env, cwd=REPO, capture_output=True, text=True,
                          timeout=timeout)


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as fh:   # a zombie waiting for its reaper counts as gone
        return fh.read().rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.parametrize("pool", POOLS)
def test_a_process_that_never_closes_its_env_workers_still_exits(pool):
    # multiprocessing's exit hook terminates daemonic children and then joins them; the trainer's
    # workers ignore SIGTERM, so an unclosed pool used to hang the interpreter's exit forever
    done = python(POOLS[pool] + "; print('started')")
    assert done.returncode == 0 and "started" in done.stdout, done.stderr


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads worker states from /proc (Linux)")
@pytest.mark.parametrize("pool", POOLS)
def test_env_workers_exit_when_their_parent_is_killed(pool):
    # each worker used to inherit the parent's end of its own pipe and of the workers' forked before
    # it, so after a SIGKILL of the parent no recv() saw EOF and the orphans waited forever
    done = python(POOLS[pool] + "; import os, signal; print(*[p.pid for p in procs], flush=True); "
                  "os.kill(os.getpid(), signal.SIGKILL)")
    pids = [int(p) for p in done.stdout.split()]
    assert done.returncode == -9 and len(pids) == 3, done.stderr
    deadline = time.monotonic() + 30
    while any(alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = [p for p in pids if alive(p)]
    for p in left:
        os.kill(p, 9)
    assert left == []
