/* test_geometry.c - shapes and the Embree bridge: hit distances and normals of quads,
 * spheres, cubes and loaded meshes (OBJ, PLY) against closed-form values; mesh areas;
 * mesh errors naming the path; uniformity and pdf of area sampling (means within five
 * standard errors); watertightness of closed shapes (rays from inside aimed at seams
 * leave exactly once); the same answers from many OpenMP threads. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "check.h"
#include "core/status.h"
#include "geometry/geometry.h"
#include "geometry/shape.h"

/* ---- helpers ---------------------------------------------------------------------- */

static uint64_t rng_state = 0x853c49e6748fea9bULL;

static double rnd(void)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return (double)(z >> 11) * 0x1.0p-53;
}

static vec3 rnd_dir(void)
{
    double z = 1 - 2 * rnd(), phi = 2 * PTPB_PI * rnd();
    double r = sqrt(fmax(0.0, 1 - z * z));
    return v3(r * cos(phi), r * sin(phi), z);
}

static mat4 translate(double x, double y, double z)
{
    mat4 m = mat4_identity();
    m.m[0][3] = x, m.m[1][3] = y, m.m[2][3] = z;
    return m;
}

static mat4 scale(double x, double y, double z)
{
    mat4 m = mat4_identity();
    m.m[0][0] = x, m.m[1][1] = y, m.m[2][2] = z;
    return m;
}

/* Rotation by deg degrees about axis 0 (x), 1 (y) or 2 (z). */
static mat4 rotate(int axis, double deg)
{
    double a = deg * PTPB_PI / 180, c = cos(a), s = sin(a);
    int i = (axis + 1) % 3, j = (axis + 2) % 3;
    mat4 m = mat4_identity();
    m.m[i][i] = c, m.m[i][j] = -s, m.m[j][i] = s, m.m[j][j] = c;
    return m;
}

static mat4 compose3(mat4 a, mat4 b, mat4 c) { return mat4_mul(a, mat4_mul(b, c)); }

static struct shape make_shape(enum shape_type type, mat4 xform)
{
    struct shape s;
    memset(&s, 0, sizeof s);
    s.type = type;
    s.xform = xform;
    s.light = -1;
    snprintf(s.name, sizeof s.name, "shape%d", (int)type);
    ptpb_status st = shape_build_analytic(&s);
    CHECK(st == PTPB_OK);
    if (st)
        fprintf(stderr, "  %s\n", ptpb_error_message());
    return s;
}

static struct geometry *make_geometry(const struct shape *shapes, int n)
{
    struct geometry *g = NULL;
    ptpb_status st = geometry_create(shapes, n, &g);
    CHECK(st == PTPB_OK && g != NULL);
    if (st)
        fprintf(stderr, "  %s\n", ptpb_error_message());
    return g;
}

#define CHECK_VEC(a, b, tol)           \
    do {                               \
        vec3 va_ = (a), vb_ = (b);     \
        CHECK_NEAR(va_.x, vb_.x, tol); \
        CHECK_NEAR(va_.y, vb_.y, tol); \
        CHECK_NEAR(va_.z, vb_.z, tol); \
    } while (0)

/* Trace and check t, normal and shape of a hit expected to exist. */
static void expect_hit(const struct geometry *g, vec3 o, vec3 d, double tmin, double tmax, double t, vec3 n,
                       int shape, double tol)
{
    struct hit h;
    memset(&h, 0, sizeof h);
    int hit = geometry_intersect(g, o, d, tmin, tmax, &h);
    CHECK(hit);
    if (!hit) {
        fprintf(stderr, "  missed: o (%g %g %g) d (%g %g %g)\n", o.x, o.y, o.z, d.x, d.y, d.z);
        return;
    }
    CHECK_NEAR(h.t, t, tol);
    CHECK_VEC(h.p, v3_madd(o, d, h.t), 1e-12 * (1 + h.t));
    CHECK_VEC(h.n, n, tol);
    CHECK_NEAR(v3_length(h.n), 1.0, 1e-12);
    CHECK(h.shape == shape);
}

static void expect_miss(const struct geometry *g, vec3 o, vec3 d, double tmin, double tmax)
{
    struct hit h;
    CHECK(!geometry_intersect(g, o, d, tmin, tmax, &h));
}

static const char *temp_dir(void)
{
    const char *d = getenv("TMPDIR");
    return d && *d ? d : "/tmp";
}

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    CHECK(f != NULL);
    if (!f)
        return;
    fputs(text, f);
    fclose(f);
}

static int sample_count(int full) { return check_quick() ? full / 10 : full; }

static double wall_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* ---- quads ------------------------------------------------------------------------ */

