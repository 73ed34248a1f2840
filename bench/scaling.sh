#!/usr/bin/env bash
# The scaling table of docs/performance.md: `weft bench` for 1 and 2 threads and 1, 2 and 4 layers,
# printed as a markdown table (ns per particle-step, wall time, particles, neighbour builds, memory).
# Each row is the fastest of REPEAT runs: the 2-core VM's speed varies by 15-30 % from minute to
# minute, and the minimum is the least disturbed. With WEFT_BASE set to a second binary, both run
# in turn (base, then weft, REPEAT times) and the table gets a column for each: a comparison of two
# builds under the same conditions. OpenMP's wait policy is the caller's: on a quiet machine the
# default (threads spin briefly between parallel regions) saves a thread wake-up of about 20 us per
# region on this VM; on a loaded one, `OMP_WAIT_POLICY=passive` keeps spinning threads from losing
# their cores (docs/performance.md).
#   bash bench/scaling.sh [STEPS=300] [REPEAT=3] [SIZE_CM=weft bench's default, 7.4]
# SIZE_CM is the side of the patch (`weft bench --size-cm`); the 4-layer row at 7.4 cm has
# 637,445 particles.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
weft="${WEFT:-$root/build/weft}"
base="${WEFT_BASE:-}"
steps="${1:-300}"
repeat="${2:-3}"
size="${3:-}"
[ "$#" -le 3 ] || { echo "at most three arguments: STEPS REPEAT SIZE_CM" >&2; exit 2; }
source "$root/bench/check_args.sh"
need_whole STEPS "$steps"
need_whole REPEAT "$repeat"
size_arg=()
if [ -n "$size" ]; then
  need_size_cm "$size"
  size_arg=(--size-cm "$size")
fi
run() {  # binary layers threads -> "ns wall particles builds bytes"
  "$1" bench --threads "$3" --layers "$2" --steps "$steps" "${size_arg[@]}" --json |
    python3 -c "import json,sys; d=json.load(sys.stdin); print(d['ns_per_particle_step'], d['wall_seconds'], d['particles'], d['neighbor_list_builds'], round(d['bytes_per_particle']))"
}
best() { sort -g | head -1; }
if [ -n "$base" ]; then
  echo "| layers | particles | threads | base ns / particle-step | ns / particle-step | base bytes / particle | bytes / particle |"
  echo "|---|---|---|---|---|---|---|"
else
  echo "| layers | particles | threads | ns / particle-step | wall (s) | neighbour builds | bytes / particle |"
  echo "|---|---|---|---|---|---|---|"
fi
for layers in 1 2 4; do
  for threads in 1 2; do
    new_runs=""; base_runs=""
    for _ in $(seq "$repeat"); do
      [ -n "$base" ] && base_runs+="$(run "$base" "$layers" "$threads")"$'\n'
      new_runs+="$(run "$weft" "$layers" "$threads")"$'\n'
    done
    read -r ns wall n builds bytes <<< "$(printf '%s' "$new_runs" | best)"
    if [ -n "$base" ]; then
      read -r bns _ _ _ bbytes <<< "$(printf '%s' "$base_runs" | best)"
      printf '| %d | %d | %d | %.1f | %.1f | %d | %d |\n' "$layers" "$n" "$threads" "$bns" "$ns" "$bbytes" "$bytes"
    else
      printf '| %d | %d | %d | %.1f | %.2f | %d | %d |\n' "$layers" "$n" "$threads" "$ns" "$wall" "$builds" "$bytes"
    fi
  done
done
