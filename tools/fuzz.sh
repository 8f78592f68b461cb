#!/usr/bin/env bash
# fuzz.sh - run the libFuzzer targets of tests/fuzz (built by `make fuzz` into build-fuzz/)
# for SECONDS each (default 60), all at once, on a working copy of the seed corpora
# (tests/fuzz/corpus/NAME -> build-fuzz/corpus/NAME, which keeps what they find).
# Prints each target's last status line (executions, cov:, exec/s) and its corpus size;
# exits 1 when a target found a crash, leak, timeout or out-of-memory (the input is
# saved as build-fuzz/artifacts/NAME-*; rerun it with build-fuzz/NAME FILE).
#   tools/fuzz.sh [SECONDS] [TARGET ...]    targets: scene mesh render_dir (default all)
#   tools/fuzz.sh --ci                      what CI runs (make test-sanitize): each target
#                                           from a fresh copy of the seed corpus, seed 1, a
#                                           fixed number of inputs (so a clean clone always
#                                           runs the same inputs), capped at 60 s each
#   tools/fuzz.sh --check                   exit 0 when clang can build libFuzzer targets
# Leaks inside assimp's own importers (ObjFileParser on a malformed OBJ: an exception
# path of libassimp.so.5 that frees nothing) are not ours to fix: tests/fuzz/lsan.supp
# names that library, and only it.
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

ci=0
corpus=corpus
if [ "${1:-}" = --ci ]; then
    ci=1
    corpus=corpus-ci
    shift
    set -- 60 "$@"
    rm -rf "$B/$corpus"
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
    mkdir -p "$B/$corpus/$t"
    cp -n tests/fuzz/corpus/"$t"/* "$B/$corpus/$t/" 2>/dev/null
    # --ci: inputs per target, sized to about 30 s each on the 2-core CI machine
    runs=""
    if [ $ci = 1 ]; then
        case $t in scene) runs="-seed=1 -runs=200000" ;; mesh) runs="-seed=1 -runs=6000" ;; *) runs="-seed=1 -runs=100000" ;; esac
    fi
    # -close_fd_mask=2: the tools' error lines go nowhere; libFuzzer's and the
    # sanitizers' reports still reach the log
    # mesh: the slow unwinder, so that a leak's stack reaches libassimp through libstdc++'s
    # operator new (which has no frame pointers) and the suppression can match it
    ASAN_OPTIONS="$([ "$t" = mesh ] && echo fast_unwind_on_malloc=0:)${ASAN_OPTIONS:-}" \
    LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}" \
    nice "$exe" $runs -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 $([ "$t" = render_dir ] && echo -close_fd_mask=2) -print_final_stats=1 \
        -artifact_prefix="$B/artifacts/$t-" ${FUZZ_FLAGS:-} "$B/$corpus/$t" > "$B/logs/$t.log" 2>&1 &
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
    n=$(ls "$B/$corpus/$t" | wc -l)
    bytes=$(du -sb "$B/$corpus/$t" | cut -f1)
    echo "fuzz_$t: ${runs:-?} runs (limit ${secs} s); last: ${last:-none}; corpus $n files, $bytes bytes"
    if grep -qE 'ERROR: (libFuzzer|AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer)|runtime error:|SUMMARY: ' "$log"; then
        echo "fuzz_$t: FAILED, see $log:" >&2
        grep -E 'ERROR:|runtime error:|SUMMARY:|Test unit written' "$log" | head -5 >&2
        status=1
    fi
done
exit $status