static void test_quad_unit(void)
{
    struct shape s = make_shape(SHAPE_QUAD, mat4_identity());
    CHECK(s.n_verts == 4 && s.n_tris == 2);
    CHECK_NEAR(s.area, 1.0, 1e-15);
    CHECK(s.tri_cdf[0] == 0 && s.tri_cdf[2] == 1.0);
    CHECK_NEAR(s.tri_cdf[1], 0.5, 1e-15);
    struct geometry *g = make_geometry(&s, 1);
    vec3 up = v3(0, 1, 0);
    expect_hit(g, v3(0.1, 1, 0.2), v3(0, -1, 0), 0, INFINITY, 1.0, up, 0, 1e-12);
    expect_hit(g, v3(0.1, -2, 0.2), v3(0, 1, 0), 0, INFINITY, 2.0, up, 0, 1e-12); /* back: not flipped */
    vec3 d = v3_normalize(v3(0.3, -1, 0.2));
    expect_hit(g, v3(0, 1, 0), d, 0, INFINITY, sqrt(1.13), up, 0, 1e-12);
    expect_miss(g, v3(0.6, 1, 0), v3(0, -1, 0), 0, INFINITY);
    expect_miss(g, v3(0.1, 1, 0.2), v3(0, -1, 0), 0, 0.999);
    expect_miss(g, v3(0.1, 1, 0.2), v3(0, -1, 0), 1.001, INFINITY);
    expect_miss(g, v3(0.1, 1, 0.2), v3(0, 1, 0), 0, INFINITY);
    geometry_destroy(g);
    shape_fini(&s);
    shape_fini(&s); /* twice is fine */
}

static void test_quad_transformed(void)
{
    /* x in [0, 2], y in [0.5, 3.5] (local z scaled by 3, rotated onto -y), z = 3, normal +z */
    struct shape s = make_shape(SHAPE_QUAD, compose3(translate(1, 2, 3), rotate(0, 90), scale(2, 1, 3)));
    CHECK_NEAR(s.area, 6.0, 1e-6);
    struct geometry *g = make_geometry(&s, 1);
    expect_hit(g, v3(1.5, 2.5, 10), v3(0, 0, -1), 0, INFINITY, 7.0, v3(0, 0, 1), 0, 1e-6);
    expect_hit(g, v3(0.1, 0.6, -1), v3(0, 0, 1), 0, INFINITY, 4.0, v3(0, 0, 1), 0, 1e-6);
    expect_miss(g, v3(1.5, 3.6, 10), v3(0, 0, -1), 0, INFINITY);
    expect_miss(g, v3(2.1, 2.5, 10), v3(0, 0, -1), 0, INFINITY);
    bbox b = geometry_bounds(g);
    CHECK_VEC(b.lo, v3(0, 0.5, 3), 1e-6);
    CHECK_VEC(b.hi, v3(2, 3.5, 3), 1e-6);
    geometry_destroy(g);
    shape_fini(&s);

    /* Mirrors: the normal is the inverse-transpose image of +y. */
    struct shape m[2] = {
        make_shape(SHAPE_QUAD, scale(-1, 1, 1)),
        make_shape(SHAPE_QUAD, compose3(translate(0, 0, 5), scale(1, -2, 1), mat4_identity()))};
    g = make_geometry(m, 2);
    expect_hit(g, v3(0.1, 1, 0.1), v3(0, -1, 0), 0, INFINITY, 1.0, v3(0, 1, 0), 0, 1e-12);
    expect_hit(g, v3(0.1, 1, 5.1), v3(0, -1, 0), 0, INFINITY, 1.0, v3(0, -1, 0), 1, 1e-12);
    vec3 p, n;
    double pdf;
    shape_sample_point(&m[0], 0.3, 0.6, 0.7, &p, &n, &pdf);
    CHECK_VEC(n, v3(0, 1, 0), 1e-12);
    shape_sample_point(&m[1], 0.3, 0.6, 0.2, &p, &n, &pdf);
    CHECK_VEC(n, v3(0, -1, 0), 1e-12);
    geometry_destroy(g);
    shape_fini(&m[0]);
    shape_fini(&m[1]);

    struct shape flat;
    memset(&flat, 0, sizeof flat);
    flat.type = SHAPE_QUAD;
    flat.xform = scale(0, 1, 1);
    ptpb_error_clear();
    CHECK(shape_build_analytic(&flat) != PTPB_OK);
    CHECK(flat.verts == NULL && flat.n_tris == 0);
    ptpb_error_clear();
}

/* ---- spheres ---------------------------------------------------------------------- */

