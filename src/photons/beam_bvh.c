/* beam_bvh.c - a BVH over diced photon beams (see beam_bvh.h).
 *
 * Build: pieces in beam order, sorted by the 30-bit Morton code of their box centres
 * (stable radix sort, its passes in parallel blocks); a range splits where the highest
 * bit in which its first and last codes differ turns to 1, with leaves of at most
 * LEAF_MAX pieces; below depth
 * MEDIAN_DEPTH, or where the codes coincide, the range is split in half by count, which
 * bounds the depth by MEDIAN_DEPTH + log2(n) < STACK. Node boxes are made bottom-up.
 * (A binned SAH was used before: 2-3x the build time, no faster queries at these sizes,
 * and the build dominated scenes with many short beams and a small R.) Subtrees of more
 * than TASK_PIECES pieces are built as OpenMP tasks; a subtree of c pieces owns 2c - 1 node
 * slots, so the layout (and the order in which queries visit beams) depends only on the
 * beams, never on the thread count.
 * The binary tree is then collapsed (as tasks too: a first pass counts each subtree's
 * wide nodes and packets, which fixes where each subtree goes, so the result is again
 * independent of the thread count) into 4-wide nodes of float boxes (each rounded
 * outwards and grown by the margin) whose
 * leaves are packets of up to 4 pieces in SIMD layout: a subtree of at most 4 pieces
 * becomes one packet, and a node takes the children of its largest-area interior child
 * until it has 4.
 * Query: slab test of the segment against the inflated boxes, 4 at a time in float (two
 * rays at once in 8 lanes where the CPU has AVX2: beam_bvh_lanes.inc); at a
 * leaf packet, a float test of the 4 pieces with a margin that covers its rounding picks
 * candidates, and each candidate gets the double-precision test (1D queries: unless the
 * float comparisons, narrowed by the same bounds, pass too and the float values lie
 * within R / 1000 of the exact ones; see struct fields4): the closest
 * approach of the two lines (s_r on the ray, s_b on the beam) is accepted when
 * u <= R, 0 <= s_r < s_max and t0 <= s_b < t1 of the piece (1D); for 2D, when the chord
 * through the cylinder is not empty and its middle projects into the piece (that ray
 * point lies inside the piece's inflated box, so the piece is always visited); for
 * points (zero-length beams, one piece each), when the point lies within R of the ray
 * segment. */
#include "photons/beam_bvh.h"

#include <float.h>
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "core/buffer.h"
#include "core/status.h"

#define LEAF_MAX 4
#define MEDIAN_DEPTH 40
#define STACK 128
#define QUEUE 32 /* candidates tested together (beam_bvh_query) */
#define WIDE_STACK 512 /* a wide node pushes up to 4 children per level */
#define TASK_PIECES 8192 /* subtrees of more pieces are built, counted and collapsed as tasks */
/* Builds of fewer beams or pieces run on one thread. The parallel build has about ten
 * barriers, and where other processes hold the cores (two tests side by side under
 * ctest -j2) each can cost a scheduler time slice while a thread spins: measured on
 * test_photon_beams part 2 (10,000 beams, 95k-160k pieces) run twice side by side,
 * 68 s with the serial build, 109 s with every build parallel. The peer case's builds
 * (100,000 beams, 460k-630k pieces) are large enough to gain from it. */
#define PARALLEL_BEAMS 65536
#define PARALLEL_PIECES 262144

/* min/max without the libm calls (no NaNs here) */
static inline double mn(double a, double b) { return a < b ? a : b; }
static inline double mx(double a, double b) { return a > b ? a : b; }
static inline vec3 v_min(vec3 a, vec3 b) { return v3(mn(a.x, b.x), mn(a.y, b.y), mn(a.z, b.z)); }
static inline vec3 v_max(vec3 a, vec3 b) { return v3(mx(a.x, b.x), mx(a.y, b.y), mx(a.z, b.z)); }
static inline bbox box_union(bbox a, bbox b) { return (bbox){v_min(a.lo, b.lo), v_max(a.hi, b.hi)}; }
static inline vec3 box_center(const bbox *b) { return v3_scale(v3_add(b->lo, b->hi), 0.5); }

void beam_bvh_init(struct beam_bvh *t)
{
    t->src = NULL;
    t->beams = NULL;
    t->remap = NULL;
    t->n_beams = t->cap_beams = t->cap_remap = 0;
    t->codes = t->order = NULL;
    t->scratch = NULL;
    t->cap_codes = t->cap_order = t->cap_scratch = 0;
    t->radix = NULL;
    t->cap_radix = 0;
    t->radius = 0;
    t->nodes = NULL;
    t->pieces = NULL;
    t->boxes = NULL;
    t->wide = NULL;
    t->packets = NULL;
    t->n_nodes = t->cap_nodes = t->n_pieces = t->cap_pieces = t->cap_boxes = 0;
    t->n_wide = t->cap_wide = t->n_packets = t->cap_packets = 0;
    t->margin = 0;
    t->lanes = beam_bvh_cpu_lanes();
}

void beam_bvh_fini(struct beam_bvh *t)
{
    free(t->nodes);
    free(t->pieces);
    free(t->boxes);
    free(t->wide);
    free(t->packets);
    free(t->beams);
    free(t->remap);
    free(t->codes);
    free(t->order);
    free(t->scratch);
    free(t->radix);
    beam_bvh_init(t);
}

/* The query tree: 4 children per node, their boxes in SIMD layout (float, rounded
 * outwards and grown by the margin). child[k] >= 0: a wide node; < 0: packets
 * -child[k] - 1 .. + count[k] - 1. Children k >= n are empty. */
struct beam_bvh_wide {
    float lo[3][4], hi[3][4];
    int32_t child[4];
    int32_t count[4];
    int32_t n, pad[3];
};

