#!/usr/bin/env bash
# test_resume.sh PTPB - checkpoints and `ptpb render --resume`: for the path tracer, PTPT
# and progressive photon beams, a render of half the iterations (spp) resumed up to all of
# them equals the uninterrupted render to 1e-6 relative (the film sums are doubles and
# every unit depends only on the seed and its index: in one process it is bit for bit);
# a render stopped by renderer.timeout (inside a unit: the last checkpoint written at the
# end of a round, --checkpoint-every, stays) resumes to the same result; a checkpoint of
# another method, film shape, seed or scene, or with more iterations than asked, is
# refused with exit 2 and a message that names what differs.
. "$(dirname "$0")/lib.sh" test_resume "$@"

if ! $py -c "import numpy" 2>/dev/null; then
    echo "SKIP: /usr/bin/python3 with numpy is missing (tools/deps.sh installs python3-numpy)"
    finish
    exit
fi

# same DIR_A DIR_B TOL: transient.npy and steady.exr's source (the cube's bins summed)
# agree to TOL relative to the cube's largest value, and the sample counts are equal
same() {
    $py - "$1" "$2" "$3" <<'PY'
import json, sys
import numpy as np
a = np.load(sys.argv[1] + "/transient.npy").astype(np.float64)
b = np.load(sys.argv[2] + "/transient.npy").astype(np.float64)
tol = float(sys.argv[3])
assert a.shape == b.shape, (a.shape, b.shape)
assert a.max() > 0, "empty render"
err = np.abs(a - b).max() / a.max()
assert err <= tol, "relative difference %.3g > %.3g" % (err, tol)
ma, mb = (json.load(open(d + "/meta.json")) for d in sys.argv[1:3])
assert ma["samples_per_pixel"] == mb["samples_per_pixel"], (ma["samples_per_pixel"], mb["samples_per_pixel"])
PY
}

# units_done DIR: meta.json's iterations_done (spp_done for the path tracer)
units_done() {
    $py -c "import json,sys; m=json.load(open(sys.argv[1]))['method_settings']; print(int(m.get('iterations_done', m.get('spp_done', -1))))" "$1/meta.json"
}

# checkpoint_units FILE: units_done in a checkpoint's JSON header (after 8 + 8 bytes)
checkpoint_units() {
    $py -c "
import json, struct, sys
b = open(sys.argv[1], 'rb').read()
n = struct.unpack('<Q', b[8:16])[0]
print(int(json.loads(b[16:16 + n - 1])['units_done']))" "$1" 2>/dev/null || echo -1
}

scene=scenes/cornell_fog.json
common=(--set 'camera.resolution=[16,12]' --threads 2 --no-progress --quiet)
methods=(transient_path_tracer ptpt progressive_photon_beams)
# integrator object, then the count key and its full value
integrator() {
    case $1 in
    transient_path_tracer) echo '{"type": "transient_path_tracer", "max_bounces": 6}' ;;
    ptpt) echo '{"type": "ptpt", "max_bounces": 6, "iterations": 12}' ;;
    progressive_photon_beams) echo '{"type": "progressive_photon_beams", "max_bounces": 6, "iterations": 8,
        "photons_per_iteration": 2000, "time_bandwidth": 0.3}' ;;
    esac
}
count_key() { [ "$1" = transient_path_tracer ] && echo renderer.spp || echo integrator.iterations; }
full_count() { case $1 in transient_path_tracer) echo 20 ;; ptpt) echo 12 ;; *) echo 8 ;; esac; }

