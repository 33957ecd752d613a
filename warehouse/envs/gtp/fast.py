"""The C++ backend of the GTP env: ``warehouse._core.GtpKernel`` plus a read-only view.

The kernel runs the step phases of ``dynamics.py`` (kept as the readable
reference and the oracle of the equivalence tests) and writes the observation
source vector and the masks straight into numpy buffers. Randomness stays in
Python: the env draws each replacement request from its own Generator.
"""

from __future__ import annotations

import numpy as np

from warehouse.envs.gtp.types import (
    AGV,
    MODE_AGV_FREE,
    MODE_AGV_LOADED,
    MODE_PICKER,
    PICKER,
)

try:
    from warehouse._core import GtpKernel  # type: ignore[attr-defined]
except ImportError:  # pragma: no cover - depends on the build
    GtpKernel = None


def available() -> bool:
    return GtpKernel is not None


def make_kernel(env, planner, obs_layout):
    p = env.params
    R, C = env.grid_shape
    tp, fr = planner._flags
    o = obs_layout
    return GtpKernel(
        rows=R, cols=C,
        free=planner.passable[MODE_AGV_FREE].ravel(), loaded=planner.passable[MODE_AGV_LOADED].ravel(),
        picker=planner.passable[MODE_PICKER].ravel(), highway=planner.highway_flat.astype(np.uint8),
        loc_cell=np.asarray(env._loc_cell, dtype=np.int32), n_delivery=env.n_delivery,
        n_agvs=p.n_agvs, n_pickers=p.n_pickers, stuck_threshold=p.stuck_threshold,
        stuck_release=p.stuck_release, fixing_steps=p.fixing_clash_steps, turn_penalty=tp, first_reached=fr,
        delivery_lag=p.delivery_lag,
        status_idx=o.status_idx.ravel(), pos_idx=o.pos_idx.ravel(), target_idx=o.target_idx.ravel(),
        rack_order=o.rack_order, rack_offset=o.n_agents_len, source_size=o.size,
        gather_agv=o.gather["agv"].ravel(), gather_picker=o.gather["picker"].ravel(),
        obs_dim_agv=o.dim["agv"], obs_dim_picker=o.dim["picker"],
    )


class KernelView:
    """What heuristics, renderers and tests read from a core, served by the kernel."""

    def __init__(self, kernel, n_agvs: int, n_pickers: int, item_of_cell: dict[int, int]):
        self.k = kernel
        self.n = n_agvs + n_pickers
        self.agvs = range(n_agvs)
        self.pickers = range(n_agvs, self.n)
        self.kind = [AGV] * n_agvs + [PICKER] * n_pickers
        self.item_of_cell = item_of_cell

    pos = property(lambda self: self.k.pos)
    head = property(lambda self: self.k.head)
    busy = property(lambda self: self.k.busy)
    target = property(lambda self: self.k.target)
    carrying = property(lambda self: self.k.carrying)
    req = property(lambda self: self.k.req)
    requests = property(lambda self: self.k.requests)
    requested = property(lambda self: self.k.requested.astype(bool))
    shelf_loc = property(lambda self: self.k.shelf_loc)
    stuck_count = property(lambda self: self.k.stuck_count)
    fixing = property(lambda self: self.k.fixing)

    @property
    def path(self):
        return self.k.paths

    @property
    def shelf_at_cell(self) -> dict[int, int]:
        arr = self.k.shelf_at_cell
        cells = np.flatnonzero(arr >= 0)
        return dict(zip(cells.tolist(), arr[cells].tolist()))

    @property
    def agv_at(self) -> dict[int, int]:
        pos = self.k.pos
        return {pos[i]: i for i in self.agvs}

    @property
    def picker_at(self) -> dict[int, int]:
        pos = self.k.pos
        return {pos[i]: i for i in self.pickers}

    def mode(self, i: int) -> int:
        return self.k.mode(i)
