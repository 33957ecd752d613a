#!/usr/bin/env bash
# Editable install for development: `python -m warehouse` inside the checkout then finds the C++ core (a plain
# `pip install .` leaves the checkout's warehouse/ without it, and every simulating command warns). Serialised
# with flock because several developers may share one checkout and one build folder.
set -euo pipefail
cd "$(dirname "$0")/.."
# Without build isolation pip does not fetch the build requirements: say which are missing instead of a traceback
missing=$(python - <<'PY'
import importlib.metadata
needed = ("scikit-build-core", "pybind11", "cmeel-eigen")   # [build-system] requires in pyproject.toml
missing = []
for name in needed:
    try:
        importlib.metadata.distribution(name)
    except importlib.metadata.PackageNotFoundError:
        missing.append(name)
print(" ".join(missing))
PY
)
if [ -n "$missing" ]; then
    echo "scripts/dev_install.sh builds without isolation, so this environment needs the build requirements" \
         "([build-system] requires in pyproject.toml, versions there): pip install $missing" >&2
    exit 1
fi
exec flock /tmp/warehouse-build.lock python -m pip install -q --no-build-isolation --no-deps -e . -Cbuild-dir=build/editable
