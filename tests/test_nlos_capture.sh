#!/usr/bin/env bash
# test_nlos_capture.sh PTPB - the nlos camera end to end: capture.hdf5 read back with h5py the
# way tal's reader does (tal/io/capture_data.py: every root key from its set, enums and
# the YAML scene_info parsed), H equal to transient.npy summed over RGB in (T, Sx, Sy),
# grids (Sx, Sy, 3) on the wall, confocal laser grid = sensor grid, single (1, 1, 3),
# delta_t and t_start in metres; bad nlos cameras give one message with exit code 2.
# Without HDF5 in the build the capture checks are skipped (ptpb warns that it is not
# written). The photon method's confocal capture has the same layout. `ptpb backproject`
# finds a hidden patch within 5 cm, also in the photon method's confocal capture.
. "$(dirname "$0")/lib.sh" test_nlos_capture "$@"

bad=tests/scenes/bad
# expect_bad FILE TEXT...: `ptpb info FILE` exits 2 with one line naming FILE and TEXTs.
expect_bad() {
    local file=$bad/$1
    shift
    run info "$file"
    if [ "$rc" = 2 ]; then ok; else fail "$file: exit code $rc, expected 2; stderr: $err"; fi
    [ "$(printf '%s\n' "$err" | grep -c .)" = 1 ] && ok || fail "$file: more than one line: $err"
    contains "$file" "$err" "$file"
    for text in "$@"; do contains "$text" "$err" "$file"; done
}
expect_bad nlos_grid_off_wall.json "camera.grid" "sensor point [0, 0]" "not on a surface"
expect_bad nlos_grid_beyond_wall.json "camera.grid" "hits nothing"
expect_bad nlos_laser_off_wall.json "camera.laser_point" "not on a surface"
expect_bad nlos_missing_grid.json "camera.grid" "missing"
expect_bad nlos_bad_resolution.json "camera.grid.resolution" "[4, 0.5]"
expect_bad nlos_bad_scan.json "camera.scan" '"raster"'
expect_bad nlos_other_light.json "only light" "primitives[2]"
expect_bad nlos_mirror_wall.json "camera.grid" "not lambert"
expect_bad nlos_no_transient.json "transient: missing" "time-resolved"

# scene SCAN LEGS: a wall z = 0 and a hidden patch at z = 0.8 (vacuum)
scene() {
    local laser=""
    [ "$1" = single ] && laser='"laser_point": [-0.2, 0.1, 0],'
    cat <<JSON
{"bsdfs": [{"name": "wall", "type": "lambert", "albedo": 0.7}, {"name": "patch", "type": "lambert", "albedo": 0.9}],
 "primitives": [
  {"name": "wall", "type": "quad", "bsdf": "wall", "transform": {"scale": [3, 1, 3], "rotation": [90, 0, 0]}},
  {"name": "patch", "type": "quad", "bsdf": "patch",
   "transform": {"scale": [0.3, 1, 0.3], "rotation": [-90, 0, 0], "position": [0.1, 0.05, 0.8]}}],
 "camera": {"type": "nlos", "scan": "$1", $laser
            "grid": {"center": [0, 0, 0], "u": [1, 0, 0], "v": [0, 1, 0], "size": [1.2, 1.0], "resolution": [6, 5]},
            "laser_origin": [0, 1.5, 2], "sensor_origin": [0.1, 1.4, 2], "first_and_last_legs": $2},
 "integrator": {"type": "transient_path_tracer", "max_bounces": 2},
 "renderer": {"spp": 256}, "transient": {"t_min": 1, "t_max": 41, "bins": 80}}
JSON
}

# the photon method's confocal capture (light paths per scan point) in the same layout
pb=(--set integrator.type=progressive_photon_beams --set integrator.iterations=1
    --set integrator.photons_per_iteration=4000)
