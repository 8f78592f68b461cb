/* test_beam_queries.c - the beam BVH's query engine (photons/beam_bvh.h) against brute
 * force: batched queries (beam_bvh_query_batch) report exactly the hits of single
 * queries, with the same values and in the same order per ray, for the 1D, chord and
 * point queries, in 4 lanes and (AVX2) in 8; beams limited
 * to spans (beam_bvh_build_spans) report exactly the brute-force hits whose closest point
 * on the beam lies inside the span, and chords clipped to the span; beams far from the origin (float rounding of the
 * single-precision tests) lose nothing; the values of 1D hits that the float test decided
 * alone (no double re-test) lie within R / 1000 of the exact ones. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "photons/beam_bvh.h"

enum { NB = 4000, NR = 200, MAX_HITS = 4096 };

struct record {
    int n;
    int index[MAX_HITS];
    double s_r[MAX_HITS], s_b[MAX_HITS], u[MAX_HITS], sin_theta[MAX_HITS];
    double s_lo[MAX_HITS], s_hi[MAX_HITS]; /* the chord's ends (chord queries) */
};

static void record_hit(void *ctx, const struct beam_hit *h)
{
    struct record *r = ctx;
    if (r->n < MAX_HITS) {
        r->index[r->n] = h->index;
        r->s_r[r->n] = h->s_r;
        r->s_b[r->n] = h->s_b;
        r->u[r->n] = h->u;
        r->sin_theta[r->n] = h->sin_theta;
        r->s_lo[r->n] = h->s_lo;
        r->s_hi[r->n] = h->s_hi;
    }
    r->n++;
}

static void make_beams(struct beam *beams, int points, vec3 offset, rng *r)
{
    for (int i = 0; i < NB; i++) {
        vec3 o = v3_add(offset, v3(rng_uniform(r), rng_uniform(r), rng_uniform(r)));
        vec3 d = sample_uniform_sphere(rng_uniform(r), rng_uniform(r));
        memset(&beams[i], 0, sizeof beams[i]);
        beams[i].o = o;
        beams[i].d = d;
        beams[i].length = points ? 0.0 : 0.4 * rng_uniform(r);
        beams[i].phi = beams[i].dpdf = rgb_gray(1);
        beams[i].eta = 1;
        beams[i].opl0 = 3.0 * rng_uniform(r);
    }
}

static struct beam_query make_query(vec3 offset, enum beam_query_kind kind, rng *r)
{
    vec3 o = v3_add(offset, v3(-0.2 + 1.4 * rng_uniform(r), -0.2 + 1.4 * rng_uniform(r), -0.2));
    vec3 d = v3_normalize(v3(rng_uniform(r) - 0.5, rng_uniform(r) - 0.5, 1.0));
    struct beam_query q = {o, d, 0.5 + rng_uniform(r), 0, 10, kind};
    return q;
}

/* Brute force: is beam b hit by q (restricted to beam parameters [a, e])? */
static int brute(const struct beam *b, const struct beam_query *q, double R, double a, double e)
{
    vec3 dd = v3_sub(b->o, q->o);
    if (q->kind == BEAM_QUERY_POINT) {
        double s_r = v3_dot(dd, q->d);
        return s_r >= 0 && s_r < q->s_max && v3_length2(v3_sub(dd, v3_scale(q->d, s_r))) <= R * R;
    }
    vec3 c = v3_cross(q->d, b->d);
    double sin2 = v3_length2(c), cw = v3_dot(q->d, b->d), dw = v3_dot(dd, q->d), db = v3_dot(dd, b->d);
    double s_r = (dw - cw * db) / sin2, s_b = (cw * dw - db) / sin2;
    return s_r >= 0 && s_r < q->s_max && s_b >= a && s_b < e && fabs(v3_dot(dd, c)) / sqrt(sin2) <= R;
}

/* The span callback of the test: the middle half of each beam, and every fifth beam dropped. */
static int middle_half(void *user, const struct beam *b, double *a, double *e)
{
    const struct beam *base = user;
    if ((b - base) % 5 == 0)
        return 0;
    *a = 0.25 * b->length;
    *e = 0.75 * b->length;
    return 1;
}

