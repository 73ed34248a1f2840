#!/usr/bin/env bash
# weft v50 --replicas: each speed runs N times with strength seeds s, s+1, ...; the result has the
# per-speed perforation fractions and every replica as a run; a replica rerun alone with its seed
# gives the same residual to the bit; replicas without strength scatter are refused (exit 2).
set -u
weft="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fail=1; fi; }
cat > "$tmp/patch.toml" <<'TOML'
name = "patch"
[target]
width_cm = 1.0
span_cm = 1.0
[projectile]
preset = "fsp_22"
mass_g = 0.1
diameter_cm = 0.3
[physics]
strength_scatter = "weibull"
strength_weibull_modulus = 6
strength_seed = 11
[run]
end_time_us = 60
TOML
"$weft" v50 "$tmp/patch.toml" --high 400 --max-runs 2 --replicas 2 --threads 1 --quiet \
  --out "$tmp/v50" > "$tmp/out.txt" 2>&1; rc=$?
check "v50 with replicas ran (exit $rc)" "[ $rc -le 1 ] && [ -f $tmp/v50/v50.json ]"
check "the report has 2 speeds of 2 replicas and 4 runs" "python3 - '$tmp/v50/v50.json' <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
assert j['replicas'] == 2, j['replicas']
assert len(j['speeds']) == 2 and all(s['replicas'] == 2 for s in j['speeds']), j['speeds']
assert [r['replica'] for r in j['runs']] == [0, 1, 0, 1], [r['replica'] for r in j['runs']]
for s in j['speeds']:
    assert s['decided'] == 0 or abs(s['probability'] - s['perforations'] / s['decided']) < 1e-12
PY"
check "the replicas ran with seeds 11 and 12" \
  "grep -q 'strength_seed = 11' $tmp/v50/v_400_r0/scenario.resolved.toml && grep -q 'strength_seed = 12' $tmp/v50/v_400_r1/scenario.resolved.toml"
check "the text report lists P(perf) per speed" "grep -q 'P(perf)' $tmp/out.txt"
"$weft" run "$tmp/patch.toml" --threads 2 --quiet --out "$tmp/again" --set projectile.velocity_m_s=400 \
  --set physics.strength_seed=12 > /dev/null 2>&1
check "a replica rerun alone (2 threads) gives the same residual to the bit" "python3 - '$tmp/v50/v_400_r1/summary.json' '$tmp/again/summary.json' <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
assert a['residual_velocity_m_s'] == b['residual_velocity_m_s'] and a['outcome'] == b['outcome'], (a['residual_velocity_m_s'], b['residual_velocity_m_s'])
assert a['failed_particles'] == b['failed_particles']
PY"
# --extend-until-us: a run at 40 m/s, still in contact at 30 us, is carried on (weft resume) by 30 us
# at a time until it stops (at about 83 us).
"$weft" v50 "$tmp/patch.toml" --low 40 --high 400 --max-runs 2 --threads 1 --quiet --out "$tmp/ext" \
  --set run.end_time_us=30 --extend-until-us 150 > /dev/null 2>&1; rc=$?
check "an undecided run carried on until decided (exit $rc)" "python3 - '$tmp/ext/v50.json' <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
low = [r for r in j['runs'] if r['vi_m_s'] == 40][0]
assert low['outcome'] == 'stopped', low['outcome']
assert j['bracketed'], j['status']
PY"
"$weft" v50 "$tmp/patch.toml" --extend-until-us 10 --set run.end_time_us=30 --out "$tmp/bad" --quiet > /dev/null 2> "$tmp/err"; rc=$?
check "--extend-until-us before the end time: exit 2 (got $rc)" "[ $rc -eq 2 ] && grep -q 'must be later' $tmp/err"
sed -i 's/strength_scatter = "weibull"/strength_scatter = "none"/' "$tmp/patch.toml"
"$weft" v50 "$tmp/patch.toml" --replicas 3 --out "$tmp/none" --quiet > /dev/null 2> "$tmp/err"; rc=$?
check "replicas without scatter: exit 2, one line (got $rc: $(cat $tmp/err))" \
  "[ $rc -eq 2 ] && [ \$(wc -l < $tmp/err) -eq 1 ] && grep -q 'needs strength scatter' $tmp/err && [ ! -e $tmp/none ]"
exit $fail
