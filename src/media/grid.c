/* grid.c - "grid" media: a grey density grid read from Mitsuba's .vol format, trilinear
 * between lattice vertices, and the trackers against its global majorant d_max.
 *
 * Both trackers walk the majorant grid (coarse cells of MEDIUM_GRID_BLOCK^3 lattice
 * cells, each with the largest density it can hold, d_max below; a 3D DDA) and restart
 * their exponential at each cell face (memoryless), so empty space costs one step per
 * cell and dense cells do not slow down the thin ones.
 * Free flight (delta tracking, Woodcock; spectral form of Kutz et al. 2017 with one
 * grey density): the hero channel h draws tentative collisions at rate mu_h =
 * sigma_t_h * d_max; one is real with probability d(x) / d_max, the same for every
 * channel. Each channel c's tracker would have drawn the same tentative collisions with
 * pdf mu_c exp(-mu_c dx); dividing the channel-independent real/null probabilities out,
 * a null collision has value f_c = pdf_c = mu_c exp(-mu_c dx) and a real one f_c =
 * sigma_s_c * d_max exp(-mu_c dx) against pdf_c = mu_c exp(-mu_c dx): the hero's weight
 * f / pdf is the albedo, and the channels' pdf products feed the path's spectral MIS
 * (media/spectral.h). f and pdf are renormalised together (a common factor cancels).
 * Transmittance (ratio tracking, Novak et al. 2014): tentative collisions at twice the
 * largest channel's majorant, mu, each multiplying Tr_c by 1 - sigma_t_c d(x) / mu in
 * [1/2, 1] (at the majorant itself the densest channel's estimate would be 0 or 1),
 * with Russian roulette once every channel is below 0.1: unbiased. Outside the box the
 * density is 0. */
#include "media/grid.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "media/medium.h"

#define VOL_HEADER_BYTES 48
/* Ratio tracking's rate over the majorant: with rate c mu a constant density's estimate
 * has relative variance exp(tau / c) - 1 (c = 1: exp(tau) - 1, an estimate of 0 or 1),
 * for c times the lookups. */
#define GRID_RATIO_RATE 2.0

void medium_grid_destroy(struct medium_grid *g)
{
    if (!g)
        return;
    free(g->v);
    free(g->major);
    free(g);
}

static ptpb_status fail(char *why, size_t n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static ptpb_status fail(char *why, size_t n, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, n, fmt, ap);
    va_end(ap);
    return PTPB_ERR_SCENE;
}

/* Coarse cells along one axis of n vertices, their size over the box extent. */
static int coarse(int n, double extent, double *size)
{
    if (n < 2) {
        *size = extent;
        return 1;
    }
    *size = extent * MEDIUM_GRID_BLOCK / (n - 1);
    return (n - 1 + MEDIUM_GRID_BLOCK - 1) / MEDIUM_GRID_BLOCK;
}

/* The largest value over the vertices [a0, a1] x [b0, b1] x [c0, c1] (clamped). */
static float block_max(const struct medium_grid *g, int a0, int a1, int b0, int b1, int c0, int c1)
{
    a0 = a0 < 0 ? 0 : a0, b0 = b0 < 0 ? 0 : b0, c0 = c0 < 0 ? 0 : c0;
    a1 = a1 > g->nx - 1 ? g->nx - 1 : a1, b1 = b1 > g->ny - 1 ? g->ny - 1 : b1, c1 = c1 > g->nz - 1 ? g->nz - 1 : c1;
    float m = 0.0f;
    for (int k = c0; k <= c1; k++)
        for (int j = b0; j <= b1; j++)
            for (int i = a0; i <= a1; i++) {
                float v = g->v[i + (size_t)g->nx * (j + (size_t)g->ny * k)];
                m = v > m ? v : m;
            }
    return m;
}

static ptpb_status build_majorants(struct medium_grid *g, char *why, size_t n)
{
    const int B = MEDIUM_GRID_BLOCK;
    g->mx = coarse(g->nx, g->box.hi.x - g->box.lo.x, &g->cell.x);
    g->my = coarse(g->ny, g->box.hi.y - g->box.lo.y, &g->cell.y);
    g->mz = coarse(g->nz, g->box.hi.z - g->box.lo.z, &g->cell.z);
    g->major = malloc((size_t)g->mx * g->my * g->mz * sizeof *g->major);
    if (!g->major)
        return fail(why, n, "out of memory for the majorant grid");
    for (int k = 0; k < g->mz; k++)
        for (int j = 0; j < g->my; j++)
            for (int i = 0; i < g->mx; i++)
                g->major[i + (size_t)g->mx * (j + (size_t)g->my * k)] =
                    block_max(g, i * B - 1, i * B + B + 1, j * B - 1, j * B + B + 1, k * B - 1, k * B + B + 1);
    return PTPB_OK;
}

