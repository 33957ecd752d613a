"""Fixed-size observation encodings (paper appendix, Environment 1).

A location is encoded by its grid cell, normalised: (row / (rows - 1), col / (cols - 1)).
Every worker contributes one *agent block* of 6 floats; agents are ordered AGVs first
(agv_0..), then pickers (picker_0..):

| field      | meaning                                                          |
|------------|------------------------------------------------------------------|
| cur_row    | current location (last location reached), normalised row        |
| cur_col    | ... normalised column                                            |
| tgt_row    | target location (= current location when idle), normalised row  |
| tgt_col    | ... normalised column                                            |
| busy       | 1 while travelling / queueing / picking / at the depot           |
| waiting    | AGV: 1 while it waits at an item location (queue or for a picker); picker: 1 while it waits at a location for an AGV |

An AGV's order is an *order block* of ``3 + 3 * K`` floats (K = the order profile's
``max_lines``): ``has_order``, ``complete`` (all lines received, heading to the depot),
``remaining / K``, then K line slots ``(present, row, col)`` in the order's line order
(sorted location ids); a received line's slot becomes (0, 0, 0).

| kind    | vector                                                               |
|---------|----------------------------------------------------------------------|
| agv     | own agent block (6) + all agent blocks (6 (V+P)) + own order block    |
| picker  | own agent block (6) + all agent blocks + every AGV's order block      |
| manager | all agent blocks + every AGV's order block + [orders not yet delivered / N] |

``state()`` = the manager observation. ``obs_offsets(kind, ...)`` gives the table
of (name, start, size) rows; docs/ptg.md prints it for the shipped layouts.
"""

from __future__ import annotations

AGENT_FIELDS = ("cur_row", "cur_col", "tgt_row", "tgt_col", "busy", "waiting")
ORDER_HEAD = ("has_order", "complete", "remaining_frac")
SLOT_FIELDS = ("present", "row", "col")
AGENT_DIM = len(AGENT_FIELDS)


def order_dim(max_lines: int) -> int:
    return len(ORDER_HEAD) + len(SLOT_FIELDS) * max_lines


def obs_offsets(kind: str, n_agvs: int, n_pickers: int, max_lines: int) -> list[tuple[str, int, int]]:
    """(name, start, size) of each part of a ``kind`` observation ("agv", "picker", "manager")."""
    n_agents = n_agvs + n_pickers
    od = order_dim(max_lines)
    rows: list[tuple[str, int]] = []
    if kind in ("agv", "picker"):
        rows.append(("self", AGENT_DIM))
    rows += [(f"agent[agv_{i}]", AGENT_DIM) for i in range(n_agvs)]
    rows += [(f"agent[picker_{i}]", AGENT_DIM) for i in range(n_pickers)]
    if kind == "agv":
        rows.append(("own_order", od))
    elif kind in ("picker", "manager"):
        rows += [(f"order[agv_{i}]", od) for i in range(n_agvs)]
        if kind == "manager":
            rows.append(("orders_left_frac", 1))
    else:
        raise ValueError(f"unknown observation kind {kind!r}")
    out, start = [], 0
    for name, size in rows:
        out.append((name, start, size))
        start += size
    assert start == obs_dim(kind, n_agvs, n_pickers, max_lines) or n_agents < 0
    return out


def obs_dim(kind: str, n_agvs: int, n_pickers: int, max_lines: int) -> int:
    n_agents = n_agvs + n_pickers
    od = order_dim(max_lines)
    if kind == "agv":
        return AGENT_DIM * (1 + n_agents) + od
    if kind == "picker":
        return AGENT_DIM * (1 + n_agents) + od * n_agvs
    if kind == "manager":
        return AGENT_DIM * n_agents + od * n_agvs + 1
    raise ValueError(f"unknown observation kind {kind!r}")


def offsets_markdown(n_agvs: int, n_pickers: int, max_lines: int) -> str:
    """Markdown table of the observation offsets, agent blocks collapsed."""
    lines = ["| kind | part | start | size |", "|---|---|---|---|"]
    for kind in ("agv", "picker", "manager"):
        rows = obs_offsets(kind, n_agvs, n_pickers, max_lines)
        merged: list[list] = []
        for name, start, size in rows:
            base = name.split("[")[0] + ("[agv_*]" if "[agv_" in name else "[picker_*]" if "[picker_" in name else "")
            if merged and merged[-1][0] == base:
                merged[-1][2] += size
            else:
                merged.append([base, start, size])
        for name, start, size in merged:
            lines.append(f"| {kind} | {name} | {start} | {size} |")
    return "\n".join(lines)
