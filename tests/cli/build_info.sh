#!/usr/bin/env bash
# weft --version names the release and the commit; summary.json carries the same, with the build
# type and flags; a source tree outside git configures with the commit "unknown".
set -u
weft="$1"
src="$(cd "$(dirname "$0")/../.." && pwd)"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/resume_common.sh"
fail=0
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; else echo "ok: $1"; fi; }

line=$("$weft" --version); rc=$?
echo "$line"
check "--version exits 0 with one line" "[ $rc -eq 0 ] && [ \$(printf '%s\n' \"\$line\" | wc -l) -eq 1 ]"
check "--version names release and commit" "printf '%s' \"\$line\" | grep -Eq '^weft [0-9]+\.[0-9]+\.[0-9]+ \(commit ([0-9a-f]{12}|unknown), [A-Za-z]+ build, '"
release=$(grep -E '^project\(weft VERSION' "$src/CMakeLists.txt" | sed -E 's/.*VERSION ([0-9.]+).*/\1/')
check "--version's release is CMake's project version ($release)" "printf '%s' \"\$line\" | grep -q \"^weft $release \""

checkpointed_patch build_info 0.5 1 > "$tmp/s.toml"
"$weft" run "$tmp/s.toml" --out "$tmp/run" --quiet > /dev/null || { echo "FAIL: run"; exit 1; }
python3 - "$tmp/run/summary.json" "$line" <<'PY' || fail=1
import json, sys
s = json.load(open(sys.argv[1])); line = sys.argv[2]
keys = ["weft_version", "weft_commit", "build_type", "build_flags", "compiler"]
missing = [k for k in keys if not isinstance(s.get(k), str) or not s.get(k)]
if missing: print("FAIL: summary.json lacks", missing); sys.exit(1)
want = "weft %s (commit %s, %s build, %s, flags: %s)" % tuple(s[k] for k in
                                                             ["weft_version", "weft_commit", "build_type", "compiler", "build_flags"])
if want != line: print("FAIL: summary.json's build keys do not match --version:", want); sys.exit(1)
print("ok: summary.json carries", ", ".join("%s=%s" % (k, s[k]) for k in keys[:3]))
PY

# configure (only) a copy of the sources that is no git checkout
mkdir -p "$tmp/copy"
(cd "$src" && tar --exclude='./build*' --exclude='./.git' --exclude='./runs' -cf - .) | (cd "$tmp/copy" && tar -xf -)
if GIT_DIR=/nonexistent GIT_CEILING_DIRECTORIES="$tmp" cmake -S "$tmp/copy" -B "$tmp/b" -DWEFT_BUILD_TESTS=OFF > "$tmp/cmake.log" 2>&1; then
  check "outside git the commit is 'unknown'" "grep -q 'R\"weft(unknown)weft\"' $tmp/b/generated/build_info.cpp"
else
  echo "FAIL: configuring the copy: $(tail -3 "$tmp/cmake.log")"; fail=1
fi
exit $fail