static int same_record(const struct record *a, const struct record *b)
{
    size_t n = (size_t)(a->n < MAX_HITS ? a->n : MAX_HITS);
    return a->n == b->n && !memcmp(a->index, b->index, sizeof(int) * n) &&
           !memcmp(a->s_r, b->s_r, sizeof(double) * n) && !memcmp(a->s_b, b->s_b, sizeof(double) * n) &&
           !memcmp(a->u, b->u, sizeof(double) * n) && !memcmp(a->sin_theta, b->sin_theta, sizeof(double) * n);
}

/* Batches against single queries, with 4 lanes (SSE) and, where the CPU has AVX2, 8
 * (pairs of rays); batches of mixed kinds too (they take 4 lanes). */
static void test_batch_equals_single(void)
{
    static struct beam beams[NB];
    static struct record single[BEAM_BATCH], batch[BEAM_BATCH];
    const enum beam_query_kind kinds[] = {BEAM_QUERY_1D, BEAM_QUERY_CHORD, BEAM_QUERY_POINT};
    int widths[2] = {4, beam_bvh_cpu_lanes()}, n_widths = widths[1] == 4 ? 1 : 2;
    rng r = rng_make(5, 1, 2);
    int mismatches = 0, hits = 0;
    for (int k = 0; k < 3; k++) {
        make_beams(beams, kinds[k] == BEAM_QUERY_POINT, v3(0, 0, 0), &r);
        struct beam_bvh bvh;
        beam_bvh_init(&bvh);
        CHECK(beam_bvh_build(&bvh, beams, NB, 0.04, 2) == PTPB_OK);
        /* the beam copies sit in whole cache lines (beam_bvh.h) */
        CHECK(bvh.n_beams > 0 && (uintptr_t)bvh.beams % 64 == 0);
        for (int j = 0; j < NR; j++) {
            /* a full batch of neighbouring rays (an 8 x 8 fan, as a tile of camera rays),
             * a partial one (odd: the last pair is half empty), or 4 rays, in turn */
            struct beam_query q[BEAM_BATCH];
            q[0] = make_query(v3(0, 0, 0), kinds[k], &r);
            for (int i = 1; i < BEAM_BATCH; i++) {
                q[i] = q[0];
                q[i].d = v3_normalize(v3_add(q[0].d, v3(0.01 * (i % 8), -0.005 * (i / 8), 0)));
                q[i].s_max = q[0].s_max * (1.0 - 0.01 * i);
            }
            int n = j % 3 == 0 ? BEAM_BATCH : (j % 3 == 1 ? 37 : 4);
            if (kinds[k] == BEAM_QUERY_1D && j % 5 == 4)
                q[n - 1].kind = BEAM_QUERY_CHORD;
            void *ctx[BEAM_BATCH];
            for (int i = 0; i < n; i++) {
                ctx[i] = &batch[i];
                single[i].n = 0;
                beam_bvh_query(&bvh, &q[i], record_hit, &single[i]);
                hits += single[i].n;
            }
            for (int w = 0; w < n_widths; w++) {
                bvh.lanes = widths[w];
                for (int i = 0; i < n; i++)
                    batch[i].n = 0;
                beam_bvh_query_batch(&bvh, q, n, record_hit, ctx);
                for (int i = 0; i < n; i++)
                    mismatches += !same_record(&single[i], &batch[i]);
            }
        }
        beam_bvh_fini(&bvh);
    }
    printf("batched queries (lanes 4%s): %d hits over 3 x %d batches, %d rays differ from single queries\n",
           n_widths == 2 ? " and 8" : "", hits, NR, mismatches);
    CHECK(hits > 1000);
    CHECK(mismatches == 0);
}

