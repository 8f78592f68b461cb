/* test_hostile_files.c - the checks that stand between input files and their parsers
 * (issue 14; docs/hardening.md, "Meshes and fuzzing"): mesh_file.c before assimp (PLY
 * variants that must load with the right area, and cut or inconsistent ones that must
 * be refused with a message naming the file and none of its content), OBJ's "mtllib"
 * (no other file opened), the .npy reader (a shape larger than the file is refused
 * before anything is allocated for it) and the scene path policy (scene_path.c). */
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "core/vec.h"
#include "geometry/shape.h"
#include "ptpb.h"
#include "scene/scene_path.h"

static char dir[PATH_MAX];

static const char *path_of(const char *name)
{
    static char p[PATH_MAX + 64];
    snprintf(p, sizeof p, "%.*s/%s", PATH_MAX - 1, dir, name);
    return p;
}

static const char *write_bytes(const char *name, const void *data, size_t n)
{
    const char *p = path_of(name);
    FILE *f = fopen(p, "wb");
    CHECK(f != NULL);
    if (f) {
        CHECK(fwrite(data, 1, n, f) == n);
        fclose(f);
    }
    return p;
}

/* Load name (holding data) as a mesh; returns the status, the area in *area. */
static ptpb_status load(const char *name, const void *data, size_t n, double *area)
{
    const char *p = write_bytes(name, data, n);
    struct shape s;
    memset(&s, 0, sizeof s);
    s.type = SHAPE_MESH;
    s.xform = mat4_identity();
    ptpb_error_clear();
    ptpb_status st = shape_load_mesh(&s, p);
    *area = s.area;
    if (st == PTPB_OK)
        CHECK(s.n_tris > 0 && s.verts && s.tris);
    else
        CHECK(s.verts == NULL && s.tris == NULL && s.n_tris == 0);
    shape_fini(&s);
    return st;
}

static void expect_area(const char *name, const void *text, size_t n, double area)
{
    double a;
    ptpb_status st = load(name, text, n, &a);
    CHECK(st == PTPB_OK);
    if (st)
        fprintf(stderr, "  %s: %s\n", name, ptpb_error_message());
    else
        CHECK_NEAR(a, area, 1e-6 * area);
}

/* Refused, with a message naming the file, holding `why`, quoting nothing of the file
 * (every case holds the word SECRET). */
static void expect_refused(const char *name, const void *data, size_t n, const char *why)
{
    double a;
    CHECK(load(name, data, n, &a) == PTPB_ERR_SCENE);
    const char *msg = ptpb_error_message();
    CHECK(strstr(msg, path_of(name)) != NULL);
    CHECK(strstr(msg, why) != NULL);
    CHECK(strstr(msg, "SECRET") == NULL);
    if (!strstr(msg, why))
        fprintf(stderr, "  %s: expected '%s' in: %s\n", name, why, msg);
}

#define TEXT(s) s, sizeof s - 1

static const char tri_ascii[] = "ply\r\nformat ascii 1.0\r\ncomment SECRET\r\nelement vertex 3\r\n"
                                "property float x\r\nproperty float y\r\nproperty float z\r\n"
                                "element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n"
                                "0 0 0\r\n2 0 0\r\n0 2 0\r\n3 0 1 2"; /* CRLF, no last newline */

/* A big-endian binary PLY triangle with a double coordinate and a uint count list. */
static size_t tri_big_endian(unsigned char *buf)
{
    static const char h[] = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\n"
                            "property float y\nproperty float z\nelement face 1\n"
                            "property list uint uint vertex_index\nend_header\n";
    size_t n = sizeof h - 1;
    memcpy(buf, h, n);
    const double xs[3] = {0, 3, 0};
    const float ys[3] = {0, 0, 2};
    for (int i = 0; i < 3; i++) {
        uint64_t bx;
        uint32_t by, bz = 0;
        memcpy(&bx, &xs[i], 8);
        memcpy(&by, &ys[i], 4);
        for (int k = 7; k >= 0; k--)
            buf[n++] = (unsigned char)(bx >> (8 * k));
        for (int k = 3; k >= 0; k--)
            buf[n++] = (unsigned char)(by >> (8 * k));
        for (int k = 3; k >= 0; k--)
            buf[n++] = (unsigned char)(bz >> (8 * k));
    }
    const uint32_t face[4] = {3, 0, 1, 2};
    for (int j = 0; j < 4; j++)
        for (int k = 3; k >= 0; k--)
            buf[n++] = (unsigned char)(face[j] >> (8 * k));
    return n;
}

