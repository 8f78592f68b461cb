#!/usr/bin/env bash
# test_layers.sh - the library's modules depend downward only (tools/check_layers.py),
# and the check itself fails on an upward include (a copy of src/ with one added).
set -u
cd "$(dirname "$0")/.."
command -v python3 >/dev/null || { echo "test_layers: no python3, skipped"; exit 0; }
fail=0
python3 tools/check_layers.py . || fail=1
t=$(mktemp -d) || exit 1
trap 'rm -rf "$t"' EXIT
cp -r src "$t/src"
printf '#include "integrators/integrator.h"\n' >> "$t/src/scene/scene.c"
out=$(python3 tools/check_layers.py "$t")
rc=$?
if [ $rc -ne 1 ] || ! printf '%s\n' "$out" | grep -q 'src/scene/scene.c:.*scene (level 4) must not depend on integrators (level 6)'; then
    echo "test_layers: an upward include (scene -> integrators) was not reported: rc $rc, $out"
    fail=1
fi
[ $fail = 0 ] && echo "test_layers: passed"
exit $fail
