#!/bin/sh
# expect_exit.sh <exit code> <extended regex> <command> [args...]
# Runs the command, prints its stdout and stderr, and fails unless it exited with exactly <exit code>
# and its output (stdout and stderr together) matches <extended regex>.
expected_code=$1
pattern=$2
shift 2
output=$("$@" 2>&1)
code=$?
printf '%s\n' "$output"
if [ "$code" -ne "$expected_code" ]; then
  echo "expect_exit: exit code $code, expected $expected_code" >&2
  exit 1
fi
if ! printf '%s\n' "$output" | grep -Eq -- "$pattern"; then
  echo "expect_exit: output does not match: $pattern" >&2
  exit 1
fi