static void test_ply(void)
{
    expect_area("tri.ply", TEXT(tri_ascii), 2.0);
    char blank[sizeof tri_ascii + 2];
    const char *data = strstr(tri_ascii, "end_header\r\n") + 12;
    snprintf(blank, sizeof blank, "%.*s\r\n%s", (int)(data - tri_ascii), tri_ascii, data);
    expect_refused("blank.ply", blank, strlen(blank), "an empty line"); /* assimp: a face of no vertex */
    unsigned char be[512];
    size_t n = tri_big_endian(be);
    expect_area("be.ply", be, n, 3.0);
    expect_refused("be_cut.ply", be, n - 1, "PLY face 0");
    be[n - 1] = 3; /* index 3 of 3 vertices */
    expect_refused("be_index.ply", be, n, "a vertex index is outside");

    expect_refused("extra.ply", TEXT("ply\nformat ascii 1.0\ncomment SECRET\nelement vertex 3\nproperty float x\n"
                                     "property float y\nproperty float z\nelement face 1\n"
                                     "property list uchar int vertex_indices\nend_header\n"
                                     "0 0 0 SECRET\n1 0 0\n0 1 0\n3 0 1 2\n"),
                   "PLY vertex 0");
    expect_refused("hex.ply", TEXT("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                   "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                   "end_header\n0x1p3 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
                   "not a number");
    expect_refused("noprops.ply", TEXT("ply\nformat ascii 1.0\nelement SECRET 100000000\nelement vertex 3\n"
                                       "property float x\nend_header\n"),
                   "the element before has no property");
    expect_refused("strips.ply", TEXT("ply\nformat ascii 1.0\nelement tristrips 1\nend_header\n"), "tristrips");
    expect_refused("format.ply", TEXT("ply\nformat binary_SECRET 1.0\nend_header\n"), "PLY header line 2");
    expect_refused("nul.ply", TEXT("ply\nformat ascii 1.0\ncomment SECRET\nelem\0ent vertex 1\nend_header\n"), "NUL");
    expect_refused("empty.obj", "", 0, "an empty file");
}

static void test_obj(void)
{
    /* mtllib would make assimp open another file: the line is blanked */
    expect_area("mtl.obj", TEXT("mtllib /nonexistent/SECRET.mtl\nv 0 0 0\nv 4 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n"), 2.0);
    expect_area("neg.obj", TEXT("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf -3/1 -2/-1 -1/1\n"), 0.5);
    expect_refused("fwd.obj", TEXT("# SECRET\nv 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n"), "OBJ line 4");
    expect_refused("vt.obj", TEXT("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n"), "OBJ line 4");
    expect_refused("zero.obj", TEXT("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"), "OBJ line 4");
    expect_refused("nan.obj", TEXT("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "not finite");
    expect_refused("short.obj", TEXT("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n"), "fewer than 3 vertices");
    expect_refused("cont.obj", TEXT("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \\\n 3\n"), "line continuation");
    expect_refused("mesh.stl", TEXT("solid SECRET\n"), "not a PLY file");
}

static void test_npy(void)
{
    /* shape (2^20, 2^20, 3): 12 TB of floats in a file of 128 bytes */
    char npy[128];
    char hdr[] = "{'descr': '<f4', 'fortran_order': False, 'shape': (1048576, 1048576, 3), }";
    memset(npy, ' ', sizeof npy);
    memcpy(npy, "\x93NUMPY\x01\x00", 8);
    npy[8] = (char)(sizeof npy - 10);
    npy[9] = 0;
    memcpy(npy + 10, hdr, sizeof hdr - 1);
    npy[sizeof npy - 1] = '\n';
    const char *p = write_bytes("big.npy", npy, sizeof npy);
    float *data = (float *)1;
    int ndim;
    size_t shape[8];
    ptpb_error_clear();
    CHECK(ptpb_npy_read_f32(p, &data, &ndim, shape) == PTPB_ERR_IO);
    CHECK(data == NULL);
    CHECK(strstr(ptpb_error_message(), "truncated .npy data") != NULL);
    ptpb_error_clear();
    CHECK(ptpb_npy_read_f32(dir, &data, &ndim, shape) == PTPB_ERR_IO); /* a directory */
    CHECK(strstr(ptpb_error_message(), "not a regular file") != NULL);
    ptpb_error_clear();
}

static void test_paths(void)
{
    char out[64];
    CHECK(scene_path_resolve("scenes", "meshes/a.ply", 0, out, sizeof out) == NULL);
    CHECK(strcmp(out, "scenes/meshes/a.ply") == 0);
    CHECK(scene_path_resolve("", "a/../b.ply", 0, out, sizeof out) == NULL && strcmp(out, "a/../b.ply") == 0);
    CHECK(scene_path_resolve("scenes", "/etc/passwd", 0, out, sizeof out) != NULL);
    CHECK(scene_path_resolve("scenes", "../x.ply", 0, out, sizeof out) != NULL);
    CHECK(scene_path_resolve("scenes", "a/../../x.ply", 0, out, sizeof out) != NULL);
    CHECK(scene_path_resolve("scenes", "./a//..//../x.ply", 0, out, sizeof out) != NULL);
    CHECK(scene_path_resolve("scenes", "", 1, out, sizeof out) != NULL);
    CHECK(scene_path_resolve("scenes", "/etc/passwd", 1, out, sizeof out) == NULL && strcmp(out, "/etc/passwd") == 0);
    CHECK(scene_path_resolve("scenes", "../x.ply", 1, out, sizeof out) == NULL && strcmp(out, "scenes/../x.ply") == 0);
    char longname[100];
    memset(longname, 'a', sizeof longname - 1);
    longname[sizeof longname - 1] = 0;
    CHECK(scene_path_resolve("scenes", longname, 0, out, sizeof out) != NULL);
}

int main(void)
{
    snprintf(dir, sizeof dir, "%s/ptpb_test_hostile.XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    test_ply();
    test_obj();
    test_npy();
    test_paths();
    char cmd[PATH_MAX + 16];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return check_summary("test_hostile_files");
}
