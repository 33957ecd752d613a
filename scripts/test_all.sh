#!/usr/bin/env bash
# Every test of the project: the C++ library alone (ctest), then the Python
# package as installed (pytest). Run from an environment where the package and
# its [test] extra are installed (see README). Exits non-zero if either fails.
set -uo pipefail
mkdir -p "$(dirname "$0")/../build"
cd "$(dirname "$0")/.."
jobs=${WAREHOUSE_TEST_JOBS:-2}
status=0
prefix=$(python -m cmeel cmake 2>/dev/null || python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
if cmake -S . -B build/ctest -DWAREHOUSE_BUILD_PYTHON=OFF -DWAREHOUSE_BUILD_TESTS=ON \
        -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >build/ctest.configure.log 2>&1 \
   && cmake --build build/ctest -j"$jobs" >build/ctest.build.log 2>&1; then
    ctest --test-dir build/ctest --output-on-failure -j"$jobs" || status=1
else
    echo "C++ build for ctest failed:" >&2
    tail -n 40 build/ctest.configure.log build/ctest.build.log >&2 2>/dev/null
    status=1
fi
pytest -n "$jobs" -q "$@" || status=1
exit $status
