"""Whether the C++ core (``warehouse._core``) is there whole, and what to say when it is not.

Every user of the core falls back to pure Python when an import of it fails, which gives the same numbers more slowly
(benchmarks/results/native_fallback.txt: GTP episodes about 6x, GTP training about 2.5x, PTG heuristics alike; the
rollout planner's tries 15-60x, README's speed table). The fallback is silent by design, so that layouts and the envs
work anywhere, and that makes a missing core easy to miss: ``python -m warehouse`` inside a source checkout after a
plain ``pip install .`` imports the checkout's ``warehouse/``, which holds no build. ``problem()`` names what is wrong
and what fixes it.
"""

from __future__ import annotations

import importlib
import os

# What the Python side takes from the core (each with a fallback): a build without one of them is from older sources
NAMES = ("distance_matrix", "grid_paths", "GtpKernel", "GtpBatch", "PtgRolloutModel", "choose_without_replacement",
         "draw_order_locations")

SLOWER = ("the same numbers, more slowly (GTP episodes about 6x, GTP training about 2.5x, the rollout planner's "
          "tries 15-60x)")


def problem() -> str | None:
    """None when the core imports and has every name in ``NAMES``; else one sentence: what is wrong, what fixes it."""
    import warehouse
    package_dir = os.path.dirname(os.path.abspath(warehouse.__file__))
    try:
        core = importlib.import_module("warehouse._core")
    except ModuleNotFoundError as err:
        if err.name != "warehouse._core":   # the core is there but needs a module that is not
            return _fails_to_load(package_dir, err)
        return (f"the C++ core warehouse._core is not in {package_dir}, so routing and the simulators run in pure "
                f"Python: {SLOWER}. A source checkout's warehouse/ holds no build, and `python -m warehouse` run "
                "inside the checkout imports it instead of the installed package: use the installed `warehouse` "
                "command there, or build the checkout in place with scripts/dev_install.sh")
    except ImportError as err:
        return _fails_to_load(package_dir, err)
    missing = [name for name in NAMES if not hasattr(core, name)]
    if missing:
        return (f"the C++ core {getattr(core, '__file__', 'warehouse._core')} lacks {', '.join(missing)} (a build of "
                f"older sources), so those parts run in pure Python: {SLOWER}. Rebuild it: pip install . again, or "
                "scripts/dev_install.sh in a source checkout")
    return None


def _fails_to_load(package_dir: str, err: ImportError) -> str:
    return (f"the C++ core warehouse._core in {package_dir} fails to load ({err}), so routing and the simulators "
            f"run in pure Python: {SLOWER}. Rebuild it for this Python: pip install . again, or "
            "scripts/dev_install.sh in a source checkout")
