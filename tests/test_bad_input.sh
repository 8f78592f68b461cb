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
expect_bad bdpt_light_paths_zero.json "integrator.light_paths" "got 0"
expect_bad bdpt_equiangular_not_bool.json "integrator.equiangular" "expected true or false, got 1"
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
# grid media: the .vol file's problems name the scene, the key, the .vol file and the fault
expect_bad grid_truncated.json "media[0].density" "vol/truncated.vol" "truncated .vol file: 5 of 8 values"
expect_bad grid_wrong_header.json "media[0].density" "vol/wrong_header.vol" "wrong header" "version 2 (expected 3)"
expect_bad grid_nan_value.json "media[0].density" "vol/nan_value.vol" "value 2 is not finite"
expect_bad grid_negative_value.json "media[0].density" "vol/negative_value.vol" "value 4 is negative"
expect_bad grid_sigma_t_and_sigma_s.json "media[0].sigma_s" "sigma_t and albedo, or sigma_s and sigma_a"

# Issue 14 (hardening), input validation: one bad file per class of value the renderer's
# arithmetic cannot take (docs/hardening.md, "Input validation").
expect_bad emission_overflow.json "primitives[1].emission" "<= 1e15" "got 1e+39"                 # row 10
expect_bad density_overflow.json "media[0].sigma_s" "sigma_s x density is inf" "bound 1e+09"     # row 10
expect_bad coefficient_above_bound.json "media[0].sigma_s" "1e+10 per metre" "bound 1e+09"       # row 10
expect_bad spot_power_tiny_cone.json "primitives[1].power: gives an intensity (W/sr) over the cone of inf" "bound 1e15"  # row 10
expect_bad area_power_tiny_shape.json "primitives[0].power: gives a radiance" "of 3.18e+23" "bound 1e15"  # row 10
expect_bad emission_time_far.json "primitives[1].emission_profile.t0" "(-1e9, 1e9)" "got 1e+20"   # row 2
expect_bad transient_tmax_far.json "transient.t_max" "(-1e9, 1e9)" "got 1e+300"                  # row 2
expect_bad bin_too_narrow.json "transient.bins" "at most 1e+06 bins" "got 2000000"              # row 2
expect_bad threads_above_bound.json "renderer.threads" "[0, 1024]" "got 100000"                   # row 6
expect_bad camera_up_parallel.json "camera.transform.up" "not parallel" "got [0, 1, 0]"           # row 17
expect_bad camera_up_zero.json "camera.transform.up" "non-zero" "got [0, 0, 0]"                   # row 17
expect_bad negative_scale.json "primitives[0].transform.scale" "> 0" "got [1, -1, 1]"             # row 17
expect_bad camera_non_affine.json "camera.transform" "affine" "0, 0.5, 0, 1]"                     # row 17
expect_bad singular_matrix.json "primitives[0].transform" "singular"                              # row 17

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

# expect_bad_at PATH RC TEXT...: `ptpb info PATH` exits RC (within 60 s) with one error
# line that names PATH and contains every TEXT.
expect_bad_at() {
    local file=$1 want=$2
    shift 2
    "$ptpb" info "$file" >"$tmp/run.stdout" 2>"$tmp/run.stderr" </dev/null &
    local pid=$! waited=0
    while kill -0 "$pid" 2>/dev/null && [ "$waited" -lt 600 ]; do sleep 0.1; waited=$((waited + 1)); done
    if kill -0 "$pid" 2>/dev/null; then kill "$pid"; fail "$file: still running after 60 s"; fi
    wait "$pid"
    rc=$?
    err=$(cat "$tmp/run.stderr")
    all=$(cat "$tmp/run.stdout" "$tmp/run.stderr")
    no_crash "$file"
    if [ "$rc" = "$want" ]; then ok; else fail "$file: exit code $rc, expected $want; stderr: $err"; fi
    local lines
    lines=$(printf '%s\n' "$err" | grep -c .)
    if [ "$lines" = 1 ]; then ok; else fail "$file: $lines lines on stderr, expected one: $err"; fi
    contains "$file" "$err" "$file"
    for text in "$@"; do
        contains "$text" "$err" "$file"
    done
}

# row 14: scene files are read up to 64 MiB; devices, directories and big files are refused.
expect_bad_at /dev/zero 2 "larger than the limit of 64 MiB"
expect_bad_at "$tmp" 2 "is a directory"
truncate -s 65M "$tmp/huge.json"
expect_bad_at "$tmp/huge.json" 2 "65.0 MiB, above the limit of 64 MiB"
# row 17: a NUL byte is refused (cJSON stopped there and ignored the rest); the parser's
# nesting limit gets its own message, not a plain syntax error.
printf '{"camera": {"resolution": 8}}\0{"x": [' >"$tmp/nul.json"
expect_bad_at "$tmp/nul.json" 2 "nul.json:1:30:" "NUL byte"
python3 -c "print('{\"a\": ' + '[' * 1200 + ']' * 1200 + '}')" >"$tmp/deep.json"
expect_bad_at "$tmp/deep.json" 2 "nested deeper than 1000 levels"
# row 17: no "-nan" in any message (printf's sign of a NaN)
run info tests/scenes/tiny_plane.json --set 'primitives[0].transform.scale=[1e300, 1, 1e300]'
no_crash "huge scale"
if [ "$rc" = 2 ]; then ok; else fail "huge scale: exit code $rc, expected 2; stderr: $err"; fi
case $err in *nan*) fail "huge scale: a nan in the message: $err" ;; *) ok ;; esac
contains "primitives[0]" "$err" "huge scale"

