"""Which pickers own which zones, for the heuristics whose pickers keep to zones (PDM, CTA)."""

from __future__ import annotations

import numpy as np


def split_groups(n: int, groups: int) -> list[range]:
    """``n`` items in ``groups`` contiguous runs whose sizes differ by at most one, the longer first."""
    k, m = divmod(n, groups)
    return [range(i * k + min(i, m), (i + 1) * k + min(i + 1, m)) for i in range(groups)]


def zone_owners(n_zones: int, n_pickers: int) -> np.ndarray:
    """bool [n_pickers, n_zones + 1]: picker p owns zone z (the last column, the delivery locations' zone id, is
    no one's). With no more pickers than zones each picker owns a contiguous group of zones; with more, the
    pickers are split over the zones and a zone's pickers share it (one picker per zone left the others idle)."""
    owns = np.zeros((n_pickers, n_zones + 1), dtype=bool)
    if n_pickers == 0 or n_zones == 0:
        return owns
    if n_pickers <= n_zones:
        for p, zones in enumerate(split_groups(n_zones, n_pickers)):
            owns[p, list(zones)] = True
    else:
        for z, pickers in enumerate(split_groups(n_pickers, n_zones)):
            owns[list(pickers), z] = True
    return owns
