#!/usr/bin/env bash
# test_output_safety.sh PTPB - the output guarantees of issue 14 (docs/hardening.md#outputs),
# one block per row of the issue, each failing on the code before the fix:
#   row 9   a symlink planted at the old predictable temporary name is not written through
#   row 12  stale temporaries are removed by the next render; SIGTERM writes the partial
#           result like Ctrl-C; a SIGKILLed render does not block the next one
#   row 7   a second render into a directory being rendered fails at once (exit 1)
#   row 8   a write that fails (file size limit; ENOSPC on a small tmpfs when mount
#           works) leaves no meta.json and no temporary, exit 1 naming the file
#   row 13  -o onto a file, under a file, onto frames/ as a file, or a read-only
#           filesystem (when mount works) fails before the render starts, exit 1
#   row 16  the tools refuse a meta.json shape that disagrees with the cube (exit 2);
#           converge refuses a reference of the right size but another shape (exit 2)
. "$(dirname "$0")/lib.sh" test_output_safety "$@"
mounts=()
trap 'for m in "${mounts[@]}"; do umount "$m" 2>/dev/null; done; rm -rf "$tmp"' EXIT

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
long=(--set renderer.spp=100000000) # a render that runs until it is stopped
slow=("${long[@]}" --set renderer.timeout=20) # ... or for 20 s: a check made after it is too late

render() { "$ptpb" render "$tmp/plane.json" --no-progress --quiet "$@"; }
# In the background, as the ptpb process itself (so that $! is its pid): render_bg ARGS... &
render_bg() { exec "$ptpb" render "$tmp/plane.json" --no-progress --quiet "$@"; }
temps() { find "$1" -name '*.tmp-*' | sort; }

# Wait (at most 20 s) until a render holds DIR's lock: its lock file exists (created just
# before flock is taken; probing it with flock(1) could take the lock from the render).
wait_locked() {
    for _ in $(seq 200); do
        if [ -e "$1/.ptpb.lock" ]; then sleep 0.2; return 0; fi
        sleep 0.1
    done
    return 1
}

# ---------------------------------------------------------------------------------------
# row 9: planted symlinks at "NAME.tmp-PID" (the old names) are neither followed nor kept
mkdir -p "$tmp/sym/frames"
printf 'precious' > "$tmp/victim"
bash -c 'for f in transient.npy steady.exr steady.png meta.json frames/frame_0000.png; do
           ln -s "$2" "$1/$f.tmp-$$"; done
         exec "$3" render "$4" -o "$1" --no-progress --quiet' _ "$tmp/sym" "$tmp/victim" "$ptpb" "$tmp/plane.json" \
    && ok || bad "render with planted symlinks failed"
[ "$(cat "$tmp/victim")" = precious ] && ok || bad "a planted symlink was written through: $(head -c 40 "$tmp/victim" | od -c | head -2)"
[ -z "$(temps "$tmp/sym")" ] && ok || bad "planted temporaries left: $(temps "$tmp/sym")"
# ... nor by the tools (video hands ffmpeg its temporary; streak's PNG)
render -o "$tmp/symtools" && ok || bad "render for the tools failed"
printf 'precious' > "$tmp/victim2"
if command -v ffmpeg >/dev/null; then
    bash -c 'ln -s "$2" "$1/video.mp4.tmp-$$"; exec "$3" video "$1" >/dev/null' _ "$tmp/symtools" "$tmp/victim2" "$ptpb" \
        && ok || bad "video with a planted symlink failed"
    [ "$(cat "$tmp/victim2")" = precious ] && [ -s "$tmp/symtools/video.mp4" ] && ok \
        || bad "ptpb video wrote through a planted symlink"
fi
bash -c 'ln -s "$2" "$1/streak_y0.png.tmp-$$"; exec "$3" streak "$1" --row 0 >/dev/null' _ "$tmp/symtools" "$tmp/victim2" \
    "$ptpb" && ok || bad "streak with a planted symlink failed"
