#!/bin/sh
# Summaries and curves of the learning runs so far (finished or not): sh benchmarks/results/train_summarise.sh
# One table + PNG per run set: benchmarks/results/train_<set>.txt / .png
# Ablations of the manager (OUT=results/learn_ablation): gtp_small_jointcredit_lr1e-3 (the paper's eq. 1 as one
# reward, plain heads) and gtp_small_plainheads_lr1e-3 (worker credit, plain heads); the defaults are in results/learn.
set -u
OUT=${OUT:-results/learn}
# Run sets of other OUT folders (e.g. results/learn_entropy_linear) are named after the folder, so that they never
# overwrite the defaults' files: train_gtp_small_entropy_linear_lr1e-3.txt.
case $OUT in
    results/learn|results/learn_ablation) tag="";;
    *) tag="_$(basename "$OUT" | sed 's/^learn_//')";;
esac
# Baselines: the best heuristic over 100 seeded episodes (gtp_cta_fidelity.txt, ptg_calibration.txt).
for set in "$OUT"/*_lr*; do
    [ -d "$set" ] || continue
    name=$(basename "$set")
    ls -d "$set"/*/seed_*/ > /dev/null 2>&1 || continue
    case $name in
        gtp_small_joint*) base="CTA=53.52"; title="GTP Small, HxAC with joint manager credit, plain heads";;
        gtp_small_plain*) base="CTA=53.52"; title="GTP Small, HxAC with worker credit, plain heads";;
        gtp_small*) base="CTA=53.52"; title="GTP Small";;
        gtp_large*) base="CTA=67.92"; title="GTP Large";;
        ptg_small*) base="FM=974.6"; title="PTG Small";;
        ptg_medium*) base="FM=1225.7"; title="PTG Medium";;
        ptg_large*) base="FM=1168.4"; title="PTG Large";;
        ptg_disjoint*) base="PDM=611.1"; title="PTG Disjoint";;
        *) base="none=0"; title=$name;;
    esac
    [ -n "$tag" ] && title="$title ($(echo "$tag" | cut -c2- | tr _ ' '))"
    file="train_${name%_lr*}${tag}_lr${name##*_lr}"
    PYTHONPATH=. python benchmarks/plot_train_curves.py "$set"/*/seed_*/ --baseline "$base" --smooth 100 \
        --title "$title: training pick rate (lr ${name##*_lr}, 32 envs)" \
        --png "benchmarks/results/$file.png" --out "benchmarks/results/$file.txt"
done
