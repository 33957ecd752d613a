#!/bin/sh
# Summaries and curves of the learning runs so far (finished or not): sh benchmarks/results/train_summarise.sh
# One table + PNG per run set: benchmarks/results/train_<set>.txt / .png
# Ablations of the manager (OUT=results/learn_ablation): gtp_small_jointcredit_lr1e-3 (the paper's eq. 1 as one
# reward, plain heads) and gtp_small_plainheads_lr1e-3 (worker credit, plain heads); the defaults are in results/learn.
# Runs whose git-ignored folders are gone still count through their compact copies (table1_run.sh, compact_runs.sh):
# a run is read from $OUT when its folder is there, else from $COMPACT. Notes written by hand below a summary's
# generated part (after its "# (* = run not finished" line) are kept when the summary is rebuilt.
set -u
OUT=${OUT:-results/learn}
COMPACT=${COMPACT:-benchmarks/results/table1_runs/$(basename "$OUT")}
# Run sets of other OUT folders (e.g. results/learn_entropy_linear) are named after the folder, so that they never
# overwrite the defaults' files: train_gtp_small_entropy_linear_lr1e-3.txt.
case $OUT in
    results/learn|results/learn_ablation) tag="";;
    *) tag="_$(basename "$OUT" | sed 's/^learn_//')";;
esac
# Baselines: the best heuristic over 100 seeded episodes (gtp_cta_fidelity.txt, ptg_calibration.txt); on PTG also CN
# (coordinated nearest, Table I), the expert the "+fromCN" learners start from.
for name in $(ls -d "$OUT"/*_lr* "$COMPACT"/*_lr* 2>/dev/null | xargs -n1 basename | sort -u); do
    runs=""
    for rel in $( (cd "$OUT/$name" 2>/dev/null && ls -d -- */seed_*/); (cd "$COMPACT/$name" 2>/dev/null && ls -d -- */seed_*/) ); do
        case " $runs " in *"/$name/$rel "*) continue;; esac
        if [ -d "$OUT/$name/$rel" ]; then runs="$runs $OUT/$name/$rel"; else runs="$runs $COMPACT/$name/$rel"; fi
    done
    [ -n "$runs" ] || continue
    case $name in
        gtp_small_joint*) base="CTA=53.52"; title="GTP Small, HxAC with joint manager credit, plain heads";;
        gtp_small_plain*) base="CTA=53.52"; title="GTP Small, HxAC with worker credit, plain heads";;
        gtp_small*) base="CTA=53.52"; title="GTP Small";;
        gtp_large*) base="CTA=67.92"; title="GTP Large";;
        ptg_small*) base="FM=974.6 --baseline CN=934.6"; title="PTG Small";;
        ptg_medium*) base="FM=1225.7 --baseline CN=1272.0"; title="PTG Medium";;
        ptg_large*) base="FM=1168.4 --baseline CN=1224.2"; title="PTG Large";;
        ptg_disjoint*) base="PDM=611.1 --baseline CN=598.7"; title="PTG Disjoint";;
        *) base="none=0"; title=$name;;
    esac
    [ -n "$tag" ] && title="$title ($(echo "$tag" | cut -c2- | tr _ ' '))"
    file="train_${name%_lr*}${tag}_lr${name##*_lr}"
    notes=$(mktemp)
    # plot_train_curves.py (record.py) keeps a "# Notes (by hand" block itself: only the lines above such a block are
    # carried here, or the block would be appended twice
    [ -f "benchmarks/results/$file.txt" ] && sed -e '1,/^# (\* = run not finished/d' -e '/^# Notes (by hand/,$d' \
        "benchmarks/results/$file.txt" > "$notes"
    first=$(echo $runs | cut -d' ' -f1)   # the envs of the set's first run (sets differ: 32 on GTP, 8 with lookahead)
    envs=$(python -c 'import json, sys; c = json.load(open(sys.argv[1])); print(c.get("config", c)["envs"])' "$first/config.json")
    # shellcheck disable=SC2086
    PYTHONPATH=. python benchmarks/plot_train_curves.py $runs --baseline $base --smooth 100 \
        --title "$title: training pick rate (lr ${name##*_lr}, $envs envs)" \
        --png "benchmarks/results/$file.png" --out "benchmarks/results/$file.txt" > /dev/null \
        && cat "$notes" >> "benchmarks/results/$file.txt"
    rm -f "$notes"
done
