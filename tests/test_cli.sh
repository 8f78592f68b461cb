#!/usr/bin/env bash
# test_cli.sh - the command line's options: help and version, exit codes (0 ok, 2 bad
# usage), one clear error line per bad option that names the option and the value, and
# missing files named in the message. Scene-content errors are tested elsewhere.
# Usage (from the source root): bash tests/test_cli.sh BUILD/ptpb
. "$(dirname "$0")/lib.sh" test_cli "$@"

# expect_usage_error WHAT ARGS...: exit 2, one error line naming WHAT, then the pointer
# to the subcommand's help.
expect_usage_error() {
    local what=$1
    shift
    expect_rc 2 "$@"
    contains "$what" "$err" "stderr of 'ptpb $*'"
    contains "ptpb: " "$err" "stderr of 'ptpb $*'"
    local lines
    lines=$(printf '%s\n' "$err" | wc -l)
    if [ "$lines" -le 2 ]; then ok; else fail "ptpb $* printed $lines lines on stderr: $err"; fi
}

printf '{}\n' >"$tmp/scene.json"
scene=$tmp/scene.json
outdir=$tmp/out_dir

# Help and version
expect_rc 0 --help
contains render "$out" "ptpb --help"
contains info "$out" "ptpb --help"
expect_rc 0 -h
contains render "$out" "ptpb -h"
expect_rc 0 --version
contains "ptpb " "$out" "ptpb --version"
expect_rc 0 help
contains render "$out" "ptpb help"
expect_rc 0 render --help
for opt in -o --set --threads --seed --exposure --no-auto-exposure --frames-every --memory-limit \
    --no-progress --quiet GiB EV ns; do
    contains "$opt" "$out" "ptpb render --help"
done
expect_rc 0 help render
contains --frames-every "$out" "ptpb help render"
expect_rc 0 info --help
contains --set "$out" "ptpb info --help"
expect_rc 0 help info
expect_rc 0 render --help --threads abc
expect_rc 2 help bogus
expect_rc 2

# Unknown commands and options
expect_usage_error frobnicate frobnicate
expect_usage_error --bogus --bogus
expect_usage_error --bogus render "$scene" -o "$outdir" --bogus
contains "see 'ptpb render --help'" "$err" "stderr of an unknown render option"
expect_usage_error --bogus info "$scene" --bogus
contains "see 'ptpb info --help'" "$err" "stderr of an unknown info option"
expect_usage_error --threads info "$scene" --threads 2

# Missing arguments
expect_usage_error -o render "$scene"
expect_usage_error SCENE render -o "$outdir"
expect_usage_error SCENE info
expect_usage_error "unexpected argument" render "$scene" "$scene" -o "$outdir"

