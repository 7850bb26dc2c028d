#!/usr/bin/env bash
# Count CI on fresh clones: clone this repo's HEAD N times, run .ci/run in each (CI=true,
# no stdin), optionally with both cores kept busy by another process, print the tally.
#   scripts/ci_soak.sh [N] [--busy]        (default N=10)
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
runs=${1:-10}
busy=${2:-}
work=$(mktemp -d /tmp/motor_drive_soak.XXXXXX)
load=()
if [ "$busy" = --busy ]; then
  for _ in 1 2; do python3 -c 'while True: pass' & load+=($!); done
fi
trap 'kill "${load[@]}" 2>/dev/null' EXIT
passed=0
for i in $(seq 1 "$runs"); do
  git clone -q "$root" "$work/$i"
  commit=$(git -C "$work/$i" rev-parse --short HEAD)
  start=$(date +%s)
  (cd "$work/$i" && CI=true bash .ci/run </dev/null >"$work/$i.log" 2>&1)
  rc=$?
  tail=$(grep -E '^(=+ )?[0-9]+ (passed|failed)' "$work/$i.log" | tail -1)
  echo "run $i ($commit): exit $rc, $(( $(date +%s) - start )) s: $tail"
  [ $rc = 0 ] && passed=$((passed + 1))
  rm -rf "$work/$i/.venv" "$work/$i/build"
done
echo "ci_soak: $passed of $runs fresh-clone runs passed${busy:+ (both cores busy)}; logs in $work"
[ "$passed" = "$runs" ]
