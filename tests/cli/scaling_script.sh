#!/usr/bin/env bash
# bench/scaling.sh: bad arguments are refused with exit code 2 and a message naming them; a good
# set prints the table's six rows (1, 2 and 4 layers, each on 1 and 2 threads) of the patch it
# was given, with the particle count weft bench reports for that patch; with WEFT_BASE set, the
# table has the comparison's columns.
set -u
weft="$1"
root="$(cd "$(dirname "$0")/../.." && pwd)"
script="$root/bench/scaling.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
for args in "0" "x" "10 0" "10 1.5" "10 1 abc" "10 1 0.5" "10 1 31" "1 1 1 extra"; do
  # shellcheck disable=SC2086
  WEFT="$weft" bash "$script" $args > "$tmp/out" 2>&1
  rc=$?
  [ "$rc" -eq 2 ] || { cat "$tmp/out"; fail "arguments '$args' gave exit code $rc, not 2"; }
  grep -q -E "must be|at most" "$tmp/out" || { cat "$tmp/out"; fail "arguments '$args': no message naming the argument"; }
done
# Each layer count's particles, as weft bench reports them for a 1 cm patch.
for layers in 1 2 4; do
  "$weft" bench --threads 1 --steps 1 --layers "$layers" --size-cm 1 --json |
    python3 -c "import json,sys; print(json.load(sys.stdin)['particles'])" > "$tmp/n$layers" || fail "weft bench --layers $layers"
done
WEFT="$weft" bash "$script" 2 1 1 > "$tmp/table" 2>&1 || { cat "$tmp/table"; fail "bash scaling.sh 2 1 1"; }
WEFT="$weft" WEFT_BASE="$weft" bash "$script" 2 1 1 > "$tmp/both" 2>&1 || { cat "$tmp/both"; fail "WEFT_BASE=weft bash scaling.sh 2 1 1"; }
python3 - "$tmp" <<'PY' || exit 1
import sys
tmp = sys.argv[1]
n = {l: int(open(f"{tmp}/n{l}").read()) for l in (1, 2, 4)}
def rows(name, columns):
    lines = [l for l in open(f"{tmp}/{name}").read().splitlines() if l.startswith("| ")]
    head, body = lines[0], [l.strip("|").split("|") for l in lines[1:]]
    body = [[c.strip() for c in r] for r in body]
    if len(head.strip("|").split("|")) != columns or any(len(r) != columns for r in body):
        sys.exit(f"FAIL: {name}: not {columns} columns:\n" + "\n".join(lines))
    return body
for name, columns in (("table", 7), ("both", 7)):
    body = rows(name, columns)
    got = [(int(r[0]), int(r[2])) for r in body]
    if got != [(1, 1), (1, 2), (2, 1), (2, 2), (4, 1), (4, 2)]:
        sys.exit(f"FAIL: {name}: (layers, threads) rows {got}")
    for r in body:
        if int(r[1]) != n[int(r[0])]:
            sys.exit(f"FAIL: {name}: {r[0]} layer(s) of {r[1]} particles; weft bench --size-cm 1 gives {n[int(r[0])]}")
        if not float(r[3]) > 0:
            sys.exit(f"FAIL: {name}: no time in {r}")
    if name == "both" and not all(float(r[4]) > 0 and int(r[5]) > 0 and int(r[6]) > 0 for r in body):
        sys.exit(f"FAIL: both: the comparison's columns {body}")
if not n[1] < n[2] < n[4]:
    sys.exit(f"FAIL: particles by layers {n}")
PY
echo "scaling.sh: arguments, rows and the patch's particles as expected"
