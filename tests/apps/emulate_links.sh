#!/bin/sh
# emulate_links.sh <softshape> <work dir>
# `softshape emulate --dir D` replaces a link a crashed emulator left in D (here a dangling
# dxl_bus), links its devices there, and removes its links when SIGTERM ends it (exit 0).
cli=$1
dir=$2
rm -rf "$dir"
mkdir -p "$dir" || exit 1
fail() { echo "emulate_links: $*" >&2; exit 1; }
ln -s /nonexistent/pts/99 "$dir/dxl_bus"
"$cli" emulate --robot sv2 --dir "$dir" > "$dir/out.txt" 2>&1 &
pid=$!
i=0
while [ ! -e "$dir/imu_1" ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
[ -e "$dir/dxl_bus" ] || fail "dxl_bus does not lead to a device (the stale link was not replaced)"
[ -c "$(readlink "$dir/dxl_bus")" ] || fail "dxl_bus does not point at a character device"
[ -e "$dir/imu_0" ] && [ -e "$dir/imu_1" ] || fail "no IMU links"
kill -TERM "$pid"
wait "$pid"
code=$?
cat "$dir/out.txt"
[ "$code" -eq 0 ] || fail "exit status $code after SIGTERM, expected 0"
for name in dxl_bus imu_0 imu_1; do
  [ -L "$dir/$name" ] && fail "$name left behind"
done
grep -q "removed 3 links from" "$dir/out.txt" || fail "no note of the removed links"
echo "emulate_links: stale link replaced, links removed at exit"