static void test_sphere(void)
{
    struct shape s = make_shape(SHAPE_SPHERE, compose3(translate(1, 2, 3), scale(2, 2, 2), mat4_identity()));
    CHECK_NEAR(s.radius, 2.0, 1e-15);
    CHECK_VEC(s.center, v3(1, 2, 3), 1e-15);
    CHECK_NEAR(s.area, 16 * PTPB_PI, 1e-12);
    CHECK(s.n_tris == 0 && s.verts == NULL);
    struct shape ns = make_shape(SHAPE_SPHERE, compose3(rotate(1, 30), scale(1, 3, 2), mat4_identity()));
    CHECK_NEAR(ns.radius, 3.0, 1e-15);

    struct geometry *g = make_geometry(&s, 1);
    vec3 c = s.center, z = v3(0, 0, 1);
    expect_hit(g, v3_add(c, v3(0, 0, -10)), z, 0, INFINITY, 8.0, v3(0, 0, -1), 0, 1e-12);
    double t = 10 - sqrt(4 - 0.25);
    expect_hit(g, v3_add(c, v3(0.5, 0, -10)), z, 0, INFINITY, t, v3(0.25, 0, -sqrt(3.75) / 2), 0, 1e-9);
    vec3 d = v3_normalize(v3(1, 1, 1));
    expect_hit(g, c, d, 0, INFINITY, 2.0, d, 0, 1e-12);  /* from inside: outward normal */
    expect_hit(g, c, d, -5, INFINITY, 2.0, d, 0, 1e-12); /* negative tmin is 0: not behind */
    expect_hit(g, v3_add(c, v3(0.3, 0.1, 0)), z, 0, INFINITY, sqrt(3.9), v3(0.15, 0.05, sqrt(3.9) / 2), 0,
               1e-9);
    expect_miss(g, v3_add(c, v3(2.0001, 0, -10)), z, 0, INFINITY);
    expect_miss(g, v3_add(c, v3(0, 0, -10)), z, 0, 7.9);

    /* A ray leaving a surface point: tmin is respected after the double refinement. */
    vec3 p = v3_add(c, v3(0, 0, -2));
    expect_hit(g, p, z, 1e-9, INFINITY, 4.0, z, 0, 1e-12);
    expect_miss(g, p, v3(0, 0, -1), 1e-9, INFINITY);
    geometry_destroy(g);

    /* Precision far from the origin: a 1 mm sphere 1 km away. */
    struct shape far = make_shape(
        SHAPE_SPHERE, compose3(translate(1000.1, -500.3, 250.7), scale(1e-3, 1e-3, 1e-3), mat4_identity()));
    g = make_geometry(&far, 1);
    expect_hit(g, v3_add(far.center, v3(0, 0, -1)), z, 0, INFINITY, 1 - 1e-3, v3(0, 0, -1), 0, 1e-9);
    expect_hit(g, v3_add(far.center, v3(0, 0, -1e-4)), z, 0, INFINITY, 1.1e-3, z, 0, 1e-9);
    geometry_destroy(g);

    /* A large sphere from inside: the hit point lies on it to double precision. */
    struct shape big = make_shape(SHAPE_SPHERE, scale(1e4, 1e4, 1e4));
    g = make_geometry(&big, 1);
    for (int i = 0; i < 1000; i++) {
        vec3 o = v3(rnd() * 10, rnd() * 10, rnd() * 10), dir = rnd_dir();
        struct hit h;
        CHECK(geometry_intersect(g, o, dir, 0, INFINITY, &h));
        CHECK_NEAR(v3_length(h.p), 1e4, 1e-8);
        CHECK(v3_dot(h.n, dir) > 0);
    }
    geometry_destroy(g);
    shape_fini(&s);
    shape_fini(&ns);
    shape_fini(&far);
    shape_fini(&big);
}

/* ---- cubes ------------------------------------------------------------------------ */

static vec3 axis_vec(int axis, double sign)
{
    double a[3] = {0, 0, 0};
    a[axis] = sign;
    return v3(a[0], a[1], a[2]);
}

static void test_cube_axes(void)
{
    struct shape s = make_shape(SHAPE_CUBE, mat4_identity());
    CHECK(s.n_tris == 12);
    CHECK_NEAR(s.area, 6.0, 1e-15);
    struct geometry *g = make_geometry(&s, 1);
    for (int axis = 0; axis < 3; axis++)
        for (int k = 0; k < 2; k++) {
            vec3 n = axis_vec(axis, k ? 1 : -1);
            vec3 off = v3_scale(v3(0.1, 0.2, 0.3), 1.0);
            off = v3_sub(off, v3_scale(n, v3_dot(off, n))); /* in the face plane */
            expect_hit(g, v3_add(off, v3_scale(n, 5)), v3_neg(n), 0, INFINITY, 4.5, n, 0, 1e-12);
            vec3 o = v3(0.1, -0.2, 0.05);
            expect_hit(g, o, n, 0, INFINITY, 0.5 - v3_dot(o, n), n, 0, 1e-12); /* from inside */
        }
    geometry_destroy(g);
    shape_fini(&s);

    /* Rotated and scaled: 1 x 2 x 3, area 22; along the rotated x axis. */
    s = make_shape(SHAPE_CUBE, compose3(translate(0, 1, 0), rotate(1, 30), scale(1, 2, 3)));
    CHECK_NEAR(s.area, 22.0, 1e-5);
    g = make_geometry(&s, 1);
    vec3 ax = mat4_vector(&s.xform, v3(1, 0, 0));
    vec3 o = v3_add(v3(0, 1, 0), v3_scale(ax, 4));
    expect_hit(g, o, v3_neg(ax), 0, INFINITY, 3.5, ax, 0, 1e-6);
    expect_hit(g, v3(0, 1, 0), v3(0, 1, 0), 0, INFINITY, 1.0, v3(0, 1, 0), 0, 1e-6);
    geometry_destroy(g);
    shape_fini(&s);
}

