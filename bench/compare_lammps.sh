#!/usr/bin/env bash
# Runs weft's benchmark workload and the LAMMPS peer workload (bench/lammps_sheet.in: a bonded
# granular sheet of 164,025 spheres with harmonic bonds, Hooke contact with friction and a rigid
# projectile, on 2 MPI ranks) on this machine, one after the other, and prints both in ns per
# particle-step and their ratio. Installs LAMMPS from Debian if it is missing (never run by CI).
# weft runs under the caller's OpenMP wait policy (bench/scaling.sh says why).
#   bash bench/compare_lammps.sh [THREADS=2] [STEPS=300] [ROUNDS=1] [SIZE_CM=7.4]
# SIZE_CM is the side of weft's patch (`weft bench --size-cm`). 7.4, the default and weft bench's,
# is the LAMMPS sheet's size (165,557 particles against its 164,857 atoms); a smaller patch, such
# as 2.5 cm (26,957 particles, a third of them the projectile's, which cost little), flatters weft
# (docs/performance.md).
# With ROUNDS > 1 both run that many times, alternating, and the median ratio and the range are
# printed last: on a shared VM one pair can be off by a factor of two within minutes
# (docs/performance.md, "Reading a timing on the shared VM"). First it prints what
# weft_machine_probe measures of the machine (stream bandwidth, cache-resident passes on one and
# two threads, a cache line's round trip between two CPUs), where that is built next to weft.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
[ "$#" -le 4 ] || { echo "at most four arguments: THREADS STEPS ROUNDS SIZE_CM" >&2; exit 2; }
threads="${1:-2}"
steps="${2:-300}"
rounds="${3:-1}"
size="${4:-7.4}"
# After each ratio it prints where the time of a step goes in both, grouped by what the
# two codes do alike (bench/time_breakdown.py: LAMMPS's timing sections, weft's phases).
# (every argument checked before anything is installed or run)
source "$here/check_args.sh"
need_whole THREADS "$threads"
need_whole STEPS "$steps" 1000000
need_whole ROUNDS "$rounds"
need_size_cm "$size"
weft="${WEFT:-$root/build/weft}"
if ! command -v lmp > /dev/null; then
  echo "installing LAMMPS and Open MPI from Debian" >&2
  apt-get install -y --no-install-recommends lammps openmpi-bin > /dev/null
fi
[ -x "$weft" ] || { echo "build weft first (bash scripts/setup.sh)" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# What the machine gives two threads right now (bench/machine_probe.cpp), where it is built.
probe="$(dirname "$weft")/weft_machine_probe"
[ -x "$probe" ] && "$probe"

# The share of the machine's CPU time the hypervisor gave to others between two readings of
# /proc/stat's "cpu" line (field 9: steal, over fields 2-9), as weft bench reports it.
ticks() { head -1 /proc/stat 2>/dev/null || echo "cpu 0 0 0 0 0 0 0 0"; }
steal_between() {
  python3 -c 'import sys
a, b = ([int(x) for x in s.split()[1:9]] for s in sys.argv[1:3])
d = [y - x for x, y in zip(a, b)]
print(f"{100 * d[7] / sum(d):.1f} %" if sum(d) > 0 else "unknown")' "$1" "$2"
}

ratios=""
for round in $(seq 1 "$rounds"); do
  # LAMMPS: the second run's loop time, "Loop time of T on P procs for N steps with M atoms".
  t0="$(ticks)"
  (cd "$work" && mpirun --allow-run-as-root --oversubscribe -np "$threads" lmp -in "$here/lammps_sheet.in" \
     -var steps "$steps" -log lammps.log > lammps.out 2>&1) || { tail -20 "$work/lammps.out"; exit 1; }
  t1="$(ticks)"
  line="$(grep 'Loop time of' "$work/lammps.log" | tail -1)"
  lmp_ns="$(echo "$line" | awk '{print $4 * 1e9 / ($9 * $12)}')"
  lmp_atoms="$(echo "$line" | awk '{print $12}')"

  weft_json="$("$weft" bench --threads "$threads" --steps "$steps" --size-cm "$size" --json)"
  weft_ns="$(echo "$weft_json" | python3 -c 'import json,sys; print(json.load(sys.stdin)["ns_per_particle_step"])')"
  weft_n="$(echo "$weft_json" | python3 -c 'import json,sys; print(json.load(sys.stdin)["particles"])')"
  weft_steal="$(echo "$weft_json" | python3 -c 'import json,sys; s=json.load(sys.stdin)["cpu_time"]["steal_fraction"]; print("unknown" if s is None else f"{100*s:.1f} %")')"

  echo "LAMMPS ($(lmp -h | grep -m1 "^Large-scale" | sed "s/^Large-scale Atomic\/Molecular Massively Parallel Simulator - //")) on $threads MPI ranks: $line"
  printf 'lammps: %d atoms, %.1f ns per particle-step (steal over both of its runs: %s)\n' "$lmp_atoms" "$lmp_ns" "$(steal_between "$t0" "$t1")"
  printf 'weft:   %d particles (a %s cm patch), %.1f ns per particle-step (%d threads; steal over the timed steps: %s)\n' "$weft_n" "$size" "$weft_ns" "$threads" "$weft_steal"
  python3 -c "print(f'ratio weft / lammps: {$weft_ns / $lmp_ns:.2f}')"
  echo "$weft_json" > "$work/weft.json"
  python3 "$here/time_breakdown.py" "$work/lammps.log" "$work/weft.json" || true  # (says what it lacks)
  ratios="$ratios $(python3 -c "print($weft_ns / $lmp_ns)")"
done
if [ "$rounds" -gt 1 ]; then
  python3 -c 'import statistics, sys
r = [float(x) for x in sys.argv[1:]]
print(f"ratio weft / lammps over {len(r)} rounds: median {statistics.median(r):.2f}, range {min(r):.2f}-{max(r):.2f}")' $ratios
fi

