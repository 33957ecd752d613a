"""N copies of an ArrayEnv stepped in lockstep: in this process or in worker processes.

    venv = VectorEnv(functools.partial(make_env, "gtp/small"), 8, workers="subprocess")
    batch = venv.reset(seed=0)                 # env i is seeded seed + i
    batch = venv.step({"agv": a_agv, "picker": a_picker})   # arrays [N, n_kind]

Arrays gain a leading env axis: ``obs[kind]`` [N, n_kind, obs_dim], ``mask[kind]``
[N, n_kind, n_actions] (int8), ``reward[kind]`` / ``deciding[kind]`` [N, n_kind],
``done`` [N]. With ``autoreset=True`` (default) an env whose episode ended is reset
at once (continuing its own generator, so runs stay reproducible): its ``reward``
is the final step's, its ``obs``/``mask``/``deciding`` are the new episode's, and
``info[i]["final"]`` holds the ended episode's info (``episode`` stats included).
In-process and subprocess workers give identical results for the same seeds.
``make_fn`` must be picklable for subprocess workers (a top-level function or a
``functools.partial`` of one).
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class VecBatch:
    obs: dict[str, np.ndarray]
    mask: dict[str, np.ndarray]
    reward: dict[str, np.ndarray]
    deciding: dict[str, np.ndarray]
    done: np.ndarray
    elapsed_s: np.ndarray
    info: list[dict[str, Any]] = field(default_factory=list)


def _spec(env) -> dict[str, Any]:
    return {
        "kinds": tuple(env.kinds), "n_agents": dict(env.n_agents), "obs_dim": dict(env.obs_dim),
        "n_actions": dict(env.n_actions), "n_zones": env.n_zones,
        "action_zone": {k: np.asarray(v) for k, v in env.action_zone.items()},
        "manager_obs_dim": env.manager_obs_dim, "state_dim": getattr(env, "state_dim", None),
    }


def _step_one(env, actions, autoreset: bool):
    batch = env.step(actions)
    if batch.done and autoreset:
        final = dict(batch.info)
        new = env.reset(None)
        batch.obs, batch.mask, batch.deciding = new.obs, new.mask, new.deciding
        batch.info = {"final": final}
    return batch


def close_inherited(parent_ends: list) -> None:
    """In a forked worker: close the parent's ends of this worker's pipe and of the pipes of the workers
    forked before it. Held open here, they would keep a worker's recv() from ever seeing EOF when the
    parent dies (a SIGKILL, an out-of-memory kill), and the orphaned workers would wait forever."""
    for end in parent_ends:
        end.close()


def _worker(conn, make_fn, autoreset: bool, parent_ends: list) -> None:
    close_inherited(parent_ends)
    env = None
    try:
        env = make_fn()
        while True:
            cmd, arg = conn.recv()
            if cmd == "close":
                conn.send(("ok", None))
                break
            try:
                conn.send(("ok", _answer(env, cmd, arg, autoreset)))
            except (EOFError, OSError, KeyboardInterrupt):
                raise
            except Exception as exc:  # noqa: BLE001 - a refused action: report it and keep serving
                _send_error(conn, exc)
    except (EOFError, OSError, KeyboardInterrupt):
        pass
    except Exception as exc:  # noqa: BLE001 - make_fn failed: report it instead of dying silently
        _send_error(conn, exc)
    finally:
        conn.close()


def _answer(env, cmd: str, arg: Any, autoreset: bool) -> Any:
    if cmd == "step":
        return _step_one(env, arg, autoreset)
    if cmd == "reset":
        return env.reset(arg)
    if cmd == "call":
        return getattr(env, arg)()
    if cmd == "spec":
        return _spec(env)
    raise ValueError(f"unknown vector env command {cmd!r}")


def _send_error(conn, exc: Exception) -> None:
    try:
        conn.send(("error", exc))
    except TypeError:   # the exception does not pickle: its text still tells what went wrong
        conn.send(("error", RuntimeError(f"{type(exc).__name__}: {exc}")))
    except (OSError, EOFError):  # the parent is gone
        pass


def close_workers(conns: list, procs: list) -> None:
    """Ask each pipe worker to close, then reap it (terminated if it hangs); a worker
    that already died is skipped."""
    for conn in conns:
        try:
            conn.send(("close", None))
            conn.recv()
        except (EOFError, BrokenPipeError, OSError):
            pass
        conn.close()
    for proc in procs:
        proc.join(timeout=5)
        if proc.is_alive():
            proc.terminate()
            proc.join(timeout=1)
        if proc.is_alive():  # a worker that ignores SIGTERM (the trainer's do) and hangs
            proc.kill()
            proc.join()


def _in_env(index: int, exc: Exception) -> Exception:
    """``exc`` with the env it came from: a ValueError (a refused action) gets ``env I:`` in front."""
    named = ValueError(f"env {index}: {exc}") if type(exc) is ValueError else exc
    named.env_index = index
    return named


class VectorEnv:
    def __init__(self, make_fn: Callable[[], Any], num_envs: int, *, workers: str = "inproc",
                 autoreset: bool = True, start_method: str | None = None):
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if workers not in ("inproc", "subprocess"):
            raise ValueError(f"workers must be 'inproc' or 'subprocess', got {workers!r}")
        self.num_envs = num_envs
        self.workers = workers
        self.autoreset = autoreset
        self._closed = False
        self._out_of_step: int | str | None = None   # the env whose step failed while the others stepped
        if workers == "inproc":
            self._envs = [make_fn() for _ in range(num_envs)]
            spec = _spec(self._envs[0])
        else:
            ctx = mp.get_context(start_method or ("fork" if "fork" in mp.get_all_start_methods() else "spawn"))
            self._conns, self._procs = [], []
            for _ in range(num_envs):
                parent, child = ctx.Pipe()
                proc = ctx.Process(target=_worker, args=(child, make_fn, autoreset, [parent, *self._conns]),
                                   daemon=True)
                proc.start()
                child.close()
                self._conns.append(parent)
                self._procs.append(proc)
            spec = self._ask_all([("spec", None)] * num_envs)[0]
        for k, v in spec.items():
            setattr(self, k, v)

    # -- transport ----------------------------------------------------------------------------
    def _ask_all(self, msgs: list[tuple[str, Any]]) -> list[Any]:
        for conn, msg in zip(self._conns, msgs):
            conn.send(msg)
        out, failed = [], None
        for i, conn in enumerate(self._conns):   # every reply is read, so the pipes stay in step after an error
            try:
                status, value = conn.recv()
            except EOFError:
                raise RuntimeError(f"vector env worker {i} died") from None
            if status == "error" and failed is None:
                failed = (i, value)
            out.append(value)
        if failed is not None:
            raise _in_env(*failed)
        return out

    def _run(self, cmd: str, args: list[Any]) -> list[Any]:
        if self._closed:
            raise RuntimeError("vector env is closed")
        if cmd == "step" and self._out_of_step is not None:
            raise RuntimeError(f"an earlier step failed in env {self._out_of_step} after other envs had stepped, "
                               "so the envs are out of step; call reset()")
        try:
            if self.workers == "subprocess":
                return self._ask_all([(cmd, a) for a in args])
            out = []
            for i, (env, a) in enumerate(zip(self._envs, args)):
                try:
                    out.append(_answer(env, cmd, a, self.autoreset))
                except Exception as exc:  # noqa: BLE001 - named by env, like the workers' errors
                    raise _in_env(i, exc) from exc
            return out
        except Exception as exc:
            if cmd == "step":
                self._out_of_step = getattr(exc, "env_index", "?")
            raise

    # -- API ------------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> VecBatch:
        seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        batch = self._stack(self._run("reset", seeds))
        self._out_of_step = None
        return batch

    def step(self, actions: dict[str, np.ndarray]) -> VecBatch:
        per_env = []
        for i in range(self.num_envs):
            a = {}
            for kind in self.kinds:
                arr = np.asarray(actions[kind]) if kind in actions else None
                want = (self.num_envs, self.n_agents[kind])
                if arr is None or arr.shape != want:
                    got = None if arr is None else arr.shape
                    raise ValueError(f"actions[{kind!r}] must have shape {want}, got {got}")
                a[kind] = arr[i]
            per_env.append(a)
        return self._stack(self._run("step", per_env))

    def manager_obs(self) -> np.ndarray:
        return np.stack(self._run("call", ["manager_obs"] * self.num_envs))

    def state(self) -> np.ndarray:
        return np.stack(self._run("call", ["state"] * self.num_envs))

    def pick_rate(self) -> np.ndarray:
        return np.array(self._run("call", ["pick_rate"] * self.num_envs))

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self.workers == "subprocess":
            close_workers(self._conns, self._procs)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001, S110 - interpreter shutdown: nothing left to report to
            pass

    def _stack(self, batches) -> VecBatch:
        kinds = self.kinds
        return VecBatch(
            obs={k: np.stack([b.obs[k] for b in batches]) for k in kinds},
            mask={k: np.stack([b.mask[k] for b in batches]) for k in kinds},
            reward={k: np.stack([b.reward[k] for b in batches]) for k in kinds},
            deciding={k: np.stack([b.deciding[k] for b in batches]) for k in kinds},
            done=np.array([b.done for b in batches], dtype=bool),
            elapsed_s=np.array([b.elapsed_s for b in batches], dtype=np.float64),
            info=[b.info for b in batches],
        )
