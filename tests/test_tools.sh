#!/usr/bin/env bash
# test_tools.sh PTPB - the tools that look at a render: `ptpb video` makes an H.264 MP4
# with one frame per time bin (counted by ffprobe), also side by side; `ptpb profile`
# writes a CSV whose values are transient.npy / bin width at the pixel (checked with
# NumPy) and a PNG plot of the documented size; `ptpb streak` writes the x-t image of a
# row (W x T with --raw, the documented size with axes) matching the cube; and bad
# input (pixel or row outside the image, other bin counts, a steady render, a missing
# directory, bad options) exits 2 with one message, a missing ffmpeg exits 1 saying to
# install it. Renders are tiny (16 x 12 pixels, 16 bins, 4 spp).
# Usage (from the source root): bash tests/test_tools.sh BUILD/ptpb
. "$(dirname "$0")/lib.sh" test_tools "$@"

mkdir "$tmp/tmpdir"
export TMPDIR=$tmp/tmpdir # the video's temporary frames go here: checked to be cleaned up

# expect_error CODE WHAT ARGS...: exit CODE, one "ptpb: ..." message naming WHAT (plus at
# most the pointer to --help).
expect_error() {
    local code=$1 what=$2
    shift 2
    expect_rc "$code" "$@"
    contains "$what" "$err" "stderr of 'ptpb $*'"
    contains "ptpb: " "$err" "stderr of 'ptpb $*'"
    local lines
    lines=$(printf '%s\n' "$err" | wc -l)
    if [ "$lines" -le 2 ]; then ok; else fail "ptpb $* printed $lines lines on stderr: $err"; fi
}

