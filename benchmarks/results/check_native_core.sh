# Sourced by the benchmark scripts (from the repository root): `check_native_core "$W" SCRIPT` refuses to start when
# W, `PYTHON -m warehouse`, would run without the whole C++ core (warehouse/native_core.py says why and what fixes
# it). Run here, `python -m warehouse` imports this checkout's warehouse/, which after a plain `pip install .` holds
# no build: hours of runs would go by in pure Python and record its steps/s. ALLOW_PURE_PYTHON=1 lets them. An
# installed `warehouse` command is not checked here: each of its runs warns on its own.
check_native_core() {
    py=${1%% -m warehouse}
    [ "$py -m warehouse" = "$1" ] || return 0
    [ "${ALLOW_PURE_PYTHON:-0}" = 1 ] && return 0
    if ! problem=$($py -c "from warehouse import native_core; print(native_core.problem() or '')" 2>&1); then
        echo "$2: \`$1\` cannot start from $(pwd): $problem" >&2
        exit 1
    fi
    [ -z "$problem" ] && return 0
    echo "$2: $problem (ALLOW_PURE_PYTHON=1 runs anyway)" >&2
    exit 1
}