[ "$(cat "$tmp/victim2")" = precious ] && ok || bad "ptpb streak wrote through a planted symlink"
# the final name as a symlink: replaced by the file, the target untouched
ln -sf "$tmp/victim" "$tmp/sym/transient.npy"
render -o "$tmp/sym" && ok || bad "render over a symlinked transient.npy failed"
[ -f "$tmp/sym/transient.npy" ] && [ ! -L "$tmp/sym/transient.npy" ] && [ "$(cat "$tmp/victim")" = precious ] \
    && ok || bad "transient.npy symlink followed"

# ---------------------------------------------------------------------------------------
# row 12: stale temporaries of a killed render are cleaned by the next render
mkdir -p "$tmp/stale/frames"
for f in .transient.npy.tmp-AbCdEfGhIjKl meta.json.tmp-4242 steady.exr.tmp-1 frames/.frame_0003.png.tmp-ZZZZZZZZZZZZ \
         frames/frame_0019.exr.tmp-31337 notes.txt.tmp-5 keep.txt; do
    : > "$tmp/stale/$f"
done
render -o "$tmp/stale" && ok || bad "render into a directory with stale temporaries failed"
[ "$(temps "$tmp/stale")" = "$tmp/stale/notes.txt.tmp-5" ] && ok || bad "stale temporaries left: $(temps "$tmp/stale")"
[ -e "$tmp/stale/keep.txt" ] && ok || bad "a file that is no temporary of ours was removed"
[ ! -e "$tmp/stale/.ptpb.lock" ] && ok || bad "the lock file is left after the render"

# SIGKILL: the lock dies with the process; the next render goes ahead and cleans up
render_bg -o "$tmp/kill" "${long[@]}" &
pid=$!
wait_locked "$tmp/kill" && ok || bad "no lock while rendering"
kill -KILL $pid
wait $pid 2>/dev/null
render -o "$tmp/kill" && ok || bad "render after a SIGKILLed one failed"
[ -s "$tmp/kill/meta.json" ] && [ ! -e "$tmp/kill/.ptpb.lock" ] && [ -z "$(temps "$tmp/kill")" ] \
    && ok || bad "directory after a SIGKILLed render and a new one: $(ls -A "$tmp/kill")"

# SIGTERM behaves like Ctrl-C: stops, writes the partial result, exit 0
render_bg -o "$tmp/term" "${long[@]}" 2>"$tmp/term.err" &
pid=$!
wait_locked "$tmp/term" && ok || bad "no lock while rendering"
sleep 0.5
kill -TERM $pid
wait $pid
rc=$?
[ $rc -eq 0 ] && ok || bad "SIGTERM: exit code $rc, expected 0 as for Ctrl-C; $(cat "$tmp/term.err")"
grep -q '"stop_reason":[[:space:]]*"interrupt"' "$tmp/term/meta.json" 2>/dev/null && ok \
    || bad "SIGTERM: meta.json does not mark the partial result"
[ -s "$tmp/term/transient.npy" ] && [ -z "$(temps "$tmp/term")" ] && [ ! -e "$tmp/term/.ptpb.lock" ] \
    && ok || bad "SIGTERM: outputs: $(ls -A "$tmp/term" 2>&1)"
contains "SIGTERM" "$(cat "$tmp/term.err")" "the SIGTERM message"

# ---------------------------------------------------------------------------------------
# row 7: a second render into a directory being rendered fails at once
render_bg -o "$tmp/busy" "${long[@]}" &
pid=$!
wait_locked "$tmp/busy" && ok || bad "no lock while rendering"
run render "$tmp/plane.json" -o "$tmp/busy" --no-progress --quiet --set 'camera.resolution=[4,4]' \
    --set renderer.timeout=30
[ "$rc" = 1 ] && ok || bad "second render into a busy directory: exit $rc, expected 1 at once; $err"
contains "$tmp/busy" "$err" "the busy-directory message"
contains "another render" "$err" "the busy-directory message"
kill -INT $pid
wait $pid && ok || bad "the first render did not end cleanly"
$py - "$tmp/busy" <<'PY' && ok || bad "the busy directory holds a mix"
import json, sys
m = json.load(open(sys.argv[1] + "/meta.json"))
assert m["shape"] == [5, 6, 20, 3], m["shape"]
assert "[4,4]" not in m.get("command_line", ""), m["command_line"]
PY