/* Checks of values and box, then the majorant and the mean. */
static ptpb_status finish(struct medium_grid *g, char *why, size_t n)
{
    const double lo[3] = {g->box.lo.x, g->box.lo.y, g->box.lo.z}, hi[3] = {g->box.hi.x, g->box.hi.y, g->box.hi.z};
    for (int k = 0; k < 3; k++)
        if (!isfinite(lo[k]) || !isfinite(hi[k]) || !(hi[k] > lo[k]))
            return fail(why, n, "bounding box axis %d: expected min < max (finite numbers), got %g .. %g", k, lo[k], hi[k]);
    size_t count = (size_t)g->nx * g->ny * g->nz;
    double sum = 0.0;
    g->d_max = 0.0;
    for (size_t i = 0; i < count; i++) {
        double v = g->v[i];
        if (!isfinite(v))
            return fail(why, n, "value %zu is not finite (%g)", i, v);
        if (v < 0)
            return fail(why, n, "value %zu is negative (%g; densities must be >= 0)", i, v);
        g->d_max = fmax(g->d_max, v);
        sum += v;
    }
    g->d_mean = sum / (double)count;
    return build_majorants(g, why, n);
}

ptpb_status medium_grid_create(int nx, int ny, int nz, bbox box, const float *v, struct medium_grid **out,
                               char *why, size_t why_size)
{
    *out = NULL;
    if (nx < 1 || ny < 1 || nz < 1)
        return fail(why, why_size, "resolution %d x %d x %d: expected >= 1 per axis", nx, ny, nz);
    struct medium_grid *g = calloc(1, sizeof *g);
    size_t count = (size_t)nx * ny * nz;
    if (g)
        g->v = malloc(count * sizeof *g->v);
    if (!g || !g->v) {
        medium_grid_destroy(g);
        return fail(why, why_size, "out of memory for %zu values", count);
    }
    g->nx = nx;
    g->ny = ny;
    g->nz = nz;
    g->box = box;
    memcpy(g->v, v, count * sizeof *g->v);
    ptpb_status st = finish(g, why, why_size);
    if (st != PTPB_OK) {
        medium_grid_destroy(g);
        return st;
    }
    *out = g;
    return PTPB_OK;
}