# row 17: the explicit axes too: zero, or parallel to each other (or up to z_axis)
for t in '{"z_axis": [0, 0, 1], "up": [0, 0, -2]}|up|parallel to z_axis' \
    '{"x_axis": [1, 0, 0], "y_axis": [2, 0, 0]}|y_axis|parallel to x_axis' \
    '{"x_axis": [0, 0, 0]}|x_axis|non-zero'; do
    IFS='|' read -r xf key what <<<"$t"
    run info tests/scenes/tiny_plane.json --set "camera.transform=$xf"
    no_crash "camera.transform=$xf"
    if [ "$rc" = 2 ]; then ok; else fail "camera.transform=$xf: exit code $rc, expected 2; stderr: $err"; fi
    contains "camera.transform.$key: expected a" "$err" "camera.transform=$xf"
    contains "$what" "$err" "camera.transform=$xf"
done

# row 17: unknown keys beyond an object's 64th member are reported (counted after 16
# lines); a long unknown key is cut in the message and in meta.json.
python3 - "$tmp/many_keys.json" <<'PY'
import json, sys
cam = {"resolution": 4}
cam.update({"k%02d" % i: i for i in range(70)})
json.dump({"camera": cam, "renderer": {"spp": 1}}, open(sys.argv[1], "w"))
PY
run info "$tmp/many_keys.json"
if [ "$rc" = 0 ]; then ok; else fail "many keys: exit code $rc; stderr: $err"; fi
contains 'camera: unknown key "k15" (ignored)' "$err" "many keys"
contains 'camera: 54 more unknown or duplicate keys (ignored)' "$err" "many keys"
python3 - "$tmp/long_key.json" <<'PY'
import json, sys
json.dump({"camera": {"resolution": 4}, "renderer": {"spp": 1}, "x" * 1000000: 1, "huge": 1e999},
          open(sys.argv[1], "w"))
PY
sed -i 's/"huge": Infinity/"huge": 1e999/' "$tmp/long_key.json"
run render "$tmp/long_key.json" -o "$tmp/long_key_out" -q
if [ "$rc" = 0 ]; then ok; else fail "long key: exit code $rc; stderr: $(printf '%s' "$err" | cut -c1-300)"; fi
if [ "${#err}" -lt 1000 ]; then ok; else fail "long key: ${#err} characters on stderr"; fi
contains '"xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx..." at the top level' "$err" "long key"
meta_size=$(wc -c <"$tmp/long_key_out/meta.json")
if [ "$meta_size" -lt 100000 ]; then ok; else fail "long key: meta.json has $meta_size bytes"; fi
# row 11 and 17: meta.json never holds null for a number (a steady render's t_max_ns, an
# unknown key of 1e999 that cJSON read as inf)
if grep -q null "$tmp/long_key_out/meta.json"; then fail "meta.json holds null: $(grep null "$tmp/long_key_out/meta.json")"; else ok; fi
contains '"huge":	"inf"' "$(cat "$tmp/long_key_out/meta.json")" "meta.json of an inf setting"

# row 15: a film whose size overflows size_t is reported as such, and refused by render
run info tests/scenes/tiny_plane.json --set 'camera.resolution=[65536, 65536]' --set transient.bins=1073741824
if [ "$rc" = 0 ]; then ok; else fail "film overflow info: exit code $rc; stderr: $err"; fi
contains "film memory: too large to address" "$out" "film overflow info"
run render tests/scenes/tiny_plane.json -o "$tmp/overflow_out" --set 'camera.resolution=[65536, 65536]' \
    --set transient.bins=1073741824
no_crash "film overflow render"
if [ "$rc" = 2 ]; then ok; else fail "film overflow render: exit code $rc, expected 2; stderr: $err"; fi
contains "tiny_plane.json: film of 65536 x 65536 x 1073741824 bins is too large to address" "$err" "film overflow render"

# row 1: a medium so thin that free flights reach 1e20 m: no Embree ray.valid() abort
# (path tracer and PTPT, max_bounces >= 2)
for integ in transient_path_tracer ptpt; do
    run render tests/scenes/tiny_plane.json -o "$tmp/thin_$integ" -q --set integrator.type=$integ \
        --set 'media=[{"name":"fog","type":"homogeneous","sigma_s":1e-20}]' --set camera.medium=fog \
        --set 'primitives[1].medium=fog' --set renderer.spp=2 --set integrator.iterations=2
    no_crash "thin medium, $integ"
    if [ "$rc" = 0 ]; then ok; else fail "thin medium, $integ: exit code $rc; stderr: $err"; fi
done
# row 3: a surface radius of 1e-20 m (signed overflow in the photon grid's cells; UBSan)
run render tests/scenes/tiny_plane.json -o "$tmp/tiny_radius" -q --set integrator.type=photon_beams \
    --set integrator.surface_radius=1e-20 --set integrator.iterations=2
no_crash "surface_radius 1e-20"
if [ "$rc" = 0 ]; then ok; else fail "surface_radius 1e-20: exit code $rc; stderr: $err"; fi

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
# row 17: a ']' without its '[' (and other malformed paths) is refused, not read as "a"
for key in 'a]' 'a[' 'a[]' 'a.[0]' 'a..b' '[0]' 'camera]' 'primitives[0]]'; do
    run info "$tmp/unknown_key.json" --set "$key=1"
    no_crash "--set $key"
    if [ "$rc" = 2 ]; then ok; else fail "--set $key=1: exit code $rc, expected 2; stderr: $err"; fi
    contains "--set $key: malformed key path" "$err" "--set $key"
done
run info "$tmp/unknown_key.json" --set 'primitives[0].bsdf=nothing_here'
no_crash "--set to a missing bsdf"
contains 'primitives[0].bsdf: no bsdf named "nothing_here"' "$err" "--set to a missing bsdf"

finish
