#!/usr/bin/env bash
# run.sh BUILD - run every benchmark in bench/ against the build folder BUILD, printing
# the figures and appending them to bench/results.csv (with the date and machine).
set -euo pipefail
build=${1:-build}
csv=bench/results.csv
[ -f "$csv" ] || echo "benchmark,threads,width,height,bins,spp,seconds,rate" > "$csv"
echo "# $(date -u +%Y-%m-%dT%H:%MZ) $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
for b in "$build"/bench_*; do
  [ -x "$b" ] || continue
  case "$(basename "$b")" in
    bench_peer) "$b" "bench/scenes/peer_infinite.json" "$csv" 16 ;;
    bench_hetero) "$b" "bench/scenes/smoke_bench.json" "$csv" ;;
    *) "$b" "bench/scenes/cornell_fog_bench.json" "$csv" ;;
  esac
done