/* Up to 4 pieces in SIMD layout (float): the piece's start point p = o + t0 d, the beam
 * direction, and the piece's length t1 - t0 (lanes k >= n are empty). */
struct beam_bvh_packet {
    float px[4], py[4], pz[4];
    float dx[4], dy[4], dz[4];
    float len[4];         /* < 0: empty lane */
    int32_t id[4];        /* beam (index into t->beams) << 4 | piece j; -1: empty */
};

size_t beam_bvh_bytes(const struct beam_bvh *t)
{
    return t->cap_nodes * sizeof *t->nodes + t->cap_pieces * sizeof *t->pieces + t->cap_boxes * sizeof *t->boxes +
           t->cap_wide * sizeof *t->wide +
           t->cap_packets * sizeof *t->packets + t->cap_beams * sizeof *t->beams +
           t->cap_remap * sizeof(int) + (t->cap_codes + t->cap_order) * sizeof(uint32_t) +
           t->cap_scratch * sizeof(bbox) + t->cap_radix * sizeof *t->radix;
}


#ifndef PIECE_R
#define PIECE_R 8.0 /* piece length in radii (4: 1.6x the memory, no faster) */
#endif
/* Where piece j of a span [a, e] diced into m pieces of step (e - a) / m starts (the
 * last one ends at e); the build and the queries compute it alike. */
static inline double piece_t(double a, double step, int j) { return a + step * j; }

