#!/usr/bin/env bash
# weft resume refuses, at once and with exit code 2, a checkpoint with flipped bytes (its
# checksum), a checkpoint cut short, and a scenario.resolved.toml edited after the checkpoint; an
# unedited record (or one whose end time alone differs) resumes.
set -u
weft="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/resume_common.sh"
fail=0
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; else echo "ok: $1"; fi; }
checkpointed_patch refusals 2 1 > "$tmp/s.toml"
"$weft" run "$tmp/s.toml" --out "$tmp/run" --quiet >/dev/null || { echo "FAIL: the checkpointed run"; exit 1; }
[ -f "$tmp/run/checkpoint.bin" ] && [ -f "$tmp/run/scenario.resolved.toml" ] || { echo "FAIL: no checkpoint or record"; exit 1; }
check "the checkpoint is of format 6" "head -c 8 $tmp/run/checkpoint.bin | grep -q WEFTCKP6"

# one flipped bit in the middle of the payload
cp -r "$tmp/run" "$tmp/flip"
python3 - "$tmp/flip/checkpoint.bin" <<'PY'
import sys
p = sys.argv[1]; b = bytearray(open(p, "rb").read()); b[len(b) // 2] ^= 0x04; open(p, "wb").write(b)
PY
"$weft" resume "$tmp/flip" --end-time-us 3 --quiet > /dev/null 2> "$tmp/err"; rc=$?
check "flipped bytes: exit 2, one line naming the checksum" "[ $rc -eq 2 ] && [ \$(wc -l < $tmp/err) -eq 1 ] && grep -q 'checksum does not match' $tmp/err"
check "flipped bytes: nothing rewritten" "cmp -s $tmp/run/summary.json $tmp/flip/summary.json"

# cut short
cp -r "$tmp/run" "$tmp/cut"
head -c 100000 "$tmp/run/checkpoint.bin" > "$tmp/cut/checkpoint.bin"
"$weft" resume "$tmp/cut" --end-time-us 3 --quiet > /dev/null 2> "$tmp/err"; rc=$?
check "truncated checkpoint: exit 2" "[ $rc -eq 2 ] && grep -q 'not a usable weft checkpoint' $tmp/err"

# an edited physics value in the record
cp -r "$tmp/run" "$tmp/edit"
sed -i 's/^friction_coefficient = .*/friction_coefficient = 0.5/' "$tmp/edit/scenario.resolved.toml"
"$weft" resume "$tmp/edit" --end-time-us 3 --quiet > /dev/null 2> "$tmp/err"; rc=$?
check "edited physics value: exit 2, one line naming the key" "[ $rc -eq 2 ] && [ \$(wc -l < $tmp/err) -eq 1 ] && grep -q 'physics.friction_coefficient is 0.5 here' $tmp/err"
check "edited physics value: the record is kept as edited" "grep -q '^friction_coefficient = 0.5' $tmp/edit/scenario.resolved.toml"

# a record that does not parse
cp -r "$tmp/run" "$tmp/garbled"
echo "[physics" >> "$tmp/garbled/scenario.resolved.toml"
"$weft" resume "$tmp/garbled" --end-time-us 3 --quiet > /dev/null 2> "$tmp/err"; rc=$?
check "garbled record: exit 2 naming the file" "[ $rc -eq 2 ] && grep -q 'scenario.resolved.toml:' $tmp/err"

# the end time alone may differ (--end-time-us sets it); an untouched record resumes
cp -r "$tmp/run" "$tmp/end"
sed -i 's/^end_time_us = .*/end_time_us = 2.5/' "$tmp/end/scenario.resolved.toml"
"$weft" resume "$tmp/end" --end-time-us 3 --quiet > /dev/null 2> "$tmp/err"; rc=$?
check "record with another end time resumes" "[ $rc -eq 0 ]"
"$weft" resume "$tmp/run" --end-time-us 3 --quiet > /dev/null 2> "$tmp/err"; rc=$?
check "untouched record resumes" "[ $rc -eq 0 ] && grep -q '\"end_time_us\": 3' $tmp/run/summary.json"
exit $fail
