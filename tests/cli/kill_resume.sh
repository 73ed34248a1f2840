#!/usr/bin/env bash
# A run killed with SIGKILL and resumed from its checkpoint gives the same summary as an
# uninterrupted run with the same thread count, to the last bit (timing keys aside).
set -u
weft="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/resume_common.sh"
checkpointed_patch resume_test 12 2 > "$tmp/s.toml"
"$weft" run "$tmp/s.toml" --out "$tmp/ref" --quiet >/dev/null || { echo "FAIL: reference run"; exit 1; }
"$weft" run "$tmp/s.toml" --out "$tmp/cut" --quiet >/dev/null &
pid=$!
# wait for a checkpoint a few microseconds in, then kill without warning
for _ in $(seq 1 600); do
  if [ -f "$tmp/cut/checkpoint.bin" ] && [ "$(find "$tmp/cut/checkpoint.bin" -newer "$tmp/s.toml" -size +1k | wc -l)" -gt 0 ]; then
    sleep 0.3; break
  fi
  sleep 0.05
done
kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
[ -f "$tmp/cut/checkpoint.bin" ] || { echo "FAIL: no checkpoint was written"; exit 1; }
if [ -f "$tmp/cut/summary.json" ]; then echo "note: run finished before the kill; resuming anyway"; fi
"$weft" resume "$tmp/cut" --quiet >/dev/null || { echo "FAIL: resume"; exit 1; }
same_run "$tmp/ref" "$tmp/cut" "resumed run equals the uninterrupted run"
