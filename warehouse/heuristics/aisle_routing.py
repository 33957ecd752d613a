"""Routes over a PTG layout's item locations: TSP or the classic aisle routings.

``route(layout, locs, start_loc, end_loc, method)`` orders item locations for one
worker. ``method``:

* ``"tsp"``: shortest route on the layout's distance matrix (``tsp.solve`` over the
  distinct aisle nodes the locations are served from; locations at one node stay
  together);
* ``"sshape"``: S-shape (traversal) routing: aisles holding stops one after the
  other, each traversed fully in alternating directions;
* ``"largest_gap"``: largest-gap routing: first and last aisles traversed fully,
  the others entered from the front and from the back up to their largest gap.

The aisle routings only fix the *visiting order*; workers still travel the
shortest path between consecutive stops.
"""

from __future__ import annotations

import numpy as np

from warehouse.heuristics import tsp

METHODS = ("tsp", "sshape", "largest_gap")


def check_routing(method: str) -> str:
    """``method`` if it names a routing; the policies check theirs when built, where a typo (``s-shape``) used
    to pass until the first route, mid-episode, as a traceback."""
    if method not in METHODS:
        raise ValueError(f"unknown routing {method!r}; choose one of {', '.join(METHODS)}")
    return method


def route(layout, locs, start_loc: int | None = None, end_loc: int | None = None,
          method: str = "tsp") -> np.ndarray:
    """Item locations ``locs`` in visiting order (int64 array)."""
    locs = np.unique(np.asarray(locs, dtype=np.int64))
    if locs.size <= 1:
        return locs
    if method == "sshape":
        return sshape_order(layout, locs, start_loc)
    if method == "largest_gap":
        return largest_gap_order(layout, locs, start_loc)
    check_routing(method)
    di = layout.location_dist_index
    nodes = di[locs]
    uniq = np.unique(nodes)
    start = None if start_loc is None else int(di[start_loc])
    end = None if end_loc is None else int(di[end_loc])
    if uniq.size == 1:
        order_nodes = uniq
    else:
        stops = uniq if start is None else uniq[uniq != start]
        order_nodes = tsp.solve(layout.dist_m, stops, start=start, end=end)
        if start is not None and start in uniq:
            order_nodes = np.concatenate(([start], order_nodes))
        if end is not None and end in uniq and end not in order_nodes:
            order_nodes = np.concatenate((order_nodes, [end]))
    rank = np.empty(int(layout.dist_m.shape[0]), dtype=np.int64)
    rank[order_nodes] = np.arange(order_nodes.size)
    return locs[np.argsort(rank[nodes], kind="stable")]


def _aisle_axis_pos(layout, locs: np.ndarray) -> np.ndarray:
    """Position of each location along its aisle (the coordinate that varies within it)."""
    rc = layout.location_cell[locs].astype(np.float64)
    aisles = layout.location_aisle[locs]
    pos = np.empty(locs.size)
    for a in np.unique(aisles):
        sel = aisles == a
        all_in = layout.location_cell[layout.location_aisle == a]
        axis = 0 if np.ptp(all_in[:, 0]) >= np.ptp(all_in[:, 1]) else 1
        pos[sel] = rc[sel, axis]
    return pos


def sshape_order(layout, locs, start_loc: int | None = None) -> np.ndarray:
    """S-shape (traversal) routing: visit aisles holding stops one after another,
    traversing each one fully in alternating directions.

    Aisles are taken in increasing (section, aisle) order, starting from the end
    nearer ``start_loc``; stops without an aisle (delivery) go last.
    """
    locs = np.unique(np.asarray(locs, dtype=np.int64))
    if locs.size <= 1:
        return locs
    aisle = layout.location_aisle[locs]
    sect = layout.location_section[locs]
    pos = _aisle_axis_pos(layout, locs)
    keys = sorted(set(zip(sect.tolist(), aisle.tolist())))
    if start_loc is not None and len(keys) > 1:
        first = locs[(sect == keys[0][0]) & (aisle == keys[0][1])][0]
        lastl = locs[(sect == keys[-1][0]) & (aisle == keys[-1][1])][0]
        if layout.location_distance(start_loc, lastl) < layout.location_distance(start_loc, first):
            keys = keys[::-1]
    out = []
    # Start each traversal from the aisle end nearer the start (front = low pos by default).
    ascending = True
    if start_loc is not None:
        sel0 = (sect == keys[0][0]) & (aisle == keys[0][1])
        p0 = pos[sel0]
        lo, hi = locs[sel0][np.argmin(p0)], locs[sel0][np.argmax(p0)]
        ascending = layout.location_distance(start_loc, lo) <= layout.location_distance(start_loc, hi)
    for sc, ai in keys:
        sel = (sect == sc) & (aisle == ai)
        o = np.argsort(pos[sel], kind="stable")
        if not ascending:
            o = o[::-1]
        out.append(locs[sel][o])
        ascending = not ascending
    return np.concatenate(out)


def largest_gap_order(layout, locs, start_loc: int | None = None) -> np.ndarray:
    """Largest-gap routing: the first and last aisles are traversed fully; in the
    others the picker enters from the front and from the back up to the largest
    gap between stops. Visiting order: first aisle (front to back), back parts
    of the middle aisles, last aisle (back to front), front parts of the middle
    aisles on the way back. Per section, sections in index order.
    """
    locs = np.unique(np.asarray(locs, dtype=np.int64))
    if locs.size <= 1:
        return locs
    aisle = layout.location_aisle[locs]
    sect = layout.location_section[locs]
    pos = _aisle_axis_pos(layout, locs)
    out = []
    for sc in np.unique(sect):
        s_sel = sect == sc
        aisles = np.unique(aisle[s_sel])
        if aisles.size == 1:
            sel = s_sel & (aisle == aisles[0])
            out.append(locs[sel][np.argsort(pos[sel], kind="stable")])
            continue
        # Aisle extent (front = min pos) from all its locations.
        front, back = [], []
        ext_lo = pos[s_sel].min()
        ext_hi = pos[s_sel].max()
        for k, ai in enumerate(aisles):
            sel = s_sel & (aisle == ai)
            p = pos[sel]
            o = np.argsort(p, kind="stable")
            l_sorted, p_sorted = locs[sel][o], p[o]
            if k == 0:
                front.append(l_sorted)           # traversed front -> back
                continue
            if k == aisles.size - 1:
                back.append(l_sorted[::-1])      # traversed back -> front
                continue
            gaps = np.diff(np.concatenate(([ext_lo], p_sorted, [ext_hi])))
            g = int(np.argmax(gaps))             # stops [0, g) from front, [g, ..) from back
            back.append(l_sorted[g:][::-1])
            front.insert(1, l_sorted[:g])        # front parts visited in reverse aisle order
        # Order: first aisle, back parts (increasing aisle), last aisle, front parts (decreasing).
        seq = [front[0]] + back[:-1] + [back[-1]] + front[1:]
        out.append(np.concatenate([x for x in seq if x.size]))
    return np.concatenate(out)
