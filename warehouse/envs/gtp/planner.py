"""Path planning for GTP agents: TA-RWARE's turn-penalised, first-reached A*.

Paths are lists of flat cell ids, the start excluded and the goal included;
an empty list means "no path" (or start == goal). Plans that ignore other
agents depend only on (mode, start, goal), so they are memoised; clash and
stuck repairs, which treat agents as obstacles, are planned afresh.

The search runs in ``warehouse._core.grid_paths`` when the extension is built
and in a pure-Python fallback otherwise (same rules; tie-breaking between
equal-cost expansions may differ).
"""

from __future__ import annotations

import heapq

import numpy as np

from warehouse.compile.compiled import CellType, CompiledLayout
from warehouse.envs.gtp.types import MODE_AGV_FREE, MODE_AGV_LOADED, MODE_PICKER

try:  # the C++ core lands separately; the env works without it
    from warehouse import _core  # type: ignore[attr-defined]
    _GRID_PATHS = getattr(_core, "grid_paths", None)
except ImportError:  # pragma: no cover - depends on the build
    _GRID_PATHS = None


_NEIGHBOURS = ((-1, 0), (0, -1), (0, 1), (1, 0))  # up, left, right, down: the C++ core's order


def _astar_optimal_py(passable: np.ndarray, start: int, goal: int, cols: int) -> list[int]:
    """Plain optimal 4-connected A* (no turn cost), re-relaxing like pyastar2d: its paths are as long as pyastar2d's
    and the C++ core's, but ties break otherwise (1,214 of 2,000 plans differ), so without the extension
    ``path_search="optimal"`` is not bit for bit the core's (the turn-penalised fallback is)."""
    rows = passable.shape[0]
    flat = passable.ravel()
    gr, gc = divmod(goal, cols)
    g = {start: 0}
    parent = {start: -1}
    sr, sc = divmod(start, cols)
    heap = [(abs(sr - gr) + abs(sc - gc), 0, start)]
    tick = 0
    while heap:
        _, _, u = heapq.heappop(heap)
        if u == goal:
            path = [u]
            while parent[path[-1]] != -1:
                path.append(parent[path[-1]])
            return path[::-1]
        ur, uc = divmod(u, cols)
        for dr, dc in _NEIGHBOURS:
            vr, vc = ur + dr, uc + dc
            if not (0 <= vr < rows and 0 <= vc < cols):
                continue
            v = vr * cols + vc
            if not (flat[v] or v == goal):
                continue
            gv = g[u] + 1
            if gv < g.get(v, 1 << 30):
                g[v] = gv
                parent[v] = u
                tick += 1
                heapq.heappush(heap, (gv + abs(vr - gr) + abs(vc - gc), tick, v))
    return []


def _astar_py(passable: np.ndarray, start: int, goal: int, cols: int) -> list[int]:
    """4-connected A*, +1 per change of direction, a cell's first parent is kept."""
    if start == goal:
        return [start]
    rows = passable.shape[0]
    flat = passable.ravel()
    gr, gc = divmod(goal, cols)
    parent = {start: -1}
    arrive_dir = {start: -1}
    gcost = {start: 0}
    sr, sc = divmod(start, cols)
    heap = [(abs(sr - gr) + abs(sc - gc), 0, 0, start)]  # (f, -g, push order, cell): the core's pop order
    tick = 0
    while heap:
        _, _, _, u = heapq.heappop(heap)
        ur, uc = divmod(u, cols)
        du, g = arrive_dir[u], gcost[u]
        for d, (dr, dc) in enumerate(_NEIGHBOURS):
            vr, vc = ur + dr, uc + dc
            if not (0 <= vr < rows and 0 <= vc < cols):
                continue
            v = vr * cols + vc
            if v in parent or not (flat[v] or v == goal):
                continue
            parent[v] = u
            arrive_dir[v] = d
            gv = g + 1 + (1 if (du >= 0 and d != du) else 0)
            gcost[v] = gv
            if v == goal:
                path = [v]
                while parent[path[-1]] != -1:
                    path.append(parent[path[-1]])
                return path[::-1]
            tick += 1
            heapq.heappush(heap, (gv + abs(vr - gr) + abs(vc - gc), -gv, tick, v))
    return []


PATH_SEARCHES = {"turn-penalised": (True, True), "optimal": (False, False)}


