#!/usr/bin/env bash
# Editable install for development: `python -m warehouse` inside the checkout then finds the C++ core (a plain
# `pip install .` leaves the checkout's warehouse/ without it, and every simulating command warns). Serialised
# with flock because several developers may share one checkout and one build folder.
set -euo pipefail
cd "$(dirname "$0")/.."
# Without build isolation pip does not fetch the build requirements: say which are missing instead of a traceback
missing=$(python - <<'PY'
import importlib.util
needed = {"scikit-build-core": "scikit_build_core", "pybind11": "pybind11", "cmeel-eigen": "cmeel"}
print(" ".join(name for name, module in needed.items() if importlib.util.find_spec(module) is None))
PY
)
if [ -n "$missing" ]; then
    echo "scripts/dev_install.sh builds without isolation, so this environment needs the build requirements" \
         "([build-system] requires in pyproject.toml): pip install $missing" >&2
    exit 1
fi
exec flock /tmp/warehouse-build.lock python -m pip install -q --no-build-isolation --no-deps -e . -Cbuild-dir=build/editable
