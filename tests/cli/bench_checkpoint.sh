#!/usr/bin/env bash
# `weft bench --checkpoint RUN_DIR` times real steps of a real run: it restores the checkpoint
# (the run's particles, from the checkpoint's time) and reports every repeat; bad use is refused
# with exit code 2. The executable asks for huge pages unless WEFT_HUGE_PAGES=0, and the run's
# results do not depend on it.
set -u
weft="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/resume_common.sh"
checkpointed_patch bench_test 3 1 > "$tmp/run.toml"
"$weft" run "$tmp/run.toml" --out "$tmp/run" --quiet >/dev/null || { echo "FAIL: run"; exit 1; }
"$weft" bench --checkpoint "$tmp/run" --steps 4 --repeat 2 --json > "$tmp/bench.json" || { echo "FAIL: bench"; exit 1; }
WEFT_HUGE_PAGES=0 "$weft" run "$tmp/run.toml" --out "$tmp/small" --quiet >/dev/null || { echo "FAIL: run, small pages"; exit 1; }
WEFT_HUGE_PAGES=0 "$weft" bench --checkpoint "$tmp/small" --steps 1 --json > "$tmp/small.json" || { echo "FAIL: bench, small pages"; exit 1; }
python3 - "$tmp/run/summary.json" "$tmp/bench.json" "$tmp/small/summary.json" "$tmp/small.json" <<'PY' || exit 1
import json, sys
run, b, small_run, small = (json.load(open(p)) for p in sys.argv[1:5])
def check(ok, what):
    if not ok:
        print("FAIL:", what, json.dumps(b, indent=1)); sys.exit(1)
check(b["particles"] == run["particles"], "the run's particles")
check(b["projectile_particles"] == run["projectile_particles"] > 0, "the projectile's particles, as the run counts them")
# the last checkpoint of a 3 us run with one every 1 us: t = 3 (within a step)
check(abs(b["start_time_us"] - 3.0) <= run["time_step_us"] * 1.01, "steps from the checkpoint's time")
check(b["steps"] == 4 and b["threads"] == 1, "steps, and the checkpointed run's thread count")
reps = b["repeats_ns_per_particle_step"]
check(len(reps) == 2 and all(r > 0 for r in reps), "two timed repeats")
check(b["ns_per_particle_step"] == min(reps), "the fastest repeat reported")
check(sum(b["phase_ns_per_particle_step"].values()) > 0, "phase times")
# the host's share of the CPU time: a fraction, or null where no tick of /proc/stat passed
share = lambda v: v is None or 0.0 <= v <= 1.0
steals = b["repeats_steal_fraction"]
check(len(steals) == 2 and all(share(v) for v in steals), "the steal share of each repeat")
check(share(b["cpu_time"]["steal_fraction"]) and share(b["cpu_time"]["idle_fraction"]), "the steal and idle shares")
check(b["cpu_time"]["steal_fraction"] == steals[reps.index(min(reps))], "the fastest repeat's steal share")
check("cpu_steal_fraction" in run and share(run["cpu_steal_fraction"]), "the run's steal share")
check(b["huge_pages"]["requested"] and not small["huge_pages"]["requested"], "huge pages asked for unless WEFT_HUGE_PAGES=0")
for key in ("residual_velocity_m_s", "end_time_us", "steps", "failed_particles"):
    check(run[key] == small_run[key], "the same run on small pages: " + key)
check(run["energy_j"] == small_run["energy_j"], "the same energies on small pages")
print("ok: bench from a checkpoint,", b["ns_per_particle_step"], "ns per particle-step; huge pages:",
      b["huge_pages"]["bytes"] >> 20, "MiB")
PY
expect2() {  # expect2 WHAT ARGS...: exit code 2 with a message on stderr
  what="$1"; shift
  "$weft" bench "$@" >/dev/null 2>"$tmp/err"; rc=$?
  [ $rc -eq 2 ] && [ -s "$tmp/err" ] || { echo "FAIL: $what gave exit code $rc: $(cat "$tmp/err")"; exit 1; }
}
expect2 "a folder without a checkpoint" --checkpoint "$tmp"
expect2 "--repeat without --checkpoint" --repeat 2
expect2 "--layers with --checkpoint" --checkpoint "$tmp/run" --layers 2
expect2 "--size-cm with --checkpoint" --checkpoint "$tmp/run" --size-cm 3
# the list's skin and horizon may be set for the checkpoint's steps (a performance knob)
"$weft" bench --checkpoint "$tmp/run" --steps 2 --skin-cm 0.003 --skin-speed-steps 24 --json > "$tmp/knobs.json" ||
  { echo "FAIL: bench with --skin-cm and --skin-speed-steps"; exit 1; }
expect2 "a negative horizon" --checkpoint "$tmp/run" --skin-speed-steps -1
echo "ok: bad uses refused"
