#!/bin/sh
# metrics_matches_simulate.sh <softshape> <log.csv> <simulate args...>
# Runs `softshape simulate <args> --out <log.csv>`, then `softshape metrics <log.csv>`, and fails
# unless, for every coordinate, the settling time metrics prints for the last step equals the one
# simulate printed (simulate summarises the last step). At least one coordinate must have settled,
# so the comparison is not between two "not settled".
cli=$1
log=$2
shift 2
if ! sim=$("$cli" simulate "$@" --out "$log" --force 2>&1); then
  printf '%s\n' "$sim"
  echo "metrics_matches_simulate: simulate failed" >&2
  exit 1
fi
if ! met=$("$cli" metrics "$log" 2>&1); then
  printf '%s\n' "$sim" "$met"
  echo "metrics_matches_simulate: metrics failed" >&2
  exit 1
fi
printf '%s\n' "$sim" "$met"
# metrics: "  <step> <coord> <target> <ss error> <settling> <overshoot> <peak>" per step; the last
# step's row of each coordinate wins. simulate: "  <coord> <target> <final> <settling> <overshoot>".
pairs=$(printf '%s\n' "$met" | sed 's/not settled/not_settled/' |
  awk '$1 ~ /^[0-9]+$/ && NF >= 7 { last[$2] = $5 } END { for (c in last) print c, last[c] }')
if [ -z "$pairs" ]; then
  echo "metrics_matches_simulate: no metrics rows" >&2
  exit 1
fi
settled=0
status=0
while read -r coord settling; do
  expected=$(printf '%s\n' "$sim" | sed 's/not settled/not_settled/' |
    awk -v c="$coord" '$1 == c && NF >= 5 { print $4 }')
  if [ "$expected" != "$settling" ]; then
    echo "metrics_matches_simulate: $coord: metrics settling '$settling', simulate '$expected'" >&2
    status=1
  fi
  [ "$settling" != "not_settled" ] && settled=$((settled + 1))
done <<PAIRS
$pairs
PAIRS
if [ "$settled" -eq 0 ]; then
  echo "metrics_matches_simulate: no coordinate settled" >&2
  status=1
fi
[ "$status" -eq 0 ] && echo "metrics_matches_simulate: settling times agree"
exit "$status"