/* Spans, and beams 1 km from the origin (the single-precision tests' margins). */
static void test_spans_and_far(void)
{
    static struct beam beams[NB];
    static int count[NB];
    const vec3 offsets[] = {{0, 0, 0}, {1000, -700, 400}};
    rng r = rng_make(9, 3, 4);
    for (int far = 0; far < 2; far++)
        for (int spans = 0; spans < 2; spans++)
            for (int points = 0; points < 2; points++) {
                if (spans && points)
                    continue;
                vec3 off = offsets[far];
                make_beams(beams, points, off, &r);
                struct beam_bvh bvh;
                beam_bvh_init(&bvh);
                const double R = 0.03;
                CHECK(beam_bvh_build_spans(&bvh, beams, NB, R, 2, spans ? middle_half : NULL, beams) == PTPB_OK);
                int mismatches = 0, found = 0, dup = 0;
                for (int j = 0; j < NR; j++) {
                    struct beam_query q = make_query(off, points ? BEAM_QUERY_POINT : BEAM_QUERY_1D, &r);
                    struct record rec = {0};
                    beam_bvh_query(&bvh, &q, record_hit, &rec);
                    memset(count, 0, sizeof count);
                    for (int i = 0; i < rec.n && i < MAX_HITS; i++)
                        count[rec.index[i]]++;
                    for (int i = 0; i < NB; i++) {
                        double a = 0, e = beams[i].length;
                        int in = !spans || middle_half(beams, &beams[i], &a, &e);
                        int expect = in && brute(&beams[i], &q, R, a, points ? INFINITY : e);
                        found += expect;
                        dup += count[i] > 1;
                        mismatches += (count[i] > 0) != expect;
                    }
                }
                printf("%s%s%s: %d brute-force hits over %d rays, %d mismatches, %d reported twice\n",
                       points ? "points" : "1D beams", spans ? ", middle-half spans" : "",
                       far ? ", 1 km from the origin" : "", found, NR, mismatches, dup);
                CHECK(found > 100);
                CHECK(mismatches == 0);
                CHECK(dup == 0);
                beam_bvh_fini(&bvh);
            }
}

/* Brute force: the chord of q through the cylinder of radius R around beam parameters
 * [a, e] of b; 0 if empty. */
static int brute_chord(const struct beam *b, const struct beam_query *q, double R, double a, double e, double *lo,
                       double *hi)
{
    vec3 dd = v3_sub(b->o, q->o), c = v3_cross(q->d, b->d);
    double sin2 = v3_length2(c), cw = v3_dot(q->d, b->d), dw = v3_dot(dd, q->d), db = v3_dot(dd, b->d);
    if (sin2 < 1e-12)
        return 0;
    double s_r = (dw - cw * db) / sin2, s_b = (cw * dw - db) / sin2, u = fabs(v3_dot(dd, c)) / sqrt(sin2);
    if (u > R)
        return 0;
    double half = sqrt(R * R - u * u) / sqrt(sin2);
    double s0 = s_r + (a - s_b) / cw, s1 = s_r + (e - s_b) / cw;
    *lo = fmax(fmax(0.0, s_r - half), fmin(s0, s1));
    *hi = fmin(fmin(q->s_max, s_r + half), fmax(s0, s1));
    return *hi > *lo;
}

/* Chord queries over beams limited to spans (the 2D kernel with the exact footprint in a
 * time window): each beam is reported once, exactly when the chord through the cylinder
 * around its span is not empty, with that chord's ends (not the whole beam's). */
