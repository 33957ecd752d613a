#!/bin/sh
# Table I of Krnjaic et al. (IROS 2024) at a budget a 2-core machine affords.
# Run from the repository root (venv active):   sh benchmarks/results/table1_run.sh
# Background:  nohup sh benchmarks/results/table1_run.sh > results/table1.log 2>&1 &
#
# Phase 1: the heuristics on all six layouts (FM, PDM and NL on PTG; CTA on GTP), through `warehouse sweep`.
# Phase 2: the learners, through benchmarks/results/train_learning.sh (10,000-episode runs bounded by time,
#          lr 1e-3; see that script for the job list). Every phase is bounded by `timeout` and resumes
#          when this script is rerun (learners checkpoint on SIGTERM).
# Phase 3: the report over both, and a compact copy of the run folders (no checkpoints) that the
#          committed report can be rebuilt from.
set -u
WAREHOUSE=${WAREHOUSE:-"python -m warehouse"}   # or the installed `warehouse` script

OUT=${OUT:-results/table1}                                  # heuristic run folders (git-ignored)
LEARN=${LEARN:-results/learn}                               # learner run folders (git-ignored)
REPORT=${REPORT:-benchmarks/results/table1_report}         # committed report
COMPACT=${COMPACT:-benchmarks/results/table1_runs}         # committed small files of every run
HEUR_EPISODES=${HEUR_EPISODES:-50}
HEUR_SEEDS=${HEUR_SEEDS:-0-4}
WORKERS=${WORKERS:-2}
HEUR_LIMIT=${HEUR_LIMIT:-40m}
PHASES=${PHASES:-"heuristics learners report"}   # e.g. PHASES=report rebuilds the report from what exists
has() { case " $PHASES " in *" $1 "*) return 0;; esac; return 1; }

echo "table1: start $(date -u +%FT%TZ) out=$OUT learn=$LEARN"
# 1. heuristics (evaluation episodes per seed; seeds of the episodes derive from the run seed)
if has heuristics; then
timeout -k 60 "$HEUR_LIMIT" $WAREHOUSE sweep --algos fm pdm nearest --layouts ptg/small ptg/medium ptg/large ptg/disjoint \
    --seeds "$HEUR_SEEDS" --episodes "$HEUR_EPISODES" --workers "$WORKERS" --out "$OUT"
echo "table1: FM/PDM sweep exit $?"
timeout -k 60 "$HEUR_LIMIT" $WAREHOUSE sweep --algos cta --layouts gtp/small gtp/large \
    --seeds "$HEUR_SEEDS" --episodes "$HEUR_EPISODES" --workers "$WORKERS" --out "$OUT"
echo "table1: CTA sweep exit $?"
fi
# 2. learners
if has learners; then
OUT="$LEARN" sh benchmarks/results/train_learning.sh
echo "table1: learner runs exit $?"
fi
has report || exit 0

# 3. report from whatever there is (unfinished learner runs are scored on their last 50 episodes, marked *)
$WAREHOUSE report "$OUT" "$LEARN" -o "$REPORT" --include-partial
echo "table1: report exit $?"
rm -rf "$COMPACT"
mkdir -p "$COMPACT/table1" "$COMPACT/learn"
for pair in "$OUT:table1" "$LEARN:learn"; do
    src=${pair%%:*}; dst=$(cd "$COMPACT/${pair##*:}" && pwd)
    (cd "$src" && find . \( -name progress.csv -o -name final.json -o -name config.json -o -name spec.json \
        -o -name error.txt -o -name sweep.json \) -exec cp --parents {} "$dst/" \;)
done
# learner progress files: only the columns the report and the curves read (10,000 rows each)
find "$COMPACT/learn" -name progress.csv | while read -r f; do
    awk -F, '{ sub(/\r$/, "") } NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i }
             { print $col["episode"] "," $col["env_steps"] "," $col["pick_rate"] "," $col["entropy"] "," $col["manager_entropy"] }' \
        "$f" > "$f.tmp" && mv "$f.tmp" "$f"
done
echo "table1: done $(date -u +%FT%TZ); report in $REPORT, run files in $COMPACT"
