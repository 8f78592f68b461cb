/* beam_bvh_lanes.inc - the float lane tests and the batched walk of beam_bvh.c, written
 * once for both lane widths: beam_bvh.c includes it with W 4 (f4, one ray per group of 4
 * lanes: slab4, candidates4, query_batch4) and, on x86-64, with W 8 (f8 under AVX2, a
 * group is a pair of rays of the batch, 2k and 2k + 1, in lanes 0-3 and 4-7: slab8,
 * candidates8, query_batch8). Expects f<W>_* lane operations, struct ray<W>, LANES_FN
 * and WALK_FN (the functions' attributes). Each ray gets exactly the candidates, values
 * and order of a walk alone (see query_batch in beam_bvh.c's header comment). */

#define LANES_CAT_(a, b) a##b
#define LANES_CAT(a, b) LANES_CAT_(a, b)
#define NAME(x) LANES_CAT(x, W)         /* slab4 / slab8 */
#define V(op) LANES_CAT(LANES_CAT(f, W), _##op) /* f4_add / f8_add */
#define VT LANES_CAT(f, W)              /* f4 / f8 */
#define RAY struct LANES_CAT(ray, W)    /* struct ray4 / struct ray8 */
#define G (W / 4)                       /* rays per group */

/* Bit 4h + k set where ray h of the group meets child box k (each grown by the query
 * margin). */
LANES_FN int NAME(slab)(const struct beam_bvh_wide *n, const RAY *r)
{
    VT lo = V(mul)(V(sub)(V(data)(n->lo[0]), r->lo_x), r->ix), hi = V(mul)(V(sub)(V(data)(n->hi[0]), r->hi_x), r->ix);
    VT t0 = V(max)(r->t_min, V(min)(lo, hi)), t1 = V(min)(r->s_max, V(max)(lo, hi));
    lo = V(mul)(V(sub)(V(data)(n->lo[1]), r->lo_y), r->iy);
    hi = V(mul)(V(sub)(V(data)(n->hi[1]), r->hi_y), r->iy);
    t0 = V(max)(t0, V(min)(lo, hi));
    t1 = V(min)(t1, V(max)(lo, hi));
    lo = V(mul)(V(sub)(V(data)(n->lo[2]), r->lo_z), r->iz);
    hi = V(mul)(V(sub)(V(data)(n->hi[2]), r->hi_z), r->iz);
    t0 = V(max)(t0, V(min)(lo, hi));
    t1 = V(min)(t1, V(max)(lo, hi));
    int kids = (1 << n->n) - 1;
    return V(le)(t0, t1) & (G == 2 ? kids | kids << 4 : kids);
}

/* 1D queries: the lanes whose test the float values decide alone (sure), and for them
 * the hit's values: s_r, s_b from the piece's start, u, sin(theta). */
struct NAME(fields) {
    int sure;
    VT s_r, s_b, u, sin_t;
};

/* Lanes of a packet whose pieces may pass the query's test: a superset, since every
 * comparison is widened by a bound on its float rounding (slack = eps |dd|_1 + margin,
 * dd = piece start - ray origin), so the double test that follows decides alone; f
 * gets the lanes (1D queries only; none for the others) that need no double test. */
