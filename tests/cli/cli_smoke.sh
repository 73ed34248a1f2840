#!/usr/bin/env bash
# CLI contract checks: exit codes and JSON keys of interface.md.
set -u
weft="$1"
fail=0
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; else echo "ok: $1"; fi; }
tmp=$(mktemp -d)
check "fabric --json has the keys" "$weft fabric --preset style706 --json | python3 -c 'import json,sys; d=json.load(sys.stdin); [d[k] for k in \"phi l1_cm l2_cm h1_cm h2_cm h3_cm yarn_pitch_cm yarns_per_inch particles_per_cm2 particle_mass_g areal_density_g_cm2\".split()]'"
printf '[fabric]\nlayerz = 2\n' > "$tmp/bad.toml"
"$weft" run "$tmp/bad.toml" --out "$tmp/out" 2> "$tmp/err"; rc=$?
check "unknown key exits 2" "[ $rc -eq 2 ]"
check "unknown key message names line and suggestion" "grep -q 'bad.toml:2' $tmp/err && grep -q \"did you mean 'layers'\" $tmp/err"
check "nothing written for bad input" "[ ! -e $tmp/out/summary.json ]"
"$weft" run "$tmp/missing.toml" 2>/dev/null; rc=$?
check "missing file exits 2" "[ $rc -eq 2 ]"
"$weft" frobnicate 2>/dev/null; rc=$?
check "unknown command exits 2" "[ $rc -eq 2 ]"
"$weft" render "$tmp/no_such_run" 2> "$tmp/err"; rc=$?
check "render of a missing run folder exits 2" "[ $rc -eq 2 ] && grep -q 'does not exist' $tmp/err && [ \$(wc -l < $tmp/err) -eq 1 ]"
"$weft" render "$tmp" 2> "$tmp/err"; rc=$?
check "render of a run without snapshots exits 2" "[ $rc -eq 2 ] && grep -q 'no snapshots' $tmp/err"
"$weft" render "$tmp" --field colour 2>/dev/null; rc=$?
check "render with an unknown field exits 2" "[ $rc -eq 2 ]"
"$weft" plot "$tmp/no_such_run" 2>/dev/null; rc=$?
check "plot of a missing run folder exits 2" "[ $rc -eq 2 ]"
"$weft" sweep "$tmp/bad.toml" --velocities 300 --out "$tmp/sw" 2>/dev/null; rc=$?
check "sweep of a bad scenario exits 2" "[ $rc -eq 2 ] && [ ! -e $tmp/sw ]"
"$weft" sweep "$tmp/bad.toml" 2>/dev/null; rc=$?
check "sweep without --velocities exits 2" "[ $rc -eq 2 ]"
printf '[run]\nend_time_us = 1\n' > "$tmp/ok.toml"
"$weft" v50 "$tmp/ok.toml" --low 400 --high 300 --out "$tmp/v50" 2>/dev/null; rc=$?
check "v50 with --low above --high exits 2" "[ $rc -eq 2 ]"
for t in -3 100000 2.5; do
  "$weft" run "$tmp/ok.toml" --out "$tmp/thr" --threads "$t" --quiet 2> "$tmp/err"; rc=$?
  check "run --threads $t exits 2 with one line naming --threads" "[ $rc -eq 2 ] && [ \$(wc -l < $tmp/err) -eq 1 ] && grep -q -- '--threads' $tmp/err && [ ! -e $tmp/thr ]"
done
"$weft" run "$tmp/ok.toml" --out "$tmp/thr" --threads 100000 2> "$tmp/err"
check "--threads 100000 names the limit" "grep -q 'more than 1024' $tmp/err"
"$weft" resume "$tmp/nowhere" --threads -3 2> "$tmp/err"; rc=$?
check "resume --threads -3 exits 2" "[ $rc -eq 2 ] && grep -q 'below 0' $tmp/err"
"$weft" sweep "$tmp/ok.toml" --velocities 300 --threads 100000 --out "$tmp/sw2" 2> "$tmp/err"; rc=$?
check "sweep --threads 100000 exits 2 before any run" "[ $rc -eq 2 ] && [ ! -e $tmp/sw2 ]"
"$weft" run "$tmp/ok.toml" --bogus 2> "$tmp/err"; rc=$?
check "an unknown option exits 2 with one line" "[ $rc -eq 2 ] && [ \$(wc -l < $tmp/err) -eq 1 ]"
check "validate --dry-run lists the cases" "$weft validate --dry-run | grep -q fsp_L1_v300"
"$weft" validate fsp --layers 3 --dry-run 2>/dev/null; rc=$?
check "validate with filters that select nothing exits 2" "[ $rc -eq 2 ]"
"$weft" validate fsp --set fabric.yarn_scale=2 --dry-run 2>/dev/null; rc=$?
check "validate refuses coarse yarns unless asked" "[ $rc -eq 2 ]"
check "validate runs coarse yarns when asked" "$weft validate fsp --set fabric.yarn_scale=2 --allow-coarse-yarns --dry-run | grep -q fsp_L1_v300"
rm -rf "$tmp"
exit $fail
