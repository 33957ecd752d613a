#!/bin/sh
# Learning-result runs (GTP Small, then PTG Medium), bounded by `timeout`. From the repository root, venv active:
#   nohup sh benchmarks/results/train_learning.sh > benchmarks/results/train_learning.log 2>&1 &
# A phase runs its jobs concurrently (the algorithms advance together, so a cut at any time compares them at
# about equal episode counts). Each job trains toward 10,000 episodes; `timeout` stops it with SIGTERM after
# LIMIT: the trainer finishes the episodes in flight, checkpoints and exits 143. Rerunning this script resumes
# every unfinished run (--resume). Summaries + curves at any time: sh benchmarks/results/train_summarise.sh
#
# Job = algo:seed:lr. Run folders: $OUT/<layout>_lr<lr>/<algo>/seed_<seed>.
# lr 1e-3 besides the paper's 3e-4 (the config default): at 3e-4 nothing moved in the first 800 episodes of
# the probes (train_probes_gtp_small.txt), and a shared 2-core machine may not afford 10,000 episodes per run.
set -u
W=${WAREHOUSE:-"python -m warehouse"}
OUT=${OUT:-results/learn}
LIMIT=${LIMIT:-75m}
ENVS=${ENVS:-32}
GTP_PHASES=${GTP_PHASES-"hiac:0:1e-3,hseac:0:1e-3,iac:0:1e-3,seac:0:1e-3 hiac:0:3e-4,hseac:0:3e-4,hiac:1:1e-3,hseac:1:1e-3 iac:1:1e-3,seac:1:1e-3,hsnac:0:1e-3,snac:0:1e-3"}
PTG_PHASES=${PTG_PHASES-"hseac:0:1e-3,iac:0:1e-3"}

one() {  # layout algo seed lr
    dir="$OUT/$(echo "$1" | tr / _)_lr$4/$2/seed_$3"
    if [ -f "$dir/final.json" ]; then echo "done: $dir"; return; fi
    mkdir -p "$(dirname "$dir")"
    resume=""
    [ -f "$dir/checkpoints/latest.pt" ] && resume="--resume"
    echo "$(date -u +%T) start $dir $resume"
    # shellcheck disable=SC2086
    timeout -k 300 "$LIMIT" $W train "$1" --algo "$2" --seed "$3" --episodes 10000 --envs "$ENVS" --lr "$4" \
        --out "$dir" --no-progress $resume > "$dir.log" 2>&1
    echo "$(date -u +%T) exit $? $dir"
}

phase() {  # layout "algo:seed:lr,..."
    for job in $(echo "$2" | tr , ' '); do
        a=$(echo "$job" | cut -d: -f1); s=$(echo "$job" | cut -d: -f2); l=$(echo "$job" | cut -d: -f3)
        one "$1" "$a" "$s" "$l" &
    done
    wait
}

for p in $GTP_PHASES; do phase gtp/small "$p"; sh benchmarks/results/train_summarise.sh; done
for p in $PTG_PHASES; do phase ptg/medium "$p"; sh benchmarks/results/train_summarise.sh; done
echo "$(date -u +%T) all phases over"
