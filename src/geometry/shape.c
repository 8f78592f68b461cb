/* shape.c - world-space data of the scene's primitives, triangle-mesh loading (assimp)
 * and uniform sampling of points by area.
 *
 * Quads and cubes are expanded into triangles: local vertices are transformed in double
 * and stored as float (the representation Embree intersects and lights sample). A
 * transform that mirrors (det of its 3x3 part < 0) would turn cross(v1 - v0, v2 - v0)
 * inwards, so the winding is then swapped: the geometric normal stays the transformed
 * front normal (the inverse-transpose direction of local +y for a quad, outwards for a
 * cube or mesh). Meshes keep the file's winding under the same rule. A sphere keeps its
 * centre (xform * origin) and radius (the largest column length of the 3x3 part, i.e.
 * Tungsten's "largest scale component"); it has no triangles.
 *
 * Sampling: a triangle is chosen by binary search in the normalised cumulative area
 * (tri_cdf) with u3, a point in it by the square-root warp of (u1, u2); a sphere point
 * by z = 1 - 2 u1, phi = 2 pi u2. Either way the density is 1 / area.
 *
 * Meshes: the file is read and checked by mesh_file.c (complete PLY header, every declared
 * value present, indices in range, finite vertices: assimp is not safe on such input),
 * then parsed by assimp from memory with aiProcess_ValidateDataStructure; the result is
 * checked again (indices against each mesh's vertex count, finite vertices, counts that
 * fit an int) before anything uses it. assimp's messages are shown without what they
 * quote from the file.
 *
 * Building or loading overwrites the triangle arrays without freeing them (so a shape
 * whose arrays were never set is fine); shape_fini frees them. On failure they are NULL.
 *
 * Invariants after a successful build or load: area > 0; triangle shapes have
 * n_tris > 0, every index < n_verts, tri_cdf[0] = 0, tri_cdf non-decreasing,
 * tri_cdf[n_tris] = 1; loaded meshes contain no zero-area triangle.
 */
#include "geometry/shape.h"

#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include "core/status.h"
#include "geometry/mesh_file.h"

