"""K envs in lockstep for the trainer, stepped in this process or in worker processes.

Unlike ``warehouse.envs.vector.VectorEnv`` (every env every call, autoreset,
seeds ``seed + i``), the trainer needs to step a *subset* of its envs (an env
whose episode ended waits for the others: checkpoints happen where no episode
is in flight) and to seed every episode itself. With ``workers > 0`` the envs
are split into contiguous chunks, one per forked worker process; observations,
masks, rewards and manager observations are written into shared memory, and
the pipes carry only actions and small replies. Results are identical to
in-process stepping (each env is deterministic given its seed and actions).
"""

from __future__ import annotations

import mmap
import multiprocessing as mp
import signal
import traceback
import weakref
from typing import Any, Callable

import numpy as np

from warehouse.envs.api import episode_truncated
from warehouse.envs.gtp.batch import GtpEnvBatch
from warehouse.envs.vector import close_inherited, close_workers
from warehouse.errors import WarehouseError


class _Arrays:
    """Stacked per-env arrays, optionally in shared memory (visible to forked workers)."""

    def __init__(self, spec, n_envs: int, shared: bool):
        layout: list[tuple[str, tuple[int, ...], Any]] = []
        for k in spec.kinds:
            n = spec.n_agents[k]
            layout += [(f"obs/{k}", (n_envs, n, spec.obs_dim[k]), np.float32),
                       (f"mask/{k}", (n_envs, n, spec.n_actions[k]), np.bool_),
                       (f"deciding/{k}", (n_envs, n), np.bool_),
                       (f"reward/{k}", (n_envs, n), np.float32)]
        layout += [("manager_obs", (n_envs, spec.manager_obs_dim), np.float32),
                   ("done", (n_envs,), np.bool_), ("truncated", (n_envs,), np.bool_),
                   ("pick_rate", (n_envs,), np.float64)]
        sizes = [int(np.prod(s)) * np.dtype(d).itemsize for _, s, d in layout]
        offsets = np.concatenate([[0], np.cumsum([(s + 63) // 64 * 64 for s in sizes])]).astype(int)
        total = max(int(offsets[-1]), 64)
        self._buf = mmap.mmap(-1, total) if shared else bytearray(total)
        self.a: dict[str, np.ndarray] = {}
        for (name, shape, dtype), off in zip(layout, offsets[:-1]):
            self.a[name] = np.frombuffer(self._buf, dtype=dtype, count=int(np.prod(shape)),
                                         offset=int(off)).reshape(shape)

    def put(self, e: int, batch, kinds) -> None:
        a = self.a
        for k in kinds:
            a[f"obs/{k}"][e] = batch.obs[k]
            a[f"mask/{k}"][e] = batch.mask[k] != 0
            a[f"deciding/{k}"][e] = batch.deciding[k]
            a[f"reward/{k}"][e] = batch.reward[k]
        a["done"][e] = bool(batch.done)
        a["truncated"][e] = episode_truncated(batch)


class _Chunk:
    """The envs of one worker (or all of them, in-process) and the code that steps them."""

    def __init__(self, envs: list, first: int, arrays: _Arrays, kinds, manager_obs: bool):
        self.envs, self.first, self.arrays, self.kinds, self.manager_obs = envs, first, arrays, kinds, manager_obs
        self.rows = slice(first, first + len(envs))
        # C++ GTP envs step together in one call that writes into the arrays (same episodes, less Python).
        self.batch = (GtpEnvBatch(envs, {name: a[self.rows] for name, a in arrays.a.items()}, manager_obs)
                      if GtpEnvBatch.supports(envs) else None)

    def _after(self, e: int, env, batch) -> None:
        self.arrays.put(e, batch, self.kinds)
        if batch.done:
            self.arrays.a["pick_rate"][e] = float(env.pick_rate())
        if self.manager_obs:   # at an episode's end too: a time-limit bootstrap reads the manager's last view
            self.arrays.a["manager_obs"][e] = env.manager_obs()

    def reset(self, seeds: dict[int, int]) -> None:
        for e, seed in seeds.items():
            env = self.envs[e - self.first]
            self._after(e, env, env.reset(seed=seed))

    def step(self, actions: dict[str, np.ndarray], active: np.ndarray) -> None:
        if self.batch is not None:
            a = self.arrays.a
            self.batch.step({k: actions[k][self.rows] for k in self.kinds}, active[self.rows],
                            a["done"][self.rows], a["pick_rate"][self.rows])
            a["truncated"][self.rows] = a["done"][self.rows]   # a GTP episode ends only at its step cap
            return
        for j, env in enumerate(self.envs):
            e = self.first + j
            if active[e]:
                self._after(e, env, env.step({k: actions[k][e] for k in self.kinds}))


def _worker(conn, chunk_fn: Callable[[], _Chunk], parent_ends: list) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)    # the parent handles signals and closes us
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    close_inherited(parent_ends)
    try:
        chunk = chunk_fn()
        conn.send(("ok", None))
        while True:
            cmd, arg = conn.recv()
            if cmd == "step":
                chunk.step(*arg)
            elif cmd == "reset":
                chunk.reset(arg)
            elif cmd == "close":
                conn.send(("ok", None))
                break
            conn.send(("ok", None))
    except EOFError:
        pass
    except Exception:
        try:
            conn.send(("error", traceback.format_exc()))
        except Exception:
            pass
    finally:
        conn.close()


class EnvPool:
    def __init__(self, factory: Callable[[], Any], n_envs: int, spec_of: Callable[[Any], Any], *,
                 workers: int = 0, manager_obs: bool = False):
        self.n_envs = n_envs
        self.first_env = factory()              # also gives the spec (and layout info) to the parent
        self.spec = spec_of(self.first_env)
        kinds = self.spec.kinds
        self.workers = max(0, min(int(workers), n_envs))
        self.arrays = _Arrays(self.spec, n_envs, shared=self.workers > 0)
        self.a = self.arrays.a
        self._conns: list = []
        self._procs: list = []
        self._chunks: list[_Chunk] = []
        if self.workers == 0:
            envs = [self.first_env] + [factory() for _ in range(n_envs - 1)]
            self._chunks = [_Chunk(envs, 0, self.arrays, kinds, manager_obs)]
            return
        ctx = mp.get_context("fork")
        bounds = np.linspace(0, n_envs, self.workers + 1).round().astype(int)
        for w in range(self.workers):
            lo, hi = int(bounds[w]), int(bounds[w + 1])

            def chunk_fn(lo=lo, hi=hi):
                return _Chunk([factory() for _ in range(lo, hi)], lo, self.arrays, kinds, manager_obs)

            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_worker, args=(child, chunk_fn, [parent, *self._conns]), daemon=True)
            proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)
        # The workers ignore SIGTERM (the parent handles signals), so multiprocessing's exit hook, which
        # terminates daemonic children and then joins them, would wait forever for a pool nobody closed.
        # A finalizer runs before that hook and sends them "close".
        self._finalizer = weakref.finalize(self, close_workers, list(self._conns), list(self._procs))
        try:
            self._wait()
        except BaseException:
            self.close()
            raise

    def _wait(self) -> None:
        for i, conn in enumerate(self._conns):
            try:
                status, value = conn.recv()
            except EOFError:
                raise WarehouseError(f"env worker {i} died") from None
            if status == "error":
                raise WarehouseError(f"env worker {i} failed:\n{value}")

    def reset(self, seeds: dict[int, int]) -> None:
        """Reset env e with seeds[e] for every e given."""
        if not self._conns:
            self._chunks[0].reset(seeds)
            return
        bounds = np.linspace(0, self.n_envs, self.workers + 1).round().astype(int)
        for w, conn in enumerate(self._conns):
            conn.send(("reset", {e: s for e, s in seeds.items() if bounds[w] <= e < bounds[w + 1]}))
        self._wait()

    def step(self, actions: dict[str, np.ndarray], active: np.ndarray) -> None:
        """Step the active envs; results land in ``self.a`` (obs/…, done, truncated, pick_rate, manager_obs)."""
        if not self._conns:
            self._chunks[0].step(actions, active)
            return
        for conn in self._conns:
            conn.send(("step", (actions, active)))
        self._wait()

    def local_envs(self) -> list:
        """The env objects, for code that reads their state (an expert policy); only without workers."""
        if self._conns:
            raise WarehouseError("the envs live in worker processes; read their state with env_workers=0")
        return self._chunks[0].envs

    def close(self) -> None:
        if self._conns:
            self._finalizer()   # runs close_workers once, however often close is called
        self._conns, self._procs = [], []
