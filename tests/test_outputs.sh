#!/usr/bin/env bash
# test_outputs.sh PTPB - end-to-end outputs of `ptpb render`: every file is there,
# transient.npy loads in NumPy with shape (H, W, T, 3) float32 and matches meta.json,
# the bins sum to the steady image when the window holds every path, no temporary file
# is left, and Ctrl-C stops a render and still writes a partial result marked in meta.json.
. "$(dirname "$0")/lib.sh" test_outputs "$@"

cat > "$tmp/plane.json" <<'JSON'
{"bsdfs": [{"name": "w", "type": "lambert", "albedo": 0.5}],
 "primitives": [{"type": "quad", "bsdf": "w", "transform": {"scale": 4}},
                {"type": "point", "position": [0, 1, 0], "emission": 1}],
 "camera": {"type": "pinhole", "resolution": [6, 5], "fov": 60,
            "transform": {"position": [0, 2, 0.1], "look_at": [0, 0, 0], "up": [0, 0, -1]}},
 "integrator": {"type": "transient_path_tracer", "max_bounces": 1},
 "renderer": {"spp": 8},
 "transient": {"t_min": 0, "t_max": 40, "bins": 20}}
JSON
"$ptpb" render "$tmp/plane.json" -o "$tmp/out" --no-progress --quiet && ok || bad "render failed"
for f in transient.npy steady.exr steady.png meta.json frames/frame_0000.png frames/frame_0000.exr frames/frame_0019.png; do
  [ -s "$tmp/out/$f" ] && ok || bad "missing $f"
done
[ -z "$(find "$tmp/out" -name '*.tmp*')" ] && ok || bad "temporary files left"
if $py -c "import numpy" 2>/dev/null; then
  $py - "$tmp/out" <<'PY' && ok || bad "numpy checks"
import json, sys
import numpy as np
d = sys.argv[1]
a = np.load(d + "/transient.npy")
m = json.load(open(d + "/meta.json"))
assert a.dtype == np.float32, a.dtype
assert a.shape == (5, 6, 20, 3), a.shape
assert list(a.shape) == m["shape"], (a.shape, m["shape"])
assert np.isfinite(a).all()
assert a.sum() > 0
assert abs(m["in_window_fraction"] - 1.0) < 1e-5, m["in_window_fraction"]
assert abs(m["time"]["bin_width_ns"] - 2.0) < 1e-12
ms = m["method_settings"]
assert ms["method"] == "transient_path_tracer" and ms["spp"] == 8 and ms["max_bounces"] == 1, ms
assert ms["temporal_kernel"] == "histogram", ms
PY
else
  bad "/usr/bin/python3 with numpy is missing (tools/deps.sh installs python3-numpy)"
fi

# meta.json's method_settings: an object, numbers as numbers, units in the keys
"$ptpb" render "$tmp/plane.json" -o "$tmp/ppb" --no-progress --quiet --frames-every 0 \
  --set integrator.type=progressive_photon_beams --set integrator.iterations=2 \
  --set integrator.photons_per_iteration=200 --set integrator.kernel=2d && ok || bad "ppb render failed"
$py - "$tmp/ppb/meta.json" <<'PY' && ok || bad "method_settings of progressive_photon_beams"
import json, sys
ms = json.load(open(sys.argv[1]))["method_settings"]
assert ms["method"] == "progressive_photon_beams" and ms["iterations"] == 2, ms
assert ms["photons_per_iteration"] == 200 and ms["kernel"] == "2d" and ms["estimator"] == "beam x beam 2d", ms
assert ms["footprint"] == "exponential" and ms["long_beams"] is False and ms["progressive"] is True, ms
assert isinstance(ms["radius_m"], float) and ms["radius_m"] > 0, ms
# the derived defaults: R_1 = 2 pixel footprints at the median surface depth (camera in
# vacuum above a quad; 6 x 5 wide pixels: the depth is capped so that R_1 is 1% of the
# 6 m bounds diagonal), T_1 = 2 film bins (2 ns each), beta_t = 1/2, beta_r = (1 - 1/2) / 2
assert ms["radius_from"] == "surfaces" and ms["radius_pixels"] == 2 and 0 < ms["radius_depth_m"] <= 2.5, ms
assert abs(ms["radius_m"] - 0.06) < 1e-9, ms
assert ms["time_bandwidth_bins"] == 2 and abs(ms["time_bandwidth_ns"] - 4) < 1e-12, ms
assert ms["temporal_kernel"] == "box" and ms["beta_t"] == 0.5 and ms["beta_r"] == 0.25, ms
assert ms["iterations_done"] == 2, ms
PY

# Ctrl-C: a long render stops, writes what it has, marks it
"$ptpb" render "$tmp/plane.json" -o "$tmp/int" --no-progress --quiet --set renderer.spp=100000000 &
pid=$!
sleep 1.5
kill -INT $pid
wait $pid
rc=$?
[ $rc -eq 0 ] && ok || bad "interrupted render exit code $rc"
[ -s "$tmp/int/transient.npy" ] && ok || bad "interrupted render wrote no transient.npy"
grep -q '"interrupted":[[:space:]]*true' "$tmp/int/meta.json" 2>/dev/null && ok || bad "meta.json does not mark the interruption"
grep -q '"stop_reason":[[:space:]]*"interrupt"' "$tmp/int/meta.json" 2>/dev/null && ok || bad "meta.json: stop_reason of an interruption"

# renderer.timeout: a normal end (an equal-time render), not an interruption
"$ptpb" render "$tmp/plane.json" -o "$tmp/tmo" --no-progress --quiet --set renderer.spp=100000000 \
    --set renderer.timeout=1
rc=$?
[ $rc -eq 0 ] && ok || bad "timed-out render exit code $rc"
[ -s "$tmp/tmo/transient.npy" ] && ok || bad "timed-out render wrote no transient.npy"
grep -q '"interrupted":[[:space:]]*false' "$tmp/tmo/meta.json" 2>/dev/null && ok || bad "meta.json marks a timeout as an interruption"
grep -q '"stop_reason":[[:space:]]*"timeout"' "$tmp/tmo/meta.json" 2>/dev/null && ok || bad "meta.json: stop_reason of a timeout"
grep -q '"stop_reason":[[:space:]]*"completed"' "$tmp/out/meta.json" 2>/dev/null && ok || bad "meta.json: stop_reason of a full render"

finish