LANES_FN int NAME(candidates)(const struct beam_bvh_packet *p, const RAY *r, enum beam_query_kind kind,
                              struct NAME(fields) *f)
{
    f->sure = 0;
    VT ddx = V(sub)(V(data)(p->px), r->ox), ddy = V(sub)(V(data)(p->py), r->oy), ddz = V(sub)(V(data)(p->pz), r->oz);
    VT len = V(data)(p->len);
    int valid = V(le)(r->zero, len);
    VT slack = V(add)(r->m, V(mul)(r->eps, V(add)(V(add)(V(abs)(ddx), V(abs)(ddy)), V(add)(V(abs)(ddz), r->one))));
    if (kind == BEAM_QUERY_POINT) {
        /* the point's projection on the ray inside the segment, its distance <= R */
        VT s = V(add)(V(add)(V(mul)(ddx, r->dx), V(mul)(ddy, r->dy)), V(mul)(ddz, r->dz));
        VT cx = V(sub)(V(mul)(ddy, r->dz), V(mul)(ddz, r->dy));
        VT cy = V(sub)(V(mul)(ddz, r->dx), V(mul)(ddx, r->dz));
        VT cz = V(sub)(V(mul)(ddx, r->dy), V(mul)(ddy, r->dx));
        VT u2 = V(add)(V(add)(V(mul)(cx, cx), V(mul)(cy, cy)), V(mul)(cz, cz));
        VT rr = V(add)(r->r_m, slack);
        return valid & V(le)(u2, V(mul)(rr, rr)) & V(le)(V(sub)(r->zero, slack), s) &
               V(le)(s, V(add)(r->s_max, slack));
    }
    VT bx = V(data)(p->dx), by = V(data)(p->dy), bz = V(data)(p->dz);
    VT cx = V(sub)(V(mul)(r->dy, bz), V(mul)(r->dz, by));
    VT cy = V(sub)(V(mul)(r->dz, bx), V(mul)(r->dx, bz));
    VT cz = V(sub)(V(mul)(r->dx, by), V(mul)(r->dy, bx));
    VT sin2 = V(add)(V(add)(V(mul)(cx, cx), V(mul)(cy, cy)), V(mul)(cz, cz));
    VT e = V(add)(V(add)(V(mul)(ddx, cx), V(mul)(ddy, cy)), V(mul)(ddz, cz));
    /* u sin = |dd . c| <= R sin, squared (no square root on the way to the mask):
     * |e| - slack <= r_m sin */
    VT ae = V(abs)(e), d = V(sub)(ae, slack);
    int near = V(le)(d, r->zero) | V(le)(V(mul)(d, d), V(mul)(r->r_m2, sin2));
    if (kind == BEAM_QUERY_CHORD)
        return valid & near;
    /* 1D: the closest points inside both segments, on sin^2-scaled parameters */
    VT cw = V(add)(V(add)(V(mul)(r->dx, bx), V(mul)(r->dy, by)), V(mul)(r->dz, bz));
    VT dw = V(add)(V(add)(V(mul)(ddx, r->dx), V(mul)(ddy, r->dy)), V(mul)(ddz, r->dz));
    VT db = V(add)(V(add)(V(mul)(ddx, bx), V(mul)(ddy, by)), V(mul)(ddz, bz));
    VT num_r = V(sub)(dw, V(mul)(cw, db)), num_b = V(sub)(V(mul)(cw, dw), db);
    VT neg = V(sub)(r->zero, slack);
    VT wb = V(add)(slack, V(mul)(r->eps, len)), wr = V(add)(slack, V(mul)(r->eps, V(min)(r->s_max, V(set)(1e3f))));
    VT len_b = V(mul)(len, sin2), len_r = V(mul)(r->s_max, sin2);
    VT hi_b = V(add)(len_b, wb), hi_r = V(add)(len_r, wr);
    int inside = V(le)(neg, num_b) & V(le)(num_b, hi_b) & V(le)(neg, num_r) & V(le)(num_r, hi_r);
    int c = valid & near & inside;
    if (c) {
        /* the same comparisons narrowed by the same bounds: where they hold, the double
         * test would pass too. The float values stand where their error, at most
         * slack / sin^2 in s_r and s_b (and slack / sin in u), is below R / 1000, far
         * inside the kernel's own blur R (and R / 1000 / c in time); else, as at small
         * angles, the double test recomputes them. */
        VT ds = V(add)(ae, slack);
        int sure = V(le)(V(mul)(ds, ds), V(mul)(r->r_lo2, sin2)) & V(le)(slack, num_b) &
                   V(le)(V(add)(num_b, wb), len_b) & V(le)(slack, num_r) & V(le)(V(add)(num_r, wr), len_r) &
                   V(le)(slack, V(mul)(r->r_tol, sin2));
        f->sure = c & sure;
        if (f->sure) {
            VT inv = V(div)(r->one, sin2), sin_t = V(sqrt)(sin2);
            f->s_r = V(mul)(num_r, inv);
            f->s_b = V(mul)(num_b, inv);
            f->u = V(mul)(V(mul)(ae, inv), sin_t);
            f->sin_t = sin_t;
        }
    }
    return c;
}

/* The groups of a ray mask: bit G g set where a ray of group g is in it. */
static inline uint64_t NAME(groups)(uint64_t rays)
{
    return G == 2 ? (rays | rays >> 1) & 0x5555555555555555ull : rays;
}
/* The lanes of group g whose ray is in the mask. */
static inline int NAME(present)(uint64_t rays, int g)
{
    if (G == 1)
        return 15;
    static const int lanes[4] = {0, 15, 240, 255};
    return lanes[rays >> (2 * g) & 3];
}

/* Up to BEAM_BATCH rays walk the tree together: a node is read once for all the rays
 * that reach it, and each ray sees its own hits in the same (depth-first) order as if it
 * walked alone, so a batch reports exactly what the single queries report. Candidates
 * wait in a small queue per ray, their beams prefetched, so that the memory reads of
 * several candidates overlap. With 8 lanes (query_batch8: all queries of the kind
 * q[0].kind), rays 2k and 2k + 1 are tested together. */