/* ---- meshes ----------------------------------------------------------------------- */

static const char tetra_obj[] = "# unit tetrahedron, outward winding\n"
                                "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

/* Box [0,1] x [0,2] x [0,3] with quad faces (the loader triangulates). */
static const char box_ply[] = "ply\nformat ascii 1.0\nelement vertex 8\n"
                              "property float x\nproperty float y\nproperty float z\n"
                              "element face 6\nproperty list uchar int vertex_indices\nend_header\n"
                              "0 0 0\n1 0 0\n0 2 0\n1 2 0\n0 0 3\n1 0 3\n0 2 3\n1 2 3\n"
                              "4 1 3 7 5\n4 0 4 6 2\n4 2 6 7 3\n4 0 1 5 4\n4 4 5 7 6\n4 0 2 3 1\n";

static void mesh_path(char *buf, size_t n, const char *ext)
{
    snprintf(buf, n, "%s/ptpb_test_geometry_%ld.%s", temp_dir(), (long)getpid(), ext);
}

static struct shape load_mesh(const char *path, mat4 xform)
{
    struct shape s;
    memset(&s, 0, sizeof s);
    s.type = SHAPE_MESH;
    s.xform = xform;
    ptpb_status st = shape_load_mesh(&s, path);
    CHECK(st == PTPB_OK);
    if (st)
        fprintf(stderr, "  %s\n", ptpb_error_message());
    return s;
}

/* Every triangle's normal points away from the (convex) mesh's vertex centroid. */
static int outward_winding(const struct shape *s)
{
    vec3 c = v3(0, 0, 0);
    for (int i = 0; i < s->n_verts; i++)
        c = v3_add(c, v3(s->verts[3 * i], s->verts[3 * i + 1], s->verts[3 * i + 2]));
    c = v3_scale(c, 1.0 / s->n_verts);
    for (int t = 0; t < s->n_tris; t++) {
        vec3 p[3];
        for (int k = 0; k < 3; k++) {
            const float *v = s->verts + 3 * s->tris[3 * t + k];
            p[k] = v3(v[0], v[1], v[2]);
        }
        vec3 n = v3_cross(v3_sub(p[1], p[0]), v3_sub(p[2], p[0]));
        if (v3_dot(n, v3_sub(p[0], c)) <= 0)
            return 0;
    }
    return 1;
}

static void test_mesh_obj(void)
{
    char path[512];
    mesh_path(path, sizeof path, "obj");
    write_file(path, tetra_obj);
    struct shape s = load_mesh(path, mat4_mul(translate(1, 0, 0), scale(2, 2, 2)));
    CHECK(s.n_tris == 4);
    double area = 4 * (1.5 + sqrt(3) / 2);
    CHECK_NEAR(s.area, area, 1e-9 * area);
    CHECK(outward_winding(&s));
    struct geometry *g = make_geometry(&s, 1);
    vec3 d = v3_scale(v3(-1, -1, -1), 1 / sqrt(3));
    expect_hit(g, v3(3, 2, 2), d, 0, INFINITY, 4 / sqrt(3), v3_neg(d), 0, 1e-9);
    expect_hit(g, v3(-1, 0.4, 0.4), v3(1, 0, 0), 0, INFINITY, 2.0, v3(-1, 0, 0), 0, 1e-12);
    expect_hit(g, v3(1.4, 0.4, -3), v3(0, 0, 1), 0, INFINITY, 3.0, v3(0, 0, -1), 0, 1e-12);
    expect_miss(g, v3(-1, 1.9, 1.9), v3(1, 0, 0), 0, INFINITY);
    geometry_destroy(g);
    shape_fini(&s);

    /* A mirroring transform keeps the front side outwards. */
    s = load_mesh(path, scale(-1, 1, 1));
    CHECK(outward_winding(&s));
    shape_fini(&s);
    remove(path);
}

