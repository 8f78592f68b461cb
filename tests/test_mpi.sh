#!/usr/bin/env bash
# test_mpi.sh PTPB - `mpirun -np N ptpb render`: the photon methods' iterations and the
# path tracer's / PTPT's samples spread over the ranks give the cube of a one-process
# render of the same scene and seed to 1e-5 relative (the film sums are doubles, reduced
# in rank order); a checkpoint written by 2 ranks resumes with 3 (and one written at a
# timeout with 1); Ctrl-C (SIGINT to mpirun) and `kill -USR1` (forwarded by mpirun) stop
# every rank and keep a normalised partial result marked in meta.json. Skipped when
# ptpb is built without MPI (CMake PTPB_MPI) or mpirun is missing.
. "$(dirname "$0")/lib.sh" test_mpi "$@"

if ! command -v mpirun >/dev/null 2>&1 || ! ldd "$ptpb" 2>/dev/null | grep -q libmpi; then
    echo "SKIP: ptpb built without MPI or no mpirun (tools/deps.sh installs libopenmpi-dev openmpi-bin)"
    finish
    exit
fi
if ! $py -c "import numpy" 2>/dev/null; then
    echo "SKIP: /usr/bin/python3 with numpy is missing (tools/deps.sh installs python3-numpy)"
    finish
    exit
fi
# as root mpirun wants these; more ranks than cores needs --oversubscribe
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mpi() { # NP ARGS...: mpirun -np NP ptpb ARGS..., rc and err as run()
    local np=$1
    shift
    mpirun --oversubscribe -np "$np" "$ptpb" "$@" >"$tmp/mpi.stdout" 2>"$tmp/mpi.stderr" </dev/null
    rc=$?
    err=$(cat "$tmp/mpi.stderr")
}
expect_mpi() { # CODE NP ARGS...
    local want=$1
    shift
    mpi "$@"
    if [ "$rc" = "$want" ]; then ok; else fail "mpirun -np $* exited $rc, expected $want; stderr: $err"; fi
}

# same DIR_A DIR_B TOL: the cubes agree to TOL relative to the largest value, and so do
# the mean sample counts
same() {
    $py - "$1" "$2" "$3" <<'PY'
import json, sys
import numpy as np
a = np.load(sys.argv[1] + "/transient.npy").astype(np.float64)
b = np.load(sys.argv[2] + "/transient.npy").astype(np.float64)
tol = float(sys.argv[3])
assert a.shape == b.shape and a.max() > 0, (a.shape, b.shape, a.max())
err = np.abs(a - b).max() / a.max()
assert err <= tol, "relative difference %.3g > %.3g" % (err, tol)
ma, mb = (json.load(open(d + "/meta.json")) for d in sys.argv[1:3])
assert ma["samples_per_pixel"] == mb["samples_per_pixel"], (ma["samples_per_pixel"], mb["samples_per_pixel"])
PY
}

scene=scenes/cornell_fog.json
loud=(--set 'camera.resolution=[16,12]' --threads 1 --no-progress)
common=("${loud[@]}" --quiet)
pt=(--set 'integrator={"type": "transient_path_tracer", "max_bounces": 6}' --set renderer.spp=24)
ptpt=(--set 'integrator={"type": "ptpt", "max_bounces": 6, "iterations": 10}')
ppb=(--set 'integrator={"type": "progressive_photon_beams", "max_bounces": 6, "iterations": 8,
    "photons_per_iteration": 2000, "time_bandwidth": 0.3}')

# -np 2 (and 3) against one process
for m in pt ptpt ppb; do
    declare -n margs=$m
    expect_rc 0 render $scene -o "$tmp/$m.1" "${common[@]}" "${margs[@]}"
    for np in 2 3; do
        expect_mpi 0 $np render $scene -o "$tmp/$m.$np" "${common[@]}" "${margs[@]}"
        same "$tmp/$m.1" "$tmp/$m.$np" 1e-5 && ok || bad "$m: -np $np differs from one process"
    done
    unset -n margs
done
# rank 0 alone prints: one summary line, not one per rank
mpi 2 render $scene -o "$tmp/ppb.2" "${loud[@]}" "${ppb[@]}"
n=$(grep -c '^wrote ' "$tmp/mpi.stdout")
[ "$n" = 1 ] && ok || bad "-np 2 printed $n summaries"

