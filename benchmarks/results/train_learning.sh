#!/bin/sh
# Learning-result runs of the learners on GTP Small (then PTG Medium), bounded by `timeout`.
# From the repository root, venv active:
#   nohup sh benchmarks/results/train_learning.sh > benchmarks/results/train_learning.log 2>&1 &
# A phase runs its jobs concurrently (all algorithms advance together, so a cut at any time compares
# them at equal episode counts); each job trains toward 10,000 episodes and `timeout` stops it with
# SIGTERM after LIMIT: the trainer finishes the episodes in flight, checkpoints and exits 143.
# Rerunning this script resumes every unfinished run (--resume) for another LIMIT.
# Summaries + curves (also at any time): sh benchmarks/results/train_summarise.sh
#
# LR: 1e-3, not the paper's 3e-4 (the config default): on this machine a run affords a few thousand
# episodes, not 10,000, and at 3e-4 nothing moves in the first 800 episodes (train_probes_gtp_small.txt).
set -u
W=${WAREHOUSE:-"python -m warehouse"}
OUT=${OUT:-results/learn}                 # run folders (git-ignored)
LIMIT=${LIMIT:-120m}
ENVS=${ENVS:-8}
LR=${LR:-1e-3}
GTP_PHASES=${GTP_PHASES:-"hiac:0,hseac:0,iac:0,seac:0 hiac:1,hseac:1,iac:1,seac:1"}
PTG_PHASES=${PTG_PHASES:-"hseac:0,iac:0"}

one() {  # layout algo seed
    dir="$OUT/$(echo "$1" | tr / _)/$2/seed_$3"
    if [ -f "$dir/final.json" ]; then echo "done: $dir"; return; fi
    mkdir -p "$(dirname "$dir")"
    resume=""
    [ -f "$dir/checkpoints/latest.pt" ] && resume="--resume"
    echo "$(date -u +%T) start $dir $resume"
    # shellcheck disable=SC2086
    timeout -k 300 "$LIMIT" $W train "$1" --algo "$2" --seed "$3" --episodes 10000 --envs "$ENVS" --lr "$LR" \
        --out "$dir" --no-progress $resume > "$dir.log" 2>&1
    echo "$(date -u +%T) exit $? $dir"
}

phase() {  # layout "algo:seed,algo:seed,..."
    for job in $(echo "$2" | tr , ' '); do
        one "$1" "${job%%:*}" "${job##*:}" &
    done
    wait
}

for p in $GTP_PHASES; do phase gtp/small "$p"; sh benchmarks/results/train_summarise.sh gtp; done
for p in $PTG_PHASES; do phase ptg/medium "$p"; sh benchmarks/results/train_summarise.sh ptg; done
echo "$(date -u +%T) all phases over"
