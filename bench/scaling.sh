#!/usr/bin/env bash
# The scaling table of docs/performance.md: `weft bench` for 1 and 2 threads and 1, 2 and 4 layers,
# printed as a markdown table (ns per particle-step, wall time, particles, neighbour builds, memory).
#   bash bench/scaling.sh [STEPS=300]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
weft="${WEFT:-$root/build/weft}"
steps="${1:-300}"
echo "| layers | particles | threads | ns / particle-step | wall (s) | neighbour builds | bytes / particle |"
echo "|---|---|---|---|---|---|---|"
for layers in 1 2 4; do
  for threads in 1 2; do
    OMP_WAIT_POLICY=passive "$weft" bench --threads "$threads" --layers "$layers" --steps "$steps" --json |
      python3 -c "import json,sys; d=json.load(sys.stdin); print(f\"| $layers | {d['particles']} | $threads | {d['ns_per_particle_step']:.1f} | {d['wall_seconds']:.2f} | {d['neighbor_list_builds']} | {d['bytes_per_particle']:.0f} |\")"
  done
done