static double det3(const mat4 *m)
{
    const double(*a)[4] = m->m;
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

static ptpb_status alloc_tris(struct shape *s, long n_verts, long n_tris)
{
    if (n_verts > INT_MAX / 3 || n_tris > INT_MAX / 3)
        return error_set(PTPB_ERR_SCENE, "%s: too many vertices or triangles", s->name);
    s->verts = malloc(sizeof *s->verts * 3 * (size_t)(n_verts ? n_verts : 1));
    s->tris = malloc(sizeof *s->tris * 3 * (size_t)(n_tris ? n_tris : 1));
    s->tri_cdf = malloc(sizeof *s->tri_cdf * (size_t)(n_tris + 1));
    if (!s->verts || !s->tris || !s->tri_cdf) {
        shape_fini(s);
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory for %ld triangles", s->name, n_tris);
    }
    s->n_verts = (int)n_verts;
    s->n_tris = (int)n_tris;
    return PTPB_OK;
}

static void set_vertex(struct shape *s, int i, vec3 local)
{
    vec3 w = mat4_point(&s->xform, local);
    s->verts[3 * i + 0] = (float)w.x;
    s->verts[3 * i + 1] = (float)w.y;
    s->verts[3 * i + 2] = (float)w.z;
}

static vec3 vertex(const struct shape *s, uint32_t i)
{
    const float *v = s->verts + 3 * (size_t)i;
    return v3(v[0], v[1], v[2]);
}

/* Unnormalised geometric normal of triangle t: |result| = 2 * area. */
static vec3 tri_cross(const struct shape *s, int t)
{
    const uint32_t *ix = s->tris + 3 * (size_t)t;
    vec3 p0 = vertex(s, ix[0]);
    return v3_cross(v3_sub(vertex(s, ix[1]), p0), v3_sub(vertex(s, ix[2]), p0));
}

static void flip_if_mirrored(struct shape *s)
{
    if (det3(&s->xform) >= 0)
        return;
    for (int t = 0; t < s->n_tris; t++) {
        uint32_t tmp = s->tris[3 * t + 1];
        s->tris[3 * t + 1] = s->tris[3 * t + 2];
        s->tris[3 * t + 2] = tmp;
    }
}

/* Area and normalised cumulative area of the triangles; fails on zero total area.
 * what names the shape in the message. */
static ptpb_status finish_tris(struct shape *s, const char *what)
{
    double sum = 0;
    s->tri_cdf[0] = 0;
    for (int t = 0; t < s->n_tris; t++) {
        sum += 0.5 * v3_length(tri_cross(s, t));
        s->tri_cdf[t + 1] = sum;
    }
    if (!(sum > 0) || !isfinite(sum)) {
        shape_fini(s);
        if (!isfinite(sum))
            return error_set(PTPB_ERR_SCENE, "%s: degenerate shape (its surface area is not finite: a vertex or the "
                             "transform holds a value too large)", what);
        return error_set(PTPB_ERR_SCENE, "%s: degenerate shape (surface area %g m^2)", what, sum);
    }
    for (int t = 1; t < s->n_tris; t++)
        s->tri_cdf[t] /= sum;
    s->tri_cdf[s->n_tris] = 1.0;
    s->area = sum;
    return PTPB_OK;
}

/* Unit square in the local xz plane; cross(v1 - v0, v2 - v0) = +y for both triangles. */
static ptpb_status build_quad(struct shape *s)
{
    static const double corner[4][2] = {{-0.5, -0.5}, {-0.5, 0.5}, {0.5, 0.5}, {0.5, -0.5}};
    static const uint32_t tris[6] = {0, 1, 2, 0, 2, 3};
    ptpb_status st = alloc_tris(s, 4, 2);
    if (st)
        return st;
    for (int i = 0; i < 4; i++)
        set_vertex(s, i, v3(corner[i][0], 0, corner[i][1]));
    memcpy(s->tris, tris, sizeof tris);
    flip_if_mirrored(s);
    return finish_tris(s, s->name);
}

/* [-0.5, 0.5]^3 with 8 shared corners (corner i has x, y, z = +0.5 where bits 0, 1, 2 of
 * i are set); each face is two triangles, counter-clockwise seen from outside. */
static ptpb_status build_cube(struct shape *s)
{
    static const uint32_t face[6][4] = {
        {1, 3, 7, 5}, {0, 4, 6, 2}, /* +x, -x */
        {2, 6, 7, 3}, {0, 1, 5, 4}, /* +y, -y */
        {4, 5, 7, 6}, {0, 2, 3, 1}, /* +z, -z */
    };
    ptpb_status st = alloc_tris(s, 8, 12);
    if (st)
        return st;
    for (int i = 0; i < 8; i++)
        set_vertex(s, i, v3(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5));
    for (int f = 0; f < 6; f++) {
        uint32_t *t = s->tris + 6 * f;
        t[0] = face[f][0], t[1] = face[f][1], t[2] = face[f][2];
        t[3] = face[f][0], t[4] = face[f][2], t[5] = face[f][3];
    }
    flip_if_mirrored(s);
    return finish_tris(s, s->name);
}

static ptpb_status build_sphere(struct shape *s)
{
    double r = 0;
    for (int j = 0; j < 3; j++)
        r = fmax(r, v3_length(v3(s->xform.m[0][j], s->xform.m[1][j], s->xform.m[2][j])));
    s->center = mat4_point(&s->xform, v3(0, 0, 0));
    s->radius = r;
    s->area = 4 * PTPB_PI * r * r;
    if (!(r > 0) || !isfinite(s->area))
        return error_set(PTPB_ERR_SCENE, "%s: degenerate sphere (radius %g)", s->name, r);
    return PTPB_OK;
}

static void clear_tris(struct shape *s)
{
    s->verts = NULL;
    s->tris = NULL;
    s->tri_cdf = NULL;
    s->n_verts = s->n_tris = 0;
    s->area = 0;
}

ptpb_status shape_build_analytic(struct shape *s)
{
    clear_tris(s);
    switch (s->type) {
    case SHAPE_QUAD:
        return build_quad(s);
    case SHAPE_CUBE:
        return build_cube(s);
    case SHAPE_SPHERE:
        return build_sphere(s);
    case SHAPE_MESH:
        break;
    }
    return error_set(PTPB_ERR_INTERNAL, "%s: a mesh is not an analytic shape", s->name);
}

/* Vertices and triangle faces (other faces, points and lines, are skipped) of all
 * meshes of the file; 0 when a mesh lacks its arrays or the counts do not fit. */
static int count_mesh(const struct aiScene *sc, long *n_verts, long *n_tris)
{
    *n_verts = *n_tris = 0;
    if (sc->mNumMeshes && !sc->mMeshes)
        return 0;
    for (unsigned m = 0; m < sc->mNumMeshes; m++) {
        const struct aiMesh *mesh = sc->mMeshes[m];
        if (!mesh || (mesh->mNumVertices && !mesh->mVertices) || (mesh->mNumFaces && !mesh->mFaces))
            return 0;
        *n_verts += mesh->mNumVertices;
        for (unsigned f = 0; f < mesh->mNumFaces; f++)
            *n_tris += mesh->mFaces[f].mNumIndices == 3 && mesh->mFaces[f].mIndices;
        if (*n_verts > INT_MAX / 3 || *n_tris > INT_MAX / 3)
            return 0;
    }
    return 1;
}

/* Copy the triangles and the world-space vertices; every index is checked against its
 * mesh's vertex count and every vertex must be finite (also after the transform). */
static ptpb_status copy_mesh(struct shape *s, const struct aiScene *sc, const char *path)
{
    int v = 0, t = 0;
    for (unsigned m = 0; m < sc->mNumMeshes; m++) {
        const struct aiMesh *mesh = sc->mMeshes[m];
        for (unsigned f = 0; f < mesh->mNumFaces; f++) {
            const struct aiFace *face = &mesh->mFaces[f];
            if (face->mNumIndices != 3 || !face->mIndices)
                continue;
            for (int k = 0; k < 3; k++) {
                if (face->mIndices[k] >= mesh->mNumVertices)
                    return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: vertex index out of range", path);
                s->tris[3 * t + k] = (uint32_t)v + face->mIndices[k];
            }
            t++;
        }
        for (unsigned i = 0; i < mesh->mNumVertices; i++, v++) {
            const struct aiVector3D *p = &mesh->mVertices[i];
            if (!isfinite(p->x) || !isfinite(p->y) || !isfinite(p->z))
                return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: vertex %d is not finite", path, v);
            set_vertex(s, v, v3(p->x, p->y, p->z));
            const float *w = s->verts + 3 * (size_t)v;
            if (!isfinite(w[0]) || !isfinite(w[1]) || !isfinite(w[2]))
                return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: vertex %d is out of float range after the "
                                                 "transform", path, v);
        }
    }
    return PTPB_OK;
}