static int32_t le_i32(const unsigned char *b) { return (int32_t)((uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24); }

static float le_f32(const unsigned char *b)
{
    uint32_t u = (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* The header's fields; PTPB_ERR_SCENE with the reason. */
static ptpb_status read_header(const unsigned char *h, int res[3], bbox *box, char *why, size_t n)
{
    if (memcmp(h, "VOL", 3) != 0)
        return fail(why, n, "wrong header: not a .vol file (it does not begin with \"VOL\")");
    if (h[3] != 3)
        return fail(why, n, "wrong header: .vol version %d (expected 3)", h[3]);
    int32_t enc = le_i32(h + 4);
    if (enc != 1)
        return fail(why, n, "wrong header: .vol encoding %d (expected 1 = float32)", (int)enc);
    for (int k = 0; k < 3; k++) {
        res[k] = le_i32(h + 8 + 4 * k);
        if (res[k] < 1 || res[k] > 1 << 14)
            return fail(why, n, "wrong header: resolution %d on axis %d (expected 1 .. 16384)", res[k], k);
    }
    int32_t channels = le_i32(h + 20);
    if (channels != 1)
        return fail(why, n, "wrong header: %d channels (expected 1: a density)", (int)channels);
    float b[6];
    for (int k = 0; k < 6; k++)
        b[k] = le_f32(h + 24 + 4 * k);
    box->lo = v3(b[0], b[1], b[2]);
    box->hi = v3(b[3], b[4], b[5]);
    return PTPB_OK;
}

ptpb_status medium_grid_load_vol(const char *path, struct medium_grid **out, char *why, size_t why_size)
{
    *out = NULL;
    FILE *f = fopen(path, "rb");
    if (!f)
        return fail(why, why_size, "cannot read \"%s\": %s", path, strerror(errno));
    unsigned char h[VOL_HEADER_BYTES];
    int res[3];
    bbox box;
    ptpb_status st;
    if (fread(h, 1, sizeof h, f) != sizeof h) {
        fclose(f);
        return fail(why, why_size, "truncated .vol file (shorter than its 48-byte header)");
    }
    if ((st = read_header(h, res, &box, why, why_size)) != PTPB_OK) {
        fclose(f);
        return st;
    }
    size_t count = (size_t)res[0] * res[1] * res[2];
    unsigned char *raw = malloc(count * 4);
    float *v = malloc(count * sizeof *v);
    if (!raw || !v) {
        free(raw);
        free(v);
        fclose(f);
        return fail(why, why_size, "out of memory for %zu values", count);
    }
    size_t got = fread(raw, 4, count, f);
    fclose(f);
    if (got != count) {
        free(raw);
        free(v);
        return fail(why, why_size, "truncated .vol file: %zu of %zu values (%d x %d x %d)", got, count, res[0], res[1], res[2]);
    }
    for (size_t i = 0; i < count; i++)
        v[i] = le_f32(raw + 4 * i);
    free(raw);
    st = medium_grid_create(res[0], res[1], res[2], box, v, out, why, why_size);
    free(v);
    return st;
}

/* One axis: lattice coordinate of x, the lower vertex and the fraction. */
static void axis(double x, double lo, double hi, int n, int *i, double *fr)
{
    if (n < 2) {
        *i = 0;
        *fr = 0.0;
        return;
    }
    double u = (x - lo) / (hi - lo) * (n - 1);
    u = u < 0 ? 0 : (u > n - 1 ? n - 1 : u);
    int k = (int)u;
    if (k > n - 2)
        k = n - 2;
    *i = k;
    *fr = u - k;
}

double medium_grid_density(const struct medium_grid *g, vec3 x)
{
    if (x.x < g->box.lo.x || x.x > g->box.hi.x || x.y < g->box.lo.y || x.y > g->box.hi.y || x.z < g->box.lo.z ||
        x.z > g->box.hi.z)
        return 0.0;
    int i, j, k;
    double fx, fy, fz;
    axis(x.x, g->box.lo.x, g->box.hi.x, g->nx, &i, &fx);
    axis(x.y, g->box.lo.y, g->box.hi.y, g->ny, &j, &fy);
    axis(x.z, g->box.lo.z, g->box.hi.z, g->nz, &k, &fz);
    size_t sx = g->nx > 1 ? 1 : 0, sy = g->ny > 1 ? (size_t)g->nx : 0, sz = g->nz > 1 ? (size_t)g->nx * g->ny : 0;
    const float *p = g->v + (size_t)i + (size_t)j * g->nx + (size_t)k * g->nx * g->ny;
    double c00 = p[0] + fx * (p[sx] - p[0]), c10 = p[sy] + fx * (p[sy + sx] - p[sy]);
    double c01 = p[sz] + fx * (p[sz + sx] - p[sz]), c11 = p[sz + sy] + fx * (p[sz + sy + sx] - p[sz + sy]);
    double c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
    return c0 + fz * (c1 - c0);
}

int medium_grid_clip(const struct medium_grid *g, const struct medium_ray *ray, double *t0, double *t1)
{
    double a = 0.0, b = ray->tmax;
    const double o[3] = {ray->o.x, ray->o.y, ray->o.z}, d[3] = {ray->d.x, ray->d.y, ray->d.z};
    const double lo[3] = {g->box.lo.x, g->box.lo.y, g->box.lo.z}, hi[3] = {g->box.hi.x, g->box.hi.y, g->box.hi.z};
    for (int k = 0; k < 3; k++) {
        if (d[k] == 0.0) {
            if (o[k] < lo[k] || o[k] > hi[k])
                return 0;
            continue;
        }
        double inv = 1.0 / d[k], ta = (lo[k] - o[k]) * inv, tb = (hi[k] - o[k]) * inv;
        if (ta > tb) {
            double s = ta;
            ta = tb;
            tb = s;
        }
        a = ta > a ? ta : a;
        b = tb < b ? tb : b;
    }
    *t0 = a;
    *t1 = b;
    return a < b;
}

/* A walk through the majorant grid's cells along a ray, from t0 to t1 (3D DDA). */
struct walk {
    const struct medium_grid *g;
    int i[3], n[3], step[3];
    double next[3], delta[3];
    double t, t1;
};

static void walk_init(struct walk *w, const struct medium_grid *g, const struct medium_ray *ray, double t0, double t1)
{
    const double o[3] = {ray->o.x, ray->o.y, ray->o.z}, d[3] = {ray->d.x, ray->d.y, ray->d.z};
    const double lo[3] = {g->box.lo.x, g->box.lo.y, g->box.lo.z}, size[3] = {g->cell.x, g->cell.y, g->cell.z};
    const int n[3] = {g->mx, g->my, g->mz};
    w->g = g;
    w->t = t0;
    w->t1 = t1;
    for (int k = 0; k < 3; k++) {
        double x = o[k] + d[k] * t0;
        int c = (int)floor((x - lo[k]) / size[k]);
        c = c < 0 ? 0 : (c > n[k] - 1 ? n[k] - 1 : c);
        w->i[k] = c;
        w->n[k] = n[k];
        if (d[k] > 0) {
            w->step[k] = 1;
            w->next[k] = (lo[k] + (c + 1) * size[k] - o[k]) / d[k];
            w->delta[k] = size[k] / d[k];
        } else if (d[k] < 0) {
            w->step[k] = -1;
            w->next[k] = (lo[k] + c * size[k] - o[k]) / d[k];
            w->delta[k] = -size[k] / d[k];
        } else {
            w->step[k] = 0;
            w->next[k] = INFINITY;
            w->delta[k] = INFINITY;
        }
    }
}

/* The next span [*ta, *tb] and its majorant density; 0 when the walk is done. */
static int walk_next(struct walk *w, double *ta, double *tb, double *major)
{
    if (!(w->t < w->t1))
        return 0;
    int k = w->next[0] < w->next[1] ? (w->next[0] < w->next[2] ? 0 : 2) : (w->next[1] < w->next[2] ? 1 : 2);
    *ta = w->t;
    *tb = w->next[k] < w->t1 ? w->next[k] : w->t1;
    const struct medium_grid *g = w->g;
    *major = g->major[w->i[0] + (size_t)g->mx * (w->i[1] + (size_t)g->my * w->i[2])];
    w->t = *tb;
    w->i[k] += w->step[k];
    w->next[k] += w->delta[k];
    if (w->i[k] < 0 || w->i[k] >= w->n[k])
        w->t = w->t1;
    return 1;
}

/* Multiply f and pdf by w, then renormalise both by max(pdf) (a common factor cancels
 * in the path's spectral MIS). */
static void tally(rgb *f, rgb *pdf, rgb wf, rgb wp)
{
    *f = rgb_mul(*f, wf);
    *pdf = rgb_mul(*pdf, wp);
    double s = rgb_max(*pdf);
    if (s > 0 && isfinite(s)) {
        *f = rgb_scale(*f, 1.0 / s);
        *pdf = rgb_scale(*pdf, 1.0 / s);
    }
}

/* Delta tracking inside one majorant cell [ta, tb] (majorant density dm > 0): 1 and
 * out->t if a real collision happened, else 0 with the pass tallied. */
static int track_cell(const struct medium *m, const struct medium_ray *ray, int channel, rng *r, double ta,
                      double tb, double dm, struct medium_sample_spectral *out)
{
    const struct medium_grid *g = m->grid;
    rgb mu = rgb_scale(m->sigma_t, dm);
    double mu_h = rgb_channel(mu, channel);
    if (!(mu_h > 0)) {
        rgb pass = rgb_exp_neg(mu, tb - ta);
        tally(&out->f, &out->pdf, pass, pass);
        return 0;
    }
    /* f and pdf relative to mu_h per tentative collision */
    rgb step_pdf = rgb_scale(mu, 1.0 / mu_h);
    for (double t = ta;;) {
        double dt = -log1p(-rng_uniform(r)) / mu_h;
        if (!(t + dt < tb)) {
            rgb pass = rgb_exp_neg(mu, tb - t);
            tally(&out->f, &out->pdf, pass, pass);
            return 0;
        }
        t += dt;
        rgb decay = rgb_exp_neg(mu, dt);
        double d = medium_grid_density(g, v3_madd(ray->o, ray->d, t));
        if (rng_uniform(r) * dm < d) {
            tally(&out->f, &out->pdf, rgb_scale(rgb_mul(decay, m->sigma_s), dm / mu_h), rgb_mul(decay, step_pdf));
            out->t = t;
            return 1;
        }
        rgb null = rgb_mul(decay, step_pdf);
        tally(&out->f, &out->pdf, null, null);
    }
}

void grid_sample_flight(const struct medium *m, const struct medium_ray *ray, int channel, rng *r,
                        struct medium_sample_spectral *out)
{
    const struct medium_grid *g = m->grid;
    double t0, t1, ta, tb, dm;
    out->scattered = 0;
    out->t = ray->tmax;
    out->f = out->pdf = rgb_gray(1.0);
    if (!medium_grid_clip(g, ray, &t0, &t1))
        return;
    struct walk w;
    walk_init(&w, g, ray, t0, t1);
    while (walk_next(&w, &ta, &tb, &dm))
        if (dm > 0 && track_cell(m, ray, channel, r, ta, tb, dm, out)) {
            out->scattered = 1;
            return;
        }
}

rgb grid_tr(const struct medium *m, const struct medium_ray *ray, rng *r)
{
    const struct medium_grid *g = m->grid;
    double t0, t1, ta, tb, dm;
    rgb tr = rgb_gray(1.0);
    double k_max = rgb_max(m->sigma_t);
    if (!(k_max > 0) || !medium_grid_clip(g, ray, &t0, &t1))
        return tr;
    struct walk w;
    walk_init(&w, g, ray, t0, t1);
    while (walk_next(&w, &ta, &tb, &dm)) {
        if (!(dm > 0))
            continue;
        double mu = GRID_RATIO_RATE * k_max * dm;
        rgb k = rgb_scale(m->sigma_t, 1.0 / mu);
        for (double t = ta;;) {
            t += -log1p(-rng_uniform(r)) / mu;
            if (!(t < tb))
                break;
            double d = medium_grid_density(g, v3_madd(ray->o, ray->d, t));
            tr = rgb_mul(tr, rgb_make(1.0 - k.r * d, 1.0 - k.g * d, 1.0 - k.b * d));
            if (rgb_max(tr) < 0.1) {
                if (rng_uniform(r) < 0.5)
                    return rgb_gray(0.0);
                tr = rgb_scale(tr, 2.0);
            }
        }
    }
    return tr;
}

double grid_distance_pdf(const struct medium *m, const struct medium_ray *ray, double t)
{
    const struct medium_grid *g = m->grid;
    double t0, t1;
    struct medium_ray upto = {ray->o, ray->d, t};
    double inside = medium_grid_clip(g, &upto, &t0, &t1) ? t1 - t0 : 0.0;
    rgb st = rgb_scale(m->sigma_t, medium_grid_density(g, v3_madd(ray->o, ray->d, t)));
    return rgb_avg(rgb_mul(st, rgb_exp_neg(rgb_scale(m->sigma_t, g->d_max), inside)));
}

void grid_describe(const struct medium *m, char *buf, size_t size)
{
    const struct medium_grid *g = m->grid;
    rgb mj = medium_majorant(m);
    char mjs[96];
    if (mj.r == mj.g && mj.g == mj.b)
        snprintf(mjs, sizeof mjs, "%g", mj.r);
    else
        snprintf(mjs, sizeof mjs, "[%g, %g, %g]", mj.r, mj.g, mj.b);
    snprintf(buf, size, "grid %d x %d x %d, bounds [%g, %g, %g] .. [%g, %g, %g] m, density max %g mean %g, majorant %s /m, ",
             g->nx, g->ny, g->nz, g->box.lo.x, g->box.lo.y, g->box.lo.z, g->box.hi.x, g->box.hi.y, g->box.hi.z,
             g->d_max, g->d_mean, mjs);
}

/* No density (nothing scatters) past the grid's box. */
double grid_reach(const struct medium *m, const struct medium_ray *ray)
{
    struct medium_ray r = {ray->o, ray->d, INFINITY};
    double t0, t1;
    return medium_grid_clip(m->grid, &r, &t0, &t1) ? t1 : 0.0;
}