# png_size FILE: prints "W H" from the PNG header.
png_size() {
    $py -c 'import struct, sys
d = open(sys.argv[1], "rb").read(24)
assert d[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
print(*struct.unpack(">II", d[16:24]))' "$1" 2>/dev/null
}

scene() { # scene NAME TRANSIENT-BLOCK: a coloured diffuse plane under a point light
    cat >"$tmp/$1.json" <<JSON
{"bsdfs": [{"name": "w", "type": "lambert", "albedo": [0.7, 0.5, 0.3]}],
 "primitives": [{"type": "quad", "bsdf": "w", "transform": {"scale": 4}},
                {"type": "point", "position": [0, 1, 0], "emission": 1}],
 "camera": {"type": "pinhole", "resolution": [16, 12], "fov": 90,
            "transform": {"position": [0, 2, 0.1], "look_at": [0, 0, 0], "up": [0, 0, -1]}},
 "integrator": {"type": "transient_path_tracer", "max_bounces": 1},
 "renderer": {"spp": 4}$2}
JSON
}
scene pulse ', "transient": {"t_min": 8, "t_max": 24, "bins": 16}'
scene coarse ', "transient": {"t_min": 8, "t_max": 24, "bins": 8}'
scene still ''
expect_rc 0 render "$tmp/pulse.json" -o "$tmp/a" --quiet --no-progress
expect_rc 0 render "$tmp/pulse.json" -o "$tmp/b" --quiet --no-progress --set transient.unwarp=true
expect_rc 0 render "$tmp/coarse.json" -o "$tmp/coarse" --quiet --no-progress
expect_rc 0 render "$tmp/still.json" -o "$tmp/still" --quiet --no-progress

# Help
for cmd in video profile streak view; do
    expect_rc 0 "$cmd" --help
    contains "usage: ptpb $cmd" "$out" "ptpb $cmd --help"
    expect_rc 0 help "$cmd"
    contains "usage: ptpb $cmd" "$out" "ptpb help $cmd"
done

# ---------------------------------------------------------------------------------- #
# video
if command -v ffmpeg >/dev/null && command -v ffprobe >/dev/null; then
    frames() { ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames \
        -of csv=p=0 "$1" 2>/dev/null; }
    stream() { ffprobe -v error -select_streams v:0 -show_entries stream=codec_name,pix_fmt,width,height \
        -of csv=p=0 "$1" 2>/dev/null; }
    expect_rc 0 video "$tmp/a" --fps 12
    [ -s "$tmp/a/video.mp4" ] && ok || fail "video: no non-empty $tmp/a/video.mp4"
    n=$(frames "$tmp/a/video.mp4")
    [ "$n" = 16 ] && ok || fail "video: ffprobe counts '$n' frames, expected 16 (the bin count)"
    s=$(stream "$tmp/a/video.mp4")
    IFS=, read -r codec w h pix <<<"$s"
    [ "$codec" = h264 ] && [ "$pix" = yuv420p ] && ok || fail "video: stream is '$s', expected h264 yuv420p"
    [ $((w % 2)) = 0 ] && [ $((h % 2)) = 0 ] && [ "$w" -ge 320 ] && ok || fail "video: frame size ${w}x$h"
    expect_rc 0 video "$tmp/a" --side-by-side "$tmp/b" --labels warped,unwarped -o "$tmp/sbs.mp4" --exposure 1
    n=$(frames "$tmp/sbs.mp4")
    [ "$n" = 16 ] && ok || fail "side-by-side video: $n frames, expected 16"
    IFS=, read -r codec w2 h2 pix <<<"$(stream "$tmp/sbs.mp4")"
    [ "$w2" -ge $((2 * w)) ] && ok || fail "side-by-side video is $w2 wide, one panel is $w"
    [ -z "$(find "$tmp" -name '*.tmp-*')" ] && ok || fail "video: temporary files left: $(find "$tmp" -name '*.tmp-*')"
    [ -z "$(ls -A "$TMPDIR")" ] && ok || fail "video: temporary frames left in \$TMPDIR: $(ls -A "$TMPDIR")"
    expect_error 2 "same bin count" video "$tmp/a" "$tmp/coarse" -o "$tmp/bad.mp4"
    expect_error 2 "--labels" video "$tmp/a" "$tmp/b" --labels one -o "$tmp/bad.mp4"
    expect_error 2 "--fps" video "$tmp/a" --fps 0
else
    echo "SKIP: ffmpeg/ffprobe not installed (tools/deps.sh installs ffmpeg): video checks skipped"
fi
# Without ffmpeg on PATH: exit 1, and the message says to install it.
PATH=/nonexistent "$ptpb" video "$tmp/a" -o "$tmp/none.mp4" >"$tmp/stdout" 2>"$tmp/stderr" </dev/null
rc=$?
err=$(cat "$tmp/stderr")
[ "$rc" = 1 ] && ok || fail "video without ffmpeg exited $rc, expected 1: $err"
contains "install" "$err" "video without ffmpeg"
contains "ffmpeg" "$err" "video without ffmpeg"
[ "$(printf '%s\n' "$err" | wc -l)" = 1 ] && ok || fail "video without ffmpeg: more than one line: $err"
[ ! -e "$tmp/none.mp4" ] && ok || fail "video without ffmpeg wrote a file"

# ---------------------------------------------------------------------------------- #
# profile
expect_rc 0 profile "$tmp/a" --pixel 9,6 -o "$tmp/prof"
[ -s "$tmp/prof.csv" ] && ok || fail "profile: no $tmp/prof.csv"
[ "$(png_size "$tmp/prof.png")" = "800 500" ] && ok || fail "profile plot size '$(png_size "$tmp/prof.png")', expected 800 500"
$py - "$tmp/a" "$tmp/prof.csv" 9 6 <<'PY' && ok || fail "profile CSV values differ from transient.npy / bin width"
import csv, json, sys
import numpy as np
d, path, x, y = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
cube = np.load(d + "/transient.npy").astype(np.float64)
time = json.load(open(d + "/meta.json"))["time"]
rows = list(csv.reader(open(path)))
assert rows[0] == ["t_ns", "a_r", "a_g", "a_b", "a_lum"], rows[0]
v = np.array(rows[1:], dtype=np.float64)
assert v.shape == (time["bins"], 5), v.shape
t = time["t_min_ns"] + (np.arange(time["bins"]) + 0.5) * time["bin_width_ns"]
assert np.allclose(v[:, 0], t, rtol=0, atol=1e-9), v[:, 0]
want = cube[y, x] / time["bin_width_ns"]
assert want.max() > 0, "the test pixel is black"
assert np.allclose(v[:, 1:4], want, rtol=1e-6, atol=0), (v[:, 1:4], want)
lum = 0.2126 * want[:, 0] + 0.7152 * want[:, 1] + 0.0722 * want[:, 2]
assert np.allclose(v[:, 4], lum, rtol=1e-6, atol=1e-30)
PY
expect_rc 0 profile "$tmp/a" "$tmp/b" --pixel 0,0 --labels pulse,unwarped --channel g --size 640x400 -o "$tmp/two"
head -n 1 "$tmp/two.csv" | grep -qx 't_ns,pulse_r,pulse_g,pulse_b,pulse_lum,unwarped_r,unwarped_g,unwarped_b,unwarped_lum' &&
    ok || fail "two-render CSV header: $(head -n 1 "$tmp/two.csv")"
[ "$(wc -l <"$tmp/two.csv")" = 17 ] && ok || fail "two-render CSV has $(wc -l <"$tmp/two.csv") lines, expected 17"
[ "$(png_size "$tmp/two.png")" = "640 400" ] && ok || fail "--size 640x400 plot is $(png_size "$tmp/two.png")"
expect_rc 0 profile "$tmp/a" "$tmp/coarse" --pixel 3,3 -o "$tmp/mixed"
head -n 1 "$tmp/mixed.csv" | grep -q '^a_t_ns,a_r,.*,coarse_t_ns,coarse_r' && ok ||
    fail "different time axes: $(head -n 1 "$tmp/mixed.csv")"
expect_rc 0 profile "$tmp/a" --pixel 2,2
[ -s "$tmp/a/profile_x2_y2.csv" ] && [ -s "$tmp/a/profile_x2_y2.png" ] && ok || fail "default profile prefix"
expect_error 2 "--pixel 16,5" profile "$tmp/a" --pixel 16,5 -o "$tmp/bad"
contains "16 x 12" "$err" "pixel out of range message"
expect_error 2 "--pixel 3,12" profile "$tmp/a" --pixel 3,12 -o "$tmp/bad"
[ ! -e "$tmp/bad.csv" ] && ok || fail "profile of a bad pixel wrote a CSV"
expect_error 2 "--pixel" profile "$tmp/a" --pixel 3 -o "$tmp/bad"
expect_error 2 "--pixel" profile "$tmp/a" --pixel=-1,2 -o "$tmp/bad"
expect_error 2 "missing --pixel" profile "$tmp/a"
expect_error 2 "--channel" profile "$tmp/a" --pixel 1,1 --channel x
expect_error 2 "unknown option '--bogus'" profile "$tmp/a" --pixel 1,1 --bogus

# ---------------------------------------------------------------------------------- #
# streak
expect_rc 0 streak "$tmp/a" --row 6 --raw -o "$tmp/raw.png"
[ "$(png_size "$tmp/raw.png")" = "16 16" ] && ok || fail "raw streak is $(png_size "$tmp/raw.png"), expected W x T = 16 16"
expect_rc 0 streak "$tmp/a" --row 6
# documented: (kx W + 76) x (kt T + 64), kx = ceil(256 / 16) = 16, kt = ceil(256 / 16) = 16
[ "$(png_size "$tmp/a/streak_y6.png")" = "332 320" ] && ok || fail "streak is $(png_size "$tmp/a/streak_y6.png"), expected 332 320"
expect_rc 0 streak "$tmp/a" --row 6 --scale 2 -o "$tmp/s2.png"
[ "$(png_size "$tmp/s2.png")" = "108 96" ] && ok || fail "--scale 2 streak is $(png_size "$tmp/s2.png"), expected 108 96"
$py - "$tmp/a" "$tmp/raw.png" 6 <<'PY' && ok || fail "raw streak does not match the cube's row"
import sys, zlib, struct
import numpy as np
d, path, row = sys.argv[1], sys.argv[2], int(sys.argv[3])
data = open(path, "rb").read()
pos, idat = 8, b""
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    if kind == b"IHDR":
        w, h, depth, ctype = struct.unpack(">IIBB", data[pos + 8:pos + 18])
    if kind == b"IDAT":
        idat += data[pos + 8:pos + 8 + n]
    pos += 12 + n
assert depth == 8 and ctype == 2, (depth, ctype)
raw = zlib.decompress(idat)
stride = 3 * w + 1
img = np.zeros((h, w, 3))
prev = np.zeros(3 * w, dtype=np.int64)
for j in range(h):  # undo the PNG filters
    f, line = raw[j * stride], np.frombuffer(raw[j * stride + 1:(j + 1) * stride], dtype=np.uint8).astype(np.int64)
    out = np.zeros(3 * w, dtype=np.int64)
    for i in range(3 * w):
        a = out[i - 3] if i >= 3 else 0
        b = prev[i]
        c = prev[i - 3] if i >= 3 else 0
        p = a + b - c
        pred = [0, a, b, (a + b) // 2, a if abs(p - a) <= abs(p - b) and abs(p - a) <= abs(p - c) else (b if abs(p - b) <= abs(p - c) else c)][f]
        out[i] = (line[i] + pred) & 255
    img[j] = out.reshape(w, 3)
    prev = out
cube = np.load(d + "/transient.npy")[row]  # (W, T, 3)
want = cube.transpose(1, 0, 2)             # (T, W, 3): rows are time
assert img.shape == want.shape, (img.shape, want.shape)
assert ((img.max(axis=2) > 0) == (want.max(axis=2) > 0)).all(), "lit pixels differ"
lum_i, lum_w = img.sum(axis=2), want.sum(axis=2)
assert np.unravel_index(lum_i.argmax(), lum_i.shape) == np.unravel_index(lum_w.argmax(), lum_w.shape)
PY
expect_error 2 "--row 12" streak "$tmp/a" --row 12
contains "12 rows" "$err" "row out of range message"
expect_error 2 "missing --row" streak "$tmp/a"
expect_error 2 "--row" streak "$tmp/a" --row x
expect_error 2 "--scale" streak "$tmp/a" --row 1 --scale 0
expect_error 2 "takes no value" streak "$tmp/a" --row 1 --raw=yes

# ---------------------------------------------------------------------------------- #
# Directories that are not usable renders
expect_error 2 "steady render" profile "$tmp/still" --pixel 1,1
expect_error 2 "steady render" streak "$tmp/still" --row 1
expect_error 2 "$tmp/nowhere" profile "$tmp/nowhere" --pixel 1,1
expect_error 2 "$tmp/nowhere" view "$tmp/nowhere"
expect_error 2 "missing render directory" streak --row 1
mkdir "$tmp/notnpy"
cp "$tmp/a/meta.json" "$tmp/notnpy/"
printf 'not an npy file' >"$tmp/notnpy/transient.npy"
expect_error 2 "transient.npy" streak "$tmp/notnpy" --row 1

finish
