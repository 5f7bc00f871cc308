#!/bin/sh
# tune_out.sh <softshape> <work dir>
# `softshape tune --out` writes the tuned gains as an experiment spec: the file names the command
# that made it, `softshape experiment` runs it, and its table shows the tuned gains with the
# steady-state error and saturated ticks the tuner reported for them (the same closed loop). A second
# run onto the file without --force is refused (exit 2, naming --force) and leaves the file as it was.
cli=$1
dir=$2
rm -rf "$dir"
mkdir -p "$dir" || exit 1
fail() { echo "tune_out: $*" >&2; exit 1; }
spec="$dir/tuned.yaml"
tune="tune --robot sv1 --controller pdplus,pidplus --duration 1.5 --max-evals 8"
# shellcheck disable=SC2086
"$cli" $tune --out "$spec" --force >"$dir/tune.txt" 2>&1 || fail "tune failed: $(cat "$dir/tune.txt")"
grep -q "^wrote $spec" "$dir/tune.txt" || fail "no 'wrote' line: $(cat "$dir/tune.txt")"
# The command with every setting spelled out (defaults too), in the order of --help.
head -n 2 "$spec" |
  grep -q "^#   softshape tune --robot sv1 --controller pdplus,pidplus .*--duration 1.5 --max-evals 8 .*--out $spec$" ||
  fail "the header does not hold the command: $(head -n 3 "$spec")"
"$cli" experiment "$spec" --no-plots --no-logs --out "$dir/exp" --force >"$dir/exp.txt" 2>&1 ||
  fail "experiment on the written spec failed: $(cat "$dir/exp.txt")"
grep -q "2 cases (0 failed)" "$dir/exp.txt" || fail "expected 2 cases: $(cat "$dir/exp.txt")"
for label in PD+ PID+; do
  # "Result PD+: kp=8.037,kd=0.000319" then "  cost … | e_ss -0.3529 % | … (current 0, tension 0,
  # speed 0) | …"
  gains=$(grep -A1 "^Result $label:" "$dir/tune.txt" | head -n 1 | sed 's/.*: //')
  metrics=$(grep -A1 "^Result $label:" "$dir/tune.txt" | tail -n 1)
  kp=$(printf '%s' "$gains" | sed 's/.*kp=\([^,]*\).*/\1/')
  kd=$(printf '%s' "$gains" | sed 's/.*kd=\([^,]*\).*/\1/')
  ess=$(printf '%s' "$metrics" | sed 's/.*| e_ss \([^ ]*\) %.*/\1/')
  speed=$(printf '%s' "$metrics" | sed 's/.*speed \([0-9]*\)).*/\1/')
  [ -n "$kp" ] && [ -n "$ess" ] || fail "$label: no result in the tune output: $(cat "$dir/tune.txt")"
  row=$(awk -v l="$label" '$1 == l' "$dir/exp.txt")
  [ -n "$row" ] || fail "$label: no row in the experiment table: $(cat "$dir/exp.txt")"
  # shellcheck disable=SC2086
  set -- $row
  [ "$2" = "$kp" ] && [ "$3" = "$kd" ] || fail "$label: table gains $2/$3, tuned $kp/$kd"
  [ "$6" = "$ess" ] || fail "$label: table e_ss $6 %, the tuner's $ess %"
  eval "last=\${$(($# - 1))}"
  [ "$last" = "$speed" ] || fail "$label: table speed-saturated ticks $last, the tuner's $speed"
done
cp "$spec" "$dir/before.yaml"
# shellcheck disable=SC2086
out=$("$cli" $tune --out "$spec" 2>&1)
code=$?
[ "$code" -eq 2 ] || fail "second run without --force: exit $code, expected 2: $out"
printf '%s\n' "$out" | grep -q "option --out: $spec: exists; give --force to replace it" ||
  fail "second run without --force: message does not name the file and --force: $out"
cmp -s "$spec" "$dir/before.yaml" || fail "the refused run changed the file"
echo "tune_out: spec written, run by experiment with the tuned gains and metrics, overwrite refused"
