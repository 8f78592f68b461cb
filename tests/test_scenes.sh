#!/usr/bin/env bash
# test_scenes.sh PTPB - the scenes in scenes/: each loads with `ptpb info` (exit 0, no
# warning) and renders at a tiny preview (16 x 16 pixels, 1 sample per pixel, or one
# iteration of 1000 photons for the photon-beam method) without error, writing its
# outputs; the generated meshes in scenes/meshes/ are closed, consistently oriented and
# outward (tools/meshgen.py check), and tools/meshgen.py regenerates meshes that pass the
# same check with the same vertex and triangle counts.
. "$(dirname "$0")/lib.sh" test_scenes "$@"

for scene in scenes/*.json; do
  name=$(basename "$scene" .json)
  if "$ptpb" info "$scene" > "$tmp/$name.info" 2> "$tmp/$name.err"; then ok; else bad "$name: ptpb info failed: $(cat "$tmp/$name.err")"; fi
  if [ -s "$tmp/$name.err" ]; then bad "$name: ptpb info printed: $(cat "$tmp/$name.err")"; else ok; fi
  tiny=(--set 'camera.resolution=[16,16]' --set renderer.spp=1)
  if grep -q '^camera: nlos' "$tmp/$name.info"; then
    tiny=(--set 'camera.grid.resolution=[4,4]' --set renderer.spp=1)
  fi
  if grep -q '^integrator: progressive_photon_beams' "$tmp/$name.info"; then
    tiny+=(--set integrator.iterations=1 --set integrator.photons_per_iteration=1000)
  fi
  if "$ptpb" render "$scene" -o "$tmp/$name" --threads 2 --no-progress --quiet "${tiny[@]}" 2> "$tmp/$name.rerr"; then
    ok
  else
    bad "$name: tiny render failed: $(cat "$tmp/$name.rerr")"
  fi
  [ -s "$tmp/$name.rerr" ] && bad "$name: tiny render printed: $(cat "$tmp/$name.rerr")"
  for f in transient.npy steady.png meta.json; do
    [ -s "$tmp/$name/$f" ] && ok || bad "$name: tiny render wrote no $f"
  done
done

meshes=(scenes/meshes/*.ply)
if [ -e "${meshes[0]}" ]; then
  if $py tools/meshgen.py check "${meshes[@]}" > "$tmp/check.out"; then ok; else bad "mesh check: $(cat "$tmp/check.out")"; fi
else
  bad "no meshes in scenes/meshes/"
fi

# the generator still makes the committed meshes (same sizes; bitwise equality would
# depend on the machine's floating point)
if $py -c "import numpy" 2> /dev/null; then
  if $py tools/meshgen.py all -o "$tmp/gen" > "$tmp/gen.out"; then ok; else bad "meshgen.py all: $(cat "$tmp/gen.out")"; fi
  for m in "${meshes[@]}"; do
    b=$(basename "$m")
    [ -s "$tmp/gen/$b" ] || { bad "meshgen.py does not generate $b"; continue; }
    $py - "$m" "$tmp/gen/$b" <<'PY' && ok || bad "regenerated $b differs in size from scenes/meshes/$b"
import sys
sys.path.insert(0, "tools")
import meshgen
a, b = (meshgen.read_ply(p) for p in sys.argv[1:3])
assert (len(a[0]), len(a[1])) == (len(b[0]), len(b[1])), ((len(a[0]), len(a[1])), (len(b[0]), len(b[1])))
PY
  done
else
  echo "note: /usr/bin/python3 has no numpy; mesh regeneration not checked"
fi

finish
