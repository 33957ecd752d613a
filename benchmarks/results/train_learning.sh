#!/bin/sh
# Learning-result runs, bounded by `timeout`, PARALLEL at a time (one per core). From the repository root, venv active,
# checkout installed in place (scripts/dev_install.sh):
#   nohup sh benchmarks/results/train_learning.sh > benchmarks/results/train_learning.log 2>&1 &
# Job = layout:algo:seed:lr, run in the order given. Each job trains toward EPISODES (10,000) episodes; `timeout` stops it with
# SIGTERM after LIMIT: the trainer finishes the episodes in flight, checkpoints and exits 143. Rerunning this
# script resumes every unfinished run (--resume) and skips finished ones. Summaries + curves at any time:
#   sh benchmarks/results/train_summarise.sh
# Run folders: $OUT/<layout>_lr<lr>/<algo>/seed_<seed>; with EPISODES other than 10,000, $OUT/<layout>_lr<lr>_ep<N>/...
# (a smaller budget is its own run, never a resume of a 10,000-episode one).
# GTP at lr 1e-3 besides the paper's 3e-4 (the config default): at 3e-4 nothing moved in the first 800 episodes
# of the probes (train_probes_gtp_small.txt), and a shared 2-core machine cannot afford 10,000 episodes per run.
set -u
W=${WAREHOUSE:-"python -m warehouse"}
OUT=${OUT:-results/learn}
LIMIT=${LIMIT:-3h}
ENVS=${ENVS:-32}
EPISODES=${EPISODES:-10000}
TRAIN_ARGS=${TRAIN_ARGS:-}   # extra `warehouse train` flags for every job, e.g. "--entropy-schedule linear" (pick an OUT)
PARALLEL=${PARALLEL:-2}
# The runs behind benchmarks/results/train_*.txt and the learner rows of Table I (ptg/medium at the paper's 3e-4:
# at 1e-3 its manager collapsed within 400 episodes, see train_manager_ablation.txt):
JOBS=${JOBS-"gtp/small:hiac:0:1e-3 gtp/small:hseac:0:1e-3 gtp/small:iac:0:1e-3 gtp/small:seac:0:1e-3
gtp/small:hiac:1:1e-3 gtp/small:hseac:1:1e-3 gtp/small:iac:1:1e-3 ptg/medium:hseac:0:3e-4
gtp/small:hseac:2:1e-3 gtp/small:hiac:2:1e-3 gtp/small:hsnac:0:1e-3 gtp/small:iac:2:1e-3 gtp/small:snac:0:1e-3"}

one() {  # layout:algo:seed:lr
    layout=$(echo "$1" | cut -d: -f1); algo=$(echo "$1" | cut -d: -f2)
    seed=$(echo "$1" | cut -d: -f3); lr=$(echo "$1" | cut -d: -f4)
    budget=""
    [ "$EPISODES" = 10000 ] || budget="_ep$EPISODES"
    dir="$OUT/$(echo "$layout" | tr / _)_lr$lr$budget/$algo/seed_$seed"
    if [ -f "$dir/final.json" ]; then echo "done: $dir"; return; fi
    mkdir -p "$(dirname "$dir")"
    resume=""
    [ -f "$dir/checkpoints/latest.pt" ] && resume="--resume"
    echo "$(date -u +%T) start $dir $resume"
    # shellcheck disable=SC2086
    timeout -k 300 "$LIMIT" $W train "$layout" --algo "$algo" --seed "$seed" --episodes "$EPISODES" --envs "$ENVS" \
        --lr "$lr" --out "$dir" --no-progress $TRAIN_ARGS $resume > "$dir.log" 2>&1
    echo "$(date -u +%T) exit $? $dir"
}

if [ "${1:-}" = "--one" ]; then one "$2"; exit 0; fi
. benchmarks/results/check_native_core.sh
check_native_core "$W" train_learning.sh
# shellcheck disable=SC2086
printf '%s\n' $JOBS | xargs -P "$PARALLEL" -I JOB sh "$0" --one JOB
# The summaries are of results/ run sets, beside the committed copies of the same name under table1_runs/: an OUT
# elsewhere (a scratch folder) would be summarised together with the committed runs of its folder's name and its
# table written among the records, so it is left to be summarised, or compared, by hand.
case $OUT in
    results/*|./results/*|"$(pwd)"/results/*) sh benchmarks/results/train_summarise.sh;;
    *) echo "$(date -u +%T) $OUT is outside results/: no summary written (benchmarks/plot_train_curves.py compares"\
            "its runs; train_summarise.sh would pool them with table1_runs/$(basename "$OUT") unless COMPACT names a" \
            "folder of their own)";;
esac
echo "$(date -u +%T) all jobs over"