for m in "${methods[@]}"; do
    key=$(count_key $m)
    n=$(full_count $m)
    args=("${common[@]}" --set "integrator=$(integrator $m)")
    expect_rc 0 render $scene -o "$tmp/$m.full" "${args[@]}" --set $key=$n
    # half, then resumed with the count raised (as after `--set KEY=N` on a longer run)
    expect_rc 0 render $scene -o "$tmp/$m.half" "${args[@]}" --set $key=$((n / 2))
    [ -s "$tmp/$m.half/checkpoint" ] && ok || bad "$m: no checkpoint written at the end"
    [ "$(units_done "$tmp/$m.half")" = $((n / 2)) ] && ok || bad "$m: meta.json of the half render"
    expect_rc 0 render $scene -o "$tmp/$m.half" "${args[@]}" --set $key=$n --resume
    same "$tmp/$m.full" "$tmp/$m.half" 1e-6 && ok || bad "$m: resumed render differs from the full one"
    [ "$(units_done "$tmp/$m.half")" = $n ] && ok || bad "$m: meta.json of the resumed render"
    # resuming a finished render changes nothing
    expect_rc 0 render $scene -o "$tmp/$m.half" "${args[@]}" --set $key=$n --resume
    same "$tmp/$m.full" "$tmp/$m.half" 1e-6 && ok || bad "$m: resuming a finished render changed it"
done

# renderer.timeout stops the render (inside a unit, or at a round's end): DIR/checkpoint
# holds the K iterations of the last round's end (--checkpoint-every); resumed up to
# K + 3 it equals the render of K + 3 (K depends on the machine's speed, the result not)
m=progressive_photon_beams
args=("${common[@]}" --set "integrator=$(integrator $m)")
expect_rc 0 render $scene -o "$tmp/long.part" "${args[@]}" --set integrator.iterations=100000 \
    --set renderer.timeout=3 --checkpoint-every 0.01
[ -s "$tmp/long.part/checkpoint" ] && ok || bad "timeout: no periodic checkpoint"
k=$(checkpoint_units "$tmp/long.part/checkpoint")
[ "$k" -ge 1 ] && ok || bad "timeout: the checkpoint holds $k iterations"
[ "$(units_done "$tmp/long.part")" -lt 100000 ] && ok || bad "timeout: the render was not cut short"
expect_rc 0 render $scene -o "$tmp/long.full" "${args[@]}" --set integrator.iterations=$((k + 3))
expect_rc 0 render $scene -o "$tmp/long.part" "${args[@]}" --set integrator.iterations=$((k + 3)) --resume
same "$tmp/long.full" "$tmp/long.part" 1e-6 && ok || bad "timeout: resumed render differs from the full one"

# refusals: exit 2, one message naming what differs
m=progressive_photon_beams
args=("${common[@]}" --set "integrator=$(integrator $m)")
refused() { # WHAT TEXT ARGS...
    local what=$1 text=$2
    shift 2
    expect_rc 2 render $scene -o "$tmp/$m.half" "${args[@]}" --resume "$@"
    contains "$text" "$err" "resume with $what: stderr"
    contains "$tmp/$m.half/checkpoint" "$err" "resume with $what: stderr"
}
refused "a film shape" "another film shape" --set 'camera.resolution=[8,8]'
refused "bins" "another film shape" --set transient.bins=30
refused "a method" "another method" --set integrator.type=photon_points
refused "a seed" "seed" --seed 7
refused "a scene setting" "another scene" --set integrator.max_bounces=3
refused "fewer iterations" "more than this render's" --set integrator.iterations=2
expect_rc 2 render $scene -o "$tmp/none" "${args[@]}" --resume
contains "no checkpoint to resume" "$err" "resume without a checkpoint: stderr"
mkdir -p "$tmp/none"
printf 'not a checkpoint' >"$tmp/none/checkpoint"
expect_rc 2 render $scene -o "$tmp/none" "${args[@]}" --resume
contains "not a ptpb checkpoint" "$err" "resume from a damaged checkpoint: stderr"
expect_rc 2 render $scene -o "$tmp/x" "${args[@]}" --checkpoint-every 0
contains "--checkpoint-every" "$err" "bad --checkpoint-every: stderr"
expect_rc 0 render $scene -o "$tmp/nock" "${args[@]}" --no-checkpoint
[ ! -e "$tmp/nock/checkpoint" ] && ok || bad "--no-checkpoint wrote a checkpoint"

finish
