/* beam_bvh.c - binned-SAH BVH over diced photon beams (see beam_bvh.h).
 *
 * Build: pieces in beam order, then a top-down binned SAH split (16 bins on the piece
 * centroids along their widest axis) with leaves of at most LEAF_MAX pieces; below depth
 * MEDIAN_DEPTH, or where the centroids coincide, the range is split in half by count,
 * which bounds the depth by MEDIAN_DEPTH + log2(n) < STACK. Subtrees of more than 8192
 * pieces are built as OpenMP tasks; a subtree of c pieces owns 2c - 1 node slots, so the
 * layout (and the order in which queries visit beams) depends only on the beams, never
 * on the thread count.
 * Query: slab test of the segment against the inflated boxes; at a leaf, the closest
 * approach of the two lines (s_r on the ray, s_b on the beam) is accepted when
 * u <= R, 0 <= s_r < s_max and t0 <= s_b < t1 of the piece (1D); for 2D, when the chord
 * through the cylinder is not empty and its middle projects into the piece (that ray
 * point lies inside the piece's inflated box, so the piece is always visited); for
 * points (zero-length beams, one piece each), when the point lies within R of the ray
 * segment. */
#include "photons/beam_bvh.h"

#include <math.h>
#include <stdlib.h>

#include "core/buffer.h"
#include "core/status.h"

#define BINS 16
#define LEAF_MAX 4
#define MEDIAN_DEPTH 40
#define STACK 128

/* min/max without the libm calls (no NaNs here) */
static inline double mn(double a, double b) { return a < b ? a : b; }
static inline double mx(double a, double b) { return a > b ? a : b; }
static inline vec3 v_min(vec3 a, vec3 b) { return v3(mn(a.x, b.x), mn(a.y, b.y), mn(a.z, b.z)); }
static inline vec3 v_max(vec3 a, vec3 b) { return v3(mx(a.x, b.x), mx(a.y, b.y), mx(a.z, b.z)); }
static inline bbox box_union(bbox a, bbox b) { return (bbox){v_min(a.lo, b.lo), v_max(a.hi, b.hi)}; }
static inline bbox box_grow(bbox a, vec3 p) { return (bbox){v_min(a.lo, p), v_max(a.hi, p)}; }
static inline vec3 box_center(const bbox *b) { return v3_scale(v3_add(b->lo, b->hi), 0.5); }

void beam_bvh_init(struct beam_bvh *t)
{
    t->beams = NULL;
    t->radius = 0;
    t->nodes = NULL;
    t->pieces = NULL;
    t->boxes = NULL;
    t->centroids = NULL;
    t->n_nodes = t->cap_nodes = t->n_pieces = t->cap_pieces = t->cap_boxes = t->cap_centroids = 0;
}

void beam_bvh_fini(struct beam_bvh *t)
{
    free(t->nodes);
    free(t->pieces);
    free(t->boxes);
    free(t->centroids);
    beam_bvh_init(t);
}

size_t beam_bvh_bytes(const struct beam_bvh *t)
{
    return t->cap_nodes * sizeof *t->nodes + t->cap_pieces * sizeof *t->pieces + t->cap_boxes * sizeof *t->boxes +
           t->cap_centroids * sizeof *t->centroids;
}


static int pieces_of(const struct beam *b, double radius)
{
    double n = ceil(b->length / (4.0 * radius));
    return n < 1 ? 1 : (n > BVH_MAX_PIECES ? BVH_MAX_PIECES : (int)n);
}

static bbox piece_box(const struct beam *b, double t0, double t1, double r)
{
    vec3 p0 = v3_madd(b->o, b->d, t0), p1 = v3_madd(b->o, b->d, t1);
    bbox x = {v_min(p0, p1), v_max(p0, p1)};
    vec3 e = v3(r, r, r);
    x.lo = v3_sub(x.lo, e);
    x.hi = v3_add(x.hi, e);
    return x;
}


static inline double box_area(bbox b)
{
    if (!(b.hi.x >= b.lo.x))
        return 0;
    vec3 e = v3_sub(b.hi, b.lo);
    return 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x);
}

