#!/usr/bin/env bash
# fuzz.sh - run the libFuzzer targets of tests/fuzz (built by `make fuzz` into build-fuzz/)
# for SECONDS each (default 60), all at once, on a working copy of the seed corpora
# (tests/fuzz/corpus/NAME -> build-fuzz/corpus/NAME, which keeps what they find).
# Prints each target's last status line (executions, cov:, exec/s) and its corpus size;
# exits 1 when a target found a crash, leak, timeout or out-of-memory (the input is
# saved as build-fuzz/artifacts/NAME-*; rerun it with build-fuzz/NAME FILE).
#   tools/fuzz.sh [SECONDS] [TARGET ...]    targets: scene mesh render_dir (default all)
#   tools/fuzz.sh --check                   exit 0 when clang can build libFuzzer targets
# Environment: BUILD_FUZZ (default build-fuzz), FUZZ_FLAGS (more libFuzzer flags).
set -u
cd "$(dirname "$0")/.."
B=${BUILD_FUZZ:-build-fuzz}

if [ "${1:-}" = --check ]; then
    command -v clang >/dev/null 2>&1 || exit 1
    t=$(mktemp -d) || exit 1
    printf 'int LLVMFuzzerTestOneInput(const char *d, unsigned long n) { return 0; }\n' > "$t/f.c"
    clang -fsanitize=fuzzer,address,undefined -fopenmp "$t/f.c" -o "$t/f" >/dev/null 2>&1
    rc=$?
    rm -rf "$t"
    exit $rc
fi

secs=${1:-60}
case $secs in '' | *[!0-9]*) echo "usage: tools/fuzz.sh [SECONDS] [TARGET ...]" >&2; exit 2 ;; esac
[ $# -gt 0 ] && shift
targets=${*:-scene mesh render_dir}
mkdir -p "$B/logs" "$B/artifacts"
pids=""
for t in $targets; do
    exe=$B/fuzz_$t
    [ -x "$exe" ] || { echo "fuzz.sh: $exe missing (run make fuzz)" >&2; exit 2; }
    mkdir -p "$B/corpus/$t"
    cp -n tests/fuzz/corpus/"$t"/* "$B/corpus/$t/" 2>/dev/null
    # -close_fd_mask=2: the tools' error lines go nowhere; libFuzzer's and the
    # sanitizers' reports still reach the log
    nice "$exe" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 $([ "$t" = render_dir ] && echo -close_fd_mask=2) -print_final_stats=1 \
        -artifact_prefix="$B/artifacts/$t-" ${FUZZ_FLAGS:-} "$B/corpus/$t" > "$B/logs/$t.log" 2>&1 &
    pids="$pids $!"
done
status=0
set -- $pids
for t in $targets; do
    wait "$1" || status=1
    shift
    log=$B/logs/$t.log
    last=$(grep -E '^#[0-9]+' "$log" | tail -1)
    runs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}')
    n=$(ls "$B/corpus/$t" | wc -l)
    bytes=$(du -sb "$B/corpus/$t" | cut -f1)
    echo "fuzz_$t: ${runs:-?} runs (limit ${secs} s); last: ${last:-none}; corpus $n files, $bytes bytes"
    if grep -qE 'ERROR: (libFuzzer|AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer)|runtime error:|SUMMARY: ' "$log"; then
        echo "fuzz_$t: FAILED, see $log:" >&2
        grep -E 'ERROR:|runtime error:|SUMMARY:|Test unit written' "$log" | head -5 >&2
        status=1
    fi
done
exit $status
