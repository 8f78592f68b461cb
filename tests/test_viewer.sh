#!/usr/bin/env bash
# test_viewer.sh PTPB - `ptpb view` writes ONE self-contained HTML file (no external
# resources, no temporary left) whose embedded cube decodes (with NumPy, following the
# format in apps/view_page.c) to transient.npy / bin width within the 16-bit log
# encoding's 0.034 %, also downsampled (block means) when the file would exceed
# --max-mb; and the page works in headless Chromium: opened as file://...#selftest, its
# own self-test moves the time slider and checks that the frame canvas changed, changes
# the exposure, clicks the brightest pixel and checks the profile plot, presses play,
# and writes PASS or FAIL into <pre id="selftest">, which this test reads back with
# --dump-dom. PTPB_VIEWER_SCREENSHOT=FILE.png also saves a screenshot of the page.
# Usage (from the source root): bash tests/test_viewer.sh BUILD/ptpb
. "$(dirname "$0")/lib.sh" test_viewer "$@"

cat >"$tmp/scene.json" <<'JSON'
{"bsdfs": [{"name": "w", "type": "lambert", "albedo": [0.7, 0.5, 0.3]}],
 "primitives": [{"type": "quad", "bsdf": "w", "transform": {"scale": 4}},
                {"type": "point", "position": [0, 1, 0], "emission": 1}],
 "camera": {"type": "pinhole", "resolution": [16, 12], "fov": 90,
            "transform": {"position": [0, 2, 0.1], "look_at": [0, 0, 0], "up": [0, 0, -1]}},
 "integrator": {"type": "transient_path_tracer", "max_bounces": 1},
 "renderer": {"spp": 4},
 "transient": {"t_min": 8, "t_max": 24, "bins": 16}}
JSON
expect_rc 0 render "$tmp/scene.json" -o "$tmp/r" --quiet --no-progress
expect_rc 0 view "$tmp/r"
page=$tmp/r/view.html
[ -s "$page" ] && ok || fail "no $page"
[ -z "$(find "$tmp" -name '*.tmp-*')" ] && ok || fail "temporary files left: $(find "$tmp" -name '*.tmp-*')"
expect_rc 0 view "$tmp/r" -o "$tmp/small.html" --max-mb 0.04
mkdir "$tmp/nosteady"
cp "$tmp/r/meta.json" "$tmp/r/transient.npy" "$tmp/nosteady/"
expect_rc 0 view "$tmp/nosteady"
expect_rc 2 view "$tmp/r" --max-mb 0
expect_rc 2 view "$tmp/r" "$tmp/r"

# Self-contained: nothing fetched from anywhere.
if grep -Eiq '(src|href)=["'"'"']?(https?:|//)|<link|@import|https?://' "$page"; then
    fail "view.html refers to external resources: $(grep -Eio '(src|href)=.{0,40}|<link.{0,40}|https?://.{0,40}' "$page" | head -3)"
else
    ok
fi

# The embedded data decode to the cube.
$py - "$tmp/r" "$page" "$tmp/small.html" <<'PY' && ok || fail "embedded cube does not decode to transient.npy / bin width"
import base64, json, re, sys
import numpy as np
d = sys.argv[1]
cube = np.load(d + "/transient.npy").astype(np.float64)  # (H, W, T, 3)
width = json.load(open(d + "/meta.json"))["time"]["bin_width_ns"]

def decoded(path):
    html = open(path).read()
    meta = json.loads(re.search(r'<script id="meta" type="application/json">(.*?)</script>', html, re.S).group(1))
    raw = base64.b64decode(re.search(r'<script id="cube" type="application/octet-stream">(.*?)</script>', html, re.S).group(1))
    code = np.frombuffer(raw, dtype="<u2").astype(np.float64)
    v = np.where(code > 0, meta["max"] * 2.0 ** (((code - 1) / 65534 - 1) * meta["stops"]), 0.0)
    return meta, v.reshape(meta["bins"], meta["height"], meta["width"], 3)

def close(got, want, meta):
    floor = meta["max"] * 2.0 ** -meta["stops"]
    assert ((got > 0) == (want > floor)).all(), "zero pattern differs"
    big = want > 1e-6 * meta["max"]
    rel = np.abs(got[big] - want[big]) / want[big]
    assert rel.max() < 4e-4, rel.max()

meta, v = decoded(sys.argv[2])
assert meta["downsample"] == 1 and (meta["width"], meta["height"]) == (16, 12), meta
want = cube.transpose(2, 0, 1, 3) / width  # (T, H, W, 3)
assert want.max() > 0
close(v, want, meta)
assert abs(meta["t_min_ns"] - 8) < 1e-12 and abs(meta["bin_width_ns"] - width) < 1e-12

meta, v = decoded(sys.argv[3])  # --max-mb 0.04: downsampled 2 x 2
f = meta["downsample"]
assert f == 2 and (meta["width"], meta["height"]) == (8, 6), meta
blocks = want.reshape(16, 6, 2, 8, 2, 3).mean(axis=(2, 4))
close(v, blocks, meta)
PY
grep -q 'steadypng' "$page" && ok || fail "steady.png is not embedded"

# In the browser
chromium=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$chromium" ]; then
    echo "SKIP: chromium not installed (tools/deps.sh installs it): browser checks skipped"
else
    browse() { # browse URL ARGS...: headless Chromium, as root too
        local url=$1
        shift
        timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
            --disable-background-networking --disable-component-update --disable-sync --disable-dev-shm-usage \
            --user-data-dir="$(mktemp -d "$tmp/chrome.XXXXXX")" --virtual-time-budget=5000 "$@" "$url" \
            2>>"$tmp/chromium.log"
    }
    for html in "$page" "$tmp/small.html" "$tmp/nosteady/view.html"; do
        browse "file://$html#selftest" --dump-dom >"$tmp/dom.html"
        verdict=$(sed -n '/<pre id="selftest"/,/<\/pre>/{p;/<\/pre>/q}' "$tmp/dom.html")
        if printf '%s' "$verdict" | grep -q '<pre id="selftest"[^>]*>PASS'; then ok; else
            fail "self-test of $(basename "$html") did not pass: ${verdict:-no verdict in the DOM; $(tail -n 3 "$tmp/chromium.log")}"
        fi
        if printf '%s' "$verdict" | grep -q '^ok   frame canvas changed when the time slider moved'; then ok; else
            fail "the frame canvas did not change when the slider moved ($(basename "$html")): $verdict"
        fi
        printf '%s' "$verdict" | grep -q '^ok   click selected pixel' && ok || fail "click on the frame: $verdict"
        printf '%s' "$verdict" | grep -q '^ok   play advanced' && ok || fail "play button: $verdict"
        case $html in
        */small.html) grep -q 'Downsampled 2 x 2' "$tmp/dom.html" && ok || fail "the downsampled page does not say so" ;;
        */nosteady/*) grep -q 'sum of the bins' "$tmp/dom.html" && ok || fail "without steady.png: no note" ;;
        esac
    done
    shot=${PTPB_VIEWER_SCREENSHOT:-$tmp/shot.png}
    browse "file://$page#selftest" --window-size=1280,1000 --screenshot="$shot" >/dev/null
    [ -s "$shot" ] && ok || fail "no screenshot $shot"
fi

finish
