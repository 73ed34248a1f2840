# Sourced by the resume tests: checkpointed_patch NAME END_US THREADS prints the scenario of a small
# checkpointed impact (0.8 cm patch, 0.1 g projectile at 150 m/s, a checkpoint every 1 us).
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
