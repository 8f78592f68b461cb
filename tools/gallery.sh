#!/bin/sh
# Re-creates the README gallery (docs/gallery/) with ptpb's own commands.
#   tools/gallery.sh            render every scene at its preview preset, then convert
#   RENDER=0 tools/gallery.sh   only redo the conversions from existing renders
#   FULL=1 tools/gallery.sh     render the full presets instead, into docs/gallery/full/
#                               (about 75 CPU minutes, 40 min on 2 free cores; beside other
#                               work run it as `chrt -i 0 ...`: the times printed are CPU
#                               seconds as well as wall seconds); KEEP="soccer juice" keeps
#                               those renders from an earlier run
# Renders go to $GALLERY_TMP (default /tmp/gallery/NAME). Each render's wall time is
# printed. ffmpeg is used only to turn ptpb video's MP4 into a small animated WebP and to put
# four of ptpb render's frame PNGs side by side.
set -eu
cd "$(dirname "$0")/.."
PTPB=${PTPB:-build/ptpb}
TMP=${GALLERY_TMP:-/tmp/gallery}
OUTD=docs/gallery
RENDER=${RENDER:-1}
STREAK_ROW=${STREAK_ROW:-80}
THREADS=${THREADS:-2}
mkdir -p "$TMP" "$OUTD"
echo "load before the renders: $(cut -d" " -f1-3 /proc/loadavg) on $(nproc) cores, --threads $THREADS"

# render NAME DIR ARGS...: ptpb render scenes/NAME.json -o DIR ARGS, timed (wall and CPU
# seconds, the CPU ones user + system of all threads)
render() {
    name=$1; dir=$2; shift 2
    [ "$RENDER" = 1 ] || return 0
    case " ${KEEP:-} " in *" $(basename "$dir") "*) return 0 ;; esac # KEEP="a b": keep those renders
    rm -rf "$dir"
    /usr/bin/time -f '%e %U %S' -o "$dir.time" \
        "$PTPB" render "scenes/$name.json" -o "$dir" --threads "$THREADS" "$@" >"$dir.log" 2>&1 ||
        { cat "$dir.log"; exit 1; }
    read -r wall user sys <"$dir.time"
    printf 'render %-28s %7.1f s wall %7.1f s CPU   (%s)\n' "$(basename "$dir")" \
        "$wall" "$(echo "$user + $sys" | bc)" "$*"
}

# anim MP4 OUT.webp WIDTH FPS QUALITY: a small looping animated WebP of ptpb video's
# MP4 (GitHub shows animated WebP in READMEs; a GIF of these noisy frames is 2-5x larger)
anim() {
    ffmpeg -v error -y -i "$1" -vf "fps=$4,scale=$3:-1:flags=lanczos" \
        -c:v libwebp -lossless 0 -q:v "$5" -compression_level 6 -loop 0 "$2"
}

# strip DIR OUT.png B1 B2 B3 B4 [WIDTH]: four frame PNGs of ptpb render side by side, each
# scaled to WIDTH pixels if given
strip() {
    d=$1; o=$2; w=${7:-}; shift 2
    set -- "$d/frames/frame_$(printf %04d "$1").png" "$d/frames/frame_$(printf %04d "$2").png" \
           "$d/frames/frame_$(printf %04d "$3").png" "$d/frames/frame_$(printf %04d "$4").png"
    f="[0][1][2][3]hstack=inputs=4"
    [ -z "$w" ] || f="[0]scale=$w:-1[a];[1]scale=$w:-1[b];[2]scale=$w:-1[c];[3]scale=$w:-1[d];[a][b][c][d]hstack=inputs=4"
    ffmpeg -v error -y -i "$1" -i "$2" -i "$3" -i "$4" -filter_complex "$f" -frames:v 1 "$o"
}

# ---- FULL=1: each scene at its full preset (the scene file as it is; cornell_fog at 512^2),
# steady image and four frames (scaled to 256 px a frame) into docs/gallery/full ----
if [ "${FULL:-0}" = 1 ]; then
    F=$TMP/full; FD=$OUTD/full
    mkdir -p "$F" "$FD"
    render cornell_fog     "$F/cornell_fog"     --set 'camera.resolution=[512,512]' --set integrator.iterations=128
    render cornell_spheres "$F/cornell_spheres" --set integrator.iterations=64
    render mirrors         "$F/mirrors"         --set integrator.iterations=48 --exposure 1.5
    render pumpkin         "$F/pumpkin"         --set integrator.iterations=48 --exposure 2
    render soccer          "$F/soccer"
    render juice           "$F/juice"           --set integrator.iterations=64
    full() {
        cp "$F/$1/steady.png" "$FD/${1}_steady.png"
        strip "$F/$1" "$FD/${1}_frames.png" "$2" "$3" "$4" "$5" 256
    }
    full cornell_fog      6 12 22 31
    full cornell_spheres 32 38 42 50
    full mirrors         12 16 20 28
    full pumpkin          0  4 12 25
    full soccer           3  8 13 18
    full juice            4  6  8 12
    ls -l "$FD"
    exit 0
