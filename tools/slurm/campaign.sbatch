#!/bin/bash
# A softshape campaign as a Slurm job array: task i of N runs the shard i/N of the cases
# (`softshape experiment --shard i/N`), each into its own folder; a dependent job merges them
# (`softshape merge`) into the folder one unsharded run writes. docs/scaling.md.
#
#   N=64
#   jid=$(sbatch --parsable --array=0-$((N - 1)) tools/slurm/campaign.sbatch \
#         experiments/robustness.yaml results/robustness)
#   sbatch --dependency=afterok:$jid --export=ALL,MERGE=1 tools/slurm/campaign.sbatch \
#         experiments/robustness.yaml results/robustness
#
# Extra `softshape experiment` flags go in $SOFTSHAPE_ARGS (e.g. "--draws 20000 --robot sv2").
# A task that was preempted or timed out is resubmitted as is: --resume runs only the cases its
# journal lacks. The shard count is the array's size (SLURM_ARRAY_TASK_COUNT).
#SBATCH --job-name=softshape-campaign
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --output=%x-%A_%a.out
set -euo pipefail
spec=${1:?usage: campaign.sbatch <spec.yaml> <output folder>}
out=${2:?usage: campaign.sbatch <spec.yaml> <output folder>}
softshape=${SOFTSHAPE:-softshape}
if [ "${MERGE:-0}" = 1 ]; then
  # The merge job: every shard's folder under $out/shards, into $out/merged.
  exec "$softshape" merge "$out"/shards/* --out "$out/merged" --force
fi
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=0-<N-1>}"
count=${SLURM_ARRAY_TASK_COUNT:-$((SLURM_ARRAY_TASK_MAX + 1))}
shard="$SLURM_ARRAY_TASK_ID/$count"
# One thread per task (the array is the parallelism); exit status 1 = some case failed, which is
# a result, not an error of the task.
# shellcheck disable=SC2086
"$softshape" experiment "$spec" --shard "$shard" --resume --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --no-plots --no-logs --out "$out/shards/$SLURM_ARRAY_TASK_ID" ${SOFTSHAPE_ARGS:-} || {
  code=$?
  [ "$code" -eq 1 ] || exit "$code"
}
