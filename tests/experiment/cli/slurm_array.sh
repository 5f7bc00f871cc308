#!/bin/sh
# tools/slurm/campaign.sbatch run as a Slurm job array would run it (3 tasks, then the merge job,
# with the SLURM_* variables set by hand): the merged folder equals one unsharded run's tables.
# Usage: slurm_array.sh <softshape> <spec.yaml> <scratch folder> <campaign.sbatch>
set -eu
cli=$1
spec=$2
tmp=$3
sbatch_script=$4
rm -rf "$tmp"
mkdir -p "$tmp"
"$cli" experiment "$spec" --no-plots --no-logs --out "$tmp/one" >/dev/null || [ $? -eq 1 ]
for task in 0 1 2; do
  SOFTSHAPE="$cli" SLURM_ARRAY_TASK_ID=$task SLURM_ARRAY_TASK_COUNT=3 \
    bash "$sbatch_script" "$spec" "$tmp/array" >/dev/null
done
SOFTSHAPE="$cli" MERGE=1 bash "$sbatch_script" "$spec" "$tmp/array" >/dev/null
for f in table.txt table.csv cases.csv factors.csv robustness.json cases.jsonl; do
  cmp "$tmp/one/sv1/small/$f" "$tmp/array/merged/$f" || { echo "FAIL: $f differs"; exit 1; }
done
echo "ok: 3 array tasks merged equal one run"
