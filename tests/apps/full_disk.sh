#!/bin/sh
# full_disk.sh <softshape> <spec.yaml> <work dir>
# Every output on a full filesystem (a 16 KiB tmpfs in a private mount namespace): `simulate --out`
# and `experiment --out` exit 4 with the path and the system's reason, and leave nothing under the
# final names (no partial log, no temporary file, no report folder, no staging folder); `run` on
# the emulated rig faults, ramps down, turns torque off and exits 4.
# Exits 77 (skipped) where the machine cannot mount a tmpfs.
cli=$1
spec=$2
dir=$3
if [ "${FULL_DISK_INNER:-}" != 1 ]; then
  rm -rf "$dir"
  mkdir -p "$dir" || exit 1
  if ! unshare -rm true 2>/dev/null && ! unshare -m true 2>/dev/null; then
    echo "full_disk: cannot create a mount namespace here; skipped"
    exit 77
  fi
  opt=-rm
  unshare -rm true 2>/dev/null || opt=-m
  FULL_DISK_INNER=1 exec unshare $opt sh "$0" "$cli" "$spec" "$dir"
fi
mount -t tmpfs -o size=16k tmpfs "$dir" || { echo "full_disk: mount failed; skipped"; exit 77; }
fail() { echo "full_disk: $*" >&2; exit 1; }
out=$("$cli" simulate --robot sv1 --target 0.2,0,0 --duration 5 --out "$dir/run.csv" 2>&1)
code=$?
printf '%s\n' "$out"
[ "$code" -eq 4 ] || fail "simulate on a full disk: exit $code, expected 4"
printf '%s\n' "$out" | grep -q "$dir/run.csv.*No space left on device" ||
  fail "simulate: the message does not name the file and the reason"
[ -z "$(ls -A "$dir")" ] || fail "simulate left files: $(ls -A "$dir")"
out=$("$cli" experiment "$spec" --out "$dir/exp" --no-plots 2>&1)
code=$?
printf '%s\n' "$out"
[ "$code" -eq 4 ] || fail "experiment on a full disk: exit $code, expected 4"
printf '%s\n' "$out" | grep -q "No space left on device" || fail "experiment: no system reason"
left=$(find "$dir" -mindepth 1 \( -name '*partial*' -o -name '*.csv' -o -name '*.json' -o -name '*.tmp*' \))
[ -z "$left" ] || fail "experiment left files: $left"
# The rig (here the emulated one) streams its log: a write failure is a fault that ramps down and
# turns torque off, the log is kept up to the fault, and the exit status 4 says it is incomplete.
rm -rf "$dir"/* "$dir"/.[!.]* 2>/dev/null
out=$("$cli" run --virtual --passive-target 0.2,0 --duration 5 --out "$dir/rig.csv" 2>&1)
code=$?
printf '%s\n' "$out"
[ "$code" -eq 4 ] || fail "run on a full disk: exit $code, expected 4"
printf '%s\n' "$out" | grep -q "FAULT at tick [0-9]*: writing the run log '.*rig.csv' failed (No space left on device): the record is incomplete" ||
  fail "run: no fault naming the log and the reason"
printf '%s\n' "$out" | grep -q "torque off confirmed: yes" || fail "run: torque off not confirmed"
echo "full_disk: simulate, experiment and run exit 4 on a full disk; no partial simulate or experiment output"

