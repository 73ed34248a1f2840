#!/usr/bin/env bash
# bench/compare_lammps.sh: every bad argument is refused with exit code 2 before anything is
# installed or run; and, with stand-ins for mpirun and lmp on the PATH (CI never installs
# LAMMPS), it times weft's real benchmark and prints LAMMPS's ns per particle-step from the
# loop time in its log, the ratio, and the median and range of the ratios over the rounds.
set -u
weft="$1"
root="$(cd "$(dirname "$0")/../.." && pwd)"
script="$root/bench/compare_lammps.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# The bad arguments run on a PATH of a few tools and a stand-in apt-get, without lmp (whether
# or not this machine has LAMMPS): were a check to come after the install, the missing lmp would
# send the script to the stand-in, which records that it was called.
mkdir -p "$tmp/bin" "$tmp/few"
for tool in bash env dirname mktemp rm cat; do ln -s "$(command -v "$tool")" "$tmp/few/$tool"; done
ln -s "$(python3 -c 'import sys; print(sys.executable)')" "$tmp/few/python3"  # (the interpreter, not a shim)
cat > "$tmp/few/apt-get" <<SH
#!$(command -v bash)
: > "$tmp/apt-get-was-called"; exit 1
SH
chmod +x "$tmp/few/apt-get"
bash_exe="$(command -v bash)"
for args in "0" "x" "2 0" "2 1000001" "2 10 0" "2 10 1.5" "2 10 1 0.5" "2 10 1 31" "2 10 1 abc" "2 10 1 2.5 extra"; do
  # shellcheck disable=SC2086
  WEFT="$weft" PATH="$tmp/few" "$bash_exe" "$script" $args > "$tmp/out" 2>&1
  rc=$?
  [ "$rc" -eq 2 ] || { cat "$tmp/out"; fail "arguments '$args' gave exit code $rc, not 2"; }
  grep -q -E "must be|at most" "$tmp/out" || { cat "$tmp/out"; fail "arguments '$args': no message naming the argument"; }
done
[ -e "$tmp/apt-get-was-called" ] && fail "a bad argument reached the install"
# (and good ones pass the checks there: on to the install, which the stand-in refuses)
WEFT="$weft" PATH="$tmp/few" "$bash_exe" "$script" 2 10 1 7.4 > "$tmp/out" 2>&1
[ -e "$tmp/apt-get-was-called" ] || { cat "$tmp/out"; fail "good arguments did not pass the checks"; }
# Stand-ins: mpirun runs the command after its options; lmp writes the log line LAMMPS writes,
# a loop of 1.5 s on the ranks it was given for the steps it was given with 150,000 atoms.
cat > "$tmp/bin/mpirun" <<'SH'
#!/usr/bin/env bash
np=1
while [ "$#" -gt 0 ] && [ "$1" != lmp ]; do [ "$1" = -np ] && { np="$2"; shift; }; shift; done
NP="$np" exec "$@"
SH
cat > "$tmp/bin/lmp" <<'SH'
#!/usr/bin/env bash
if [ "${1:-}" = -h ]; then echo "Large-scale Atomic/Molecular Massively Parallel Simulator - stand-in"; exit 0; fi
log=log.lammps steps=0
while [ "$#" -gt 0 ]; do
  case "$1" in -log) log="$2"; shift ;; -var) [ "$2" = steps ] && steps="$3"; shift 2 ;; esac; shift
done
cat > "$log" <<LOG
Loop time of 1.5 on ${NP:-1} procs for $steps steps with 150000 atoms

MPI task timing breakdown:
Section |  min time  |  avg time  |  max time  |%varavg| %total
---------------------------------------------------------------
Pair    | 0.29       | 0.3        | 0.31       |   0.0 | 20.00
Bond    | 0.23       | 0.24       | 0.25       |   0.0 | 16.00
Neigh   | 0.59       | 0.6        | 0.61       |   0.0 | 40.00
Comm    | 0.02       | 0.03       | 0.04       |   0.0 |  2.00
Output  | 0.002      | 0.003      | 0.004      |   0.0 |  0.20
Modify  | 0.29       | 0.3        | 0.31       |   0.0 | 20.00
Other   |            | 0.027      |            |       |  1.80

Nlocal:        75000.0 ave       75000 max       75000 min
LOG
SH
chmod +x "$tmp/bin/mpirun" "$tmp/bin/lmp"
WEFT="$weft" PATH="$tmp/bin:$PATH" bash "$script" 2 4 2 2 > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "the run with stand-ins"; }
python3 - "$tmp/out" <<'PY' || { cat "$tmp/out"; exit 1; }
import re, statistics, sys
text = open(sys.argv[1]).read()
def fail(what):
    print("FAIL:", what); sys.exit(1)
