"""The paper's results, Krnjaic et al. 2024 Table I, which the report sets beside ours."""

from __future__ import annotations

from warehouse.experiments.row_names import LAYOUT_ORDER

# Krnjaic et al. 2024, Table I (mean, ± half-width), order-lines per hour; see FACTS.md §2.
PAPER_TABLE: dict[tuple[str, str], tuple[float, float]] = {}
_PAPER_ROWS = {
    "fm": [(901.3, 1.9), (1098.1, 3.8), (1230.2, 5.1), (568.4, 1.7), None, None],
    "pdm": [(783.6, 2.8), (982.2, 4.0), (1123.9, 4.9), (677.4, 2.1), None, None],
    "cta": [None, None, None, None, (52.7, 0.9), (67.1, 0.8)],
    "iac": [(1053.0, 2.8), (1206.4, 4.2), (1263.9, 5.8), (733.2, 2.7), (65.2, 0.5), (80.4, 0.6)],
    "snac": [(990.9, 2.8), (1142.7, 4.3), (1235.0, 5.7), (688.7, 2.7), (60.8, 0.7), (72.1, 0.9)],
    "seac": [(1019.7, 2.9), (1185.1, 5.1), (1262.9, 5.7), (739.8, 2.4), (64.8, 0.4), (82.2, 0.5)],
    "hiac": [(1025.9, 4.3), (1232.1, 4.8), (1354.2, 5.9), (794.1, 2.7), (66.7, 0.3), (86.0, 0.5)],
    "hsnac": [(1030.8, 3.8), (1232.8, 5.1), (1363.8, 6.0), (796.9, 2.4), (66.0, 0.7), (85.0, 0.5)],
    "hseac": [(1028.2, 3.9), (1242.1, 5.0), (1370.9, 5.7), (803.5, 2.6), (64.6, 0.4), (84.8, 0.6)],
}
for _algo, _cells in _PAPER_ROWS.items():
    for _layout, _cell in zip(LAYOUT_ORDER, _cells):
        if _cell is not None:
            PAPER_TABLE[(_algo, _layout)] = _cell
