#!/bin/sh
# experiment_signal.sh <softshape> <spec.yaml> <work dir>
# Sends SIGTERM to `softshape experiment` one second into a campaign of several-second cases (one
# second after the command has installed its SIGTERM handler: start-up under the sanitizers on a
# loaded machine can take longer than a second by itself) and
# fails unless it exits 3, leaves no staging folder, and writes a summary.json that says the run is
# incomplete, lists every case with its status (completed ones first, the rest "not run") and
# points only at logs that exist and are complete (as many rows as the case's duration implies).
cli=$1
spec=$2
dir=$3
rm -rf "$dir"
mkdir -p "$dir" || exit 1
"$cli" experiment "$spec" --out "$dir" --no-plots --jobs 1 > "$dir/stdout.txt" 2> "$dir/stderr.txt" &
pid=$!
# Wait (up to 60 s) until SIGTERM (15, bit 14 of /proc/<pid>/status's SigCgt mask) is caught.
tries=0
while :; do
  mask=$(sed -n 's/^SigCgt:[[:space:]]*//p' "/proc/$pid/status" 2>/dev/null)
  if [ -n "$mask" ] && [ $(( 0x$mask & 0x4000 )) -ne 0 ]; then break; fi
  tries=$((tries + 1))
  if [ "$tries" -gt 600 ] || ! kill -0 "$pid" 2>/dev/null; then
    echo "experiment_signal: the command never installed its SIGTERM handler" >&2
    kill -KILL "$pid" 2>/dev/null
    exit 1
  fi
  sleep 0.1
done
sleep 1
kill -TERM "$pid"
wait "$pid"
code=$?
cat "$dir/stdout.txt" "$dir/stderr.txt"
if [ "$code" -ne 3 ]; then
  echo "experiment_signal: exit status $code, expected 3" >&2
  exit 1
fi
if ! grep -q "stopped by SIGTERM" "$dir/stderr.txt"; then
  echo "experiment_signal: no 'stopped by SIGTERM' message on stderr" >&2
  exit 1
fi
if find "$dir" -name '*.partial.*' | grep -q .; then
  echo "experiment_signal: a staging folder was left behind" >&2
  exit 1
fi
exec /usr/bin/python3 - "$dir" <<'PY'
import glob, json, os, sys
root = sys.argv[1]
summaries = glob.glob(os.path.join(root, "*", "*", "summary.json"))
assert len(summaries) == 1, summaries
folder = os.path.dirname(summaries[0])
s = json.load(open(summaries[0]))
assert s["complete"] is False, s["complete"]
assert s["interrupted_by"] == "SIGTERM", s["interrupted_by"]
cases = s["cases"]
assert s["cases_total"] == len(cases) == 6, s["cases_total"]
done = [c for c in cases if c["status"] == "ok"]
rest = [c for c in cases if c["status"] != "ok"]
assert 1 <= len(done) < 6, [c["status"] for c in cases]
assert s["cases_completed"] == len(done)
assert all(c["status"] == "not run" for c in rest), [c["status"] for c in rest]
assert [c["index"] for c in done] == list(range(len(done))), "completed cases are not the first"
rows = int(round(s["duration"] * s["control_rate"])) + 1
for c in done:
    log = os.path.join(folder, c["log"])
    with open(log) as f:
        n = sum(1 for _ in f) - 1
    assert n == rows, f"{log}: {n} rows, expected {rows}"
    assert os.path.exists(log + ".json"), log + ".json"
for c in rest:
    assert "log" not in c, c
logs = sorted(glob.glob(os.path.join(folder, "logs", "*.csv")))
assert len(logs) == len(done), logs
print(f"experiment_signal: {len(done)} of 6 cases completed and recorded, {len(rest)} not run")
PY