class Planner:
    """Plans for the three agent modes on one layout."""

    def __init__(self, layout: CompiledLayout, *, loaded_agv_on_highway: bool = False,
                 path_search: str = "turn-penalised"):
        """``path_search``: ``"turn-penalised"`` (+1 per turn, first-reached; FACTS.md's account of
        TA-RWARE) or ``"optimal"`` (plain A*, the core's replica of pyastar2d)."""
        if path_search not in PATH_SEARCHES:
            raise ValueError(f"path_search must be one of {sorted(PATH_SEARCHES)}, got {path_search!r}")
        self.path_search = path_search
        self._flags = PATH_SEARCHES[path_search]
        self.rows, self.cols = layout.grid_shape
        ct = layout.cell_type
        traversable = ct != CellType.BLOCKED
        highway = np.asarray(layout.highway, dtype=bool) & traversable
        delivery = ct == CellType.DELIVERY
        self.highway_flat = highway.ravel().copy()
        free = traversable.astype(np.uint8)
        loaded = (highway | delivery).astype(np.uint8) if loaded_agv_on_highway else free
        picker = highway & ~delivery
        if "rack_blocks" in (layout.meta or {}):
            # TA-RWARE's find_path bars pickers from the whole last row of its generated ("classic") layout, the
            # goals' row, highway cells too; a layout drawn by hand (testing.layout_from_ascii) keeps its last row
            picker[-1, :] = False
        # a goal a picker may not enter that is no rack (a delivery cell, a barred highway cell) has no path for it
        self.picker_barred_goal = (~picker & (highway | delivery)).ravel()
        picker = picker.astype(np.uint8)
        self.passable = {MODE_AGV_FREE: free, MODE_AGV_LOADED: loaded, MODE_PICKER: picker}
        self._cache: dict[tuple[int, int, int], tuple[int, ...]] = {}
        self.use_core = _GRID_PATHS is not None

    # -- search --------------------------------------------------------------------------
    def _search(self, passable: np.ndarray, start: int, goal: int) -> list[int]:
        if self.use_core:
            s = np.array([divmod(start, self.cols)], dtype=np.int32)
            g = np.array([divmod(goal, self.cols)], dtype=np.int32)
            cells, offsets = _GRID_PATHS(np.ascontiguousarray(passable, dtype=np.uint8), s, g, *self._flags)
            return cells[offsets[0]:offsets[1]].tolist()
        if self._flags[0]:
            return _astar_py(passable, start, goal, self.cols)
        return _astar_optimal_py(passable, start, goal, self.cols)

    def _plan(self, mode: int, start: int, goal: int, passable: np.ndarray) -> list[int]:
        cols = self.cols
        if mode == MODE_PICKER and self.picker_barred_goal[goal]:
            # as in TA-RWARE, which frees only a rack goal for pickers (the search itself always lets an agent
            # into its goal)
            return []
        if mode == MODE_PICKER and not self.highway_flat[start]:
            # A picker on a rack cell may not hop sideways onto the neighbouring rack
            # cell: it steps out to the adjacent highway first (TA-RWARE's rule).
            sr, sc = divmod(start, cols)
            gr, gc = divmod(goal, cols)
            if gr == sr and abs(gc - sc) == 1:
                shifted = None
                if sc - 1 >= 0 and self.highway_flat[start - 1]:
                    shifted = start - 1
                if sc + 1 < cols and self.highway_flat[start + 1]:
                    shifted = start + 1
                if shifted is not None:
                    grid = passable.copy()
                    grid.flat[start] = 0
                    grid.flat[shifted] = 1
                    path = self._search(grid, shifted, goal)
                    return path  # the first step leaves the rack for the highway
        path = self._search(passable, start, goal)
        return path[1:]

    def plan(self, mode: int, start: int, goal: int) -> tuple[int, ...]:
        """Plan ignoring other agents (memoised)."""
        key = (mode, start, goal)
        hit = self._cache.get(key)
        if hit is None:
            hit = tuple(self._plan(mode, start, goal, self.passable[mode]))
            self._cache[key] = hit
        return hit

    def plan_around(self, mode: int, start: int, goal: int, occupied: np.ndarray) -> list[int]:
        """Plan with the cells in ``occupied`` (flat bool) blocked, except start and goal."""
        grid = self.passable[mode].copy()
        grid.ravel()[occupied] = 0  # start and goal stay enterable: the search always allows them
        return self._plan(mode, start, goal, grid)