WALK_FN void NAME(query_batch)(const struct beam_bvh *t, const struct beam_query *q, int n_rays, beam_visit_fn visit,
                               void *const *ctx)
{
    RAY r[BEAM_BATCH / G];
    uint64_t live = 0;
    for (int i = 0; i < n_rays; i++)
        if (q[i].s_max > 0)
            live |= (uint64_t)1 << i;
    if (!t->n_wide || !live)
        return;
#if W == 4
    for (int i = 0; i < n_rays; i++)
        r[i] = ray_of(t, &q[i]);
#else
    for (int g = 0; 2 * g < n_rays; g++) {
        struct ray4 a = ray_of(t, &q[2 * g]), b = 2 * g + 1 < n_rays ? ray_of(t, &q[2 * g + 1]) : a;
        r[g] = ray8_pair(&a, &b);
    }
#endif
    struct candidate queue[BEAM_BATCH][QUEUE];
    int nq[BEAM_BATCH];
    memset(nq, 0, sizeof nq);
    struct batch_entry stack[WIDE_STACK];
    int sp = 0;
    stack[sp++] = (struct batch_entry){0, live};
    while (sp > 0) {
        struct batch_entry top = stack[--sp];
        const struct beam_bvh_wide *n = &t->wide[top.node];
        uint64_t by_child[4] = {0, 0, 0, 0};
        int any = 0;
        for (uint64_t gs = NAME(groups)(top.rays); gs; gs &= gs - 1) {
            int g = __builtin_ctzll(gs) / G;
            int hit = NAME(slab)(n, &r[g]) & NAME(present)(top.rays, g);
            any |= (hit | hit >> 4) & 15;
            /* child k's bit of each ray of the group (bits k and k + 4) to the ray's bit */
            for (int k = 0; k < 4; k++)
                by_child[k] |= (uint64_t)((hit >> k & 1) | (G == 2 ? hit >> (k + 3) & 2 : 0)) << (G * g);
        }
        /* fetch every child that will be visited before working on the first */
        for (int h = any; h; h &= h - 1) {
            int k = __builtin_ctz((unsigned)h);
            const char *x = n->child[k] >= 0 ? (const char *)&t->wide[n->child[k]]
                                             : (const char *)&t->packets[-n->child[k] - 1];
            __builtin_prefetch(x);
            __builtin_prefetch(x + 64);
        }
        /* interior children on the stack (walked in the order 3 .. 0), leaves now */
        for (int k = 0; k < 4; k++)
            if ((any >> k & 1) && n->child[k] >= 0)
                stack[sp++] = (struct batch_entry){n->child[k], by_child[k]};
        for (; any; any &= any - 1) {
            int k = __builtin_ctz((unsigned)any);
            if (n->child[k] >= 0)
                continue;
            const struct beam_bvh_packet *first = &t->packets[-n->child[k] - 1];
            for (uint64_t gs = NAME(groups)(by_child[k]); gs; gs &= gs - 1) {
                int g = __builtin_ctzll(gs) / G, in = NAME(present)(by_child[k], g);
                const struct beam_bvh_packet *pk = first;
                for (int j = 0; j < n->count[k]; j++, pk++) {
                    struct NAME(fields) f;
                    int c = NAME(candidates)(pk, &r[g], q[G * g].kind, &f) & in, got = c;
                    float v[4][W];
                    int sure = f.sure;
                    if (sure) {
                        V(store)(v[0], f.s_r);
                        V(store)(v[1], f.s_b);
                        V(store)(v[2], f.u);
                        V(store)(v[3], f.sin_t);
                    }
                    for (; c; c &= c - 1) {
                        int l = __builtin_ctz((unsigned)c), i = G * g + (l >> 2), id = pk->id[l & 3];
                        const char *b = (const char *)&t->beams[id >> 4];
                        __builtin_prefetch(b);
                        __builtin_prefetch(b + 64);
                        if (!(sure >> l & 1)) /* the exact test reads o (third line) */
                            __builtin_prefetch(b + 128);
                        struct candidate *e = &queue[i][nq[i]++];
                        e->id = id;
                        if (sure >> l & 1) {
                            e->s_r = v[0][l];
                            e->s_b = v[1][l];
                            e->u = v[2][l];
                            e->sin_t = v[3][l];
                        } else {
                            e->sin_t = 0;
                        }
                    }
                    /* a queue that got candidates from this packet may be full (the
                     * others were not after the last one) */
                    for (int h = 0; h < G; h++) {
                        int i = G * g + h;
                        if ((got >> (4 * h) & 15) && nq[i] > QUEUE - 4)
                            nq[i] = flush(t, &q[i], queue[i], nq[i], visit, ctx[i]);
                    }
                }
            }
        }
    }
    for (int i = 0; i < n_rays; i++)
        flush(t, &q[i], queue[i], nq[i], visit, ctx[i]);
}

#undef LANES_CAT_
#undef LANES_CAT
#undef NAME
#undef V
#undef VT
#undef RAY
#undef G
