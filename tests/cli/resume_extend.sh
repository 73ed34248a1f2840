#!/usr/bin/env bash
# `weft resume RUN --end-time-us T` carries a finished but undecided run on to a later end time. The
# extended run's summary and history equal those of one run straight to T (timing keys aside),
# and the command refuses an end time that is not later, and a checkpoint of an older format,
# with exit code 2.
set -u
weft="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/resume_common.sh"
checkpointed_patch extend_test 3 1 > "$tmp/short.toml"
checkpointed_patch extend_test 6 1 > "$tmp/long.toml"
"$weft" run "$tmp/long.toml" --out "$tmp/ref" --quiet >/dev/null || { echo "FAIL: reference run"; exit 1; }
"$weft" run "$tmp/short.toml" --out "$tmp/ext" --quiet >/dev/null || { echo "FAIL: short run"; exit 1; }
grep -q '"outcome": "in_contact_at_end"' "$tmp/ext/summary.json" || { echo "FAIL: the short run should be undecided"; exit 1; }
"$weft" resume "$tmp/ext" --end-time-us 2 --quiet >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] || { echo "FAIL: an earlier end time gave exit code $rc, not 2"; exit 1; }
grep -q 'not later' "$tmp/err" || { echo "FAIL: no clear message: $(cat "$tmp/err")"; exit 1; }
# A checkpoint of an earlier format (its signature's last character) is refused by name.
cp -r "$tmp/ext" "$tmp/old"
printf '2' | dd of="$tmp/old/checkpoint.bin" bs=1 seek=7 conv=notrunc 2>/dev/null
"$weft" resume "$tmp/old" --end-time-us 6 --quiet >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] || { echo "FAIL: an older checkpoint format gave exit code $rc, not 2"; exit 1; }
grep -q 'format 2' "$tmp/err" || { echo "FAIL: the older format is not named: $(cat "$tmp/err")"; exit 1; }
"$weft" resume "$tmp/ext" --end-time-us 6 --quiet >/dev/null || { echo "FAIL: resume --end-time-us"; exit 1; }
same_run "$tmp/ref" "$tmp/ext" "extended run equals the run straight to the later end time" scenario.resolved.toml
