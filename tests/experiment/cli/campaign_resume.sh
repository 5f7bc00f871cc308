#!/bin/sh
# A campaign killed midway (SIGKILL, then SIGINT) and resumed with --resume gives the tables of an
# uninterrupted run byte for byte.
# Usage: campaign_resume.sh <softshape> <spec.yaml> <scratch folder>
set -eu
cli=$1
spec=$2
tmp=$3
rm -rf "$tmp"
mkdir -p "$tmp"
args="--no-plots --no-logs --jobs 2 --draws 6"
# shellcheck disable=SC2086
"$cli" experiment "$spec" $args --out "$tmp/full" >/dev/null || [ $? -eq 1 ]
tables="table.txt table.md table.csv cases.csv factors.csv robustness.json campaign.json cases.jsonl"
for sig in KILL INT; do
  out=$tmp/$sig
  # shellcheck disable=SC2086
  "$cli" experiment "$spec" $args --out "$out" >/dev/null 2>&1 &
  pid=$!
  journal=$out/sv1/.small.journal.jsonl
  # Wait for some cases in the journal (or the run's end), then stop it.
  tries=0
  while [ "$tries" -lt 600 ]; do
    lines=$( (wc -l <"$journal") 2>/dev/null || echo 0)
    [ "$lines" -ge 8 ] && break
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.05
    tries=$((tries + 1))
  done
  kill -s "$sig" "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  # shellcheck disable=SC2086
  "$cli" experiment "$spec" $args --out "$out" --resume >"$out.log" || [ $? -eq 1 ]
  for f in $tables; do
    cmp "$tmp/full/sv1/small/$f" "$out/sv1/small/$f" || { echo "FAIL: SIG$sig: $f differs"; exit 1; }
  done
  [ ! -e "$journal" ] || { echo "FAIL: SIG$sig: the journal is left after the complete run"; exit 1; }
  echo "SIG$sig: $(grep -- '--resume' "$out.log" || echo 'no case reused')"
done
# --resume of another campaign's folder is refused.
sed 's/^seed: 5$/seed: 6/' "$spec" >"$tmp/other.yaml"
# shellcheck disable=SC2086
if "$cli" experiment "$tmp/other.yaml" $args --out "$tmp/full" --resume 2>"$tmp/other.err" >/dev/null; then
  echo "FAIL: --resume accepted another campaign's folder"
  exit 1
fi
grep -q "another campaign" "$tmp/other.err" || { cat "$tmp/other.err"; exit 1; }
echo "ok"