# ---------------------------------------------------------------------------------------
# row 8: a failed write while re-rendering into a used directory leaves no meta.json
render -o "$tmp/full" && ok || bad "first render into full/ failed"
(trap '' XFSZ; ulimit -f 64; exec "$ptpb" render "$tmp/plane.json" -o "$tmp/full" --no-progress --quiet \
    --no-checkpoint --set 'camera.resolution=[64,64]') 2>"$tmp/full.err"
rc=$?
[ $rc -eq 1 ] && ok || bad "write over the file size limit: exit $rc, expected 1; $(cat "$tmp/full.err")"
contains "transient.npy" "$(cat "$tmp/full.err")" "the write-failure message"
[ ! -e "$tmp/full/meta.json" ] && ok || bad "meta.json of the earlier render left beside a failed write"
# the same with the checkpoint (written first, from the film's double sums): it fails
render -o "$tmp/full" && ok || bad "second render into full/ failed"
(trap '' XFSZ; ulimit -f 64; exec "$ptpb" render "$tmp/plane.json" -o "$tmp/full" --no-progress --quiet \
    --set 'camera.resolution=[64,64]') 2>"$tmp/full.err"
rc=$?
[ $rc -eq 1 ] && ok || bad "checkpoint over the file size limit: exit $rc, expected 1; $(cat "$tmp/full.err")"
contains "full/checkpoint" "$(cat "$tmp/full.err")" "the checkpoint write-failure message"
[ ! -e "$tmp/full/meta.json" ] && ok || bad "meta.json of the earlier render left beside a failed write"
[ -z "$(temps "$tmp/full")" ] && [ ! -e "$tmp/full/.ptpb.lock" ] && ok || bad "temporaries after a failed write: $(ls -A "$tmp/full")"
# the real ENOSPC on a 512 KiB tmpfs, where mount works (root)
mkdir -p "$tmp/small"
if mount -t tmpfs -o size=512k tmpfs "$tmp/small" 2>/dev/null; then
    mounts+=("$tmp/small")
    render -o "$tmp/small/r" && ok || bad "small render into the tmpfs failed"
    run render "$tmp/plane.json" -o "$tmp/small/r" --no-progress --quiet --set 'camera.resolution=[64,64]'
    [ "$rc" = 1 ] && ok || bad "ENOSPC: exit $rc, expected 1; $err"
    contains "No space left" "$err" "the ENOSPC message"
    [ ! -e "$tmp/small/r/meta.json" ] && [ -z "$(temps "$tmp/small")" ] && ok || bad "ENOSPC left: $(ls -A "$tmp/small/r")"
else
    echo "test_output_safety: note: mount not permitted, the tmpfs ENOSPC case is skipped" >&2
fi

# ---------------------------------------------------------------------------------------
# row 13: an output path that cannot be written fails before the render (no 1e8 spp run:
# the render's first line, "ptpb: film W x H pixels ...", is never printed)
not_rendered() {
    if printf '%s' "$err" | grep -q '^ptpb: film '; then fail "the render started before the output check: $err"; else ok; fi
}
printf 'a file' > "$tmp/afile"
for o in "$tmp/afile" "$tmp/afile/sub"; do
    run render "$tmp/plane.json" -o "$o" --no-progress "${slow[@]}"
    [ "$rc" = 1 ] && ok || bad "-o $o: exit $rc, expected 1 before rendering; $err"
    contains "$tmp/afile" "$err" "the -o message"
    contains "not a directory" "$err" "the -o message"
    not_rendered
