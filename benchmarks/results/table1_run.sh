#!/bin/sh
# Table I of Krnjaic et al. (IROS 2024) at a budget a 2-core machine affords.
# Run from the repository root (venv active, checkout installed in place by scripts/dev_install.sh, so that
# `python -m warehouse` finds the C++ core):   sh benchmarks/results/table1_run.sh
# Background:  nohup sh benchmarks/results/table1_run.sh > results/table1.log 2>&1 &
#
# Phase 1: the heuristics on all six layouts (FM, PDM, NL and CN on PTG; CTA on GTP) and the rollout planner on PTG
# Small and Medium, through `warehouse sweep`.
# Phase 2: the learners, through benchmarks/results/train_learning.sh (10,000-episode runs bounded by time,
#          lr 1e-3; see that script for the job list). Every phase is bounded by `timeout` and resumes
#          when this script is rerun (learners checkpoint on SIGTERM).
# Phase 3: a compact copy of the run folders (no checkpoints; committed), and the report built from it.
set -u
WAREHOUSE=${WAREHOUSE:-"python -m warehouse"}   # or the installed `warehouse` script

OUT=${OUT:-results/table1}                                  # heuristic run folders (git-ignored)
LEARN=${LEARN:-results/learn}                               # learner run folders (git-ignored)
# runs with options beyond the paper (distance features, zone distance features): rows of their own ("HSEAC +dist +zone")
VARIANTS=${VARIANTS:-"learn_distance learn_zone learn_zone_nonoop learn_distance_nonoop learn_prior learn_coord learn_zonecoord learn_expert learn_expert_rollout learn_warm_rollout learn_lookahead learn_lookahead_seq learn_lookahead_sure learn_lookahead_p2000 learn_cnbar learn_tlb learn_slots learn_gae1 learn_gae4 learn_mentropy learn_mentropy0 learn_mentropy3"}   # folders under results/, as train_learning.sh's OUT
# (learn_lookahead, learn_lookahead_seq, learn_lookahead_sure, learn_lookahead_p2000: HSEAC with lookahead features,
#  planning as an input;
#  commands in train_ptg_lookahead.txt;
#  learn_cnbar: CN's move as the only input, no tries; commands in train_ptg_medium_cnbar_lr3e-4_ep1000.txt;
#  learn_tlb: --time-limit-bootstrap, GTP Small; commands in train_gtp_small_tlb_vs_plain_lr1e-3.txt;
#  learn_slots: --zone-slot-actor, GTP Small; commands in train_gtp_small_slots_lr1e-3.txt;
#  learn_gae1, learn_gae4: --gae-successors 1 / 4, GTP Small; commands in train_gtp_small_gae_successors_vs_plain_lr1e-3.txt;
#  learn_mentropy: --manager-entropy-coef 0.001, GTP Small; commands in train_gtp_small_manager_entropy_blocks.txt;
#  learn_mentropy0, learn_mentropy3: 0 and 0.003; commands in train_gtp_small_manager_entropy_dose_blocks.txt)
REPORT=${REPORT:-benchmarks/results/table1_report}         # committed report
COMPACT=${COMPACT:-benchmarks/results/table1_runs}         # committed small files of every run
HEUR_EPISODES=${HEUR_EPISODES:-50}
HEUR_SEEDS=${HEUR_SEEDS:-0-4}
WORKERS=${WORKERS:-2}
HEUR_LIMIT=${HEUR_LIMIT:-40m}
PHASES=${PHASES:-"heuristics learners report"}   # e.g. PHASES=report rebuilds the report from what exists
has() { case " $PHASES " in *" $1 "*) return 0;; esac; return 1; }
# before phase 1, not hours in at the first learner; the report alone needs no core
if has heuristics || has learners; then
    . benchmarks/results/check_native_core.sh
    check_native_core "$WAREHOUSE" table1_run.sh
fi

