#!/usr/bin/env bash
# test_bad_meshes.sh - hostile mesh files and the path policy (issue 14, rows 4 and 5;
# docs/hardening.md, "Meshes and fuzzing"; docs/scene-format.md, "File paths").
# Each bad mesh of tests/scenes/bad/meshes/ (used by tests/scenes/bad/mesh_*.json) is
# refused by `ptpb info` within 20 s (a PLY cut in its header used to hang assimp), with
# exit 2, no crash (a cut binary PLY or a face index of 2e9 used to crash assimp's
# post-processing), one line naming the scene file, the key primitives[0].file, the mesh
# and what is wrong, and nothing of the file's content (each holds MARKER_CONTENT_7f3a).
# Then: absolute paths, ".." out of the scene's directory and symbolic links that lead
# out are refused unless --allow-outside; a FIFO or /dev/zero is not read.
# Usage (from the source root): bash tests/test_bad_meshes.sh BUILD/ptpb
. "$(dirname "$0")/lib.sh" test_bad_meshes "$@"

bad=tests/scenes/bad

# run_t ARGS...: run with a 20 s limit (rc 124 = it hung).
run_t() {
    timeout 20 "$ptpb" "$@" >"$tmp/run.stdout" 2>"$tmp/run.stderr" </dev/null
    rc=$?
    err=$(cat "$tmp/run.stderr")
}

# refused WHAT TEXT...: the last run exited 2 with one line holding every TEXT.
refused() {
    local what=$1
    shift
    case $rc in
    124) fail "$what: hung (killed after 20 s)" ;;
    2) ok ;;
    *) fail "$what: exit code $rc, expected 2; stderr: $err" ;;
    esac
    case $err in *Sanitizer* | *Segmentation* | *"core dumped"* | *Aborted* | *ai_assert*)
        fail "$what: crash report: $err" ;; esac
    local lines
    lines=$(printf '%s\n' "$err" | grep -c .)
    if [ "$lines" = 1 ]; then ok; else fail "$what: $lines lines on stderr, expected one: $err"; fi
    for text in "$@"; do
        contains "$text" "$err" "$what"
    done
}

# expect_mesh NAME TEXT...: the scene mesh_NAME.json is refused with TEXT in the message.
expect_mesh() {
    local name=$1 scene=$bad/mesh_$1.json
    shift
    run_t info "$scene"
    refused "$scene" "$scene: primitives[0].file: " "$bad/meshes/$name" "cannot load mesh" "$@"
    case $err in *MARKER_CONTENT_7f3a*) fail "$scene: the message quotes the file: $err" ;; *) ok ;; esac
}

expect_mesh cut_header "PLY header is not complete"
expect_mesh cut_vertex "declares more entries than the file's 20 bytes of data can hold"
expect_mesh cut_face "PLY face 1" "a list runs past the end of the data"
expect_mesh index_2e9 "PLY face 1" "a vertex index is outside [0, vertex count)"
expect_mesh count_too_big "declares more entries than the file's 100 bytes of data can hold"
expect_mesh nan_vertex "PLY vertex 0" "not finite"
expect_mesh empty_face "PLY face 0" "a face with fewer than 3 vertices"
expect_mesh bad_index "OBJ line 5" "an index that names no vertex"
expect_mesh not_a_mesh "not a PLY file" "OBJ and PLY"

# Every bad mesh of the directory has its scene above.
for m in "$bad"/meshes/*; do
    stem=$(basename "${m%.*}")
    if [ -e "$bad/mesh_$stem.json" ]; then ok; else fail "$m has no scene $bad/mesh_$stem.json"; fi
done

# ---- the path policy ------------------------------------------------------------------
mkdir -p "$tmp/scene/meshes" "$tmp/elsewhere"
tri='v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n'
printf "$tri" >"$tmp/scene/meshes/tri.obj"
printf "$tri" >"$tmp/elsewhere/tri.obj"
ln -s "$tmp/elsewhere/tri.obj" "$tmp/scene/meshes/link.obj"
ln -s tri.obj "$tmp/scene/meshes/inside_link.obj"
mkfifo "$tmp/scene/meshes/fifo.obj"
# scene FILE: a scene in $tmp/scene naming the mesh FILE
scene() {
    printf '{"primitives": [{"type": "mesh", "file": "%s"}, {"type": "point", "position": [0, 1, 0], "power": 1}],
 "camera": {"resolution": 8}}\n' "$1" >"$tmp/scene/s.json"
}
loads() {
    if [ "$rc" = 0 ]; then ok; else fail "$1: exit code $rc, expected 0; stderr: $err"; fi
    contains "mesh, 1 triangles" "$(cat "$tmp/run.stdout")" "$1"
}

for f in meshes/tri.obj ./meshes/../meshes/tri.obj meshes/inside_link.obj; do
    scene "$f"; run_t info "$tmp/scene/s.json"; loads "relative $f"
done
scene "$tmp/elsewhere/tri.obj"
run_t info "$tmp/scene/s.json"
refused "absolute path" "primitives[0].file" "an absolute path" "--allow-outside"
run_t info --allow-outside "$tmp/scene/s.json"; loads "absolute path with --allow-outside"
scene "../elsewhere/tri.obj"
run_t info "$tmp/scene/s.json"
refused "path with .." "primitives[0].file" "leaves the scene's directory" "--allow-outside"
run_t render "$tmp/scene/s.json" -o "$tmp/out" -q
refused "render, path with .." "primitives[0].file" "leaves the scene's directory"
run_t info --allow-outside "$tmp/scene/s.json"; loads "path with .. and --allow-outside"
scene "meshes/link.obj"
run_t info "$tmp/scene/s.json"
refused "symbolic link out" "primitives[0].file" "through a symbolic link" "--allow-outside"
run_t info --allow-outside "$tmp/scene/s.json"; loads "symbolic link out with --allow-outside"
scene "meshes/fifo.obj"
run_t info "$tmp/scene/s.json"
refused "FIFO" "primitives[0].file" "not a regular file"
scene "/dev/zero"
run_t info --allow-outside "$tmp/scene/s.json"
refused "/dev/zero" "primitives[0].file" "/dev/zero: cannot load mesh: not a regular file"

finish
