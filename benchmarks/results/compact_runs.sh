#!/bin/sh
# Copy the small files of every run folder under SRC into DST (no checkpoints, no TensorBoard), so that
# reports and curves can be rebuilt from the repository after the git-ignored run folders are gone:
#   sh benchmarks/results/compact_runs.sh results/learn_zone benchmarks/results/table1_runs/learn_zone
# Learner progress.csv keeps only the columns the report and the curves read (about 360 kB a
# 10,000-episode run). Files already in DST are overwritten, others are kept: a run folder lost since
# an earlier copy stays as it was copied.
set -eu
src=$1
[ -d "$src" ] || { echo "compact_runs: $src: no such folder, nothing copied" >&2; exit 0; }
mkdir -p "$2"
dst=$(cd "$2" && pwd)
(cd "$src" && find . \( -name progress.csv -o -name final.json -o -name config.json -o -name spec.json \
    -o -name error.txt \) -not -path "*/checkpoints/*" -exec cp --parents {} "$dst/" \;)
# A sweep's sweep.json lists its own invocations and runs only: merge it into the copy (earlier sweeps' entries first,
# each once), so that the copy keeps every sweep that wrote into the folder, including those whose folders are gone.
(cd "$src" && find . -name sweep.json -not -path "*/checkpoints/*") | while read -r f; do
    mkdir -p "$(dirname "$dst/$f")"
    python3 - "$src/$f" "$dst/$f" <<'PY'
import json, os, sys
new_path, kept_path = sys.argv[1], sys.argv[2]
new = json.load(open(new_path))
if os.path.exists(kept_path):
    kept = json.load(open(kept_path))
    for key in ("invocations", "runs"):
        merged = list(kept.get(key, []))
        merged += [x for x in new.get(key, []) if x not in merged]
        new[key] = merged
tmp = kept_path + ".tmp"
with open(tmp, "w") as fh:
    json.dump(new, fh, indent=2)
    fh.write("\n")
os.replace(tmp, kept_path)
PY
done
# learner progress files (those with an entropy column) are cut to the columns that are read
find "$dst" -name progress.csv | while read -r f; do
    head -1 "$f" | grep -q entropy || continue
    awk -F, '{ sub(/\r$/, "") } NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; if (!("manager_entropy" in col)) col["manager_entropy"] = NF + 1 }
             { print $col["episode"] "," $col["env_steps"] "," $col["pick_rate"] "," $col["entropy"] "," $col["manager_entropy"] }' \
        "$f" > "$f.tmp" && mv "$f.tmp" "$f"
done