static inline double axis_of(vec3 v, int a) { return a == 0 ? v.x : (a == 1 ? v.y : v.z); }

static void swap_pieces(struct beam_bvh *t, size_t i, size_t j)
{
    struct beam_piece p = t->pieces[i];
    t->pieces[i] = t->pieces[j];
    t->pieces[j] = p;
    bbox b = t->boxes[i];
    t->boxes[i] = t->boxes[j];
    t->boxes[j] = b;
    vec3 c = t->centroids[i];
    t->centroids[i] = t->centroids[j];
    t->centroids[j] = c;
}

static inline int bin_of(double x, double c0, double scale)
{
    int k = (int)((x - c0) * scale);
    return k < 0 ? 0 : (k >= BINS ? BINS - 1 : k);
}

/* Binned SAH over [lo, hi) along the widest axis of the centroid bounds: the split
 * position (lo < mid < hi), or 0 if no split beats a leaf or the centroids coincide. */
static size_t sah_split(struct beam_bvh *t, size_t lo, size_t hi, bbox node_box)
{
    bbox cb = {t->centroids[lo], t->centroids[lo]};
    for (size_t i = lo + 1; i < hi; i++)
        cb = box_grow(cb, t->centroids[i]);
    vec3 e = v3_sub(cb.hi, cb.lo);
    int a = e.x >= e.y && e.x >= e.z ? 0 : (e.y >= e.z ? 1 : 2);
    double c0 = axis_of(cb.lo, a), ext = axis_of(e, a);
    if (!(ext > 0))
        return 0;
    double scale = BINS / ext;
    bbox bb[BINS];
    size_t cnt[BINS] = {0};
    for (int k = 0; k < BINS; k++)
        bb[k] = bbox_empty();
    for (size_t i = lo; i < hi; i++) {
        int k = bin_of(axis_of(t->centroids[i], a), c0, scale);
        cnt[k]++;
        bb[k] = box_union(bb[k], t->boxes[i]);
    }
    double right_area[BINS], best = INFINITY;
    size_t right_cnt[BINS];
    int best_bin = -1;
    bbox acc = bbox_empty();
    size_t n = 0;
    for (int k = BINS - 1; k > 0; k--) {
        acc = box_union(acc, bb[k]);
        n += cnt[k];
        right_area[k] = box_area(acc);
        right_cnt[k] = n;
    }
    acc = bbox_empty();
    n = 0;
    for (int k = 0; k < BINS - 1; k++) {
        acc = box_union(acc, bb[k]);
        n += cnt[k];
        if (!n || !right_cnt[k + 1])
            continue;
        double cost = box_area(acc) * n + right_area[k + 1] * right_cnt[k + 1];
        if (cost < best) {
            best = cost;
            best_bin = k;
        }
    }
    if (best_bin < 0 || (hi - lo <= 2 * LEAF_MAX && best >= box_area(node_box) * (hi - lo)))
        return 0;
    size_t mid = lo;
    for (size_t i = lo; i < hi; i++)
        if (bin_of(axis_of(t->centroids[i], a), c0, scale) <= best_bin)
            swap_pieces(t, i, mid++);
    return mid > lo && mid < hi ? mid : 0;
}

/* Build the subtree of pieces [lo, hi) at node index `node`. A subtree of c pieces owns
 * the 2c - 1 node slots from `node` on (left child next, right child after the left's
 * block), so the layout does not depend on which thread builds what. */
static void build_node(struct beam_bvh *t, size_t node, size_t lo, size_t hi, int depth)
{
    struct beam_bvh_node *nd = &t->nodes[node];
    bbox b = t->boxes[lo];
    for (size_t i = lo + 1; i < hi; i++)
        b = box_union(b, t->boxes[i]);
    nd->box = b;
    size_t count = hi - lo, mid = 0;
    if (count > LEAF_MAX) {
        mid = depth < MEDIAN_DEPTH ? sah_split(t, lo, hi, b) : 0;
        if (!mid && (count > 2 * LEAF_MAX || depth >= MEDIAN_DEPTH))
            mid = lo + count / 2;
    }
    if (!mid || depth + 1 >= STACK - 1) {
        nd->first = (int)lo;
        nd->count = (int)count;
        nd->right = -1;
        return;
    }
    size_t left = node + 1, right = node + 2 * (mid - lo);
    nd->first = (int)left;
    nd->right = (int)right;
    nd->count = 0;
#pragma omp task if (mid - lo > 8192) default(none) firstprivate(t, left, lo, mid, depth)
    build_node(t, left, lo, mid, depth + 1);
    build_node(t, right, mid, hi, depth + 1);
#pragma omp taskwait
}