for case in confocal-false confocal-true single-false single-true confocal-false-pb; do
    scan=${case%%-*} legs=${case#*-}
    legs=${legs%-pb}
    d=$tmp/$case
    scene $scan $legs >"$tmp/$scan-$legs.json"
    extra=()
    [ "$case" = confocal-false-pb ] && extra=("${pb[@]}")
    run render "$tmp/$scan-$legs.json" -o "$d" --no-progress --threads 2 "${extra[@]}"
    [ "$rc" = 0 ] && ok || fail "render $case: $err"
    if [ ! -f "$d/capture.hdf5" ]; then
      if printf '%s' "$err" | grep -q "built without HDF5"; then
        echo "test_nlos_capture: SKIP capture.hdf5 checks ($scan): ptpb built without HDF5"
        continue
      fi
      fail "$scan $legs: no capture.hdf5 and no warning why: $err"
      continue
    fi
    [ -z "$(find "$d" -name '*.tmp*')" ] && ok || fail "temporary files left in $d"
    # readable like the other outputs (mkstemp's 0600 would not be), under the usual umask 022
    if [ "$(stat -c %a "$d/meta.json")" = 644 ]; then
      [ "$(stat -c %a "$d/capture.hdf5")" = 644 ] && ok || fail "capture.hdf5 has mode $(stat -c %a "$d/capture.hdf5")"
    fi
    contains "capture.hdf5" "$out" "the render's summary"
    $py - "$d" "$scan" "$legs" <<'PY' && ok || fail "capture.hdf5 checks ($case)"
import json, sys
import h5py, numpy as np, yaml
d, scan, legs = sys.argv[1], sys.argv[2], sys.argv[3] == "true"
# tal's reader: every root key is a dataset from this set, read whole, size-1 arrays squeezed
tal_keys = ["H", "H_format", "sensor_xyz", "sensor_grid_xyz", "sensor_grid_normals", "sensor_grid_format",
            "laser_xyz", "laser_grid_xyz", "laser_grid_normals", "laser_grid_format", "volume_format",
            "delta_t", "t_start", "t_accounts_first_and_last_bounces", "scene_info"]
f = h5py.File(d + "/capture.hdf5", "r")
raw = {}
for k in f.keys():
    assert k in tal_keys, "unknown key " + k
    assert isinstance(f[k], h5py.Dataset), k
    v = f[k][()]
    if isinstance(v, np.ndarray) and v.size == 1:
        v = np.squeeze(v)[()]
    raw[k] = v
need = set(tal_keys) - {"volume_format"}
assert set(raw) == need, sorted(need - set(raw))
info = yaml.load(raw["scene_info"], Loader=yaml.Loader)
assert isinstance(info, dict) and info, info
assert info["scan"] == scan and "config" in info
assert int(raw["H_format"]) == 1 and int(raw["sensor_grid_format"]) == 2 and int(raw["laser_grid_format"]) == 2
assert bool(raw["t_accounts_first_and_last_bounces"]) == legs
assert f["t_accounts_first_and_last_bounces"].dtype == np.bool_, f["t_accounts_first_and_last_bounces"].dtype
cube = np.load(d + "/transient.npy")                     # (Sy, Sx, T, 3)
meta = json.load(open(d + "/meta.json"))
H = raw["H"]
assert H.dtype == np.float32 and H.shape == (80, 6, 5), (H.dtype, H.shape)
assert np.allclose(H, cube.sum(axis=3).transpose(2, 1, 0), rtol=1e-6, atol=0), "H != transient.npy summed"
assert H.sum() > 0
c = 0.299792458
assert abs(raw["delta_t"] - 0.5 * c) < 1e-9 and abs(raw["t_start"] - 1.0 * c) < 1e-9, (raw["delta_t"], raw["t_start"])
S, N = raw["sensor_grid_xyz"], raw["sensor_grid_normals"]
assert S.shape == (6, 5, 3) and N.shape == (6, 5, 3) and S.dtype == np.float32
# cell centres: x = u index, y = v index, on the wall z = 0, normals +z
xs = (np.arange(6) + 0.5) / 6 * 1.2 - 0.6
ys = (np.arange(5) + 0.5) / 5 * 1.0 - 0.5
assert np.allclose(S[:, :, 0], xs[:, None], atol=1e-5) and np.allclose(S[:, :, 1], ys[None, :], atol=1e-5)
assert np.allclose(S[:, :, 2], 0, atol=1e-5) and np.allclose(N, [0, 0, 1], atol=1e-5)
assert np.allclose(raw["sensor_xyz"], [0.1, 1.4, 2]) and np.allclose(raw["laser_xyz"], [0, 1.5, 2])
L = raw["laser_grid_xyz"]
if scan == "confocal":
    assert np.allclose(L, S) and np.allclose(raw["laser_grid_normals"], N)   # tal's is_confocal()
else:
    assert L.shape == (1, 1, 3) and np.allclose(L[0, 0], [-0.2, 0.1, 0], atol=1e-5), L
    assert raw["laser_grid_normals"].shape == (1, 1, 3)
PY
done

# same seed, same capture whatever the thread count (confocal: a light per pixel)
run render "$tmp/confocal-false.json" -o "$tmp/threads1" --no-progress --quiet --threads 1
cmp -s "$tmp/threads1/transient.npy" "$tmp/confocal-false/transient.npy" && ok ||
  fail "confocal capture differs between --threads 1 and 2"

# ptpb backproject: a 16 x 16 capture of the patch (centre (0.1, 0.05, 0.8)), confocal and
# single, and confocal with the photon method (its own light paths per scan point); the
# centroid of the filtered volume above half its maximum within 5 cm of it
for scan in confocal single confocal-pb; do
  extra=()
  # PTPB_QUICK (the sanitizer build): a quarter of the light paths (1M)
  pb_paths=10000 pb_iterations=2
  [ "${PTPB_QUICK:-0}" != 0 ] && pb_paths=4000 pb_iterations=1
  [ $scan = confocal-pb ] && extra=(--set integrator.type=progressive_photon_beams
                                    --set integrator.iterations=$pb_iterations
                                    --set integrator.photons_per_iteration=$pb_paths)
  scene ${scan%-pb} false | sed -e 's/"resolution": \[6, 5\]/"resolution": [16, 16]/' -e 's/"t_max": 41, "bins": 80/"t_max": 21, "bins": 160/' >"$tmp/bp-$scan.json"
  run render "$tmp/bp-$scan.json" -o "$tmp/bp-$scan" --no-progress --quiet --threads 2 "${extra[@]}"
  [ "$rc" = 0 ] && ok || fail "render bp-$scan: $err"
  run backproject "$tmp/bp-$scan" --bounds -0.6,-0.5,0.3,0.6,0.5,1.3 --voxel 0.02
  [ "$rc" = 0 ] && ok || fail "backproject $scan: $err"
  echo "backproject $scan: $out"
  $py - "$tmp/bp-$scan" "$out" <<'PY' && ok || fail "backproject $scan: patch not found within 5 cm"
import re, sys
import numpy as np
d, out = sys.argv[1], sys.argv[2]
v = np.load(d + "/backprojection.npy")
assert v.shape == (60, 50, 50) and v.dtype == np.float32, v.shape
c = np.array([float(x) for x in re.search(r"centroid above half the maximum at \(([^)]*)\)", out).group(1).split(",")])
# the same centroid from the .npy
lo, vox = np.array([-0.6, -0.5, 0.3]), 0.02
m = v > 0.5 * v.max()
idx = np.argwhere(m)
w = v[m]
c2 = lo + ((idx + 0.5) * w[:, None]).sum(0) / w.sum() * vox
assert np.allclose(c, c2, atol=1e-3), (c, c2)
err = np.linalg.norm(c - [0.1, 0.05, 0.8])
print("centroid", c, "error %.3f m" % err)
assert err < 0.05
PY
  [ -s "$tmp/bp-$scan/backprojection_mip.png" ] && ok || fail "no MIP PNG"
done
expect_rc 2 backproject "$tmp/bp-confocal"
contains "missing --bounds" "$err" "backproject without --bounds"
expect_rc 2 backproject "$tmp/bp-confocal" --bounds 0,0,0,1,1
contains "--bounds" "$err" "backproject with 5 numbers"
expect_rc 2 backproject "$tmp/bp-confocal" --bounds 0,0,0,1,1,1 --voxel -1
"$ptpb" render tests/scenes/tiny_plane.json -o "$tmp/plain" --quiet --no-progress >/dev/null 2>&1
expect_rc 2 backproject "$tmp/plain" --bounds 0,0,0,1,1,1
contains 'no "nlos" block' "$err" "backproject of a pinhole render"

finish
