"""Person-to-Goods environment: event-driven simulation in seconds (docs/ptg.md).

``PTGEnv(layout)`` implements ``warehouse.envs.api.ArrayEnv`` over any compiled PTG layout.
"""

from warehouse.envs.ptg.env import PTGEnv, check_ptg_layout

__all__ = ["PTGEnv", "check_ptg_layout"]
