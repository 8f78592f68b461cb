# lib.sh - what the shell tests share. Each test starts with
#     . "$(dirname "$0")/lib.sh" NAME "$@"
# (run from the source root as `bash tests/test_NAME.sh BUILD/ptpb`), which sets:
#   ptpb   the binary under test, absolute ($1, default build/ptpb)
#   py     the python with NumPy (Debian's)
#   tmp    a scratch folder, removed on exit
# and gives the checks: ok; fail MESSAGE (bad is the same); run ARGS... runs ptpb with
# no input and sets rc, out, err and all (stdout then stderr); expect_rc CODE ARGS...;
# contains TEXT HAYSTACK WHAT. The test ends with `finish`: the summary line, and the
# status (0 only if nothing failed).
set -u
test_name=$1
ptpb=${2:-build/ptpb}
case $ptpb in /*) ;; *) ptpb=$PWD/$ptpb ;; esac
py=/usr/bin/python3
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ptpb_$test_name.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
passed=0
failed=0

ok() { passed=$((passed + 1)); }
fail() { failed=$((failed + 1)); echo "FAIL: $*" >&2; }
bad() { fail "$@"; }

run() {
    "$ptpb" "$@" >"$tmp/run.stdout" 2>"$tmp/run.stderr" </dev/null
    rc=$?
    out=$(cat "$tmp/run.stdout")
    err=$(cat "$tmp/run.stderr")
    all=$(cat "$tmp/run.stdout" "$tmp/run.stderr")
}

expect_rc() {
    local want=$1
    shift
    run "$@"
    if [ "$rc" = "$want" ]; then ok; else fail "ptpb $* exited $rc, expected $want; stderr: $err"; fi
}

# contains TEXT HAYSTACK WHAT: HAYSTACK contains TEXT (a fixed string).
contains() {
    if printf '%s' "$2" | grep -qF -- "$1"; then ok; else fail "$3 does not contain '$1': $2"; fi
}

finish() {
    echo "$test_name: $passed passed, $failed failed"
    [ "$failed" -eq 0 ]
}