ptpb_status beam_bvh_build(struct beam_bvh *t, const struct beam *beams, size_t n, double radius, int threads)
{
    t->beams = beams;
    t->radius = radius;
    size_t np = 0;
    for (size_t i = 0; i < n; i++)
        np += (size_t)pieces_of(&beams[i], radius);
    if (!buffer_reserve((void **)&t->pieces, &t->cap_pieces, np, sizeof *t->pieces, 0) ||
        !buffer_reserve((void **)&t->boxes, &t->cap_boxes, np, sizeof *t->boxes, 0) ||
        !buffer_reserve((void **)&t->centroids, &t->cap_centroids, np, sizeof *t->centroids, 0) ||
        !buffer_reserve((void **)&t->nodes, &t->cap_nodes, 2 * np + 1, sizeof *t->nodes, 0))
        return error_set(PTPB_ERR_MEMORY, "out of memory building the BVH over %zu photon beams", n);
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        const struct beam *b = &beams[i];
        int m = pieces_of(b, radius);
        for (int j = 0; j < m; j++) {
            double t0 = b->length * j / m, t1 = j + 1 == m ? b->length : b->length * (j + 1) / m;
            t->pieces[k] = (struct beam_piece){(int)i, t0, t1};
            t->boxes[k] = piece_box(b, t0, t1, radius);
            t->centroids[k] = box_center(&t->boxes[k]);
            k++;
        }
    }
    t->n_pieces = np;
    t->n_nodes = np ? 2 * np - 1 : 0;
    if (!np)
        return PTPB_OK;
#pragma omp parallel num_threads(threads > 0 ? threads : 1)
#pragma omp single
    build_node(t, 0, 0, np, 0);
    return PTPB_OK;
}

/* ---------------------------------------------------------------- queries */

/* Direction components off zero, so the slab products stay finite (no 0 * inf NaNs). */
static inline double away_from_zero(double x) { return fabs(x) < 1e-30 ? copysign(1e-30, x) : x; }

static inline int slab(const bbox *b, vec3 o, vec3 inv, double s_max)
{
    double t0 = 0, t1 = s_max;
    double lo = (b->lo.x - o.x) * inv.x, hi = (b->hi.x - o.x) * inv.x;
    t0 = mx(t0, mn(lo, hi));
    t1 = mn(t1, mx(lo, hi));
    lo = (b->lo.y - o.y) * inv.y, hi = (b->hi.y - o.y) * inv.y;
    t0 = mx(t0, mn(lo, hi));
    t1 = mn(t1, mx(lo, hi));
    lo = (b->lo.z - o.z) * inv.z, hi = (b->hi.z - o.z) * inv.z;
    t0 = mx(t0, mn(lo, hi));
    t1 = mn(t1, mx(lo, hi));
    return t0 <= t1;
}

/* The chord of the ray segment through the beam segment's cylinder of radius R
 * (|x(s) - beam line| <= R and the projection s_b(s) = s_b + (s - s_r) cos in [0, L]);
 * 1 if it is not empty and its middle projects into this piece. */
