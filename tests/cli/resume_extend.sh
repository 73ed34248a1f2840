#!/usr/bin/env bash
# `weft resume RUN --end-time-us T` carries a finished but undecided run on to a later end time. The
# extended run's summary and history equal those of one run straight to T (timing keys aside),
# and the command refuses an end time that is not later, with exit code 2.
set -u
weft="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/checkpointed_patch.sh"
checkpointed_patch extend_test 3 1 > "$tmp/short.toml"
checkpointed_patch extend_test 6 1 > "$tmp/long.toml"
"$weft" run "$tmp/long.toml" --out "$tmp/ref" --quiet >/dev/null || { echo "FAIL: reference run"; exit 1; }
"$weft" run "$tmp/short.toml" --out "$tmp/ext" --quiet >/dev/null || { echo "FAIL: short run"; exit 1; }
grep -q '"outcome": "in_contact_at_end"' "$tmp/ext/summary.json" || { echo "FAIL: the short run should be undecided"; exit 1; }
"$weft" resume "$tmp/ext" --end-time-us 2 --quiet >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] || { echo "FAIL: an earlier end time gave exit code $rc, not 2"; exit 1; }
grep -q 'not later' "$tmp/err" || { echo "FAIL: no clear message: $(cat "$tmp/err")"; exit 1; }
"$weft" resume "$tmp/ext" --end-time-us 6 --quiet >/dev/null || { echo "FAIL: resume --end-time-us"; exit 1; }
python3 - "$tmp/ref/summary.json" "$tmp/ext/summary.json" "$tmp/ref/history.csv" "$tmp/ext/history.csv" \
  "$tmp/ref/scenario.resolved.toml" "$tmp/ext/scenario.resolved.toml" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
timing = {"wall_seconds", "ns_per_particle_step", "neighbor_list_builds", "snapshots", "checkpoints"}
diff = [k for k in a if k not in timing and a[k] != b.get(k)]
if diff:
    print("FAIL: summaries differ in", diff, [(a[k], b.get(k)) for k in diff]); sys.exit(1)
if open(sys.argv[3]).read() != open(sys.argv[4]).read():
    print("FAIL: histories differ"); sys.exit(1)
if open(sys.argv[5]).read() != open(sys.argv[6]).read():
    print("FAIL: the resolved scenario does not record the new end time"); sys.exit(1)
print("ok: extended run equals the run straight to the later end time, steps", a["steps"])
PY
