#!/usr/bin/env bash
# weft_machine_probe (bench/machine_probe.cpp) reports the machine's stream bandwidth on one and two
# threads, two passes over 24 MB on each, and a cache line's round trip between two CPUs, as
# JSON with --json and as one line without, also where OMP_PROC_BIND is set; anything else is
# refused with exit code 2.
set -u
probe="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$probe" --json > "$tmp/probe.json" 2> "$tmp/err" || { echo "FAIL: probe --json"; cat "$tmp/err"; exit 1; }
[ -s "$tmp/err" ] && { echo "FAIL: the probe's own checks:"; cat "$tmp/err"; exit 1; }
python3 - "$tmp/probe.json" "$(nproc)" <<'PY' || exit 1
import json, sys
d = json.load(open(sys.argv[1]))
cpus = int(sys.argv[2])
def check(ok, what):
    if not ok:
        print("FAIL:", what, d); sys.exit(1)
check(set(d) == {"stream_gbs_1", "stream_gbs_2", "cache_pass_ms_1", "cache_pass_ms_2", "line_round_trip_ns"}, "its keys")
# 96 MB moved per triad: anything from 0.1 GB/s (a very slow, shared machine) to 10 TB/s
check(all(0.1 < d[k] < 1e4 for k in ("stream_gbs_1", "stream_gbs_2")), "stream bandwidths")
# 2 x 24 MB read and written per iteration
check(all(0.01 < d[k] < 1e4 for k in ("cache_pass_ms_1", "cache_pass_ms_2")), "pass times")
# a round trip where there are two CPUs to pass the line between (-1 otherwise)
check(d["line_round_trip_ns"] > 1 if cpus >= 2 else d["line_round_trip_ns"] == -1, "the round trip")
PY
# with OMP_PROC_BIND set, libgomp binds the initial thread to one place before main: the round
# trip still passes the line between two of the CPUs the process was started on
if [ "$(nproc)" -ge 2 ]; then
  OMP_PROC_BIND=true "$probe" --json > "$tmp/bound.json" || { echo "FAIL: probe with OMP_PROC_BIND"; exit 1; }
  python3 -c 'import json, sys; sys.exit(0 if json.load(open(sys.argv[1]))["line_round_trip_ns"] > 1 else 1)' "$tmp/bound.json" ||
    { echo "FAIL: no round trip with OMP_PROC_BIND=true: $(cat "$tmp/bound.json")"; exit 1; }
fi
line=$("$probe") || { echo "FAIL: probe"; exit 1; }
case "$line" in machine:*GB/s*ms*ns) ;; *) echo "FAIL: the text line: $line"; exit 1 ;; esac
"$probe" --bogus > /dev/null 2>&1
rc=$?
[ "$rc" -eq 2 ] || { echo "FAIL: an unknown argument gave exit code $rc, not 2"; exit 1; }
echo "machine_probe: ok"
