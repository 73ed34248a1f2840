#!/usr/bin/env bash
# With OMP_PROC_BIND set, libgomp binds the main thread to the first OpenMP place before main; the
# processes weft starts (its huge-page re-run of itself, the child runs of a sweep) must still get
# every CPU weft was started on (src/core/cpu_affinity.hpp): the same default thread count as
# without binding, threads on different CPUs, and a sweep's two children on CPUs of their own.
set -u
weft="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
threads() { "$@" bench --threads 0 --steps 1 --size-cm 1 --json | python3 -c "import json,sys; print(json.load(sys.stdin)['threads'])"; }
free=$(threads "$weft") || { echo "FAIL: bench"; exit 1; }
for bind in true spread close; do
  bound=$(OMP_PROC_BIND=$bind threads "$weft") || { echo "FAIL: bench with OMP_PROC_BIND=$bind"; exit 1; }
  [ "$bound" = "$free" ] || { echo "FAIL: OMP_PROC_BIND=$bind: $bound threads by default, $free without binding"; exit 1; }
done
echo "ok: $free threads by default, with and without OMP_PROC_BIND"
if [ "$free" -lt 2 ]; then echo "ok: one CPU here: the rest needs two"; exit 0; fi
# each thread of a bound run on a CPU of its own (libgomp prints each thread's affinity)
OMP_PROC_BIND=true OMP_DISPLAY_AFFINITY=true "$weft" bench --threads 2 --steps 1 --size-cm 1 --json 2> "$tmp/aff" > /dev/null ||
  { echo "FAIL: bound bench"; exit 1; }
cpus=$(grep -o "affinity [0-9,-]*" "$tmp/aff" | sort -u | wc -l)
[ "$cpus" -ge 2 ] || { echo "FAIL: the bound run's two threads share a CPU: $(grep affinity "$tmp/aff")"; exit 1; }
echo "ok: a bound run's threads on $cpus CPUs"
# a bound sweep: two one-thread children, each bound to a CPU of its own
cat > "$tmp/s.toml" <<TOML
name = "binding"
[target]
width_cm = 0.6
span_cm = 0.6
[projectile]
mass_g = 0.1
diameter_cm = 0.3
velocity_m_s = 150
[run]
end_time_us = 0.2
TOML
OMP_PROC_BIND=true "$weft" sweep "$tmp/s.toml" --velocities 100,150 --jobs 2 --threads 1 --out "$tmp/sw" --quiet \
  > /dev/null 2>&1 || { echo "FAIL: bound sweep"; exit 1; }
python3 - "$tmp/sw/v_100/summary.json" "$tmp/sw/v_150/summary.json" <<'PY' || exit 1
import json, sys
a, b = (json.load(open(p))["cpus"] for p in sys.argv[1:3])
if not (len(a) == 1 and len(b) == 1 and a != b):
    print("FAIL: the bound sweep's one-thread children on CPUs", a, "and", b); sys.exit(1)
print("ok: a bound sweep's children on CPUs of their own,", a, "and", b)
PY