echo "table1: start $(date -u +%FT%TZ) out=$OUT learn=$LEARN"
# 1. heuristics (evaluation episodes per seed; seeds of the episodes derive from the run seed)
if has heuristics; then
timeout -k 60 "$HEUR_LIMIT" $WAREHOUSE sweep --algos fm pdm nearest coordinated --layouts ptg/small ptg/medium ptg/large ptg/disjoint \
    --seeds "$HEUR_SEEDS" --episodes "$HEUR_EPISODES" --workers "$WORKERS" --out "$OUT"
echo "table1: FM/PDM sweep exit $?"
timeout -k 60 "$HEUR_LIMIT" $WAREHOUSE sweep --algos cta --layouts gtp/small gtp/large \
    --seeds "$HEUR_SEEDS" --episodes "$HEUR_EPISODES" --workers "$WORKERS" --out "$OUT"
echo "table1: CTA sweep exit $?"
# The rollout planner that does not know the order queue (not in the paper), on PTG Small and Medium: 5 seeds x 50
# episodes take about 20 (Small) and 35 (Medium) minutes on 2 cores with its C++ tries (docs/ptg.md).
timeout -k 60 "$HEUR_LIMIT" $WAREHOUSE sweep --algos "rollout:horizon_s=300,future_orders=resampled,future_samples=8,depart_z=2" \
    --layouts ptg/small ptg/medium --seeds "$HEUR_SEEDS" --episodes "$HEUR_EPISODES" --workers "$WORKERS" --out "$OUT"
echo "table1: planner sweep exit $?"
# The same planner with more search (5 candidates, a 150 s horizon, 16 draws; ptg_rollout_search.txt), on PTG Small and
# Medium: 10-35 s per episode, about 45 (Small) and 70 (Medium) minutes on 2 cores.
timeout -k 60 "${PLANNER_LIMIT:-150m}" $WAREHOUSE sweep --algos "rollout:candidates=5,horizon_s=150,future_orders=resampled,future_samples=16,depart_z=2" \
    --layouts ptg/small ptg/medium --seeds "$HEUR_SEEDS" --episodes "$HEUR_EPISODES" --workers "$WORKERS" --out "$OUT"
echo "table1: stronger planner sweep exit $?"
# Where its search saturates (32 draws; ptg_rollout_search.txt), on PTG Small and Medium: with session 17's faster tries
# 6-10 s (Small) and 15-20 s (Medium) per episode, about 20 and 45 minutes on 2 cores.
timeout -k 60 "${PLANNER32_LIMIT:-120m}" $WAREHOUSE sweep --algos "rollout:candidates=5,horizon_s=150,future_orders=resampled,future_samples=32,depart_z=2" \
    --layouts ptg/small ptg/medium --seeds "$HEUR_SEEDS" --episodes "$HEUR_EPISODES" --workers "$WORKERS" --out "$OUT"
echo "table1: 32-draw planner sweep exit $?"
fi
# 2. learners
if has learners; then
OUT="$LEARN" sh benchmarks/results/train_learning.sh
echo "table1: learner runs exit $?"
fi
has report || exit 0

# 3. a compact copy of the run folders, then the report from it (unfinished learner runs are scored on
# their last 50 episodes, marked *). compact_runs.sh overwrites what it copies and keeps the rest, so
# runs whose git-ignored folders are gone still count as they were copied.
sh benchmarks/results/compact_runs.sh "$OUT" "$COMPACT/table1"
sh benchmarks/results/compact_runs.sh "$LEARN" "$COMPACT/learn"
sources="$COMPACT/table1 $COMPACT/learn"
for v in $VARIANTS; do
    sh benchmarks/results/compact_runs.sh "results/$v" "$COMPACT/$v"
    [ -d "$COMPACT/$v" ] && sources="$sources $COMPACT/$v"
done
# shellcheck disable=SC2086
$WAREHOUSE report $sources -o "$REPORT" --include-partial
echo "table1: report exit $?"
echo "table1: done $(date -u +%FT%TZ); report in $REPORT, run files in $COMPACT"
