/* fuzz_mesh.c - libFuzzer target: loading a triangle mesh (OBJ or PLY, checked by
 * mesh_file.c, parsed by assimp). Input: one byte whose lowest bit picks the file name
 * (0: mesh.ply, 1: mesh.obj), then the file. A loaded mesh must hold the invariants of
 * shape.c (indices < n_verts, finite vertices, area > 0, a CDF from 0 to 1) and sample
 * points; a failure must leave one message. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_util.h"
#include "geometry/shape.h"

static void check(int ok, const char *what)
{
    if (!ok) {
        fprintf(stderr, "fuzz_mesh: invariant broken: %s\n", what);
        abort();
    }
}

static void check_shape(const struct shape *s)
{
    check(s->n_tris > 0 && s->n_verts > 0 && s->area > 0 && isfinite(s->area), "counts and area");
    for (int i = 0; i < 3 * s->n_verts; i++)
        check(isfinite(s->verts[i]), "finite vertices");
    for (int i = 0; i < 3 * s->n_tris; i++)
        check(s->tris[i] < (uint32_t)s->n_verts, "indices < n_verts");
    check(s->tri_cdf[0] == 0 && s->tri_cdf[s->n_tris] == 1, "CDF ends");
    for (int t = 0; t < s->n_tris; t++)
        check(s->tri_cdf[t] <= s->tri_cdf[t + 1], "CDF non-decreasing");
    for (int k = 0; k < 4; k++) {
        vec3 p, n;
        double pdf;
        shape_sample_point(s, (k + 0.5) / 4, 0.37, k / 4.0, &p, &n, &pdf);
        check(isfinite(p.x) && isfinite(p.y) && isfinite(p.z) && pdf > 0, "sampled point");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    char path[PATH_MAX];
    fuzz_write_file(data[0] & 1 ? "mesh.obj" : "mesh.ply", data + 1, size - 1, path);
    struct shape s;
    memset(&s, 0, sizeof s);
    s.type = SHAPE_MESH;
    s.xform = mat4_identity();
    ptpb_error_clear();
    if (shape_load_mesh(&s, path) == PTPB_OK)
        check_shape(&s);
    else
        fuzz_check_message(ptpb_error_message());
    ptpb_error_clear();
    shape_fini(&s);
    return 0;
}
