"""Type stubs for the C++ extension ``warehouse._core`` (routing core).

All array arguments must be C-contiguous numpy arrays of exactly the stated dtype; a wrong
dtype, shape or an out-of-range id raises ``ValueError`` naming the argument. The searches
release the GIL.
"""

from typing import Any

import numpy as np
import numpy.typing as npt

def distance_matrix(
    indptr: npt.NDArray[np.int32],
    indices: npt.NDArray[np.int32],
    lengths: npt.NDArray[np.float64],
    sources: npt.NDArray[np.int32],
    targets: npt.NDArray[np.int32],
    threads: int = 0,
) -> npt.NDArray[np.float64]:
    """float64[k, t]: shortest distance sources[i] -> targets[j] on the directed CSR graph.

    ``+inf`` where unreachable. BFS when all edge lengths are equal, Dial's bucket queue when
    they are small multiples of a common dyadic or decimal quantum (PTG pitches), binary-heap
    Dijkstra otherwise. On aisle graphs it searches from the chain junctions only and combines;
    results agree with a plain search to rounding. ``threads=0`` uses every hardware thread,
    but only when the work is big enough (> ~5 ms); never more threads than the hardware has.
    """

def shortest_paths(
    indptr: npt.NDArray[np.int32],
    indices: npt.NDArray[np.int32],
    lengths: npt.NDArray[np.float64],
    starts: npt.NDArray[np.int32],
    goals: npt.NDArray[np.int32],
    allowed: npt.NDArray[np.uint8] | npt.NDArray[np.bool_] | None = None,
    threads: int = 0,
) -> tuple[npt.NDArray[np.int32], npt.NDArray[np.int64]]:
    """(nodes int32[total], offsets int64[N+1]); path i = nodes[offsets[i]:offsets[i+1]].

    Optimal paths, start and goal included, empty when unreachable. Nodes with
    ``allowed == 0`` are never entered except the goal; the start is always allowed.
    Deterministic ties: from each node the path takes the first out-edge in CSR order whose
    head may be entered and lies on a shortest path to the goal.
    """

def grid_paths(
    passable: npt.NDArray[np.uint8] | npt.NDArray[np.bool_],
    starts: npt.NDArray[np.int32],
    goals: npt.NDArray[np.int32],
    turn_penalty: bool = True,
    first_reached: bool = True,
) -> tuple[npt.NDArray[np.int32], npt.NDArray[np.int64]]:
    """4-connected A* on a [R, C] grid; (cells int32[total] as row*C+col, offsets int64[N+1]).

    starts/goals are int32[N, 2] (row, col); start and goal count as passable.
    turn_penalty: each change of direction costs 1 extra (first move free).
    first_reached: a cell keeps the first route that reaches it (fast, not optimal).
    turn_penalty=False, first_reached=False: optimal A* that reproduces TA-RWARE's
    pyastar2d search exactly, tie-breaking included. Unreachable -> empty path.
    """


class PtgRolloutState:
    """A running PTG episode's state, as native rollout tries start from it (``PtgRolloutModel.snapshot``)."""
    t: float
    lines_done: int
    n_orders: int

class PtgRolloutModel:
    """A PTG layout's distances and the workers' times, for the rollout planner's native tries
    (``warehouse.heuristics.rollout_native``, which builds the snapshot's fields from a ``PTGEnv``)."""
    def __init__(self, n_agvs: int, n_pickers: int, n_delivery: int, from_m: npt.NDArray[np.float64],
                 agv_speed: float, picker_speed: float, pick_s: float, pick_unit_s: float, depot_s: float,
                 max_time_s: float, idle_tick_s: float, max_steps: int, cn_weight: float, pick_noise: int = 0,
                 replenish_p: float = 0.0, replenish_s: float = 0.0) -> None: ...
    def snapshot(self, fields: dict) -> PtgRolloutState:
        """The state from its named fields; a missing or mis-sized field raises ``ValueError`` naming it."""
    def play(self, state: PtgRolloutState, agv_action: list[int], picker_action: list[int],
             future: tuple | None, horizon_s: float, draws: Any = None) -> tuple[int, float, int]:
        """Copy ``state``, replace its untaken orders with ``future`` (offsets, locations, units) unless None,
        step the joint action, play CN for ``horizon_s`` seconds (< 0: to the end); (lines, clock s, steps).
        ``draws``: None (the snapshot's pick factors serve) or an object with ``pick_factor()`` and ``random()``,
        asked for each draw in turn (needed with replenishment). Releases the GIL."""
    def play_many(self, state: PtgRolloutState, agv_action: list[int], picker_action: list[int],
                  futures: list[tuple | None], horizon_s: float, threads: int = 1) -> npt.NDArray[np.float64]:
        """``play`` of one joint action against each future, shared among up to ``threads`` threads (0: all);
        [len(futures), 2] of (lines, clock s), the same for any thread count. Not with replenishment."""

def choose_without_replacement(bit_generator: Any, population: int, size: int,
                               p: npt.NDArray[np.float64] | None = None) -> npt.NDArray[np.int64]:
    """numpy's ``Generator.choice(population, size, replace=False, p=p)`` made on ``bit_generator``
    (a numpy BitGenerator): the same numbers, the generator left in the same state."""

def draw_order_locations(bit_generator: Any, counts: npt.NDArray[np.int64], weights: npt.NDArray[np.float64] | None,
                         n_items: int, offset: int) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int32]]:
    """For each order in turn ``counts[i]`` distinct items as numpy's choice(replace=False) draws them, sorted,
    plus ``offset``: (offsets, locations), order i holding ``locations[offsets[i]:offsets[i + 1]]``."""
