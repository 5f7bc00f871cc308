#!/bin/sh
# run_interrupted.sh <softshape> <log.csv> <signal>
# Starts `softshape run --virtual` for a long duration, sends <signal> (INT or TERM) once the loop
# is streaming its log, and checks that run ramped down, switched torque off, left a complete log
# and exited with status 3 (interrupted by a signal).
cli=$1
log=$2
sig=$3
out="$log.out"
rm -f "$log" "$log.json" "$out"
"$cli" run --virtual --passive-target 0.2,0 --duration 60 --out "$log" >"$out" 2>&1 &
pid=$!
# Wait (at most 30 s) until the loop has written a few records: its signal handlers are installed.
i=0
while [ "$i" -lt 300 ]; do
  if [ -f "$log" ] && [ "$(wc -l <"$log")" -ge 3 ]; then break; fi
  if ! kill -0 "$pid" 2>/dev/null; then break; fi
  sleep 0.1
  i=$((i + 1))
done
kill -"$sig" "$pid"
wait "$pid"
code=$?
cat "$out"
if [ "$code" -ne 3 ]; then
  echo "run_interrupted: exit status $code, expected 3" >&2
  exit 1
fi
for pattern in "stopped by signal" "torque off confirmed: yes"; do
  if ! grep -q "$pattern" "$out"; then
    echo "run_interrupted: output lacks '$pattern'" >&2
    exit 1
  fi
done
# Complete log: one record per tick, the last one the torque-off tick of the ramp-down.
ticks=$(sed -n 's/^ *ticks \([0-9]*\) *log records \([0-9]*\) (dropped 0)$/\1 \2/p' "$out")
set -- $ticks
if [ -z "$1" ] || [ "$1" != "$2" ] || [ "$(($(wc -l <"$log") - 1))" -ne "$1" ]; then
  echo "run_interrupted: log incomplete (report '$ticks', $(wc -l <"$log") lines)" >&2
  exit 1
fi
