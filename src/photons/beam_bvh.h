/* beam_bvh.h - a bounding volume hierarchy over photon beams, queried by camera ray
 * segments for the beam x beam estimates (Jarosz et al. 2011).
 *
 * Each beam is diced into up to BVH_MAX_PIECES pieces of about 8 R so that the
 * axis-aligned boxes (each piece's segment inflated by R) stay tight for oblique beams.
 * Only the part of a beam that can still be seen is diced (beam_bvh_build's span
 * callback: e.g. the times that can reach the film's window). The tree is a Morton-order
 * binary BVH, collapsed into a 4-wide tree of single-precision boxes whose leaves hold
 * packets of 4 pieces in SIMD layout; it is rebuilt each iteration into arrays that are
 * reused, not freed. A query walks the wide tree with a fixed stack (no allocation),
 * tests 4 boxes or 4 pieces at once in single precision with a margin that covers its
 * rounding, and confirms each candidate in double precision; it reports every
 * beam whose closest approach to the ray segment lies within R, with both closest points
 * inside their segments (1D), or whose cylinder of radius R the ray segment crosses (2D);
 * a beam is reported at most once (by the piece that holds the beam point of the closest
 * approach, or of the chord's middle). Queries are thread safe after the build. */
#ifndef PTPB_PHOTONS_BEAM_BVH_H
#define PTPB_PHOTONS_BEAM_BVH_H

#include <stddef.h>
#include <stdint.h>

#include "core/vec.h"
#include "photons/beam.h"
#include "ptpb.h"

#define BVH_MAX_PIECES 16

/* Build scratch: piece j of the m pieces of a beam's span. */
struct beam_piece {
    int beam;        /* index into the beams */
    short j, m;
    double t0, t1;   /* the piece covers beam parameters [t0, t1) */
};

/* The BVH's copy of a beam that has pieces: its span [a, e] is diced into m pieces of
 * step (e - a) / m, piece j covering [a + step j, a + step (j + 1)) (the last one to e).
 * Three cache lines, aligned: a hit decided in float and the kernel that takes it read the
 * first two only (a, step, index and the beam's fields up to events), an exact test also
 * the third (o, length, e). */
struct beam_bvh_beam {
    _Alignas(64) double a;
    double step;
    int index;       /* in the beams the BVH was built over */
    int m;
    struct beam b;
    double e;
};
_Static_assert(sizeof(struct beam_bvh_beam) == 192 && offsetof(struct beam_bvh_beam, b.o) == 128,
               "a beam copy's hot fields fill its first two cache lines, o starts the third");

/* The binary build tree (scratch): node i covers pieces [lo, lo + n). */
struct beam_bvh_node {
    bbox box;
    int first;       /* interior: index of the left child; leaf: first piece */
    int count;       /* 0 for interior nodes */
    int right;       /* interior: index of the right child */
    int lo, n;       /* the pieces under the node */
    int sub_wide, sub_packets; /* interior: the wide nodes and packets collapsed from it */
};

struct beam_bvh_wide;   /* 4-wide query node (beam_bvh.c) */
struct beam_bvh_packet; /* 4 pieces in SIMD layout (beam_bvh.c) */

struct beam_bvh {
    const struct beam *src;    /* the beams built over (borrowed) */
    struct beam_bvh_beam *beams; /* the beams that have pieces, copied in the order the
                                  tree stores them (queries read them in that order) */
    size_t n_beams, cap_beams;
    int *remap;                /* build scratch: src index -> beams index */
    size_t cap_remap;
    uint32_t *codes, *order;   /* build scratch: Morton codes of the pieces, sort order */
    void *scratch;
    size_t cap_codes, cap_order, cap_scratch;
    size_t *radix;             /* build scratch: the radix sort's bucket counts per thread */
    size_t cap_radix;
    double radius;             /* R the boxes are inflated by */
    struct beam_bvh_node *nodes;
    size_t n_nodes, cap_nodes;
    struct beam_piece *pieces;
    size_t n_pieces, cap_pieces;
    bbox *boxes;               /* build scratch, per piece */
    size_t cap_boxes;
    struct beam_bvh_wide *wide; /* the query tree: node 0 is the root */
    size_t n_wide, cap_wide;
    struct beam_bvh_packet *packets;
    size_t n_packets, cap_packets;
    float margin;              /* single-precision slack of the tests, metres */
    int lanes;                 /* float lanes of the batched queries: 8 (AVX2: two rays
                                  x 4 pieces), else 4 (SSE); beam_bvh_init sets
                                  beam_bvh_cpu_lanes(), a caller may set 4. The hits are
                                  the same either way. */
};

