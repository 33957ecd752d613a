#!/bin/sh
# Table I of Krnjaic et al. (IROS 2024) at a budget a 2-core machine affords.
# Run from the repository root (venv active):   sh benchmarks/results/table1_run.sh
# Background:  nohup sh benchmarks/results/table1_run.sh > results/table1.log 2>&1 &
#
# Phase 1: the heuristics on all six layouts (FM, PDM on PTG; CTA on GTP).
# Phase 2: the six learners on the two small layouts (GTP, then PTG), a small training budget.
# Each phase is bounded by `timeout`; SIGTERM stops a sweep cleanly (learners
# checkpoint), so rerunning this script resumes where it stopped.
# Then: the report, and a compact copy of the run folders (no checkpoints) that
# the committed report can be rebuilt from.
set -u
WAREHOUSE=${WAREHOUSE:-"python -m warehouse"}   # or the installed `warehouse` script

OUT=${OUT:-results/table1}                                  # raw run folders (git-ignored)
REPORT=${REPORT:-benchmarks/results/table1_report}         # committed report
COMPACT=${COMPACT:-benchmarks/results/table1_runs}         # committed small files of every run
HEUR_EPISODES=${HEUR_EPISODES:-50}
HEUR_SEEDS=${HEUR_SEEDS:-0-4}
GTP_EPISODES=${GTP_EPISODES:-512}      # learners, GTP Small (multiples of the 32 lockstep envs)
PTG_EPISODES=${PTG_EPISODES:-128}      # learners, PTG Small (every PTG step is a decision: dearer)
LEARN_SEEDS=${LEARN_SEEDS:-0-2}
WORKERS=${WORKERS:-2}
HEUR_LIMIT=${HEUR_LIMIT:-40m}
GTP_LIMIT=${GTP_LIMIT:-60m}
PTG_LIMIT=${PTG_LIMIT:-60m}

echo "table1: start $(date -u +%FT%TZ) out=$OUT"
# 1. heuristics (evaluation episodes per seed; seeds of the episodes derive from the run seed)
timeout -k 60 "$HEUR_LIMIT" $WAREHOUSE sweep --algos fm pdm --layouts ptg/small ptg/medium ptg/large ptg/disjoint \
    --seeds "$HEUR_SEEDS" --episodes "$HEUR_EPISODES" --workers "$WORKERS" --out "$OUT"
echo "table1: FM/PDM sweep exit $?"
timeout -k 60 "$HEUR_LIMIT" $WAREHOUSE sweep --algos cta --layouts gtp/small gtp/large \
    --seeds "$HEUR_SEEDS" --episodes "$HEUR_EPISODES" --workers "$WORKERS" --out "$OUT"
echo "table1: CTA sweep exit $?"
# 2. learners (training episodes; the paper's hyperparameters = TrainConfig defaults, 32 envs in lockstep,
#    1 torch thread per run), GTP Small first (cheaper), then PTG Small
timeout -k 180 "$GTP_LIMIT" $WAREHOUSE sweep --algos iac snac seac hiac hsnac hseac --layouts gtp/small \
    --seeds "$LEARN_SEEDS" --episodes "$GTP_EPISODES" --workers "$WORKERS" --out "$OUT" --set tensorboard=false
echo "table1: GTP learner sweep exit $?"
timeout -k 180 "$PTG_LIMIT" $WAREHOUSE sweep --algos iac snac seac hiac hsnac hseac --layouts ptg/small \
    --seeds "$LEARN_SEEDS" --episodes "$PTG_EPISODES" --workers "$WORKERS" --out "$OUT" --set tensorboard=false
echo "table1: PTG learner sweep exit $?"

# 3. report from whatever finished (unfinished runs are listed, not scored)
$WAREHOUSE report "$OUT" -o "$REPORT"
echo "table1: report exit $?"
rm -rf "$COMPACT"
mkdir -p "$COMPACT"
COMPACT_ABS=$(cd "$COMPACT" && pwd)
(cd "$OUT" && find . \( -name progress.csv -o -name final.json -o -name config.json -o -name spec.json \
    -o -name error.txt -o -name sweep.json \) -exec cp --parents {} "$COMPACT_ABS/" \;)
echo "table1: done $(date -u +%FT%TZ); report in $REPORT, run files in $COMPACT"