/* Remove zero-area (and non-finite) triangles, keeping the order of the others. */
static void drop_degenerate(struct shape *s)
{
    int kept = 0;
    for (int t = 0; t < s->n_tris; t++) {
        double a2 = v3_length2(tri_cross(s, t));
        if (!(a2 > 0) || !isfinite(a2))
            continue;
        memmove(s->tris + 3 * kept, s->tris + 3 * t, 3 * sizeof *s->tris);
        kept++;
    }
    s->n_tris = kept;
}

/* assimp's message without what it may quote from the file: printable ASCII only, quoted
 * spans ('...', "...", <...>) left out, at most 100 characters. */
static void sanitize_message(const char *in, char *out, size_t size)
{
    size_t n = 0;
    char close = 0;
    for (; in && *in && n + 4 < size && n < 100; in++) {
        char ch = *in;
        if (close) {
            if (ch == close) {
                close = 0;
                memcpy(out + n, "...", 3);
                n += 3;
            }
            continue;
        }
        if (ch == '\'' || ch == '"' || ch == '<') {
            close = ch == '<' ? '>' : ch;
            continue;
        }
        out[n++] = ch >= 0x20 && ch < 0x7f ? ch : '?';
    }
    out[n] = 0;
    if (n == 0)
        snprintf(out, size, "assimp gave no reason");
}

