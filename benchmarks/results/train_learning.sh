#!/bin/sh
# Learning-result runs for the learners (GTP Small, PTG Medium), bounded by `timeout`.
# Run from the repository root with the venv active:
#   nohup sh benchmarks/results/train_learning.sh > benchmarks/results/train_learning.log 2>&1 &
# Each run trains toward the paper's 10,000 episodes; `timeout` sends SIGTERM at its limit, the
# trainer finishes the episodes in flight, checkpoints and exits, so rerunning this script resumes
# every run (`--resume`) and extends it by another LIMIT. Two runs at a time (2 cores, 1 thread each).
# Summaries + curves: benchmarks/results/train_gtp_small.txt/.png, train_ptg_medium.txt/.png.
set -u
W=${WAREHOUSE:-"python -m warehouse"}
OUT=${OUT:-results/learn}                 # run folders (git-ignored)
LIMIT=${LIMIT:-40m}                       # per run and phase
ENVS=${ENVS:-8}
GTP_PHASES=${GTP_PHASES:-"hiac:0,hseac:0 iac:0,seac:0 hiac:1,hseac:1 iac:1,seac:1"}
PTG_PHASES=${PTG_PHASES:-"hseac:0,iac:0"}

one() {  # layout algo seed
    dir="$OUT/$(echo "$1" | tr / _)/$2/seed_$3"
    if [ -f "$dir/final.json" ]; then echo "done: $dir"; return; fi
    resume=""
    [ -f "$dir/checkpoints/latest.pt" ] && resume="--resume"
    echo "$(date -u +%T) start $dir $resume"
    timeout -k 120 "$LIMIT" $W train "$1" --algo "$2" --seed "$3" --episodes 10000 --envs "$ENVS" \
        --out "$dir" --no-progress $resume > "$dir.log" 2>&1
    echo "$(date -u +%T) exit $? $dir"
}

phase() {  # layout "algo:seed,algo:seed"
    mkdir -p "$OUT/$(echo "$1" | tr / _)"
    for job in $(echo "$2" | tr , ' '); do
        mkdir -p "$OUT/$(echo "$1" | tr / _)/${job%%:*}"
        one "$1" "${job%%:*}" "${job##*:}" &
    done
    wait
}

summarise() {  # layout baseline-name=value name
    PYTHONPATH=. python benchmarks/plot_train_curves.py "$OUT/$(echo "$1" | tr / _)"/*/seed_* \
        --baseline "$2" --smooth 100 --title "$1: training pick rate" \
        --png "benchmarks/results/train_$3.png" --out "benchmarks/results/train_$3.txt"
}

for p in $GTP_PHASES; do phase gtp/small "$p"; summarise gtp/small CTA=53.70 gtp_small; done
for p in $PTG_PHASES; do phase ptg/medium "$p"; summarise ptg/medium FM=1225.7 ptg_medium; done
echo "$(date -u +%T) all phases over"