static void test_chord_spans(void)
{
    static struct beam beams[NB];
    static struct record rec;
    static int seen[NB], where[NB]; /* times reported in this query, and where */
    rng r = rng_make(17, 3, 9);
    make_beams(beams, 0, v3(0, 0, 0), &r);
    const double R = 0.03;
    struct beam_bvh bvh;
    beam_bvh_init(&bvh);
    CHECK(beam_bvh_build_spans(&bvh, beams, NB, R, 2, middle_half, beams) == PTPB_OK);
    int mismatches = 0, found = 0, clipped = 0;
    double worst = 0;
    for (int j = 0; j < NR; j++) {
        struct beam_query q = make_query(v3(0, 0, 0), BEAM_QUERY_CHORD, &r);
        rec.n = 0;
        beam_bvh_query(&bvh, &q, record_hit, &rec);
        memset(seen, 0, sizeof seen);
        for (int k = 0; k < rec.n && k < MAX_HITS; k++) {
            seen[rec.index[k]]++;
            where[rec.index[k]] = k;
        }
        for (int i = 0; i < NB; i++) {
            double a = 0, e = beams[i].length, lo = 0, hi = 0, wlo, whi;
            int expect = middle_half(beams, &beams[i], &a, &e) && brute_chord(&beams[i], &q, R, a, e, &lo, &hi);
            found += expect;
            mismatches += seen[i] != expect;
            /* the same chord over the whole beam is longer where the span cut it */
            if (expect && brute_chord(&beams[i], &q, R, 0, beams[i].length, &wlo, &whi) && whi - wlo > hi - lo + 1e-9)
                clipped++;
            if (expect && seen[i]) {
                int k = where[i];
                worst = fmax(worst, fmax(fabs(rec.s_lo[k] - lo), fabs(rec.s_hi[k] - hi)));
            }
        }
    }
    printf("chords over middle-half spans: %d brute-force chords over %d rays (%d shorter than over the whole "
           "beam), %d mismatches, ends within %.2g m\n",
           found, NR, clipped, mismatches, worst);
    CHECK(found > 100 && clipped > 10);
    CHECK(mismatches == 0);
    /* both sides compute the ends in double by slightly different formulas (a product by
     * 1 / sin^2 against a division); a clipped end divides a difference of about 1e-16 m
     * by cos(theta), so 1e-9 m covers |cos| down to 1e-7 (seen: under 1e-15 m) */
    CHECK(worst <= 1e-9);
    beam_bvh_fini(&bvh);
}

/* 1D hits near the origin and 1 km from it: s_r, s_b, u within R / 1000 of the exact
 * double values, sin(theta) within 1e-6 relative; most hits near the origin take the
 * float values (they differ from the double ones in the last bits). */
static void test_hit_values(void)
{
    static struct beam beams[NB];
    static struct record rec;
    const vec3 offsets[] = {{0, 0, 0}, {1000, -700, 400}};
    const double R = 0.03;
    rng r = rng_make(13, 5, 6);
    for (int far = 0; far < 2; far++) {
        make_beams(beams, 0, offsets[far], &r);
        struct beam_bvh bvh;
        beam_bvh_init(&bvh);
        CHECK(beam_bvh_build(&bvh, beams, NB, R, 2) == PTPB_OK);
        double worst = 0, worst_sin = 0;
        int hits = 0, inexact = 0;
        for (int j = 0; j < NR; j++) {
            struct beam_query q = make_query(offsets[far], BEAM_QUERY_1D, &r);
            rec.n = 0;
            beam_bvh_query(&bvh, &q, record_hit, &rec);
            for (int i = 0; i < rec.n && i < MAX_HITS; i++) {
                const struct beam *b = &beams[rec.index[i]];
                vec3 dd = v3_sub(b->o, q.o), c = v3_cross(q.d, b->d);
                double sin2 = v3_length2(c), cw = v3_dot(q.d, b->d), dw = v3_dot(dd, q.d), db = v3_dot(dd, b->d);
                double s_r = (dw - cw * db) / sin2, s_b = (cw * dw - db) / sin2, sin_t = sqrt(sin2);
                double u = fabs(v3_dot(dd, c)) / sin_t;
                double e = fmax(fmax(fabs(rec.s_r[i] - s_r), fabs(rec.s_b[i] - s_b)), fabs(rec.u[i] - u));
                worst = fmax(worst, e);
                worst_sin = fmax(worst_sin, fabs(rec.sin_theta[i] - sin_t) / sin_t);
                inexact += e > 1e-12;
                hits++;
            }
        }
        printf("1D hit values%s: %d hits, %d from the float test, largest error %.3g m (R / 1000 = %.3g m), "
               "sin(theta) %.3g relative\n", far ? ", 1 km from the origin" : "", hits, inexact, worst, R / 1000,
               worst_sin);
        CHECK(hits > 1000);
        CHECK(worst <= R / 1000);
        CHECK(worst_sin <= 1e-6);
        if (!far)
            CHECK(inexact > hits / 2);
        beam_bvh_fini(&bvh);
    }
}

