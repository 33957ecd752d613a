"""warehouse: order-picking with robotic and human co-workers.

Layouts (JSON) -> spec -> CompiledLayout -> environments (GTP, PTG) -> policies
(heuristics, learners) -> experiments. Nothing here imports torch; only
``warehouse.learn`` does.
"""

__version__ = "0.1.0"
