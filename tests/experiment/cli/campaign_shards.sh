#!/bin/sh
# --shard i/N over 1, 2, 3 and 7 shards, merged, gives the unsharded run's tables byte for byte;
# --case k alone gives row k; merge refuses the shards of two campaigns.
# Usage: campaign_shards.sh <softshape> <spec.yaml> <scratch folder>
set -eu
cli=$1
spec=$2
tmp=$3
rm -rf "$tmp"
mkdir -p "$tmp"
# Exit status 1 is a failed case (the campaign has one diverging case): still a complete run.
run() { "$cli" experiment "$spec" --no-plots --no-logs --jobs 2 "$@" >/dev/null || [ $? -eq 1 ]; }
run --out "$tmp/full"
full=$tmp/full/sv1/small
tables="table.txt table.md table.csv cases.csv factors.csv robustness.json campaign.json cases.jsonl"
for n in 1 2 3 7; do
  i=0
  dirs=""
  while [ "$i" -lt "$n" ]; do
    run --out "$tmp/n$n/s$i" --shard "$i/$n"
    dirs="$dirs $tmp/n$n/s$i"
    i=$((i + 1))
  done
  # shellcheck disable=SC2086
  "$cli" merge $dirs --out "$tmp/n$n/merged" >/dev/null
  for f in $tables; do
    cmp "$full/$f" "$tmp/n$n/merged/$f" || { echo "FAIL: $n shards: $f differs"; exit 1; }
  done
done
echo "shards 1, 2, 3, 7: merged tables equal the unsharded run's"
# One case alone: its cases.csv row is the campaign's row.
run --out "$tmp/case" --case 7
row_full=$(awk -F, '$1 == 7' "$full/cases.csv")
row_case=$(awk -F, '$1 == 7' "$tmp/case/sv1/small/cases.csv")
if [ -z "$row_full" ] || [ "$row_full" != "$row_case" ]; then
  echo "FAIL: --case 7: '$row_case' vs '$row_full'"
  exit 1
fi
# A shard of another campaign (another seed) is refused, naming both folders.
sed 's/^seed: 5$/seed: 6/' "$spec" >"$tmp/other.yaml"
"$cli" experiment "$tmp/other.yaml" --no-plots --no-logs --out "$tmp/other" --shard 1/2 >/dev/null ||
  [ $? -eq 1 ]
if "$cli" merge "$tmp/n2/s0" "$tmp/other" --out "$tmp/mixed" 2>"$tmp/mixed.err"; then
  echo "FAIL: merge accepted shards of two campaigns"
  exit 1
fi
grep -q "are shards of different campaigns" "$tmp/mixed.err" || { cat "$tmp/mixed.err"; exit 1; }
[ ! -e "$tmp/mixed" ] || { echo "FAIL: a refused merge wrote $tmp/mixed"; exit 1; }
# A missing shard is named.
if "$cli" merge "$tmp/n3/s0" "$tmp/n3/s1" --out "$tmp/missing" 2>"$tmp/missing.err"; then
  echo "FAIL: merge accepted 2 of 3 shards"
  exit 1
fi
grep -q "cases missing" "$tmp/missing.err" || { cat "$tmp/missing.err"; exit 1; }
echo "ok"
