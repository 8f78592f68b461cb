#!/usr/bin/env bash
# test_bad_input.sh - every kind of bad scene file is refused with exit code 2 and one
# error message that names the file and the JSON path (or line:column for a syntax error)
# and the offending value, without a crash; a render of a bad scene writes nothing; a
# missing scene file is named; unknown keys only warn; --set errors name the key path.
# The scenes are the small files of tests/scenes/bad/, one mistake each.
# Usage (from the source root): bash tests/test_bad_input.sh BUILD/ptpb
. "$(dirname "$0")/lib.sh" test_bad_input "$@"

bad=tests/scenes/bad

# no_crash WHAT: the last run did not crash and printed no sanitizer report.
no_crash() {
    if [ "$rc" -ge 128 ]; then fail "$1: killed by signal $((rc - 128))"; else ok; fi
    case $all in
    *Sanitizer* | *Segmentation* | *"core dumped"* | *Aborted*) fail "$1: crash report: $all" ;;
    *) ok ;;
    esac
}

# expect_bad FILE TEXT...: `ptpb info FILE` exits 2 with one error line that names the
# file and contains every TEXT (JSON path, offending value, ...).
expect_bad() {
    local file=$bad/$1
    shift
    run info "$file"
    no_crash "$file"
    if [ "$rc" = 2 ]; then ok; else fail "$file: exit code $rc, expected 2; stderr: $err"; fi
    local lines
    lines=$(printf '%s\n' "$err" | grep -c .)
    if [ "$lines" = 1 ]; then ok; else fail "$file: $lines lines on stderr, expected one: $err"; fi
    contains "$file" "$err" "$file"
    for text in "$@"; do
        contains "$text" "$err" "$file"
    done
}

# One mistake per file: the message names the JSON path and the value.
expect_bad malformed.json "malformed.json:4:5:" "syntax error"
expect_bad unknown_medium_type.json "media[0].type" '"heterogeneous"' "homogeneous"
expect_bad unknown_bsdf_type.json "bsdfs[1].type" '"plastic"' "lambert, mirror, dielectric"
expect_bad unknown_primitive_type.json "primitives[1].type" '"disk"' "quad, sphere, cube, mesh, point, spot"
expect_bad wrong_value_type.json "camera.fov" 'expected a number, got "abc"'
expect_bad final_gathering_not_bool.json "integrator.final_gathering" 'expected true or false, got "yes"'
expect_bad missing_bsdf_name.json 'primitives[3].bsdf: no bsdf named "foo"'
expect_bad missing_medium_name.json 'primitives[1].ext_medium: no medium named "smoke"'
expect_bad missing_mesh.json "primitives[0].file" "no_such_mesh.obj" "No such file"
expect_bad nonfinite_coefficient.json "media[0].sigma_s" "got inf"
expect_bad negative_sigma_s.json "media[0].sigma_s: expected a number >= 0 or [r, g, b], got -1"
expect_bad bad_sigma_a_array.json 'media[0].sigma_a' 'got [0.1, "x", 2]'
expect_bad medium_ior_below_1.json "media[0].ior" ">= 1" "got 0.9"
expect_bad tmax_not_after_tmin.json "transient.t_max" "t_min = 5" "got 5"
expect_bad zero_resolution.json "camera.resolution" "got [0, 128]"
expect_bad unknown_integrator.json "integrator.type" '"bidirectional_path_tracer"' "transient_path_tracer"
expect_bad missing_camera.json "camera: missing"
expect_bad albedo_above_1.json "bsdfs[0].albedo" "got [0.5, 1.5, 0.5]"
expect_bad gaussian_without_fwhm.json "primitives[0].emission_profile.fwhm" "missing"
expect_bad thinlens_camera.json "camera.type" '"thinlens"' "not supported"

# Every file of the directory is covered above.
for f in "$bad"/*.json; do
    run info "$f"
    if [ "$rc" = 2 ]; then ok; else fail "$f: exit code $rc, expected 2"; fi
done

# A render of a bad scene leaves its (fresh) output directory without outputs.
run render "$bad/negative_sigma_s.json" -o "$tmp/render_out"
no_crash "render of a bad scene"
if [ "$rc" = 2 ]; then ok; else fail "render of a bad scene: exit code $rc, expected 2"; fi
if [ -z "$(ls -A "$tmp/render_out" 2>/dev/null)" ]; then ok; else
    fail "render of a bad scene wrote: $(ls -A "$tmp/render_out")"
fi

# A missing scene file is named.
run info "$tmp/no_such_scene.json"
no_crash "missing scene"
if [ "$rc" = 2 ]; then ok; else fail "missing scene: exit code $rc, expected 2"; fi
contains "$tmp/no_such_scene.json: cannot read scene: No such file or directory" "$err" "missing scene"

# An unknown key only warns, naming the object and the key.
cat >"$tmp/unknown_key.json" <<'EOF'
{
  "bsdfs": [{"name": "white", "type": "lambert", "albedo": 0.5}],
  "primitives": [
    {"type": "quad", "bsdf": "white"},
    {"type": "point", "position": [0, 1, 0], "power": 10},
    {"type": "quad", "bsdf": "white", "colour": [1, 0, 0]}
  ],
  "camera": {"resolution": 8},
  "extras": 1
}
EOF
run info "$tmp/unknown_key.json"
no_crash "unknown key"
if [ "$rc" = 0 ]; then ok; else fail "unknown key: exit code $rc, expected 0; stderr: $err"; fi
contains 'primitives[2]: unknown key "colour" (ignored)' "$err" "unknown key"
contains '"extras"' "$err" "unknown top-level key"

# --set: a path through a non-object or an index out of range is an argument error.
run info "$tmp/unknown_key.json" --set primitives.9.bsdf=white
no_crash "--set out of range"
if [ "$rc" = 2 ]; then ok; else fail "--set out of range: exit code $rc, expected 2"; fi
contains "--set primitives.9.bsdf" "$err" "--set out of range"
run info "$tmp/unknown_key.json" --set camera.resolution.x=3
no_crash "--set through a number"
if [ "$rc" = 2 ]; then ok; else fail "--set through a number: exit code $rc, expected 2"; fi
contains "--set camera.resolution.x" "$err" "--set through a number"
run info "$tmp/unknown_key.json" --set 'primitives[0].bsdf=nothing_here'
no_crash "--set to a missing bsdf"
contains 'primitives[0].bsdf: no bsdf named "nothing_here"' "$err" "--set to a missing bsdf"

finish