fi

# ---- renders: each scene at its preview preset (scenes/README.md) ----
render cornell_fog      "$TMP/cornell_fog"
render cornell_spheres  "$TMP/cornell_spheres"  --set 'camera.resolution=[128,128]' --set integrator.iterations=4
render cornell_spheres  "$TMP/cornell_spheres_unwarped" --set 'camera.resolution=[128,128]' --set integrator.iterations=4 --set transient.unwarp=true
render mirrors          "$TMP/mirrors"          --set 'camera.resolution=[160,120]' --set integrator.iterations=6 --exposure 1.5
render pumpkin          "$TMP/pumpkin"          --set 'camera.resolution=[160,120]' --set integrator.iterations=6 --exposure 2
render soccer           "$TMP/soccer"           --set 'camera.resolution=[240,180]' --set integrator.iterations=16 --set integrator.photons_per_iteration=50000
render juice            "$TMP/juice"            --set 'camera.resolution=[160,120]' --set integrator.iterations=8 --set integrator.photons_per_iteration=400000
render smoke_plume      "$TMP/smoke_plume"      --set 'camera.resolution=[96,120]' --exposure 1.5
render nlos_fog         "$TMP/nlos_fog"
render nlos_fog         "$TMP/nlos_clear"       --set 'media[0].density=0'

# ---- conversions into docs/gallery ----
# still NAME B1 B2 B3 B4: steady image and a strip of four frames (bin numbers)
still() {
    cp "$TMP/$1/steady.png" "$OUTD/$1_steady.png"
    strip "$TMP/$1" "$OUTD/$1_frames.png" "$2" "$3" "$4" "$5"
}
# movie NAME WIDTH FPS QUALITY [ptpb video options]: the animated preview
movie() {
    name=$1; w=$2; fps=$3; q=$4; shift 4
    "$PTPB" video "$TMP/$name" --fps "$fps" "$@" -o "$TMP/$name.mp4" >/dev/null
    anim "$TMP/$name.mp4" "$OUTD/$name.webp" "$w" "$fps" "$q"
}

still cornell_fog       6 12 22 31
still cornell_spheres  32 38 42 50
still mirrors          12 16 20 28
still pumpkin           0  4 12 25
still soccer            3  8 13 18
still juice             4  6  8 12
still smoke_plume       3  7 12 20

movie cornell_fog      192 12 50
movie cornell_spheres  192 12 50
movie mirrors          240 12 40 --exposure 1.5
movie pumpkin          240 12 50 --exposure 2
movie soccer           240 12 50
movie juice            240 12 50
movie smoke_plume      160 12 50 --exposure 1.5

# cornell_spheres: warped vs unwarped side by side, and a streak image (x-t) of one row
"$PTPB" video "$TMP/cornell_spheres" --side-by-side "$TMP/cornell_spheres_unwarped" \
    --labels warped,unwarped --fps 12 -o "$TMP/cornell_spheres_sbs.mp4" >/dev/null
anim "$TMP/cornell_spheres_sbs.mp4" "$OUTD/cornell_spheres_warped_unwarped.webp" 320 12 35
"$PTPB" streak "$TMP/cornell_spheres" --row $STREAK_ROW -o "$OUTD/cornell_spheres_streak.png" >/dev/null

# nlos_fog (docs/nlos.md): per capture, the streak image of sensor row 16 (x across, time
# down) and ptpb backproject's maximum-intensity projection; without and with fog
nlos() {
    "$PTPB" streak "$TMP/$1" --row 16 -o "$TMP/$1_streak.png" >/dev/null
    t0=$(date +%s.%N)
    "$PTPB" backproject "$TMP/$1" --bounds -0.6,-0.6,0.3,0.6,0.6,1.3 --voxel 0.02 >"$TMP/$1_bp.txt"
    t1=$(date +%s.%N)
    printf 'backproject %-23s %6.1f s   (%s)\n' "$1" "$(echo "$t1 - $t0" | bc)" "$(tail -1 "$TMP/$1_bp.txt")"
    ffmpeg -v error -y -i "$TMP/$1/backprojection_mip.png" -vf scale=240:240:flags=neighbor "$TMP/$1_mip.png"
}
nlos nlos_clear
nlos nlos_fog
ffmpeg -v error -y -i "$TMP/nlos_clear_streak.png" -i "$TMP/nlos_fog_streak.png" -filter_complex hstack \
    -frames:v 1 "$OUTD/nlos_captures.png"
ffmpeg -v error -y -i "$TMP/nlos_clear_mip.png" -i "$TMP/nlos_fog_mip.png" -filter_complex hstack \
    -frames:v 1 "$OUTD/nlos_reconstructions.png"

ls -l "$OUTD"
du -sh "$OUTD"