static ptpb_status import_mesh(struct shape *s, const struct mesh_file *mf, const char *path)
{
    const unsigned flags = aiProcess_ValidateDataStructure | aiProcess_Triangulate |
                           aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices;
    const struct aiScene *sc =
        aiImportFileFromMemory(mf->data, (unsigned)mf->size, flags, mf->format == MESH_PLY ? "ply" : "obj");
    if (!sc) {
        char why[128];
        sanitize_message(aiGetErrorString(), why, sizeof why);
        return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: %s", path, why);
    }
    long n_verts, n_tris;
    ptpb_status st = PTPB_OK;
    if (!count_mesh(sc, &n_verts, &n_tris))
        st = error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: too many vertices or triangles, or missing arrays",
                       path);
    if (!st)
        st = alloc_tris(s, n_verts, n_tris);
    if (!st)
        st = copy_mesh(s, sc, path);
    aiReleaseImport(sc);
    return st;
}

ptpb_status shape_load_mesh(struct shape *s, const char *path)
{
    clear_tris(s);
    struct mesh_file mf;
    ptpb_status st = mesh_file_read(path, &mf);
    if (st)
        return st;
    st = import_mesh(s, &mf, path);
    mesh_file_fini(&mf);
    if (st) {
        shape_fini(s);
        return st;
    }
    drop_degenerate(s);
    if (s->n_tris == 0) {
        shape_fini(s);
        return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: no triangle of non-zero area", path);
    }
    flip_if_mirrored(s);
    return finish_tris(s, path);
}

void shape_fini(struct shape *s)
{
    free(s->verts);
    free(s->tris);
    free(s->tri_cdf);
    clear_tris(s);
}

/* Smallest t with tri_cdf[t + 1] > u, for u in [0, 1): never a zero-area triangle. */
static int pick_triangle(const struct shape *s, double u)
{
    int lo = 0, hi = s->n_tris - 1;
    while (lo < hi) {
        int mid = lo + (hi - lo) / 2;
        if (s->tri_cdf[mid + 1] > u)
            hi = mid;
        else
            lo = mid + 1;
    }
    return lo;
}

static void sample_sphere(const struct shape *s, double u1, double u2, vec3 *p, vec3 *n)
{
    double z = 1 - 2 * u1;
    double rxy = sqrt(fmax(0.0, 1 - z * z));
    double phi = 2 * PTPB_PI * u2;
    *n = v3(rxy * cos(phi), rxy * sin(phi), z);
    *p = v3_madd(s->center, *n, s->radius);
}

static void sample_triangles(const struct shape *s, double u1, double u2, double u3, vec3 *p, vec3 *n)
{
    int t = pick_triangle(s, fmin(u3, 0x1.fffffffffffffp-1));
    const uint32_t *ix = s->tris + 3 * (size_t)t;
    vec3 p0 = vertex(s, ix[0]), p1 = vertex(s, ix[1]), p2 = vertex(s, ix[2]);
    double su = sqrt(u1);
    double b0 = 1 - su, b1 = u2 * su;
    *p = v3_add(v3_add(v3_scale(p0, b0), v3_scale(p1, b1)), v3_scale(p2, 1 - b0 - b1));
    *n = v3_normalize(v3_cross(v3_sub(p1, p0), v3_sub(p2, p0)));
}

void shape_sample_point(const struct shape *s, double u1, double u2, double u3, vec3 *p, vec3 *n,
                        double *pdf_area)
{
    if (s->n_tris > 0)
        sample_triangles(s, u1, u2, u3, p, n);
    else
        sample_sphere(s, u1, u2, p, n);
    *pdf_area = 1.0 / s->area;
}