static void test_mesh_ply(void)
{
    char path[512];
    mesh_path(path, sizeof path, "ply");
    write_file(path, box_ply);
    struct shape s = load_mesh(path, translate(-0.5, -1, -1.5));
    CHECK(s.n_tris == 12);
    CHECK_NEAR(s.area, 22.0, 1e-9 * 22);
    CHECK(outward_winding(&s));
    struct geometry *g = make_geometry(&s, 1);
    double half[3] = {0.5, 1, 1.5};
    for (int axis = 0; axis < 3; axis++)
        for (int k = 0; k < 2; k++) {
            vec3 n = axis_vec(axis, k ? 1 : -1);
            vec3 off = v3(0.1, 0.3, -0.2);
            off = v3_sub(off, v3_scale(n, v3_dot(off, n)));
            expect_hit(g, v3_add(off, v3_scale(n, 10)), v3_neg(n), 0, INFINITY, 10 - half[axis], n, 0, 1e-12);
        }
    geometry_destroy(g);
    shape_fini(&s);
    remove(path);
}

static void expect_load_error(const char *path)
{
    struct shape s;
    memset(&s, 0, sizeof s);
    s.type = SHAPE_MESH;
    s.xform = mat4_identity();
    ptpb_error_clear();
    CHECK(shape_load_mesh(&s, path) != PTPB_OK);
    CHECK(strstr(ptpb_error_message(), path) != NULL);
    CHECK(s.verts == NULL && s.tris == NULL && s.n_tris == 0);
    ptpb_error_clear();
    shape_fini(&s);
}