done
[ "$(cat "$tmp/afile")" = "a file" ] && ok || bad "-o onto a file changed it"
mkdir -p "$tmp/framesfile" && : > "$tmp/framesfile/frames"
run render "$tmp/plane.json" -o "$tmp/framesfile" --no-progress "${slow[@]}"
[ "$rc" = 1 ] && ok || bad "frames/ a file: exit $rc, expected 1 before rendering; $err"
contains "frames" "$err" "the frames/ message"
not_rendered
mkdir -p "$tmp/ro"
if mount -t tmpfs -o ro,size=64k tmpfs "$tmp/ro" 2>/dev/null; then
    mounts+=("$tmp/ro")
    run render "$tmp/plane.json" -o "$tmp/ro" --no-progress "${slow[@]}"
    [ "$rc" = 1 ] && ok || bad "read-only filesystem: exit $rc, expected 1 before rendering; $err"
    contains "$tmp/ro" "$err" "the read-only message"
    contains "Read-only" "$err" "the read-only message"
    not_rendered
elif [ "$(id -u)" != 0 ]; then
    chmod 0555 "$tmp/ro"
    run render "$tmp/plane.json" -o "$tmp/ro" --no-progress "${slow[@]}"
    [ "$rc" = 1 ] && ok || bad "unwritable directory: exit $rc, expected 1 before rendering; $err"
    contains "$tmp/ro" "$err" "the unwritable-directory message"
else
    echo "test_output_safety: note: no read-only filesystem to test (root without mount)" >&2
fi

# ---------------------------------------------------------------------------------------
# row 16: the tools check meta.json's shape against the cube
render -o "$tmp/good" && ok || bad "render for the tools failed"
mk_variant() { # NAME PYTHON-EXPRESSION-ON-m
    cp -r "$tmp/good" "$tmp/$1"
    $py - "$tmp/$1/meta.json" "$2" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
exec(sys.argv[2])
json.dump(m, open(sys.argv[1], "w"))
PY
}
mk_variant swapped 'm["shape"] = [6, 5, 20, 3]'
mk_variant noshape 'del m["shape"]'
tool_cmds=("profile DIR --pixel 0,0 -o $tmp/prof" "streak DIR --row 0 -o $tmp/streak.png" "view DIR -o $tmp/view.html")
command -v ffmpeg >/dev/null && tool_cmds+=("video DIR -o $tmp/v.mp4")
for cmd in "${tool_cmds[@]}"; do
    run ${cmd//DIR/$tmp/good}
    [ "$rc" = 0 ] && ok || bad "ptpb ${cmd%% *} on a good render: exit $rc; $err"
    for v in swapped noshape; do
        run ${cmd//DIR/$tmp/$v}
        [ "$rc" = 2 ] && ok || bad "ptpb ${cmd%% *} with meta.json shape $v: exit $rc, expected 2; $err"
        contains "shape" "$err" "ptpb ${cmd%% *} ($v)"
        contains "$tmp/$v" "$err" "ptpb ${cmd%% *} ($v)"
    done
done

# converge: a reference of the right element count in another shape is refused at once
$py - "$tmp/good/transient.npy" "$tmp/ref_t.npy" <<'PY' && ok || bad "could not write the reshaped reference"
import sys
import numpy as np
a = np.load(sys.argv[1])
np.save(sys.argv[2], np.ascontiguousarray(a.reshape(6, 5, 20, 3)))
PY
run converge "$tmp/plane.json" --reference "$tmp/ref_t.npy" --iterations 1 -o "$tmp/conv"
[ "$rc" = 2 ] && ok || bad "converge with a (6, 5, 20, 3) reference for a (5, 6, 20, 3) film: exit $rc, expected 2; $all"
contains "ref_t.npy" "$err" "the converge shape message"
contains "(6, 5, 20, 3)" "$err" "the converge shape message"
[ ! -e "$tmp/conv.csv" ] && ok || bad "converge wrote results against a mis-shaped reference"
run converge "$tmp/plane.json" --reference "$tmp/good/transient.npy" --iterations 1 -o "$tmp/conv"
[ "$rc" = 0 ] && ok || bad "converge with the render's own cube: exit $rc; $err"

finish