static int pieces_of(const struct beam *b, double radius)
{
    double n = ceil(b->length / (PIECE_R * radius));
    return !(n >= 1) ? 1 : (n > BVH_MAX_PIECES ? BVH_MAX_PIECES : (int)n); /* NaN: 1 */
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

/* Morton order (the build's split rule): pieces sorted by the 30-bit Morton code of
 * their box centres; a range splits where the highest bit in which its first and last
 * codes differ turns to 1 (0: all codes equal, split by count). */
static size_t morton_split(const struct beam_bvh *t, size_t lo, size_t hi)
{
    uint32_t a = t->codes[lo], x = a ^ t->codes[hi - 1];
    if (!x)
        return 0;
    uint32_t bit = 1u << (31 - __builtin_clz(x));
    size_t l = lo, h = hi - 1; /* codes[l] has the bit clear, codes[h] set */
    while (h - l > 1) {
        size_t m = l + (h - l) / 2;
        if (t->codes[m] & bit)
            h = m;
        else
            l = m;
    }
    return h;
}

static inline uint32_t spread10(uint32_t v)
{
    v &= 1023u;
    v = (v | (v << 16)) & 0x030000FFu;
    v = (v | (v << 8)) & 0x0300F00Fu;
    v = (v | (v << 4)) & 0x030C30C3u;
    v = (v | (v << 2)) & 0x09249249u;
    return v;
}

/* Sort the pieces (and their boxes) by the Morton code of their centres: a stable LSD
 * radix sort, so the order depends on the beams only. */
static ptpb_status morton_sort(struct beam_bvh *t, size_t np, int threads)
{
    if (!buffer_reserve((void **)&t->codes, &t->cap_codes, 2 * np, sizeof *t->codes, 0) ||
        !buffer_reserve((void **)&t->order, &t->cap_order, 2 * np, sizeof *t->order, 0) ||
        !buffer_reserve((void **)&t->scratch, &t->cap_scratch, np, sizeof(bbox), 0))
        return error_set(PTPB_ERR_MEMORY, "out of memory building the BVH over %zu beam pieces", np);
    int nt = threads > 0 ? threads : 1;
    long n = (long)np;
    double lx = INFINITY, ly = INFINITY, lz = INFINITY, hx = -INFINITY, hy = -INFINITY, hz = -INFINITY;
#pragma omp parallel for schedule(static) num_threads(nt) reduction(min : lx, ly, lz) reduction(max : hx, hy, hz)
    for (long i = 0; i < n; i++) {
        vec3 c = box_center(&t->boxes[i]);
        lx = mn(lx, c.x), ly = mn(ly, c.y), lz = mn(lz, c.z);
        hx = mx(hx, c.x), hy = mx(hy, c.y), hz = mx(hz, c.z);
    }
    double ex = hx - lx, ey = hy - ly, ez = hz - lz;
    double sx = ex > 0 ? 1023.0 / ex : 0, sy = ey > 0 ? 1023.0 / ey : 0, sz = ez > 0 ? 1023.0 / ez : 0;
    uint32_t *key = t->codes, *key2 = t->codes + np;
    uint32_t *idx = t->order, *idx2 = t->order + np;
#pragma omp parallel for schedule(static) num_threads(nt)
    for (long i = 0; i < n; i++) {
        vec3 c = box_center(&t->boxes[i]);
        key[i] = spread10((uint32_t)((c.x - lx) * sx)) << 2 | spread10((uint32_t)((c.y - ly) * sy)) << 1 |
                 spread10((uint32_t)((c.z - lz) * sz));
        idx[i] = (uint32_t)i;
    }
    /* three passes of 10 bits over the 30-bit codes; each thread counts and moves its own
     * block of the keys, its bucket's slots after those of the blocks before it: stable,
     * so the order is the same for any thread count */
    if (!buffer_reserve((void **)&t->radix, &t->cap_radix, (size_t)nt * 1024, sizeof *t->radix, 0))
        return error_set(PTPB_ERR_MEMORY, "out of memory building the BVH over %zu beam pieces", np);
    size_t *count = t->radix;
    for (int pass = 0; pass < 3; pass++) {
        int shift = 10 * pass;
#pragma omp parallel num_threads(nt)
        {
            int id = omp_get_thread_num(), m = omp_get_num_threads();
            size_t lo = np * (size_t)id / (size_t)m, hi = np * (size_t)(id + 1) / (size_t)m;
            size_t *c = count + (size_t)id * 1024;
            memset(c, 0, 1024 * sizeof *c);
            for (size_t i = lo; i < hi; i++)
                c[(key[i] >> shift) & 1023u]++;
#pragma omp barrier
#pragma omp single
            {
                size_t at = 0;
                for (int b = 0; b < 1024; b++)
                    for (int k = 0; k < m; k++) {
                        size_t x = count[(size_t)k * 1024 + b];
                        count[(size_t)k * 1024 + b] = at;
                        at += x;
                    }
            }
            for (size_t i = lo; i < hi; i++) {
                size_t d = c[(key[i] >> shift) & 1023u]++;
                key2[d] = key[i];
                idx2[d] = idx[i];
            }
        }
        uint32_t *tk = key, *ti = idx;
        key = key2, idx = idx2, key2 = tk, idx2 = ti;
    }
    /* three passes: the sorted keys are in the second half; the build reads the first */
    memcpy(t->codes, key, np * sizeof *key);
    bbox *bx = t->scratch;
#pragma omp parallel for schedule(static) num_threads(nt)
    for (long i = 0; i < n; i++)
        bx[i] = t->boxes[idx[i]];
    memcpy(t->boxes, bx, np * sizeof *bx);
    struct beam_piece *pc = t->scratch;
#pragma omp parallel for schedule(static) num_threads(nt)
    for (long i = 0; i < n; i++)
        pc[i] = t->pieces[idx[i]];
    memcpy(t->pieces, pc, np * sizeof *pc);
    return PTPB_OK;
}

/* Build the subtree of pieces [lo, hi) at node index `node`. A subtree of c pieces owns
 * the 2c - 1 node slots from `node` on (left child next, right child after the left's
 * block), so the layout does not depend on which thread builds what. */
static void build_node(struct beam_bvh *t, size_t node, size_t lo, size_t hi, int depth)
{
    struct beam_bvh_node *nd = &t->nodes[node];
    nd->lo = (int)lo;
    nd->n = (int)(hi - lo);
    size_t count = hi - lo, mid = 0;
    if (count > LEAF_MAX) {
        mid = depth < MEDIAN_DEPTH ? morton_split(t, lo, hi) : 0;
        if (!mid && (count > 2 * LEAF_MAX || depth >= MEDIAN_DEPTH))
            mid = lo + count / 2;
    }
    if (!mid || depth + 1 >= STACK - 1) {
        bbox b = t->boxes[lo];
        for (size_t i = lo + 1; i < hi; i++)
            b = box_union(b, t->boxes[i]);
        nd->box = b;
        nd->first = (int)lo;
        nd->count = (int)count;
        nd->right = -1;
        return;
    }
    size_t left = node + 1, right = node + 2 * (mid - lo);
    nd->first = (int)left;
    nd->right = (int)right;
    nd->count = 0;
#pragma omp task if (mid - lo > TASK_PIECES) default(none) firstprivate(t, left, lo, mid, depth)
    build_node(t, left, lo, mid, depth + 1);
    build_node(t, right, mid, hi, depth + 1);
#pragma omp taskwait
    /* bottom-up: the children's boxes are done */
    nd->box = box_union(t->nodes[left].box, t->nodes[right].box);
}

/* ------------------------------------------------------- the 4-wide query tree */

/* float bounds that contain the double ones, grown by the margin */
static inline float down(double x, float m) { return (float)x - (float)(fabs(x) * 0x1p-22) - m; }
static inline float up(double x, float m) { return (float)x + (float)(fabs(x) * 0x1p-22) + m; }

static void fill_packet(struct beam_bvh *t, struct beam_bvh_packet *pk, int lo, int n)
{
    memset(pk, 0, sizeof *pk);
    for (int k = 0; k < 4; k++) {
        pk->id[k] = -1;
        pk->len[k] = -1.0f;
    }
    for (int k = 0; k < n; k++) {
        const struct beam_piece *p = &t->pieces[lo + k];
        const struct beam *b = &t->src[p->beam];
        vec3 s = v3_madd(b->o, b->d, p->t0);
        pk->px[k] = (float)s.x;
        pk->py[k] = (float)s.y;
        pk->pz[k] = (float)s.z;
        pk->dx[k] = (float)b->d.x;
        pk->dy[k] = (float)b->d.y;
        pk->dz[k] = (float)b->d.z;
        pk->len[k] = (float)(p->t1 - p->t0);
        pk->id[k] = lo + k; /* the piece, until sort_beams */
    }
}

/* Packets p, p + 1, .. for binary node i (whose subtree is a leaf here): one per 4
 * pieces. Returns their count. */
static int emit_packets(struct beam_bvh *t, int i, size_t p)
{
    const struct beam_bvh_node *nd = &t->nodes[i];
    int c = 0;
    for (int k = 0; k < nd->n; k += 4, c++)
        fill_packet(t, &t->packets[p + c], nd->lo + k, nd->n - k < 4 ? nd->n - k : 4);
    return c;
}

static inline int is_leaf(const struct beam_bvh *t, int i) { return t->nodes[i].count > 0 || t->nodes[i].n <= 4; }

/* The children of the wide node made from binary node i (interior): start with i's two
 * and open the largest-area interior child until there are 4. Returns their count. */
static int gather(const struct beam_bvh *t, int i, int kids[4])
{
    int n = 2;
    kids[0] = t->nodes[i].first;
    kids[1] = t->nodes[i].right;
    /* the grandchildren that may be opened (the left ones follow their parents) */
    __builtin_prefetch(&t->nodes[t->nodes[kids[0]].right]);
    __builtin_prefetch(&t->nodes[t->nodes[kids[1]].right]);
    while (n < 4) {
        int best = -1;
        double area = -1;
        for (int k = 0; k < n; k++)
            if (!is_leaf(t, kids[k]) && box_area(t->nodes[kids[k]].box) > area) {
                area = box_area(t->nodes[kids[k]].box);
                best = k;
            }
        if (best < 0)
            break;
        int open = kids[best];
        kids[best] = t->nodes[open].first;
        kids[n++] = t->nodes[open].right;
    }
    return n;
}

/* An empty wide node with n children. */
static void wide_clear(struct beam_bvh_wide *nd, int n)
{
    memset(nd, 0, sizeof *nd);
    nd->n = n;
    for (int k = 0; k < 4; k++)
        for (int a = 0; a < 3; a++) {
            nd->lo[a][k] = FLT_MAX;
            nd->hi[a][k] = -FLT_MAX;
        }
}

/* Child k of wide node nd: binary node i's box. */
static void wide_box(const struct beam_bvh *t, struct beam_bvh_wide *nd, int k, int i)
{
    const bbox *b = &t->nodes[i].box;
    float m = t->margin;
    nd->lo[0][k] = down(b->lo.x, m);
    nd->lo[1][k] = down(b->lo.y, m);
    nd->lo[2][k] = down(b->lo.z, m);
    nd->hi[0][k] = up(b->hi.x, m);
    nd->hi[1][k] = up(b->hi.y, m);
    nd->hi[2][k] = up(b->hi.z, m);
}

/* Store in binary node i (interior) how many wide nodes and packets collapse() makes of
 * it: the layout of the wide tree is then known before it is filled, in parallel. */
static void count_wide(struct beam_bvh *t, int i)
{
    int kids[4], n = gather(t, i, kids);
    for (int k = 0; k < n; k++) {
        int c = kids[k];
        if (!is_leaf(t, c)) {
#pragma omp task if (t->nodes[c].n > TASK_PIECES) default(none) firstprivate(t, c)
            count_wide(t, c);
        }
    }
#pragma omp taskwait
    int wide = 1, packets = 0;
    for (int k = 0; k < n; k++) {
        const struct beam_bvh_node *c = &t->nodes[kids[k]];
        if (is_leaf(t, kids[k]))
            packets += (c->n + 3) / 4;
        else {
            wide += c->sub_wide;
            packets += c->sub_packets;
        }
    }
    t->nodes[i].sub_wide = wide;
    t->nodes[i].sub_packets = packets;
}

/* Wide node w from binary node i (interior), its packets from p on: a subtree owns the
 * wide nodes [w, w + sub_wide) (its interior children from w + 1 on, depth first) and
 * the packets [p, p + sub_packets), leaf children's packets before the next child's
 * subtree, so the tree is the same whichever thread fills what. */
static void collapse(struct beam_bvh *t, size_t w, int i, size_t p)
{
    int kids[4], n = gather(t, i, kids);
    /* the beams of the leaf children's pieces (read at random by fill_packet): fetched
     * together, so that their cache misses overlap */
    for (int k = 0; k < n; k++)
        if (is_leaf(t, kids[k]))
            for (int j = 0; j < t->nodes[kids[k]].n; j++)
                __builtin_prefetch(&t->src[t->pieces[t->nodes[kids[k]].lo + j].beam]);
    struct beam_bvh_wide *nd = &t->wide[w];
    wide_clear(nd, n);
    size_t cw = w + 1;
    for (int k = 0; k < n; k++) {
        int c = kids[k];
        const struct beam_bvh_node *cn = &t->nodes[c];
        wide_box(t, nd, k, c);
        if (is_leaf(t, c)) {
            nd->child[k] = -(int32_t)p - 1;
            nd->count[k] = emit_packets(t, c, p);
            p += (size_t)nd->count[k];
        } else {
            nd->child[k] = (int32_t)cw;
#pragma omp task if (cn->n > TASK_PIECES) default(none) firstprivate(t, cw, c, p)
            collapse(t, cw, c, p);
            cw += (size_t)cn->sub_wide;
            p += (size_t)cn->sub_packets;
        }
    }
#pragma omp taskwait
}

static ptpb_status build_wide(struct beam_bvh *t, int threads)
{
    int leaf = is_leaf(t, 0);
    if (!leaf) {
#pragma omp parallel num_threads(threads > 0 ? threads : 1)
#pragma omp single
        count_wide(t, 0);
    }
    size_t n_wide = leaf ? 1 : (size_t)t->nodes[0].sub_wide;
    size_t n_packets = leaf ? (size_t)(t->nodes[0].n + 3) / 4 : (size_t)t->nodes[0].sub_packets;
    if (!buffer_reserve((void **)&t->wide, &t->cap_wide, n_wide, sizeof *t->wide, 0) ||
        !buffer_reserve((void **)&t->packets, &t->cap_packets, n_packets, sizeof *t->packets, 0))
        return error_set(PTPB_ERR_MEMORY, "out of memory building the BVH over %zu beam pieces", t->n_pieces);
    t->n_wide = n_wide;
    t->n_packets = n_packets;
    if (leaf) {
        /* a root that is a leaf: one wide node with it as the only child */
        wide_clear(&t->wide[0], 1);
        wide_box(t, &t->wide[0], 0, 0);
        t->wide[0].child[0] = -1;
        t->wide[0].count[0] = emit_packets(t, 0, 0);
        return PTPB_OK;
    }
#pragma omp parallel num_threads(threads > 0 ? threads : 1)
#pragma omp single
    collapse(t, 0, 0, 0);
    return PTPB_OK;
}

/* Copy the beams that have pieces in the order the packets first name them, and point
 * the pieces at the copies: a query then reads beams in about the order it meets them. */
static ptpb_status sort_beams(struct beam_bvh *t, size_t n, int threads)
{
    if (!buffer_reserve((void **)&t->remap, &t->cap_remap, n, sizeof *t->remap, 0))
        return error_set(PTPB_ERR_MEMORY, "out of memory building the BVH over %zu photon beams", n);
    for (size_t i = 0; i < n; i++)
        t->remap[i] = -1;
    size_t m = 0;
    for (size_t i = 0; i < t->n_packets; i++)
        for (int k = 0; k < 4 && t->packets[i].id[k] >= 0; k++) {
            int b = t->pieces[t->packets[i].id[k]].beam;
            if (t->remap[b] < 0)
                t->remap[b] = (int)m++;
        }
    if (!buffer_reserve_aligned((void **)&t->beams, &t->cap_beams, m, sizeof *t->beams,
                                _Alignof(struct beam_bvh_beam)))
        return error_set(PTPB_ERR_MEMORY, "out of memory building the BVH over %zu photon beams", n);
    /* each loop below writes each target once: in parallel */
    long nb = (long)n, np = (long)t->n_pieces, npk = (long)t->n_packets;
#pragma omp parallel num_threads(threads > 0 ? threads : 1)
    {
#pragma omp for schedule(static)
        for (long i = 0; i < nb; i++)
            if (t->remap[i] >= 0) {
                t->beams[t->remap[i]].b = t->src[i];
                t->beams[t->remap[i]].index = (int)i;
            }
        /* the span's ends and piece count from the first and last pieces */
#pragma omp for schedule(static)
        for (long i = 0; i < np; i++) {
            const struct beam_piece *p = &t->pieces[i];
            struct beam_bvh_beam *c = &t->beams[t->remap[p->beam]];
            if (p->j == 0) {
                c->a = p->t0;
                c->m = p->m;
            }
            if (p->j + 1 == p->m)
                c->e = p->t1;
        }
#pragma omp for schedule(static)
        for (long i = 0; i < (long)m; i++) {
            struct beam_bvh_beam *c = &t->beams[i];
            c->step = (c->e - c->a) / c->m; /* as the build made it */
        }
#pragma omp for schedule(static)
        for (long i = 0; i < npk; i++)
            for (int k = 0; k < 4 && t->packets[i].id[k] >= 0; k++) {
                const struct beam_piece *p = &t->pieces[t->packets[i].id[k]];
                t->packets[i].id[k] = t->remap[p->beam] << 4 | p->j;
            }
    }
    t->n_beams = m;
    return PTPB_OK;
}

ptpb_status beam_bvh_build(struct beam_bvh *t, const struct beam *beams, size_t n, double radius, int threads)
{
    return beam_bvh_build_spans(t, beams, n, radius, threads, NULL, NULL);
}

ptpb_status beam_bvh_build_spans(struct beam_bvh *t, const struct beam *beams, size_t n, double radius, int threads,
                                 beam_span_fn span, void *span_user)
{
    t->src = beams;
    t->radius = radius;
    t->n_pieces = t->n_nodes = t->n_wide = t->n_packets = t->n_beams = 0;
    /* pieces per beam (into remap, then its first piece's index), in parallel */
    if (!buffer_reserve((void **)&t->remap, &t->cap_remap, n, sizeof *t->remap, 0))
        return error_set(PTPB_ERR_MEMORY, "out of memory building the BVH over %zu photon beams", n);
    long nb = (long)n;
    size_t np = 0;
    int nt = threads > 0 && n >= PARALLEL_BEAMS ? threads : 1;
#pragma omp parallel for schedule(static) reduction(+ : np) num_threads(nt)
    for (long i = 0; i < nb; i++) {
        double a = 0, b = beams[i].length;
        int c = 0;
        if (!span || span(span_user, &beams[i], &a, &b)) {
            struct beam tmp = beams[i];
            tmp.length = b - a;
            c = pieces_of(&tmp, radius);
        }
        t->remap[i] = c;
        np += (size_t)c;
    }
    if (np > INT32_MAX / 2) /* pieces, nodes and codes are indexed by int and uint32 */
        return error_set(PTPB_ERR_MEMORY, "too many beam pieces for the BVH (%zu from %zu photon beams)", np, n);
    if (!buffer_reserve((void **)&t->pieces, &t->cap_pieces, np, sizeof *t->pieces, 0) ||
        !buffer_reserve((void **)&t->boxes, &t->cap_boxes, np, sizeof *t->boxes, 0) ||
        !buffer_reserve((void **)&t->nodes, &t->cap_nodes, 2 * np + 1, sizeof *t->nodes, 0))
        return error_set(PTPB_ERR_MEMORY, "out of memory building the BVH over %zu photon beams", n);
    int first = 0;
    for (long i = 0; i < nb; i++) {
        int c = t->remap[i];
        t->remap[i] = first;
        first += c;
    }
    double scale = 0;
#pragma omp parallel for schedule(static) reduction(max : scale) num_threads(nt)
    for (long i = 0; i < nb; i++) {
        const struct beam *b = &beams[i];
        double a = 0, e = b->length;
        if (span && !span(span_user, b, &a, &e))
            continue;
        struct beam tmp = *b;
        tmp.length = e - a;
        int m = pieces_of(&tmp, radius);
        double step = (e - a) / m;
        size_t k = (size_t)t->remap[i];
        for (int j = 0; j < m; j++, k++) {
            double t0 = piece_t(a, step, j), t1 = j + 1 == m ? e : piece_t(a, step, j + 1);
            t->pieces[k] = (struct beam_piece){(int)i, (short)j, (short)m, t0, t1};
            t->boxes[k] = piece_box(b, t0, t1, radius);
            const bbox *x = &t->boxes[k];
            scale = mx(scale, mx(mx(fabs(x->lo.x), fabs(x->hi.x)), mx(mx(fabs(x->lo.y), fabs(x->hi.y)),
                                                                 mx(fabs(x->lo.z), fabs(x->hi.z)))));
        }
    }
    t->n_pieces = np;
    t->n_nodes = np ? 2 * np - 1 : 0;
    /* covers the float rounding of the boxes, the ray and the packet tests */
    t->margin = (float)(1e-6 * (scale + radius) + 1e-7);
    if (!np)
        return PTPB_OK;
    nt = threads > 0 && np >= PARALLEL_PIECES ? threads : 1;
    ptpb_status st = morton_sort(t, np, nt);
    if (st != PTPB_OK)
        return st;
#pragma omp parallel num_threads(nt)
#pragma omp single
    build_node(t, 0, 0, np, 0);
    st = build_wide(t, nt);
    return st != PTPB_OK ? st : sort_beams(t, n, nt);
}

/* ---------------------------------------------------------------- queries */

/* Direction components off zero, so the slab products stay finite (no 0 * inf NaNs). */
static inline double away_from_zero(double x) { return fabs(x) < 1e-30 ? copysign(1e-30, x) : x; }

/* A candidate: piece j of a beam copy, its parameters recomputed as the build made them. */
struct piece {
    const struct beam_bvh_beam *c;
    double t0, t1;
    int last;
};

static inline struct piece piece_of(const struct beam_bvh *t, int id)
{
    const struct beam_bvh_beam *c = &t->beams[id >> 4];
    int j = id & 15;
    struct piece p = {c, piece_t(c->a, c->step, j), 0, j + 1 == c->m};
    p.t1 = p.last ? c->e : piece_t(c->a, c->step, j + 1);
    return p;
}

/* The chord of the ray segment through the cylinder of radius R around the beam's stored
 * span [a, e] (the whole beam [0, L], or the part of it the build's span callback kept):
 * |x(s) - beam line| <= R and the projection s_b(s) = s_b + (s - s_r) cos in [a, e];
 * 1 if it is not empty and its middle projects into this piece. */
static int chord(const struct beam_bvh *t, const struct beam_query *q, const struct piece *p, struct beam_hit *h)
{
    const struct beam *b = h->b;
    double half = sqrt(fmax(0.0, t->radius * t->radius - h->u * h->u)) / h->sin_theta;
    double lo = mx(0.0, h->s_r - half), hi = mn(q->s_max, h->s_r + half);
    double c = v3_dot(q->d, b->d), a = p->c->a, e = p->c->e;
    if (c != 0) {
        double s0 = h->s_r + (a - h->s_b) / c, s1 = h->s_r + (e - h->s_b) / c;
        lo = mx(lo, mn(s0, s1));
        hi = mn(hi, mx(s0, s1));
    } else if (!(h->s_b >= a && h->s_b <= e)) {
        return 0;
    }
    if (!(hi > lo))
        return 0;
    double sb_mid = h->s_b + (0.5 * (lo + hi) - h->s_r) * c;
    if (!(sb_mid >= p->t0 && (sb_mid < p->t1 || (p->last && sb_mid <= p->t1))))
        return 0;
    h->s_lo = lo;
    h->s_hi = hi;
    return 1;
}

/* The closest approach of the ray and the beam's line, tested as the query asks. */
static int closest(const struct beam_bvh *t, const struct beam_query *q, const struct piece *p, struct beam_hit *h)
{
    const struct beam *b = &p->c->b;
    vec3 c = v3_cross(q->d, b->d);
    double sin2 = v3_length2(c);
    if (sin2 < 1e-12)
        return 0;
    vec3 dd = v3_sub(b->o, q->o);
    /* one division and one square root, independent of each other (the hot path) */
    double inv2 = 1.0 / sin2, sin_t = sqrt(sin2);
    double cw = v3_dot(q->d, b->d), dw = v3_dot(dd, q->d), db = v3_dot(dd, b->d);
    double s_r = (dw - cw * db) * inv2, s_b = (cw * dw - db) * inv2;
    if (q->kind == BEAM_QUERY_1D && !(s_b >= p->t0 && s_b < p->t1 && s_r >= 0 && s_r < q->s_max))
        return 0;
    /* the distance of two lines: |dd . (d x d_b)| / |d x d_b| = |dd . c| sin / sin^2 */
    double u = fabs(v3_dot(dd, c)) * sin_t * inv2;
    if (u > t->radius)
        return 0;
    h->b = b;
    h->index = p->c->index;
    h->s_r = s_r;
    h->s_b = s_b;
    h->u = u;
    h->sin_theta = sin_t;
    h->s_lo = h->s_hi = s_r;
    return q->kind == BEAM_QUERY_CHORD ? chord(t, q, p, h) : 1;
}

/* A photon point (the beam's origin) within R of the ray segment. */
static int near_point(const struct beam_bvh *t, const struct beam_query *q, const struct piece *p,
                      struct beam_hit *h)
{
    const struct beam *b = &p->c->b;
    vec3 dd = v3_sub(b->o, q->o);
    double s_r = v3_dot(dd, q->d);
    if (!(s_r >= 0 && s_r < q->s_max))
        return 0;
    double u2 = v3_length2(dd) - s_r * s_r;
    if (u2 > t->radius * t->radius)
        return 0;
    h->b = b;
    h->index = p->c->index;
    h->s_r = h->s_lo = h->s_hi = s_r;
    h->s_b = 0;
    h->u = sqrt(fmax(0.0, u2));
    h->sin_theta = 1;
    return 1;
}

/* ---------------------------------------------------------------- lanes */

/* The float tests run in lanes: 4 (one ray x the 4 pieces of a packet or the 4 children
 * of a wide node, SSE) or, where the CPU has AVX2, 8 (two rays of a batch x the same 4;
 * checked at run time, beam_bvh.lanes). Both widths do the same float operations per
 * lane in the same order (no FMA), so they find the same candidates with the same
 * values; the code of the tests and of the batched walk is written once, in
 * beam_bvh_lanes.inc, and compiled for each width. */

#if defined(__SSE2__)
#include <emmintrin.h>
typedef __m128 f4;
static inline f4 f4_set(float x) { return _mm_set1_ps(x); }
static inline f4 f4_load(const float *p) { return _mm_loadu_ps(p); }
static inline f4 f4_add(f4 a, f4 b) { return _mm_add_ps(a, b); }
static inline f4 f4_sub(f4 a, f4 b) { return _mm_sub_ps(a, b); }
static inline f4 f4_mul(f4 a, f4 b) { return _mm_mul_ps(a, b); }
static inline f4 f4_div(f4 a, f4 b) { return _mm_div_ps(a, b); }
static inline f4 f4_sqrt(f4 a) { return _mm_sqrt_ps(a); }
static inline f4 f4_min(f4 a, f4 b) { return _mm_min_ps(a, b); }
static inline f4 f4_max(f4 a, f4 b) { return _mm_max_ps(a, b); }
static inline f4 f4_abs(f4 a) { return _mm_andnot_ps(_mm_set1_ps(-0.0f), a); }
/* bit k set where a[k] <= b[k] */
static inline int f4_le(f4 a, f4 b) { return _mm_movemask_ps(_mm_cmple_ps(a, b)); }
static inline void f4_store(float *p, f4 a) { _mm_storeu_ps(p, a); }
#else
typedef struct {
    float v[4];
} f4;
#define F4_MAP(expr)                                                                                                   \
    f4 r;                                                                                                              \
    for (int k = 0; k < 4; k++)                                                                                        \
        r.v[k] = (expr);                                                                                               \
    return r
static inline f4 f4_set(float x) { F4_MAP(x); }
static inline f4 f4_load(const float *p) { F4_MAP(p[k]); }
static inline f4 f4_add(f4 a, f4 b) { F4_MAP(a.v[k] + b.v[k]); }
static inline f4 f4_sub(f4 a, f4 b) { F4_MAP(a.v[k] - b.v[k]); }
static inline f4 f4_mul(f4 a, f4 b) { F4_MAP(a.v[k] * b.v[k]); }
static inline f4 f4_div(f4 a, f4 b) { F4_MAP(a.v[k] / b.v[k]); }
static inline f4 f4_sqrt(f4 a) { F4_MAP(sqrtf(a.v[k])); }
static inline f4 f4_min(f4 a, f4 b) { F4_MAP(a.v[k] < b.v[k] ? a.v[k] : b.v[k]); }
static inline f4 f4_max(f4 a, f4 b) { F4_MAP(a.v[k] > b.v[k] ? a.v[k] : b.v[k]); }
static inline f4 f4_abs(f4 a) { F4_MAP(fabsf(a.v[k])); }
static inline void f4_store(float *p, f4 a) { memcpy(p, a.v, sizeof a.v); }
static inline int f4_le(f4 a, f4 b)
{
    int m = 0;
    for (int k = 0; k < 4; k++)
        m |= (a.v[k] <= b.v[k]) << k;
    return m;
}
#endif
/* 4 floats of a node or packet, against one ray: as they are */
static inline f4 f4_data(const float *p) { return f4_load(p); }

/* The query's ray in float, broadcast to 4 lanes (the fields are listed once more in
 * RAY_FIELDS, for the 8-lane pairs). */
struct ray4 {
    f4 ox, oy, oz, dx, dy, dz, ix, iy, iz;
    f4 lo_x, lo_y, lo_z, hi_x, hi_y, hi_z; /* o -/+ the query's margin (boxes grown by it) */
    f4 s_max, t_min, zero, one;
    f4 r_m;   /* R grown by its rounding and the margin */
    f4 r_m2;  /* r_m^2 */
    f4 r_lo2; /* (R shrunk by its rounding and the margin)^2, -1 if that is <= 0 (the
                 "sure" tests) */
    f4 r_tol; /* R / 1000: how far the float hit values may be off (struct fields4) */
    f4 eps;   /* relative rounding of the float tests, per metre of |dd|_1 */
    f4 m;     /* the margin: rounding of the coordinates themselves (data and ray) */
};
#define RAY_FIELDS(X)                                                                                                  \
    X(ox) X(oy) X(oz) X(dx) X(dy) X(dz) X(ix) X(iy) X(iz) X(lo_x) X(lo_y) X(lo_z) X(hi_x) X(hi_y) X(hi_z) X(s_max)     \
        X(t_min) X(zero) X(one) X(r_m) X(r_m2) X(r_lo2) X(r_tol) X(eps) X(m)

/* A queued candidate: the piece, and for a 1D test decided in float (sin_t > 0) its
 * hit's values (struct fields4). */
struct candidate {
    int id;
    float s_r, s_b, u, sin_t;
};

/* Test the queued candidates exactly (or take the float values where they decided) and
 * report the hits, in queue order. Returns 0. */
static int flush(const struct beam_bvh *t, const struct beam_query *q, const struct candidate *queue, int nq,
                 beam_visit_fn visit, void *ctx)
{
    for (int i = 0; i < nq; i++) {
        const struct candidate *k = &queue[i];
        const struct beam_bvh_beam *c = &t->beams[k->id >> 4];
        struct beam_hit h;
        if (c->b.medium != q->medium || c->b.events > q->max_events)
            continue;
        if (k->sin_t > 0) {
            /* decided in float: only the piece's start is needed */
            h.b = &c->b;
            h.index = c->index;
            h.s_r = h.s_lo = h.s_hi = k->s_r;
            h.s_b = piece_t(c->a, c->step, k->id & 15) + k->s_b;
            h.u = k->u;
            h.sin_theta = k->sin_t;
            visit(ctx, &h);
            continue;
        }
        struct piece p = piece_of(t, k->id);
        if (q->kind == BEAM_QUERY_POINT ? near_point(t, q, &p, &h) : closest(t, q, &p, &h))
            visit(ctx, &h);
    }
    return 0;
}

/* The query's ray in float lanes. */
static struct ray4 ray_of(const struct beam_bvh *t, const struct beam_query *q)
{
    /* the data's margin (built into the boxes) plus the query's: float rounding of o */
    double o_max = fmax(fabs(q->o.x), fmax(fabs(q->o.y), fabs(q->o.z)));
    float m = t->margin + (float)(1e-6 * o_max), s_max = (float)fmin(q->s_max, 1e30);
    float r_m = (float)(t->radius * (1.0 + 1e-5)) + m, r_lo = (float)(t->radius * (1.0 - 1e-5)) - m;
    f4 ox = f4_set((float)q->o.x), oy = f4_set((float)q->o.y), oz = f4_set((float)q->o.z), mq = f4_set(m);
    struct ray4 r = {ox, oy, oz, f4_set((float)q->d.x), f4_set((float)q->d.y), f4_set((float)q->d.z),
                     f4_set((float)(1.0 / away_from_zero(q->d.x))), f4_set((float)(1.0 / away_from_zero(q->d.y))),
                     f4_set((float)(1.0 / away_from_zero(q->d.z))), f4_add(ox, mq), f4_add(oy, mq), f4_add(oz, mq),
                     f4_sub(ox, mq), f4_sub(oy, mq), f4_sub(oz, mq), f4_set(s_max + m), f4_set(-m), f4_set(0.0f),
                     f4_set(1.0f), f4_set(r_m), f4_set(r_m * r_m), f4_set(r_lo > 0 ? r_lo * r_lo : -1.0f),
                     f4_set((float)(1e-3 * t->radius)), f4_set(4e-6f), mq};
    return r;
}

/* A walk's node on the stack: the rays that reach it. */
struct batch_entry {
    int node;
    uint64_t rays; /* the rays that reach the node */
};

/* 4 lanes: one ray per group of lanes */
#define W 4
#define LANES_FN static inline
#define WALK_FN static
#include "photons/beam_bvh_lanes.inc"
#undef W
#undef LANES_FN
#undef WALK_FN

#if defined(__x86_64__) && defined(__GNUC__)
#define BVH_HAVE_AVX2 1
#include <immintrin.h>
#define AVX2_FN static inline __attribute__((target("avx2"), always_inline))
typedef __m256 f8;
AVX2_FN f8 f8_set(float x) { return _mm256_set1_ps(x); }
AVX2_FN f8 f8_add(f8 a, f8 b) { return _mm256_add_ps(a, b); }
AVX2_FN f8 f8_sub(f8 a, f8 b) { return _mm256_sub_ps(a, b); }
AVX2_FN f8 f8_mul(f8 a, f8 b) { return _mm256_mul_ps(a, b); }
AVX2_FN f8 f8_div(f8 a, f8 b) { return _mm256_div_ps(a, b); }
AVX2_FN f8 f8_sqrt(f8 a) { return _mm256_sqrt_ps(a); }
AVX2_FN f8 f8_min(f8 a, f8 b) { return _mm256_min_ps(a, b); }
AVX2_FN f8 f8_max(f8 a, f8 b) { return _mm256_max_ps(a, b); }
AVX2_FN f8 f8_abs(f8 a) { return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), a); }
/* bit k set where a[k] <= b[k] (the predicate of SSE's cmpleps) */
AVX2_FN int f8_le(f8 a, f8 b) { return _mm256_movemask_ps(_mm256_cmp_ps(a, b, _CMP_LE_OS)); }
AVX2_FN void f8_store(float *p, f8 a) { _mm256_storeu_ps(p, a); }
/* 4 floats of a node or packet, against both rays of a pair: in both halves */
AVX2_FN f8 f8_data(const float *p)
{
    __m128 x = _mm_loadu_ps(p);
    return _mm256_set_m128(x, x);
}
/* Rays a (lanes 0-3) and b (lanes 4-7). */
struct ray8 {
#define RAY8_FIELD(name) f8 name;
    RAY_FIELDS(RAY8_FIELD)
#undef RAY8_FIELD
};
/* every field of struct ray4 is listed in RAY_FIELDS */
_Static_assert(sizeof(struct ray8) == 2 * sizeof(struct ray4), "RAY_FIELDS names every field of struct ray4");
AVX2_FN struct ray8 ray8_pair(const struct ray4 *a, const struct ray4 *b)
{
    struct ray8 r;
#define RAY8_PAIR(name) r.name = _mm256_set_m128(b->name, a->name);
    RAY_FIELDS(RAY8_PAIR)
#undef RAY8_PAIR
    return r;
}
#define W 8
#define LANES_FN AVX2_FN
#define WALK_FN static __attribute__((target("avx2")))
#include "photons/beam_bvh_lanes.inc"
#undef W
#undef LANES_FN
#undef WALK_FN
#endif

int beam_bvh_cpu_lanes(void)
{
    const char *env = getenv("PTPB_SIMD");
    if (env && strcmp(env, "sse") == 0)
        return 4;
#if defined(BVH_HAVE_AVX2)
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") ? 8 : 4;
#else
    return 4;
#endif
}

void beam_bvh_query(const struct beam_bvh *t, const struct beam_query *q, beam_visit_fn visit, void *ctx)
{
    void *c[1] = {ctx};
    query_batch4(t, q, 1, visit, c);
}

void beam_bvh_query_batch(const struct beam_bvh *t, const struct beam_query *q, int n, beam_visit_fn visit,
                          void *const *ctx)
{
    for (int i = 0; i < n; i += BEAM_BATCH) {
        int m = n - i < BEAM_BATCH ? n - i : BEAM_BATCH;
#if defined(BVH_HAVE_AVX2)
        /* pairs of rays share their lanes' test, so they must ask the same kind */
        int same = 1;
        for (int k = 1; k < m; k++)
            same &= q[i + k].kind == q[i].kind;
        if (t->lanes == 8 && same && m > 1) {
            query_batch8(t, q + i, m, visit, ctx + i);
            continue;
        }
#endif
        query_batch4(t, q + i, m, visit, ctx + i);
    }
}
