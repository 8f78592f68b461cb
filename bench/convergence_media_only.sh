#!/usr/bin/env bash
# convergence_media_only.sh [BUILD] [SECONDS] [SEEDS...] - the equal-time benchmark of
# issue 8 (docs/convergence.md, "Defaults that win at equal time"): on
# bench/scenes/media_only.json, progressive_photon_beams, ptpt and transient_path_tracer,
# each with its DEFAULT settings, run SECONDS (default 20) each with 2 threads, back to
# back, for each seed (default 7), against a path-traced reference. The reference
# (65,536 spp, two halves of 32,768 spp with seeds 1001 and 1002, averaged; about 8 min
# on 2 cores) is rendered once into out/media_only/reference.npy and reused.
# Not part of bench/run.sh: one seed takes about 1 min, the first run 9 more.
set -euo pipefail
build=${1:-build}
secs=${2:-20}
shift $(( $# > 2 ? 2 : $# ))
seeds=("${@:-7}")
[ ${#seeds[@]} -gt 0 ] || seeds=(7)
scene=bench/scenes/media_only.json
out=out/media_only
mkdir -p "$out"
ref=$out/reference.npy
if [ ! -s "$ref" ]; then
  for s in 1001 1002; do
    "$build/ptpb" render "$scene" -o "$out/ref_$s" --quiet --frames-every 0 --seed $s \
      --set 'integrator={"type": "transient_path_tracer", "max_bounces": 1000}' \
      --set renderer.spp=32768 --set renderer.timeout=0
  done
  python3 - "$out/ref_1001/transient.npy" "$out/ref_1002/transient.npy" "$ref" <<'PY'
# the mean of two float32 .npy cubes of one shape; prints the reference's own variance
import array, struct, sys
def read(p):
    b = open(p, "rb").read()
    assert b[:6] == b"\x93NUMPY"
    n, off = (struct.unpack("<H", b[8:10])[0], 10) if b[6] == 1 else (struct.unpack("<I", b[8:12])[0], 12)
    a = array.array("f"); a.frombytes(b[off + n:])
    return b[:off + n], a
h, a = read(sys.argv[1]); h2, b = read(sys.argv[2])
assert h == h2 and len(a) == len(b)
open(sys.argv[3], "wb").write(h + array.array("f", ((x + y) / 2 for x, y in zip(a, b))).tobytes())
d = sum((x - y) ** 2 for x, y in zip(a, b)) / len(a)
print(f"reference: {len(a)} cells; variance of the mean ~ mse(half1, half2) / 4 = {d / 4:.3g}")
PY
fi
for seed in "${seeds[@]}"; do
  echo "# seed $seed, $(date -u +%Y-%m-%dT%H:%MZ), load $(cut -d' ' -f1-3 /proc/loadavg)"
  "$build/ptpb" converge "$scene" --reference "$ref" --time "$secs" --threads 2 --seed "$seed" \
    --methods progressive_photon_beams,ptpt,transient_path_tracer -o "$out/seed$seed" | grep "equal time"
done
