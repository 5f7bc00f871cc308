#!/bin/sh
# The MPI runner (mpirun -np 2: rank 0 the master, one worker; -np 3: two workers) gives the
# threaded runner's tables byte for byte. Exit 77 (skipped) without mpirun or without MPI in the
# build.
# Usage: campaign_mpi.sh <softshape> <spec.yaml> <scratch folder>
set -eu
cli=$1
spec=$2
tmp=$3
command -v mpirun >/dev/null 2>&1 || { echo "mpirun not found: skipped"; exit 77; }
rm -rf "$tmp"
mkdir -p "$tmp"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
"$cli" experiment "$spec" --no-plots --no-logs --jobs 2 --out "$tmp/threads" >/dev/null || [ $? -eq 1 ]
tables="table.txt table.md table.csv cases.csv factors.csv robustness.json campaign.json cases.jsonl"
# Under the sanitizers, LeakSanitizer would report Open MPI's own allocations (its component
# tables and plugins, kept until exit: ompi_op_base_op_select and dlopen'ed modules), not ours: the
# MPI ranks run with leak detection off (memory errors are still caught); the threaded run above
# keeps it.
mpi_asan="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
for np in 2 3; do
  code=0
  ASAN_OPTIONS="$mpi_asan" mpirun --oversubscribe -np "$np" "$cli" experiment "$spec" --no-plots --no-logs --mpi \
    --out "$tmp/np$np" >"$tmp/np$np.log" 2>&1 || code=$?
  if [ "$code" -ne 0 ] && [ "$code" -ne 1 ]; then
    if grep -q "this build has no MPI" "$tmp/np$np.log"; then echo "no MPI in this build: skipped"; exit 77; fi
    cat "$tmp/np$np.log"
    exit 1
  fi
  for f in $tables; do
    cmp "$tmp/threads/sv1/small/$f" "$tmp/np$np/sv1/small/$f" || { echo "FAIL: -np $np: $f differs"; exit 1; }
  done
  echo "mpirun -np $np: tables equal the threaded runner's"
done