/* The part [*t0, *t1] of beam b (parameters, metres along it) that can contribute; 0 if
 * none. NULL span: the whole beam. */
typedef int (*beam_span_fn)(void *user, const struct beam *b, double *t0, double *t1);

/* What a query asks for (the estimators of Jarosz et al. 2011 / 2008):
 * BEAM_QUERY_1D    the closest points of the two lines, both inside their segments,
 *                  within R (beam x beam 1D);
 * BEAM_QUERY_CHORD the chord of the ray through the beam segment's cylinder of radius R,
 *                  clipped to the ray segment and to the beam's span (the part the build's
 *                  span callback kept: a chord beyond it is not reported) (beam x beam 2D);
 * BEAM_QUERY_POINT the beams are points (length 0: photon points at their origin): every
 *                  point within R of the ray segment, s_r its projection on the ray
 *                  (point x beam 2D, the beam radiance estimate). */
enum beam_query_kind { BEAM_QUERY_1D, BEAM_QUERY_CHORD, BEAM_QUERY_POINT };

/* A camera ray segment o + s d, s in [0, s_max), in medium `medium`; only beams with
 * events <= max_events are reported. */
struct beam_query {
    vec3 o, d;
    double s_max;
    int medium;
    int max_events;
    enum beam_query_kind kind;
};

struct beam_hit {
    const struct beam *b; /* the BVH's copy of the beam */
    int index;            /* its index in the beams the BVH was built over */
    double s_r;        /* closest point on the ray (line) */
    double s_b;        /* closest point on the beam (line); 0 for points */
    double u;          /* distance between the two lines, or of the point to the ray (<= R) */
    double sin_theta;  /* |d x b->d|; 1 for points */
    double s_lo, s_hi; /* chord queries: the ray interval inside the beam's cylinder */
};

typedef void (*beam_visit_fn)(void *ctx, const struct beam_hit *hit);

void beam_bvh_init(struct beam_bvh *t);
void beam_bvh_fini(struct beam_bvh *t);
/* Build over beams[0 .. n) (borrowed until the next build) with radius R > 0, using up to
 * `threads` threads (the tree is the same for any count). PTPB_ERR_MEMORY on failure. */
ptpb_status beam_bvh_build(struct beam_bvh *t, const struct beam *beams, size_t n, double radius, int threads);
/* The same, with each beam limited by span (may be NULL: whole beams) to the parameters
 * that can contribute; a 1D or point query then never reports a closest approach outside
 * them (2D chords are reported whole when their middle lies in the span). */
ptpb_status beam_bvh_build_spans(struct beam_bvh *t, const struct beam *beams, size_t n, double radius, int threads,
                                 beam_span_fn span, void *span_user);
void beam_bvh_query(const struct beam_bvh *t, const struct beam_query *q, beam_visit_fn visit, void *ctx);
/* n queries at once (ctx[i] for query i), BEAM_BATCH at a time walking the tree together:
 * the same hits, in the same order per query, as n calls of beam_bvh_query, for less
 * memory traffic when the rays are coherent (neighbouring pixels). */
#define BEAM_BATCH 64
void beam_bvh_query_batch(const struct beam_bvh *t, const struct beam_query *q, int n, beam_visit_fn visit,
                          void *const *ctx);
/* The lanes this CPU runs the queries with: 8 where it has AVX2 (checked at run time;
 * the default build stays portable), 4 otherwise or when the environment variable
 * PTPB_SIMD is "sse". */
int beam_bvh_cpu_lanes(void);
/* Bytes held (capacity). */
size_t beam_bvh_bytes(const struct beam_bvh *t);

#endif