static void test_mesh_errors(void)
{
    expect_load_error("/nonexistent_ptpb_dir/missing_mesh.obj");
    char path[512];
    mesh_path(path, sizeof path, "obj");
    write_file(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    expect_load_error(path); /* no faces */
    write_file(path, "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    expect_load_error(path); /* only a zero-area triangle */
    remove(path);
}

/* ---- sampling --------------------------------------------------------------------- */

struct moments {
    double n, sum[3], sum2[3];
};

static void moments_add(struct moments *m, vec3 p)
{
    double c[3] = {p.x, p.y, p.z};
    m->n++;
    for (int k = 0; k < 3; k++)
        m->sum[k] += c[k], m->sum2[k] += c[k] * c[k];
}

/* The sample mean of each coordinate equals expected within 5 standard errors. */
static void check_mean(const struct moments *m, vec3 expected)
{
    double e[3] = {expected.x, expected.y, expected.z};
    for (int k = 0; k < 3; k++) {
        double mean = m->sum[k] / m->n;
        double var = fmax(0.0, m->sum2[k] / m->n - mean * mean);
        CHECK_NEAR(mean, e[k], 5 * sqrt(var / m->n) + 1e-12);
    }
}

static void check_fraction(double count, double n, double p)
{
    CHECK_NEAR(count / n, p, 5 * sqrt(p * (1 - p) / n));
}

static void test_sample_quad(void)
{
    struct shape s = make_shape(SHAPE_QUAD, compose3(translate(1, 2, 3), rotate(2, 40), scale(2, 1, 0.5)));
    vec3 centre = v3(1, 2, 3), normal = mat4_vector(&s.xform, v3(0, 1, 0));
    normal = v3_normalize(normal);
    int n = sample_count(200000);
    struct moments m = {0};
    int off_plane = 0, off_normal = 0, bad_pdf = 0;
    double first_tri = 0;
    for (int i = 0; i < n; i++) {
        vec3 p, nn;
        double pdf, u3 = rnd();
        shape_sample_point(&s, rnd(), rnd(), u3, &p, &nn, &pdf);
        moments_add(&m, p);
        off_plane += fabs(v3_dot(v3_sub(p, centre), normal)) > 1e-6;
        off_normal += v3_length(v3_sub(nn, normal)) > 1e-6;
        bad_pdf += pdf != 1.0 / s.area;
        first_tri += u3 < 0.5;
    }
    CHECK(off_plane == 0 && off_normal == 0 && bad_pdf == 0);
    check_mean(&m, centre);
    check_fraction(first_tri, n, 0.5);
    shape_fini(&s);
}

static void test_sample_cube_sphere_mesh(void)
{
    int n = sample_count(200000);
    struct shape cube =
        make_shape(SHAPE_CUBE, compose3(translate(-1, 0, 2), scale(1, 2, 3), mat4_identity()));
    struct moments m = {0};
    double face[6] = {0};
    for (int i = 0; i < n; i++) {
        vec3 p, nn;
        double pdf;
        shape_sample_point(&cube, rnd(), rnd(), rnd(), &p, &nn, &pdf);
        moments_add(&m, p);
        int axis = fabs(nn.x) > 0.5 ? 0 : fabs(nn.y) > 0.5 ? 1 : 2;
        face[2 * axis + (v3_dot(nn, v3(1, 1, 1)) > 0)]++;
    }
    check_mean(&m, v3(-1, 0, 2));
    double face_area[3] = {6, 3, 2}; /* faces normal to x, y, z */
    for (int f = 0; f < 6; f++)
        check_fraction(face[f], n, face_area[f / 2] / 22.0);
    shape_fini(&cube);

    struct shape sph =
        make_shape(SHAPE_SPHERE, compose3(translate(0.5, -1, 2), scale(1.5, 1.5, 1.5), mat4_identity()));
    struct moments ms = {0};
    int bad = 0;
    for (int i = 0; i < n; i++) {
        vec3 p, nn;
        double pdf;
        shape_sample_point(&sph, rnd(), rnd(), rnd(), &p, &nn, &pdf);
        moments_add(&ms, p);
        vec3 r = v3_sub(p, sph.center);
        bad += fabs(v3_length(r) - 1.5) > 1e-12 || v3_length(v3_sub(nn, v3_scale(r, 1 / 1.5))) > 1e-12 ||
               fabs(pdf - 1 / (9 * PTPB_PI)) > 1e-15;
    }
    CHECK(bad == 0);
    check_mean(&ms, sph.center);
    double z2 = ms.sum2[2] / n - 2 * 2 * ms.sum[2] / n + 4; /* E[(z - cz)^2] = r^2 / 3 */
    CHECK_NEAR(z2, 0.75, 5 * 1.5 * 1.5 * sqrt(4.0 / 45 / n));
    shape_fini(&sph);

    char path[512];
    mesh_path(path, sizeof path, "obj");
    write_file(path, tetra_obj);
    struct shape tet = load_mesh(path, mat4_identity());
    remove(path);
    double slanted = 0;
    for (int i = 0; i < n; i++) {
        vec3 p, nn;
        double pdf;
        shape_sample_point(&tet, rnd(), rnd(), rnd(), &p, &nn, &pdf);
        slanted += nn.x > 0.5;
    }
    check_fraction(slanted, n, (sqrt(3) / 2) / (1.5 + sqrt(3) / 2));
    shape_fini(&tet);
}

/* ---- watertightness --------------------------------------------------------------- */

/* A random point on a cube seam in local coordinates: one of the 12 edges or one of the
 * 6 face diagonals that the two triangles of a face share. */
static vec3 cube_seam_point(void)
{
    double u = rnd() - 0.5, a = rnd() < 0.5 ? -0.5 : 0.5, b = rnd() < 0.5 ? -0.5 : 0.5;
    int axis = (int)(rnd() * 3) % 3;
    double c[3];
    if (rnd() < 0.5) { /* edge along axis */
        c[axis] = u, c[(axis + 1) % 3] = a, c[(axis + 2) % 3] = b;
    } else { /* diagonal of the face normal to axis, through opposite corners */
        c[axis] = a, c[(axis + 1) % 3] = u, c[(axis + 2) % 3] = u;
    }
    return v3(c[0], c[1], c[2]);
}

struct leak_count {
    int misses, second_hits, inward;
};

/* Relative distance by which a ray leaving a surface must clear it: Embree intersects in
 * float, so an origin rounded to float can re-hit a neighbouring triangle within ~1e-7
 * relative (observed: some at 3e-7, none at 1e-6); 1e-5 leaves a margin. */
#define SPAWN_EPS 1e-5

/* From o towards d: exactly one hit, leaving (normal along d), then nothing beyond, when
 * continuing both ways a caller may spawn the next ray: origin offset along the normal,
 * or origin on the surface with tmin > 0. */
static void trace_out(const struct geometry *g, vec3 o, vec3 d, struct leak_count *c, double *t)
{
    struct hit h, h2;
    if (!geometry_intersect(g, o, d, 0, INFINITY, &h)) {
        c->misses++;
        return;
    }
    c->inward += v3_dot(h.n, d) <= 0;
    double eps = SPAWN_EPS * (1 + fmax(fabs(h.p.x), fmax(fabs(h.p.y), fabs(h.p.z))));
    c->second_hits += geometry_intersect(g, v3_madd(h.p, h.n, eps), d, 0, INFINITY, &h2);
    c->second_hits += geometry_intersect(g, h.p, d, eps, INFINITY, &h2);
    *t = h.t;
}

static void report_leaks(const char *what, const struct leak_count *c)
{
    CHECK(c->misses == 0);
    CHECK(c->second_hits == 0);
    CHECK(c->inward == 0);
    if (c->misses || c->second_hits || c->inward)
        fprintf(stderr, "  %s: %d misses, %d second hits, %d inward normals\n", what, c->misses,
                c->second_hits, c->inward);
}

/* Exit distance from inside an axis-aligned box (xform diagonal + translation). */
static double box_exit(const mat4 *xform, vec3 o, vec3 d)
{
    double oo[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z}, t = INFINITY;
    for (int k = 0; k < 3; k++) {
        double half = 0.5 * fabs(xform->m[k][k]), c = xform->m[k][3];
        if (dd[k] != 0)
            t = fmin(t, (c + (dd[k] > 0 ? half : -half) - oo[k]) / dd[k]);
    }
    return t;
}

/* axis_aligned: xform is diagonal + translation, and exit distances are checked too:
 * exact (1e-12) except where the ray passes within float error of an edge, there Embree
 * may pick either face and t comes from that face's plane (float-level, 1e-6). */
static void test_watertight_cube(mat4 xform, int axis_aligned)
{
    struct shape s = make_shape(SHAPE_CUBE, xform);
    struct geometry *g = make_geometry(&s, 1);
    int n = sample_count(100000), bad_t = 0, inexact_t = 0;
    struct leak_count c = {0};
    for (int i = 0; i < n; i++) {
        vec3 lo = v3(0.9 * (rnd() - 0.5), 0.9 * (rnd() - 0.5), 0.9 * (rnd() - 0.5));
        vec3 o = mat4_point(&xform, lo), target = mat4_point(&xform, cube_seam_point());
        vec3 d = i % 4 == 0 ? rnd_dir() : v3_normalize(v3_sub(target, o));
        double t = 0;
        trace_out(g, o, d, &c, &t);
        double err = axis_aligned ? fabs(t - box_exit(&xform, o, d)) : 0;
        bad_t += err > 1e-6;
        inexact_t += err > 1e-12;
    }
    report_leaks("cube", &c);
    CHECK(bad_t == 0);
    CHECK(inexact_t <= n / 1000);
    geometry_destroy(g);
    shape_fini(&s);
}

static void test_watertight_sphere(void)
{
    struct shape s =
        make_shape(SHAPE_SPHERE, compose3(translate(3, -2, 1), scale(0.7, 0.7, 0.7), mat4_identity()));
    struct geometry *g = make_geometry(&s, 1);
    int n = sample_count(100000), bad_t = 0;
    struct leak_count c = {0};
    for (int i = 0; i < n; i++) {
        vec3 o = v3_madd(s.center, rnd_dir(), 0.7 * cbrt(rnd()) * 0.999), d = rnd_dir();
        double t = 0;
        trace_out(g, o, d, &c, &t);
        vec3 oc = v3_sub(o, s.center);
        double b = v3_dot(oc, d), te = -b + sqrt(b * b - (v3_length2(oc) - 0.49));
        bad_t += fabs(t - te) > 1e-9;
    }
    report_leaks("sphere", &c);
    CHECK(bad_t == 0);
    geometry_destroy(g);
    shape_fini(&s);
}

static void test_watertight_mesh(void)
{
    char path[512];
    mesh_path(path, sizeof path, "obj");
    write_file(path, tetra_obj);
    struct shape s =
        load_mesh(path, compose3(translate(0.3, 0.1, -0.7), rotate(0, 17), scale(1.3, 0.9, 2.1)));
    remove(path);
    struct geometry *g = make_geometry(&s, 1);
    static const int edge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    int n = sample_count(100000);
    struct leak_count c = {0};
    for (int i = 0; i < n; i++) {
        double b[4] = {0.05 + rnd(), 0.05 + rnd(), 0.05 + rnd(), 0.05 + rnd()},
               sum = b[0] + b[1] + b[2] + b[3];
        vec3 o = v3(0, 0, 0);
        for (int k = 0; k < 4; k++)
            o = v3_madd(o, v3(s.verts[3 * k], s.verts[3 * k + 1], s.verts[3 * k + 2]), b[k] / sum);
        const int *e = edge[i % 6];
        vec3 a = v3(s.verts[3 * e[0]], s.verts[3 * e[0] + 1], s.verts[3 * e[0] + 2]);
        vec3 bb = v3(s.verts[3 * e[1]], s.verts[3 * e[1] + 1], s.verts[3 * e[1] + 2]);
        vec3 target = v3_add(a, v3_scale(v3_sub(bb, a), rnd()));
        double t = 0;
        trace_out(g, o, v3_normalize(v3_sub(target, o)), &c, &t);
    }
    report_leaks("tetrahedron", &c);
    geometry_destroy(g);
    shape_fini(&s);
}

/* ---- scenes of several shapes, threads -------------------------------------------- */

static void test_closest_of_several(void)
{
    struct shape s[2] = {
        make_shape(SHAPE_QUAD, scale(10, 1, 10)),
        make_shape(SHAPE_SPHERE, compose3(translate(0, 2, 0), scale(0.5, 0.5, 0.5), mat4_identity()))};
    struct geometry *g = make_geometry(s, 2);
    vec3 o = v3(0, 5, 0), down = v3(0, -1, 0);
    expect_hit(g, o, down, 0, INFINITY, 2.5, v3(0, 1, 0), 1, 1e-12);
    expect_hit(g, o, down, 2.6, INFINITY, 3.5, v3(0, -1, 0), 1, 1e-12); /* sphere's far side */
    expect_hit(g, o, down, 3.6, INFINITY, 5.0, v3(0, 1, 0), 0, 1e-12);
    expect_miss(g, o, down, 0, 2.4);
    bbox b = geometry_bounds(g);
    CHECK_VEC(b.lo, v3(-5, 0, -5), 1e-12);
    CHECK_VEC(b.hi, v3(5, 2.5, 5), 1e-12);
    geometry_destroy(g);
    shape_fini(&s[0]);
    shape_fini(&s[1]);
}

static void test_empty_and_errors(void)
{
    struct geometry *g = NULL;
    CHECK(geometry_create(NULL, 0, &g) == PTPB_OK && g != NULL);
    struct hit h;
    CHECK(!geometry_intersect(g, v3(0, 0, 0), v3(0, 0, 1), 0, INFINITY, &h));
    CHECK(geometry_bounds(g).lo.x == INFINITY);
    geometry_destroy(g);
    geometry_destroy(NULL);

    struct shape s;
    memset(&s, 0, sizeof s);
    shape_fini(&s);
    s.type = SHAPE_QUAD; /* never built: no triangles */
    snprintf(s.name, sizeof s.name, "unbuilt");
    ptpb_error_clear();
    static char sentinel;
    g = (struct geometry *)(void *)&sentinel;
    CHECK(geometry_create(&s, 1, &g) != PTPB_OK);
    CHECK(g == NULL);
    CHECK(strstr(ptpb_error_message(), "unbuilt") != NULL);
    ptpb_error_clear();
}

struct ray_result {
    int hit, shape, prim;
    double t;
    vec3 n;
};

static void test_threads(void)
{
    char path[512];
    mesh_path(path, sizeof path, "obj");
    write_file(path, tetra_obj);
    struct shape s[4] = {
        make_shape(SHAPE_QUAD, scale(8, 1, 8)),
        make_shape(SHAPE_SPHERE, compose3(translate(1, 1, 0), scale(0.7, 0.7, 0.7), mat4_identity())),
        make_shape(SHAPE_CUBE, compose3(translate(-1.5, 0.5, 1), rotate(1, 20), mat4_identity())),
        load_mesh(path, translate(0, 0, -2))};
    remove(path);
    struct geometry *g = make_geometry(s, 4);
    int n = sample_count(400000);
    vec3 *o = malloc(sizeof *o * (size_t)n), *d = malloc(sizeof *d * (size_t)n);
    struct ray_result *serial = calloc((size_t)n, sizeof *serial), *par = calloc((size_t)n, sizeof *par);
    for (int i = 0; i < n; i++) {
        o[i] = v3(6 * rnd() - 3, 3 * rnd(), 6 * rnd() - 3);
        d[i] = rnd_dir();
    }
    for (int pass = 0; pass < 2; pass++) {
        struct ray_result *r = pass ? par : serial;
        double t0 = wall_seconds();
#pragma omp parallel for schedule(dynamic, 256) num_threads(pass ? 4 : 1)
        for (int i = 0; i < n; i++) {
            struct hit h;
            r[i].hit = geometry_intersect(g, o[i], d[i], 0, INFINITY, &h);
            if (r[i].hit)
                r[i].t = h.t, r[i].shape = h.shape, r[i].prim = h.prim, r[i].n = h.n;
        }
        printf("  %d rays, %d thread(s): %.2f Mrays/s\n", n, pass ? 4 : 1, n / (wall_seconds() - t0) / 1e6);
    }
    int differ = 0, hits = 0, per_shape[4] = {0};
    for (int i = 0; i < n; i++) {
        differ += memcmp(&serial[i], &par[i], sizeof serial[i]) != 0;
        hits += serial[i].hit;
        if (serial[i].hit)
            per_shape[serial[i].shape]++;
    }
    CHECK(differ == 0);
    CHECK(hits > n / 4);
    for (int k = 0; k < 4; k++)
        CHECK(per_shape[k] > 0);
    free(o), free(d), free(serial), free(par);
    geometry_destroy(g);
    for (int k = 0; k < 4; k++)
        shape_fini(&s[k]);
}

int main(void)
{
    test_quad_unit();
    test_quad_transformed();
    test_sphere();
    test_cube_axes();
    test_mesh_obj();
    test_mesh_ply();
    test_mesh_errors();
    test_sample_quad();
    test_sample_cube_sphere_mesh();
    test_watertight_cube(compose3(translate(0.25, 0.5, -1), scale(2, 1, 0.5), mat4_identity()), 1);
    test_watertight_cube(compose3(translate(0.3, -0.2, 0.9), rotate(0, 37),
                                  compose3(rotate(1, 23), rotate(2, 11), scale(1.7, 0.6, 1.1))),
                         0);
    test_watertight_sphere();
    test_watertight_mesh();
    test_closest_of_several();
    test_empty_and_errors();
    test_threads();
    return check_summary("test_geometry");
}
