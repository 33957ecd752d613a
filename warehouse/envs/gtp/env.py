"""GTP array env: TA-RWARE's goods-to-person warehouse on any compiled GTP layout.

AGVs fetch shelves (racks) to delivery cells and back; picker robots must stand
on a rack cell for an AGV to load or unload there. Agents choose target
locations (macro actions); a built-in controller turns (a 90-degree turn costs
a step), moves and toggles loads. Dynamics: see ``dynamics.py``; observations:
``observations.py``; masks: ``masks.py``.

| | AGV | picker |
|---|---|---|
| actions | 0 no-op, 1..n_delivery delivery cells, then rack locations | same index space |
| mask | goals while carrying; empty racks when carrying, racks holding requested shelves when not; racks another AGV targets are off | racks some AGV targets and no other picker does |
| reward | -0.001 per step, +1 per delivered requested shelf | -0.001 per step, +0.1 per load/unload it serves |
| obs (partial) | 7 own + 4 per other agent + 2 per rack (Small 371) | 7 per AGV + 4 per picker (Small 72) |

One step is ``step_seconds`` (5) simulated seconds; an episode lasts
``max_steps`` (500) steps. Pick rate = deliveries * 3600 / (step_seconds * steps).

Seed contract
-------------
Each env owns one ``np.random.Generator``. ``reset(seed)`` with an int seed
replaces it by ``np.random.default_rng(seed)``; ``reset()`` / ``reset(None)``
keeps drawing from the current generator (a fresh OS-seeded one on the very
first reset). The generator is used, in this order, for: the agents' start cells
(distinct highway or delivery cells, uniformly), their headings (uniform), the
initial request queue (distinct shelves, uniformly), and then, during the
episode, one draw per delivery for the replacement request. Nothing else is
random, so the same seed and the same actions give the same trajectory, and a
sequence of ``reset()`` calls after one seeded reset is reproducible.

Options
-------
``observation``: ``"partial"`` (TA-RWARE's and the paper's, default) or ``"global"``.
``loaded_agv_on_highway``: route loaded AGVs on highways only. Off by default:
TA-RWARE's planner restricts pickers only (its ``find_path``), and with it off CTA
reproduces the paper's pick rates and spread (see benchmarks/results/gtp_cta_fidelity.txt).
``path_search``: ``"turn-penalised"`` (default: +1 per turn, first-reached A*, as
FACTS.md describes TA-RWARE) or ``"optimal"`` (plain A*, the C++ core's replica of
pyastar2d). ``enforce_mask``: see below. ``max_steps`` and GtpParams fields override the layout.

Invalid input
-------------
Actions outside ``[0, n_actions)`` or arrays of the wrong shape raise
``ValueError`` naming the agent and the valid range. With ``enforce_mask=True``
(default) an action that the last published mask forbids, given to an idle
agent, is executed as a no-op and counted in ``info["invalid_actions"]``; with
``enforce_mask=False`` it is executed as TA-RWARE would (the dynamics tolerate
any target). Actions given to busy agents are ignored.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from warehouse.compile import gtp as gtp_geometry
from warehouse.compile.compiled import CellType, CompiledLayout
from warehouse.envs.api import (
    KINDS,
    StepBatch,
    check_action_kinds,
    checked_render_mode,
    out_of_range,
    require_episode,
)
from warehouse.envs.distances import ActionDistances, normalised
from warehouse.envs.gtp import fast
from warehouse.envs.gtp.dynamics import GtpCore
from warehouse.envs.gtp.masks import build_masks
from warehouse.envs.gtp.observations import ObsLayout
from warehouse.envs.gtp.planner import Planner
from warehouse.envs.gtp.types import (
    AGV,
    MODE_AGV_FREE,
    MODE_AGV_LOADED,
    MODE_PICKER,
    TOGGLE,
    gtp_params,
)
from warehouse.option_values import as_declared

_COUNTERS = ("agv_dist", "picker_dist", "agv_moves", "picker_moves", "loads", "unloads")
# Episode totals, in the order of the C++ kernel's counters (GtpCounters), so a step's counters add in one go.
TOTALS = ("clashes", "stucks", *_COUNTERS, "agv_idle", "picker_idle", "invalid_actions", "deliveries")
_DELIVERIES = TOTALS.index("deliveries")


def _kernel_int(dtype: np.dtype) -> bool:
    """An integer dtype every value of which the kernel's int64 holds (uint64's 2**63 would turn negative)."""
    return dtype.kind == "i" or (dtype.kind == "u" and dtype.itemsize < 8)


class GtpEnv:
    """Deterministic array core of the GTP env (implements ``warehouse.envs.api.ArrayEnv``)."""

    kinds = KINDS
    paradigm = "gtp"

    def __init__(
        self,
        layout: CompiledLayout,
        *,
        observation: str = "partial",
        enforce_mask: bool = True,
        loaded_agv_on_highway: bool = False,
        path_search: str = "turn-penalised",
        backend: str = "auto",
        max_steps: int | None = None,
        render_mode: str | None = None,
        **param_overrides: Any,
    ):
        if not isinstance(layout, CompiledLayout):
            raise ValueError(f"GtpEnv needs a CompiledLayout, got {type(layout).__name__}")  # noqa: TRY004
        if max_steps is not None:
            param_overrides["max_steps"] = max_steps
        self.layout = layout
        self.params = p = gtp_params(layout, **param_overrides)
        # as_declared: bool() took the text "False" (from --env enforce_mask=False) for true
        self.enforce_mask = as_declared("enforce_mask", bool, enforce_mask)
        loaded_agv_on_highway = as_declared("loaded_agv_on_highway", bool, loaded_agv_on_highway)
        self.render_mode = checked_render_mode(render_mode)
        R, C = layout.grid_shape
        self.grid_shape = (R, C)
        self.n_agents = {"agv": p.n_agvs, "picker": p.n_pickers}
        self.n_delivery = layout.n_delivery
        self.n_items = layout.n_items
        n_act = layout.n_locations + 1
        self.n_actions = {"agv": n_act, "picker": n_act}
        self.n_zones = layout.n_zones
        zone = np.concatenate([[-1], layout.location_zone]).astype(np.int32)
        self.action_zone = {"agv": zone, "picker": zone.copy()}

        loc_rc = np.asarray(layout.location_cell, dtype=np.int64)
        loc_cell = (loc_rc[:, 0] * C + loc_rc[:, 1]).tolist()
        ct = layout.cell_type.ravel()
        if np.any(ct[loc_cell[self.n_delivery:]] != CellType.RACK):
            raise ValueError(f"layout {layout.name!r}: GTP item locations must be rack cells")
        self.planner = Planner(layout, loaded_agv_on_highway=loaded_agv_on_highway, path_search=path_search)
        if p.n_pickers:   # layout files are refused this when compiled; a grid built in code is checked here
            # the mask would offer such a rack, the picker's plan be empty, and it stay idle without a word
            walkable = self.planner.passable[MODE_PICKER].astype(bool)
            cut = gtp_geometry.unserved_items(layout.cell_type, walkable, loc_rc[self.n_delivery:])
            if cut.size:
                r, c = loc_rc[self.n_delivery + cut[0]]
                raise ValueError(f"layout {layout.name!r}: {cut.size} rack cell(s) touch no cell a picker may walk "
                                 f"on (first: row {r}, col {c}); pickers keep to highways, off delivery cells and "
                                 "off a generated layout's last row, so no AGV could be loaded there")
        traversable = ct != CellType.BLOCKED
        spawn = (np.asarray(layout.highway).ravel() | (ct == CellType.DELIVERY)) & traversable
        self._spawn_cells = np.flatnonzero(spawn)
        if self._spawn_cells.size < p.n_agvs + p.n_pickers:
            raise ValueError(f"layout {layout.name!r}: fewer highway cells than agents")
        self._core = GtpCore(
            params=p, planner=self.planner, cols=C, loc_cell=loc_cell, n_delivery=self.n_delivery,
            delivery_cells=frozenset(loc_cell[:self.n_delivery]),
            item_of_cell={c: i for i, c in enumerate(loc_cell[self.n_delivery:])},
            highway_flat=self.planner.highway_flat, n_cells=R * C,
        )
        self._loc_cell = loc_cell
        # Observation layout: racks in zone order (TA-RWARE's rack sections), ties by index.
        rack_order = np.argsort(layout.location_zone[self.n_delivery:], kind="stable")
        self._obs = ObsLayout(p.n_agvs, p.n_pickers, self.n_items, rack_order, observation)
        self.observation = observation
        self.obs_dim = dict(self._obs.dim)
        self.manager_obs_dim = int(self._obs.manager_idx.size)
        self.state_dim = int(self._obs.state_idx.size)
        cell_rc = np.stack(np.divmod(np.arange(R * C), C), axis=1).astype(np.float32)
        self._cell_rc = cell_rc
        self._target_rc = np.concatenate([[[0.0, 0.0]], loc_rc]).astype(np.float32)  # row 0: no target
        self._rng: np.random.Generator | None = None
        self._source: np.ndarray | None = None
        self._mask: dict[str, np.ndarray] | None = None
        self._steps = 0
        self._totals = np.zeros(len(TOTALS), dtype=np.int64)   # updated in place (GtpEnvBatch adds into it)
        self._action_distances: ActionDistances | None = None
        if backend not in ("auto", "cpp", "python"):
            raise ValueError(f"backend must be 'auto', 'cpp' or 'python', got {backend!r}")
        if backend == "cpp" and not fast.available():
            raise ValueError("backend 'cpp' needs warehouse._core with GtpKernel (run scripts/dev_install.sh)")
        self.backend = "cpp" if backend == "cpp" or (backend == "auto" and fast.available()) else "python"
        self._kernel = None
        if self.backend == "cpp":
            self._kernel = fast.make_kernel(self, self.planner, self._obs)
            self._core = fast.KernelView(self._kernel, p.n_agvs, p.n_pickers, self._core.item_of_cell)
            n, A = p.n_agvs + p.n_pickers, n_act
            self._M = np.zeros((n, A), dtype=np.int8)
            self._S = np.zeros(self._obs.size, dtype=np.float32)
            self._busy = np.zeros(n, dtype=np.uint8)
            self._empty_buf = np.zeros(self.n_items, dtype=np.uint8)
        self._arange_n = np.arange(p.n_agvs + p.n_pickers)

    # -- ArrayEnv -------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> StepBatch:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        elif self._rng is None:
            self._rng = np.random.default_rng()
        rng, p = self._rng, self.params
        n = p.n_agvs + p.n_pickers
        cells = rng.choice(self._spawn_cells, size=n, replace=False)
        headings = rng.integers(0, 4, size=n)
        requests = rng.choice(self.n_items, size=p.request_queue, replace=False)
        if self._kernel is not None:
            self._kernel.reset(cells.astype(np.int32), headings.astype(np.int32), requests.astype(np.int32))
        else:
            self._core.reset([int(c) for c in cells], [int(h) for h in headings],
                             [int(s) for s in requests], self.n_items)
        self._steps = 0
        self._totals[:] = 0
        if self._kernel is not None:
            return self._batch_cpp(done=False, info={}, elapsed=0.0)
        zero = {k: np.zeros(v, dtype=np.float32) for k, v in self.n_agents.items()}
        return self._batch(zero, done=False, info={}, elapsed=0.0)

    def step(self, actions: dict[str, np.ndarray]) -> StepBatch:
        if self._rng is None:
            raise RuntimeError("call reset() before step()")
        if self._steps >= self.params.max_steps:
            raise RuntimeError("episode is over; call reset()")
        if self._kernel is not None:
            return self._step_cpp(actions)
        flat, invalid = self._check_actions(actions)
        flat = flat.tolist()
        core, p = self._core, self.params
        counters = dict.fromkeys(_COUNTERS, 0)
        reward = np.full(core.n, -0.001, dtype=np.float64)
        core.assign(flat, counters)
        clashes = core.resolve_moves()
        stucks = core.resolve_stuck()
        core.execute(reward, counters)
        deliveries = core.deliver(reward, self._rng)
        core.end_step()
        self._steps += 1
        req = core.req
        agv_idle = sum(1 for i in core.agvs if req[i] == 0 or req[i] == TOGGLE)
        picker_idle = sum(1 for i in core.pickers if req[i] == 0 or req[i] == TOGGLE)
        info = {"deliveries": deliveries, "clashes": clashes, "stucks": stucks,
                "invalid_actions": invalid, "agv_idle": agv_idle, "picker_idle": picker_idle, **counters}
        self._totals += [info[k] for k in TOTALS]
        done = self._steps >= p.max_steps
        if done:
            info["episode"] = self.episode_stats()
        na = p.n_agvs
        rew = {"agv": reward[:na].astype(np.float32), "picker": reward[na:].astype(np.float32)}
        return self._batch(rew, done=done, info=info, elapsed=p.step_seconds)

    def _step_cpp(self, actions: dict[str, np.ndarray]) -> StepBatch:
        k, p = self._kernel, self.params
        na = p.n_agvs
        try:
            a, b = np.asarray(actions["agv"]), np.asarray(actions["picker"])
            fast_ok = (type(actions) is dict and len(actions) == 2 and a.shape == (na,) and b.shape == (p.n_pickers,)
                       and _kernel_int(a.dtype) and _kernel_int(b.dtype))
        except (KeyError, TypeError, IndexError, ValueError):   # not a dict of arrays: the checker names it
            fast_ok = False
        if not fast_ok:  # the careful checker raises the right error or converts integral floats
            flat, _ = self._check_actions(actions, enforce=False)  # the kernel enforces masks
            a, b = flat[:na], flat[na:]
        c = k.step(a, b, self.enforce_mask)  # range checks and mask enforcement happen in C++
        n_deliv = c[11]
        if n_deliv:
            for agv in k.deliverers():
                cands = k.free_shelves()
                k.deliver(agv, int(cands[self._rng.integers(cands.size)]))
        k.end_step()
        self._steps += 1
        info = {"deliveries": n_deliv, "clashes": c[0], "stucks": c[1], "invalid_actions": c[10],
                "agv_idle": c[8], "picker_idle": c[9], "agv_dist": c[2], "picker_dist": c[3],
                "agv_moves": c[4], "picker_moves": c[5], "loads": c[6], "unloads": c[7]}
        self._totals += c
        done = self._steps >= p.max_steps
        if done:
            info["episode"] = self.episode_stats()
        return self._batch_cpp(done=done, info=info, elapsed=p.step_seconds)

    def _batch_cpp(self, *, done: bool, info: dict, elapsed: float) -> StepBatch:
        # Fresh arrays every step (the caller owns them); the kernel fills them in one call.
        na, npk = self.params.n_agvs, self.params.n_pickers
        obs_a = np.empty((na, self.obs_dim["agv"]), dtype=np.float32)
        obs_p = np.empty((npk, self.obs_dim["picker"]), dtype=np.float32)
        M = np.empty((na + npk, self.n_actions["agv"]), dtype=np.int8)
        rew = np.empty(na + npk, dtype=np.float32)
        self._kernel.write_outputs(self._S, obs_a, obs_p, M, rew, self._busy, self._empty_buf)
        self._source = self._S
        self._empty = None  # built on demand from _empty_buf
        self._M = M
        self._mask = {"agv": M[:na], "picker": M[na:]}
        idle = self._busy == 0
        # the last step's flags and masks, as on PTG: what TrainedPolicy.act(obs, mask) reads
        self.last_deciding, self.last_mask = {"agv": idle[:na], "picker": idle[na:]}, dict(self._mask)
        return StepBatch(
            obs={"agv": obs_a, "picker": obs_p},
            mask=dict(self._mask),
            reward={"agv": rew[:na], "picker": rew[na:]},
            deciding=dict(self.last_deciding),
            done=done, elapsed_s=elapsed, info=info,
        )

    def action_distances(self) -> ActionDistances:
        """Grid steps from each cell to each action's location (warehouse.envs.distances).

        Measured on the free AGV's grid (it drives under racks), for every kind: headings, the
        highway rules of loaded AGVs and pickers and other agents make real paths longer, but
        the order of near and far is what a policy needs from it.
        """
        if self._action_distances is not None:   # static per layout; EnvSpec.of asks at every policy reset
            return self._action_distances
        from warehouse.compile.graph import distance_matrix, grid_graph
        R, C = self.grid_shape
        passable = self.planner.passable[MODE_AGV_FREE].astype(bool)
        node_cell, cell_node, indptr, indices, lengths = grid_graph(passable, np.ones(R), np.ones(C))
        loc_node = cell_node[np.asarray(self._loc_cell)]
        table = np.full((R * C, self.n_actions["agv"]), np.inf)
        table[:, 0] = 0.0
        reachable = loc_node >= 0
        d = distance_matrix(indptr, indices, lengths, np.arange(node_cell.size), loc_node[reachable])
        table[np.ix_(node_cell, 1 + np.flatnonzero(reachable))] = d
        fields = {"agv": (3, 4, 1.0, 1.0), "picker": (0, 1, 1.0, 1.0)}   # own segment: see observations.py
        self._action_distances = ActionDistances(normalised(table), np.arange(R * C).reshape(R, C), fields)
        return self._action_distances

    def manager_obs(self) -> np.ndarray:
        require_episode(self)
        return self._source[self._obs.manager_idx]

    def state(self) -> np.ndarray:
        require_episode(self)
        return self._source[self._obs.state_idx]

    def pick_rate(self) -> float:
        require_episode(self)
        if self._steps == 0:
            return 0.0
        return int(self._totals[_DELIVERIES]) * 3600.0 / (self.params.step_seconds * self._steps)

    # -- helpers for heuristics and tools -----------------------------------------------------
    @property
    def steps(self) -> int:
        return self._steps

    @property
    def core(self) -> GtpCore:
        """Read-only view of the dynamics state (positions, targets, shelves, requests)."""
        return self._core

    def location_cell(self, loc: int) -> int:
        return self._loc_cell[loc]

    def path_length(self, agent: int, loc: int) -> int:
        """Length of the path agent ``agent`` (global index, AGVs first) would plan to ``loc``."""
        k = self._kernel
        if k is not None:
            return k.plan_length(k.mode(agent), k.pos[agent], self._loc_cell[loc])
        core = self._core
        return len(self.planner.plan(core.mode(agent), core.pos[agent], self._loc_cell[loc]))

    def empty_racks(self) -> np.ndarray:
        """bool [n_items]: rack locations an AGV may return a shelf to (TA-RWARE's rule)."""
        require_episode(self)
        if self._empty is None:
            self._empty = self._empty_buf.astype(bool)
        return self._empty

    def episode_stats(self) -> dict[str, float]:
        t = dict(zip(TOTALS, self._totals.tolist()))
        t["steps"] = self._steps
        t["pick_rate"] = self.pick_rate()
        return t

    def render(self, mode: str | None = None):
        require_episode(self)
        from warehouse.envs.gtp.render import render_ansi, render_rgb
        mode = mode or self.render_mode or "rgb_array"
        if mode == "rgb_array":
            return render_rgb(self)
        if mode == "ansi":
            return render_ansi(self)
        raise ValueError(f"render mode must be 'rgb_array' or 'ansi', got {mode!r}")

    # -- internals ------------------------------------------------------------------------------
    def _check_actions(self, actions: dict[str, np.ndarray], enforce: bool = True) -> tuple[np.ndarray, int]:
        """Validated flat int64 actions (AGVs first) and the number of masked-out ones zeroed."""
        check_action_kinds(actions, self.kinds)
        hi = self.n_actions["agv"]
        parts = []
        for kind in self.kinds:
            n = self.n_agents[kind]
            a = actions.get(kind)
            if a is None:
                if n:
                    raise ValueError(f"actions lack kind {kind!r} ({n} agents)")
                a = np.zeros(0, dtype=np.int64)
            a = np.asarray(a)
            if a.shape != (n,):
                raise ValueError(f"actions[{kind!r}] must have shape ({n},), got {a.shape}")
            # integral floats are taken; booleans are not (True would silently be action 1), as on PTG;
            # finite first: inf and nan are not integral, and np.mod would warn on them
            integral_floats = a.dtype.kind == "f" and bool(np.all(np.isfinite(a))) and bool(np.all(np.mod(a, 1) == 0))
            if a.dtype.kind not in "iu" and a.size and not integral_floats:
                raise ValueError(f"actions[{kind!r}] must be integers, got dtype {a.dtype}")
            out = np.flatnonzero((a < 0) | (a >= hi))   # on the values as given, before any cast
            if out.size:
                raise out_of_range(kind, int(out[0]), a[int(out[0])], hi)
            parts.append(a.astype(np.int64))
        flat = np.concatenate(parts)
        invalid = 0
        if enforce and self.enforce_mask and self._mask is not None and flat.any():
            busy = self._busy.astype(bool) if self._kernel is not None else np.array(self._core.busy, dtype=bool)
            M = self._M if self._kernel is not None else np.concatenate([self._mask["agv"], self._mask["picker"]])
            reject = ~busy & (M[self._arange_n, flat] == 0)
            if reject.any():
                invalid = int(reject.sum())
                flat[reject] = 0
        return flat, invalid

    def _batch(self, reward: dict[str, np.ndarray], *, done: bool, info: dict, elapsed: float) -> StepBatch:
        core, o = self._core, self._obs
        na = self.params.n_agvs
        S = np.zeros(o.size, dtype=np.float32)
        pos = np.array(core.pos, dtype=np.int64)
        S[o.pos_idx] = self._cell_rc[pos]
        target = np.array(core.target, dtype=np.int64)
        S[o.target_idx] = self._target_rc[target + 1]
        carry = np.array(core.carrying[:na], dtype=np.int64)
        carrying = carry >= 0
        req = np.array(core.req, dtype=np.int64)
        stationary = (req == 0) | (req == TOGGLE)
        S[o.status_idx[:, 0]] = carrying
        S[o.status_idx[:, 1]] = carrying & core.requested[np.maximum(carry, 0)]
        S[o.status_idx[:, 2]] = req[:na] == TOGGLE
        occ_shelf = core.shelf_loc >= 0
        occupied = np.zeros(self.n_items, dtype=bool)
        occupied[core.shelf_loc[occ_shelf]] = True
        requested = np.zeros(self.n_items, dtype=bool)
        requested[core.shelf_loc[occ_shelf & core.requested]] = True
        racks = S[o.n_agents_len:].reshape(-1, 2)
        racks[:, 0] = occupied[o.rack_order]
        racks[:, 1] = requested[o.rack_order]
        self._source = S
        # A rack cell is free for a returning shelf unless a loaded AGV stands on it (TA-RWARE).
        empty = ~occupied
        blockers = carrying & stationary[:na]
        if blockers.any():
            cells = pos[:na][blockers]
            item = np.array([core.item_of_cell.get(int(c), -1) for c in cells], dtype=np.int64)
            empty[item[item >= 0]] = False
        self._empty = empty
        mask = build_masks(
            n_delivery=self.n_delivery, n_actions=self.n_actions["agv"], carrying=carrying,
            requested=requested, empty=empty, agv_targets=target[:na], picker_targets=target[na:],
        )
        self._mask = mask
        busy = np.array(core.busy, dtype=bool)
        obs = {"agv": S[o.gather["agv"]], "picker": S[o.gather["picker"]]}
        self.last_deciding, self.last_mask = {"agv": ~busy[:na], "picker": ~busy[na:]}, mask
        return StepBatch(
            obs=obs,
            mask={k: v.copy() for k, v in mask.items()},
            reward=reward,
            deciding=dict(self.last_deciding),
            done=done,
            elapsed_s=elapsed,
            info=info,
        )


__all__ = ["AGV", "MODE_AGV_FREE", "MODE_AGV_LOADED", "MODE_PICKER", "GtpEnv"]