# resume with another rank count: half with 2 ranks, the rest with 3
expect_mpi 0 2 render $scene -o "$tmp/half" "${common[@]}" "${ppb[@]}" --set integrator.iterations=4
expect_mpi 0 3 render $scene -o "$tmp/half" "${common[@]}" "${ppb[@]}" --resume
same "$tmp/ppb.1" "$tmp/half" 1e-5 && ok || bad "2 ranks resumed by 3 differ from one process"
expect_mpi 0 2 render $scene -o "$tmp/pthalf" "${common[@]}" "${pt[@]}" --set renderer.spp=10
expect_mpi 0 3 render $scene -o "$tmp/pthalf" "${common[@]}" "${pt[@]}" --resume
same "$tmp/pt.1" "$tmp/pthalf" 1e-5 && ok || bad "path tracer: 2 ranks resumed by 3 differ from one process"
# a refused checkpoint is refused once, by rank 0, with exit 2
mpi 2 render $scene -o "$tmp/half" "${common[@]}" "${ppb[@]}" --resume --set 'camera.resolution=[8,8]'
[ "$rc" != 0 ] && ok || bad "-np 2 resume of another film shape exited 0"
n=$(grep -c 'another film shape' "$tmp/mpi.stderr")
[ "$n" = 1 ] && ok || bad "-np 2 refusal printed $n times: $err"

# renderer.timeout with periodic checkpoints under 2 ranks (K iterations at the last
# round's end), resumed up to K + 3 by one process
expect_mpi 0 2 render $scene -o "$tmp/long.2" "${common[@]}" "${ppb[@]}" --set integrator.iterations=100000 \
    --set renderer.timeout=3 --checkpoint-every 0.01
[ -s "$tmp/long.2/checkpoint" ] && ok || bad "-np 2 with --checkpoint-every wrote no checkpoint"
k=$($py -c "
import json, struct, sys
b = open(sys.argv[1], 'rb').read()
n = struct.unpack('<Q', b[8:16])[0]
print(int(json.loads(b[16:16 + n - 1])['units_done']))" "$tmp/long.2/checkpoint" 2>/dev/null || echo -1)
[ "$k" -ge 2 ] && ok || bad "-np 2 checkpoint at a timeout holds $k iterations"
expect_rc 0 render $scene -o "$tmp/long.1" "${common[@]}" "${ppb[@]}" --set integrator.iterations=$((k + 3))
expect_rc 0 render $scene -o "$tmp/long.2" "${common[@]}" "${ppb[@]}" --set integrator.iterations=$((k + 3)) --resume
same "$tmp/long.1" "$tmp/long.2" 1e-5 && ok || bad "checkpoint of 2 ranks at a timeout, resumed by 1, differs"

# Ctrl-C at mpirun (it signals every rank) and kill -USR1 (forwarded): a partial result,
# marked, normalised: per pixel as bright as the full render (a wrong count would be off
# by a factor of the ranks; the median over pixels of the ratio is 1 within the noise of
# these sample counts)
stop_test() { # SIGNAL DIR
    local sig=$1 dir=$2
    mpirun --oversubscribe -np 2 "$ptpb" render $scene -o "$dir" "${common[@]}" "${ppb[@]}" \
        --set integrator.iterations=100000 >"$tmp/stop.out" 2>&1 </dev/null &
    local pid=$!
    for _ in $(seq 1 100); do # until the ranks are rendering
        [ "$(pgrep -c -P $pid)" -ge 2 ] && break
        sleep 0.1
    done
    sleep 3
    kill -$sig $pid
    wait $pid
    grep -q '"interrupted":[[:space:]]*true' "$dir/meta.json" 2>/dev/null && ok ||
        bad "$sig: meta.json does not mark the interruption: $(cat "$tmp/stop.out")"
    $py - "$dir" "$tmp/ppb.1" <<'PY' && ok || bad "$sig: partial result"
import json, sys
import numpy as np
part, full = (np.load(d + "/transient.npy").astype(np.float64) for d in sys.argv[1:3])
m = json.load(open(sys.argv[1] + "/meta.json"))
done = m["method_settings"]["iterations_done"]
assert 0 < done < 100000, done
assert m["stop_reason"] == "interrupt", m["stop_reason"]
assert np.isfinite(part).all()
p, f = part.sum(axis=(2, 3)), full.sum(axis=(2, 3))
lit = f > 0.05 * f.max()
ratio = np.median(p[lit] / f[lit])
assert 0.8 < ratio < 1.25, ratio
PY
}
stop_test INT "$tmp/int"
stop_test USR1 "$tmp/usr1"

finish
