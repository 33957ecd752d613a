"""Many C++-backed GTP envs stepped together, writing into stacked arrays.

The trainer steps K envs in lockstep. Stepping them one by one costs a Python
round trip per env (the action dict, the kernel calls, a fresh StepBatch, the
copy into the pool's arrays): about three times the C++ work itself on GTP
Small. ``GtpEnvBatch`` does the same steps with two C++ calls per lockstep
step (``warehouse._core.GtpBatch``) and writes observations, masks, rewards,
deciding flags and manager observations straight into the caller's arrays.

Each env stays a whole env: its kernel, its random generator (replacement
requests are drawn exactly as ``GtpEnv.step`` draws them), its step count,
totals, source vector (``manager_obs()``, ``state()``) and empty-rack flags, so
an episode is bit for bit the one ``GtpEnv.step`` gives. What it does not
refresh is the per-step ``StepBatch`` of ``GtpEnv.step`` (its last mask):
an env stepped here is read through the arrays, not through ``step``'s return.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from warehouse.envs.gtp.env import GtpEnv

try:
    from warehouse._core import GtpBatch  # type: ignore[attr-defined]
except ImportError:  # pragma: no cover - depends on the build
    GtpBatch = None


class GtpEnvBatch:
    """Steps ``envs`` (C++ backend, one shape) into stacked arrays ``out[...][e]``.

    ``out`` maps ``obs/agv``, ``obs/picker``, ``mask/agv``, ``mask/picker`` (bool),
    ``reward/...``, ``deciding/...`` (bool) to C-contiguous [K, n, ...] arrays, and
    optionally ``manager_obs`` [K, manager_obs_dim].
    """

    @staticmethod
    def supports(envs: Sequence[object]) -> bool:
        if GtpBatch is None or not envs or not all(type(e) is GtpEnv for e in envs):
            return False
        e0 = envs[0]
        return all(e.backend == "cpp" and e.n_agents == e0.n_agents and e.obs_dim == e0.obs_dim
                   and e.n_actions == e0.n_actions and e.manager_obs_dim == e0.manager_obs_dim
                   and e.enforce_mask == e0.enforce_mask for e in envs)

    def __init__(self, envs: Sequence[GtpEnv], out: dict[str, np.ndarray], manager_obs: bool):
        if not self.supports(envs):
            raise ValueError("GtpEnvBatch needs C++-backed GtpEnvs of one shape")
        self.envs = list(envs)
        e0 = self.envs[0]
        self._batch = GtpBatch([e._kernel for e in self.envs], [e._S for e in self.envs],
                               [e._empty_buf for e in self.envs], e0._obs.manager_idx.astype(np.int64))
        self._out = out
        self._manager_obs = out["manager_obs"] if manager_obs else None
        self._enforce = e0.enforce_mask
        self._counters = np.zeros((len(self.envs), 12), dtype=np.int64)
        self._max_steps = e0.params.max_steps
        for e in self.envs:
            e._source = e._S   # manager_obs() / state() read the source vector the batch writes

    def step(self, actions: dict[str, np.ndarray], active: np.ndarray, done: np.ndarray,
             pick_rate: np.ndarray) -> None:
        """Step every env with ``active[e]`` by ``actions[kind][e]`` (int64 [K, n]).

        Fills the arrays for those envs and ``done[e]``; ``pick_rate[e]`` when an episode ends.
        """
        envs, out = self.envs, self._out
        act = np.ascontiguousarray(active, dtype=np.bool_)
        agv = np.ascontiguousarray(actions["agv"], dtype=np.int64)
        picker = np.ascontiguousarray(actions["picker"], dtype=np.int64)
        for e in np.flatnonzero(act):
            if envs[e]._steps >= self._max_steps:
                raise RuntimeError(f"env {e}: episode is over; reset it first")
        counters = self._counters
        for e in self._batch.step(act, agv, picker, self._enforce, counters):
            env = envs[e]   # deliveries draw from the env's own generator, as GtpEnv.step does
            k = env._kernel
            for deliverer in k.deliverers():
                cands = k.free_shelves()
                k.deliver(deliverer, int(cands[env._rng.integers(cands.size)]))
        self._batch.finish(act, out["obs/agv"], out["obs/picker"], out["mask/agv"], out["mask/picker"],
                           out["reward/agv"], out["reward/picker"], out["deciding/agv"], out["deciding/picker"],
                           self._manager_obs)
        for e in np.flatnonzero(act):
            env = envs[e]
            env._totals += counters[e]
            env._steps += 1
            env._mask = None   # the last mask lives in the arrays, not in the env
            env._empty = None
            done[e] = finished = env._steps >= self._max_steps
            if finished:
                pick_rate[e] = env.pick_rate()
