#!/bin/sh
# simulate_matches_experiment.sh <softshape> <spec.yaml> <torque|stack> <work dir>
# Runs the one-case spec through `softshape simulate --spec` and through `softshape experiment`
# on the given control path and fails unless the two CSV logs are identical byte for byte.
cli=$1
spec=$2
path=$3
dir=$4
rm -rf "$dir"
mkdir -p "$dir" || exit 1
if ! "$cli" simulate --spec "$spec" --path "$path" --out "$dir/simulate.csv"; then
  echo "simulate_matches_experiment: simulate failed" >&2
  exit 1
fi
if ! "$cli" experiment "$spec" --path "$path" --out "$dir/experiment" --no-plots; then
  echo "simulate_matches_experiment: experiment failed" >&2
  exit 1
fi
logs=$(find "$dir/experiment" -path '*/logs/*.csv' | sort)
count=$(printf '%s\n' "$logs" | grep -c .)
if [ "$count" -ne 1 ]; then
  echo "simulate_matches_experiment: expected one log under $dir/experiment/*/*/logs, found $count" >&2
  exit 1
fi
if ! cmp "$dir/simulate.csv" "$logs"; then
  echo "simulate_matches_experiment: $dir/simulate.csv and $logs differ (path $path)" >&2
  exit 1
fi
echo "simulate_matches_experiment: $dir/simulate.csv and $logs are identical (path $path)"