static int chord(const struct beam_bvh *t, const struct beam_query *q, const struct beam_piece *p,
                 struct beam_hit *h)
{
    const struct beam *b = h->b;
    double half = sqrt(fmax(0.0, t->radius * t->radius - h->u * h->u)) / h->sin_theta;
    double lo = mx(0.0, h->s_r - half), hi = mn(q->s_max, h->s_r + half);
    double c = v3_dot(q->d, b->d);
    if (c != 0) {
        double s0 = h->s_r - h->s_b / c, s1 = h->s_r + (b->length - h->s_b) / c;
        lo = mx(lo, mn(s0, s1));
        hi = mn(hi, mx(s0, s1));
    } else if (!(h->s_b >= 0 && h->s_b <= b->length)) {
        return 0;
    }
    if (!(hi > lo))
        return 0;
    double sb_mid = h->s_b + (0.5 * (lo + hi) - h->s_r) * c;
    int last = p->t1 >= b->length;
    if (!(sb_mid >= p->t0 && (sb_mid < p->t1 || (last && sb_mid <= p->t1))))
        return 0;
    h->s_lo = lo;
    h->s_hi = hi;
    return 1;
}

/* The closest approach of the ray and the beam's line, tested as the query asks. */
static int closest(const struct beam_bvh *t, const struct beam_query *q, const struct beam_piece *p,
                   struct beam_hit *h)
{
    const struct beam *b = &t->beams[p->beam];
    vec3 c = v3_cross(q->d, b->d);
    double sin2 = v3_length2(c);
    if (sin2 < 1e-12)
        return 0;
    vec3 dd = v3_sub(b->o, q->o);
    double cw = v3_dot(q->d, b->d), dw = v3_dot(dd, q->d), db = v3_dot(dd, b->d);
    double s_r = (dw - cw * db) / sin2, s_b = (cw * dw - db) / sin2;
    if (q->kind == BEAM_QUERY_1D && !(s_b >= p->t0 && s_b < p->t1 && s_r >= 0 && s_r < q->s_max))
        return 0;
    /* the distance of two lines: |dd . (d x d_b)| / |d x d_b| */
    double sin_t = sqrt(sin2), u = fabs(v3_dot(dd, c)) / sin_t;
    if (u > t->radius)
        return 0;
    h->b = b;
    h->s_r = s_r;
    h->s_b = s_b;
    h->u = u;
    h->sin_theta = sin_t;
    h->s_lo = h->s_hi = s_r;
    return q->kind == BEAM_QUERY_CHORD ? chord(t, q, p, h) : 1;
}

/* A photon point (the beam's origin) within R of the ray segment. */
static int near_point(const struct beam_bvh *t, const struct beam_query *q, const struct beam_piece *p,
                      struct beam_hit *h)
{
    const struct beam *b = &t->beams[p->beam];
    vec3 dd = v3_sub(b->o, q->o);
    double s_r = v3_dot(dd, q->d);
    if (!(s_r >= 0 && s_r < q->s_max))
        return 0;
    double u2 = v3_length2(dd) - s_r * s_r;
    if (u2 > t->radius * t->radius)
        return 0;
    h->b = b;
    h->s_r = h->s_lo = h->s_hi = s_r;
    h->s_b = 0;
    h->u = sqrt(fmax(0.0, u2));
    h->sin_theta = 1;
    return 1;
}

void beam_bvh_query(const struct beam_bvh *t, const struct beam_query *q, beam_visit_fn visit, void *ctx)
{
    if (!t->n_nodes || !(q->s_max > 0))
        return;
    vec3 inv = v3(1.0 / away_from_zero(q->d.x), 1.0 / away_from_zero(q->d.y), 1.0 / away_from_zero(q->d.z));
    int stack[STACK], sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const struct beam_bvh_node *n = &t->nodes[stack[--sp]];
        if (!slab(&n->box, q->o, inv, q->s_max))
            continue;
        if (n->count == 0) {
            stack[sp++] = n->right;
            stack[sp++] = n->first;
            continue;
        }
        for (int i = n->first; i < n->first + n->count; i++) {
            const struct beam_piece *p = &t->pieces[i];
            const struct beam *b = &t->beams[p->beam];
            struct beam_hit h;
            if (b->medium != q->medium || b->events > q->max_events)
                continue;
            if (q->kind == BEAM_QUERY_POINT ? near_point(t, q, p, &h) : closest(t, q, p, &h))
                visit(ctx, &h);
        }
    }
}
