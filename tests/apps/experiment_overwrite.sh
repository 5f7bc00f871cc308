#!/bin/sh
# experiment_overwrite.sh <softshape> <spec.yaml> <work dir>
# An experiment folder holds the results of one run: a second run into it is refused (exit 2,
# naming the folder and --force, nothing changed), --force replaces the folder as a whole (a file
# the earlier run left is gone), and an output that cannot be written exits 4 naming the path.
cli=$1
spec=$2
dir=$3
rm -rf "$dir"
mkdir -p "$dir" || exit 1
fail() { echo "experiment_overwrite: $*" >&2; exit 1; }
"$cli" experiment "$spec" --out "$dir" --no-plots || fail "first run failed"
folder=$(dirname "$(ls "$dir"/*/*/summary.json)")
touch "$folder/logs/999_stale.csv"
out=$("$cli" experiment "$spec" --out "$dir" --no-plots 2>&1)
code=$?
[ "$code" -eq 2 ] || fail "second run without --force: exit $code, expected 2"
printf '%s\n' "$out" | grep -q "$folder: exists (the results of an earlier run); give --force" ||
  fail "second run without --force: message does not name the folder and --force: $out"
[ -e "$folder/logs/999_stale.csv" ] || fail "the refused run changed the folder"
"$cli" experiment "$spec" --out "$dir" --no-plots --force || fail "run with --force failed"
[ -e "$folder/logs/999_stale.csv" ] && fail "--force left a file of the earlier run"
[ -e "$folder/summary.json" ] || fail "--force: no summary.json"
ls -a "$(dirname "$folder")" | grep -q partial && fail "a staging folder was left behind"
# A folder that cannot be written: exit 4 and the path in the message.
mkdir -p "$dir/ro" && chmod 0555 "$dir/ro"
if [ "$(id -u)" -ne 0 ]; then
  out=$("$cli" experiment "$spec" --out "$dir/ro" --no-plots 2>&1)
  code=$?
  [ "$code" -eq 4 ] || fail "unwritable --out: exit $code, expected 4: $out"
fi
# /dev/full as the parent of the output: refused with the path.
out=$("$cli" experiment "$spec" --out /dev/full --no-plots 2>&1)
code=$?
[ "$code" -eq 4 ] || fail "--out /dev/full: exit $code, expected 4: $out"
printf '%s\n' "$out" | grep -q "/dev/full" || fail "--out /dev/full: message without the path: $out"
echo "experiment_overwrite: refused without --force, replaced with it, write failures exit 4"
