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
echo "Loop time of 1.5 on ${NP:-1} procs for $steps steps with 150000 atoms" > "$log"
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
PY
echo "compare_lammps: bad arguments refused; with stand-ins, ratios and their median as computed"
