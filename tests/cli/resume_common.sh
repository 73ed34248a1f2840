# Sourced by the resume tests.

# checkpointed_patch NAME END_US THREADS prints the scenario of a small checkpointed impact (0.8 cm
# patch, 0.1 g projectile at 150 m/s, a checkpoint every 1 us).
checkpointed_patch() {
cat <<TOML
name = "$1"
[target]
width_cm = 0.8
span_cm = 0.8
[projectile]
mass_g = 0.1
diameter_cm = 0.3
velocity_m_s = 150
[run]
end_time_us = $2
threads = $3
[output]
history_interval_us = 0.5
checkpoint_interval_us = 1.0
TOML
}

# same_run REF_DIR RUN_DIR WHAT [FILE ...]: the two runs' summaries are equal (timing and this-process keys aside)
# and so are their history.csv and each named FILE; prints "ok: WHAT" or the first difference and
# returns 1.
same_run() {
python3 - "$@" <<'PY'
import json, sys
ref, run, what = sys.argv[1:4]
a, b = (json.load(open(d + "/summary.json")) for d in (ref, run))
timing = {"wall_seconds", "ns_per_particle_step", "neighbor_list_builds", "snapshots", "checkpoints", "phase_ns_per_particle_step", "cpus", "thread_shares", "steps_continued", "cpu_steal_fraction"}
diff = [k for k in a if k not in timing and a[k] != b.get(k)]
if diff:
    print("FAIL: summaries differ in", diff, [(a[k], b.get(k)) for k in diff]); sys.exit(1)
for f in ["history.csv"] + sys.argv[4:]:
    if open(ref + "/" + f).read() != open(run + "/" + f).read():
        print("FAIL:", f, "differs"); sys.exit(1)
print("ok:", what + ", steps", a["steps"])
PY
}