/* A build large enough to run in parallel (>= 65,536 beams, >= 262,144 pieces) gives the
 * same tree with 2 threads as with 1: the same counts, beam copies byte for byte, and
 * the same hits in the same order with the same values for 200 rays. */
static void test_parallel_build(void)
{
    enum { N = 70000 };
    struct beam *beams = calloc(N, sizeof *beams);
    CHECK(beams != NULL);
    if (!beams)
        return;
    rng r = rng_make(17, 7, 8);
    for (int i = 0; i < N; i++) {
        beams[i].o = v3(rng_uniform(&r), rng_uniform(&r), rng_uniform(&r));
        beams[i].d = sample_uniform_sphere(rng_uniform(&r), rng_uniform(&r));
        beams[i].length = 0.4 * rng_uniform(&r);
        beams[i].phi = beams[i].dpdf = rgb_gray(1);
        beams[i].eta = 1;
    }
    struct beam_bvh one, two;
    beam_bvh_init(&one);
    beam_bvh_init(&two);
    CHECK(beam_bvh_build(&one, beams, N, 0.005, 1) == PTPB_OK);
    CHECK(beam_bvh_build(&two, beams, N, 0.005, 2) == PTPB_OK);
    int same = one.n_pieces == two.n_pieces && one.n_wide == two.n_wide && one.n_packets == two.n_packets &&
               one.n_beams == two.n_beams && !memcmp(one.beams, two.beams, one.n_beams * sizeof *one.beams);
    /* the same hits in the same order with the same values from both trees */
    static struct record ra, rb;
    for (int j = 0; j < NR && same; j++) {
        struct beam_query q = make_query(v3(0, 0, 0), BEAM_QUERY_1D, &r);
        ra.n = rb.n = 0;
        beam_bvh_query(&one, &q, record_hit, &ra);
        beam_bvh_query(&two, &q, record_hit, &rb);
        int k = ra.n < MAX_HITS ? ra.n : MAX_HITS;
        same = ra.n == rb.n && !memcmp(ra.index, rb.index, sizeof(int) * (size_t)k) &&
               !memcmp(ra.s_r, rb.s_r, sizeof(double) * (size_t)k) && !memcmp(ra.s_b, rb.s_b, sizeof(double) * (size_t)k);
    }
    printf("parallel build: %zu beams, %zu pieces, %zu wide nodes, %zu packets: 2 threads %s 1 thread\n", one.n_beams,
           one.n_pieces, one.n_wide, one.n_packets, same ? "the same as" : "DIFFERENT from");
    CHECK(one.n_pieces >= 262144);
    CHECK(same);
    /* and it answers queries: a few rays against brute force */
    int mismatches = 0, found = 0;
    for (int j = 0; j < 20; j++) {
        struct beam_query q = make_query(v3(0, 0, 0), BEAM_QUERY_1D, &r);
        static struct record rec;
        rec.n = 0;
        beam_bvh_query(&two, &q, record_hit, &rec);
        int expect = 0;
        for (int i = 0; i < N; i++)
            expect += brute(&beams[i], &q, 0.005, 0, beams[i].length);
        found += expect;
        mismatches += rec.n != expect;
    }
    printf("parallel build: %d brute-force hits over 20 rays, %d rays with another count\n", found, mismatches);
    CHECK(found > 100);
    CHECK(mismatches == 0);
    beam_bvh_fini(&one);
    beam_bvh_fini(&two);
    free(beams);
}

int main(void)
{
    test_batch_equals_single();
    test_hit_values();
    test_parallel_build();
    test_spans_and_far();
    test_chord_spans();
    return check_summary("test_beam_queries");
}
