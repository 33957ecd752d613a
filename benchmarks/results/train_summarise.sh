#!/bin/sh
# Summaries and curves of the learning runs so far (finished or not): sh benchmarks/results/train_summarise.sh [gtp|ptg]
set -u
OUT=${OUT:-results/learn}
for which in ${1:-gtp ptg}; do
    case $which in
        gtp) layout=gtp_small; base="CTA=53.70"; title="GTP Small";;
        ptg) layout=ptg_medium; base="FM=1225.7"; title="PTG Medium";;
    esac
    ls -d "$OUT/$layout"/*/seed_* > /dev/null 2>&1 || continue
    PYTHONPATH=. python benchmarks/plot_train_curves.py "$OUT/$layout"/*/seed_* --baseline "$base" --smooth 100 \
        --title "$title: training pick rate (lr 1e-3, 8 envs)" \
        --png "benchmarks/results/train_$layout.png" --out "benchmarks/results/train_$layout.txt"
done