# Option values
expect_usage_error "--threads: expected an integer in [1, 1024], got 'abc'" render "$scene" -o "$outdir" --threads abc
# issue 14 row 6: an upper bound on the threads (libgomp overflowed its stack at 100000)
expect_usage_error "--threads: expected an integer in [1, 1024], got '100000'" render "$scene" -o "$outdir" --threads 100000
expect_usage_error "got '1025'" render "$scene" -o "$outdir" --threads=1025
expect_usage_error "got 'abc'" render "$scene" -o "$outdir" --threads=abc
expect_usage_error --threads render "$scene" -o "$outdir" --threads 0
expect_usage_error --threads render "$scene" -o "$outdir" --threads -3
expect_usage_error --threads render "$scene" -o "$outdir" --threads 2.5
expect_usage_error --threads render "$scene" -o "$outdir" --threads 99999999999999999999
expect_usage_error "missing value" render "$scene" -o "$outdir" --threads
expect_usage_error "missing value" render "$scene" --output
expect_usage_error --frames-every render "$scene" -o "$outdir" --frames-every -1
expect_usage_error --frames-every render "$scene" -o "$outdir" --frames-every x
expect_usage_error --memory-limit render "$scene" -o "$outdir" --memory-limit 0
expect_usage_error --memory-limit render "$scene" -o "$outdir" --memory-limit -1
expect_usage_error --memory-limit render "$scene" -o "$outdir" --memory-limit lots
expect_usage_error --seed render "$scene" -o "$outdir" --seed -1
expect_usage_error --seed render "$scene" -o "$outdir" --seed 1x
expect_usage_error --exposure render "$scene" -o "$outdir" --exposure nan
expect_usage_error --exposure render "$scene" -o "$outdir" --exposure bright
# issue 14 row 11: 2^2000 overflowed to black PNGs and "steady_png_scale": null
expect_usage_error "--exposure: expected a number of stops (EV) in [-64, 64], got '2000'" render "$scene" -o "$outdir" --exposure 2000
expect_usage_error "got '-64.5'" render "$scene" -o "$outdir" --exposure=-64.5
expect_usage_error --no-progress render "$scene" -o "$outdir" --no-progress=1
expect_usage_error "--set: expected KEY.PATH=VALUE, got 'renderer.spp'" render "$scene" -o "$outdir" --set renderer.spp
expect_usage_error --set render "$scene" -o "$outdir" --set =4
expect_usage_error --set info "$scene" --set renderer.spp
# A bad option is reported before the scene is even read.
expect_usage_error --threads render "$tmp/missing.json" -o "$outdir" --threads abc
if [ ! -e "$outdir" ]; then ok; else fail "a usage error created the output directory"; fi

# Missing scene file: exit 2, the message names the file.
expect_rc 2 render "$tmp/missing.json" -o "$outdir" --no-progress
contains "missing.json" "$err" "stderr of a missing scene"
expect_rc 2 info "$tmp/missing.json"
contains "missing.json" "$err" "stderr of info on a missing scene"
# An existing scene file that cannot be read is an I/O error: exit 1 (issue 14, must-show
# 1). /proc/self/mem opens, and its first read fails with EIO, even for root.
if [ -r /proc/self/mem ]; then
    expect_rc 1 info /proc/self/mem
    contains "/proc/self/mem: cannot read scene: Input/output error" "$err" "stderr of an unreadable scene"
fi
expect_rc 2 info "$tmp/missing.json" --set renderer.spp=4
contains "missing.json" "$err" "stderr of info --set on a missing scene"

# Valid options reach the renderer (guarded: only once a test scene loads).
smoke=""
for s in tests/scenes/*.json; do
    [ -f "$s" ] || continue
    if "$ptpb" info "$s" --set renderer.spp=1 >/dev/null 2>&1; then smoke=$s; break; fi
done
if [ -n "$smoke" ]; then
    expect_rc 0 render "$smoke" -o "$outdir" --set renderer.spp=1 --threads 2 --seed 7 --exposure -1 \
        --no-auto-exposure --frames-every 0 --memory-limit 8 --no-progress --quiet
    if [ -z "$out" ]; then ok; else fail "--quiet printed: $out"; fi
    for f in transient.npy steady.exr steady.png meta.json; do
        if [ -f "$outdir/$f" ]; then ok; else fail "render did not write $f"; fi
    done
    if ! ls "$outdir"/frames/frame_* >/dev/null 2>&1; then ok; else fail "--frames-every 0 wrote frames"; fi
    if ! ls "$outdir"/*.tmp-* "$outdir"/frames/*.tmp-* >/dev/null 2>&1; then ok; else fail "temporary files left"; fi
    if grep -Eq '"seed":[[:space:]]*7,' "$outdir/meta.json"; then ok; else fail "meta.json lacks seed 7"; fi
    contains '"command_line"' "$(cat "$outdir/meta.json")" "meta.json"
    expect_rc 2 render "$smoke" -o "$tmp/out_small" --set renderer.spp=1 --memory-limit 0.0000001 --no-progress
    expect_rc 0 render "$smoke" -o "$tmp/out2" --set renderer.spp=1 --frames-every 1000000 --no-progress
    contains "$tmp/out2/transient.npy" "$out" "the render summary"
else
    echo "test_cli: no loadable scene in tests/scenes yet: render runs skipped"
fi

finish
