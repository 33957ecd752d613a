#!/usr/bin/env bash
# Editable install for development. Serialised with flock because several
# developers may share one checkout and one build folder.
set -euo pipefail
cd "$(dirname "$0")/.."
exec flock /tmp/warehouse-build.lock python -m pip install -q --no-build-isolation --no-deps -e . -Cbuild-dir=build/editable