# 1.5 s for 150,000 atoms x 4 steps
lammps = [float(x) for x in re.findall(r"^lammps: 150000 atoms, ([0-9.]+) ns per particle-step", text, re.M)]
weft = [(int(n), float(t)) for n, t in re.findall(r"^weft:   (\d+) particles \(a 2 cm patch\), ([0-9.]+) ns per particle-step \(2 threads", text, re.M)]
ratios = [float(x) for x in re.findall(r"^ratio weft / lammps: ([0-9.]+)$", text, re.M)]
if lammps != [2500.0, 2500.0]: fail(f"LAMMPS's ns per particle-step {lammps}, not 1.5e9 / (150000 * 4) = 2500.0 twice")
if len(weft) != 2 or any(not (1000 < n < 26957 and t > 0) for n, t in weft):
    fail(f"weft's lines {weft}: two, of a 2 cm patch (fewer particles than the 2.5 cm one)")
for (n, t), r in zip(weft, ratios):
    if abs(r - t / 2500.0) > 0.006: fail(f"ratio {r} is not {t} / 2500.0")
m = re.search(r"^ratio weft / lammps over 2 rounds: median ([0-9.]+), range ([0-9.]+)-([0-9.]+)$", text, re.M)
if not m: fail("no median over the rounds")
exact = [t / 2500.0 for _, t in weft]
if abs(float(m.group(1)) - statistics.median(exact)) > 0.006: fail("the median")
if abs(float(m.group(2)) - min(exact)) > 0.006 or abs(float(m.group(3)) - max(exact)) > 0.006: fail("the range")
# Each round's breakdown: LAMMPS's column from the stand-in's sections (seconds x 1e9 / (4 steps x
# 150,000 atoms)); weft's groups and the rest add up to its whole step, which is its line's time.
names = ["neighbour lists", "bonds and bars", "pair interactions", "integration", "the rest", "the whole step"]
want = [1000.0, 400.0, 500.0, 500.0, 100.0, 2500.0]  # Neigh; Bond; Pair; Modify; Comm+Output+Other; loop
tables = re.findall(r"^where the time goes, ns per particle-step: +LAMMPS +weft\n((?:  .*\n){6})", text, re.M)
if len(tables) != 2: fail(f"{len(tables)} breakdowns, not one per round")
for (n, t), table in zip(weft, tables):
    rows = [re.match(r"^  (.+?): +(-?[0-9.]+) +(-?[0-9.]+)$", line) for line in table.splitlines()]
    if any(r is None for r in rows) or [r.group(1) for r in rows] != names: fail(f"breakdown rows:\n{table}")
    lmp = [float(r.group(2)) for r in rows]
    w = [float(r.group(3)) for r in rows]
    if any(abs(a - b) > 0.051 for a, b in zip(lmp, want)): fail(f"LAMMPS's column {lmp}, not {want}")
    if abs(sum(w[:5]) - w[5]) > 0.3 or abs(w[5] - t) > 0.051: fail(f"weft's column {w} does not add up to {t}")
    if min(w[1:4]) <= 0: fail(f"weft's column {w}: no time in bars, pairs or integration")
PY
# The grouping itself, exactly: phases of powers of two, so each group's sum names its members.
phases='{"neighbor_build": 1, "neighbor_check": 2, "bars": 4, "damage": 8, "overlaps_pressures": 16,
 "contacts": 32, "friction_heat": 64, "heat": 128, "kick_drift_shape": 256, "kick_time_step": 512,
 "bodies": 1024}'
echo "{\"ns_per_particle_step\": 4096, \"phase_ns_per_particle_step\": $phases}" > "$tmp/w.json"
(cd "$tmp" && "$tmp/bin/lmp" -var steps 4 -log "$tmp/l.log")
breakdown="$root/bench/time_breakdown.py"
python3 "$breakdown" "$tmp/l.log" "$tmp/w.json" > "$tmp/out" || { cat "$tmp/out"; fail "time_breakdown.py"; }
got=$(awk 'NR > 1 {print $NF}' "$tmp/out" | tr '\n' ' ')
[ "$got" = "3.0 12.0 240.0 1792.0 2049.0 4096.0 " ] || { cat "$tmp/out"; fail "weft's groups: $got"; }
# and what it lacks is named, with exit code 1: a phase, or the section table
python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); del d["phase_ns_per_particle_step"]["bodies"]
json.dump(d, open(sys.argv[2], "w"))' "$tmp/w.json" "$tmp/w2.json"
python3 "$breakdown" "$tmp/l.log" "$tmp/w2.json" > "$tmp/out" 2>&1
[ $? -eq 1 ] && grep -q "no phase bodies" "$tmp/out" || { cat "$tmp/out"; fail "a missing phase"; }
head -1 "$tmp/l.log" > "$tmp/l2.log"
python3 "$breakdown" "$tmp/l2.log" "$tmp/w.json" > "$tmp/out" 2>&1
[ $? -eq 1 ] && grep -q "no timing breakdown" "$tmp/out" || { cat "$tmp/out"; fail "a log without sections"; }
echo "compare_lammps: bad arguments refused; with stand-ins, ratios, their median and the breakdowns as computed"
