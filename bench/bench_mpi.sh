#!/usr/bin/env bash
# bench_mpi.sh - issue 13's timing: `mpirun -np 2 --threads 1` against `-np 1 --threads 1`
# on cornell_fog at 32 x 32, 16 iterations of the beams, back to back, REPEAT times;
# prints each wall time, the load, and the best-of ratio. Usage: bench/bench_mpi.sh [BUILD] [REPEAT]
set -eu
build=${1:-build}
repeat=${2:-3}
command -v mpirun >/dev/null || { echo "bench_mpi: no mpirun (Debian: openmpi-bin)" >&2; exit 1; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
args=(scenes/cornell_fog.json --set 'camera.resolution=[32,32]' --set integrator.iterations=16 --threads 1
      --no-progress -q --no-checkpoint)
best1=1e9 best2=1e9 # seconds
for i in $(seq "$repeat"); do
    for np in 1 2; do
        load=$(cut -d' ' -f1 /proc/loadavg)
        t0=$(date +%s.%N)
        mpirun --oversubscribe -np $np "$build/ptpb" render "${args[@]}" -o "$out/np$np"
        t1=$(date +%s.%N)
        t=$(echo "$t1 - $t0" | bc)
        echo "run $i: -np $np --threads 1: ${t} s wall (load $load)"
        if [ $np = 1 ]; then best1=$(awk -v a="$t" -v b="$best1" 'BEGIN { print (a < b ? a : b) }')
        else best2=$(awk -v a="$t" -v b="$best2" 'BEGIN { print (a < b ? a : b) }'); fi
    done
done
echo "best of $repeat: -np 1 ${best1} s, -np 2 ${best2} s, ratio $(awk -v a="$best2" -v b="$best1" 'BEGIN { printf "%.3f", a / b }')"
