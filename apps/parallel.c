/* parallel.c - see parallel.h. The reduction is linear and in a fixed order: rank 0
 * receives each array chunk by chunk from ranks 1 .. N-1 in turn and adds it to a double
 * accumulator that starts from its own chunk, so the result does not depend on timing
 * (MPI_Reduce's order is the implementation's). Cost: (N - 1) film sizes into rank 0
 * (docs/scaling.md). Memory: three chunk buffers of CHUNK values. */
#include "parallel.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef PTPB_HAVE_MPI
#include <mpi.h>
#endif

static int ranks = 1, my_rank = 0;

#ifdef PTPB_HAVE_MPI
static int active = 0;
#define CHUNK ((size_t)1 << 20)

void par_init(int *argc, char ***argv)
{
    if (!getenv("OMPI_COMM_WORLD_SIZE") && !getenv("PMI_SIZE") && !getenv("PMIX_RANK"))
        return;
    MPI_Init(argc, argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &my_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    active = 1;
}

void par_finalize(void)
{
    if (active)
        MPI_Finalize();
    active = 0;
}

void par_abort(int code)
{
    if (active && ranks > 1)
        MPI_Abort(MPI_COMM_WORLD, code);
    par_finalize();
    exit(code);
}

/* Waits by polling every 0.2 ms rather than in MPI_Allreduce, whose busy wait would take
 * a core from the ranks still rendering when they are more than the cores
 * (--oversubscribe) or share them with other jobs. */
int par_or(int flags)
{
    int all = flags, done = 0;
    if (!active || ranks == 1)
        return all;
    MPI_Request req;
    MPI_Iallreduce(&flags, &all, 1, MPI_INT, MPI_BOR, MPI_COMM_WORLD, &req);
    for (;;) {
        MPI_Test(&req, &done, MPI_STATUS_IGNORE);
        if (done)
            break;
        struct timespec ts = {0, 200000};
        nanosleep(&ts, NULL);
    }
    return all;
}

int64_t par_bcast_i64(int64_t v)
{
    if (active && ranks > 1)
        MPI_Bcast(&v, 1, MPI_INT64_T, 0, MPI_COMM_WORLD);
    return v;
}

int64_t par_sum_i64(int64_t v)
{
    int64_t all = v;
    if (active && ranks > 1)
        MPI_Allreduce(&v, &all, 1, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
    return all;
}

/* One array of n doubles (u32: of n uint32_t): see par_reduce_film. */
static void reduce_array(void *a, size_t n, int u32, double *acc, void *tmp)
{
    MPI_Datatype type = u32 ? MPI_UINT32_T : MPI_DOUBLE;
    for (size_t off = 0; off < n; off += CHUNK) {
        int m = (int)(n - off < CHUNK ? n - off : CHUNK);
        double *d = (double *)a + off;
        uint32_t *u = (uint32_t *)a + off;
        if (my_rank != 0) {
            MPI_Send(u32 ? (void *)u : (void *)d, m, type, 0, 7, MPI_COMM_WORLD);
            continue;
        }
        for (int i = 0; i < m; i++)
            acc[i] = u32 ? u[i] : d[i];
        for (int r = 1; r < ranks; r++) {
            MPI_Recv(tmp, m, type, r, 7, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            for (int i = 0; i < m; i++)
                acc[i] += u32 ? ((uint32_t *)tmp)[i] : ((double *)tmp)[i];
        }
        for (int i = 0; i < m; i++) {
            if (u32)
                u[i] = (uint32_t)acc[i];
            else
                d[i] = acc[i];
        }
    }
}

ptpb_status par_reduce_film(ptpb_film *film)
{
    ptpb_film_sums s;
    ptpb_status st = ptpb_film_get_sums(film, &s);
    if (st != PTPB_OK || !active || ranks == 1)
        return st;
    double *acc = my_rank == 0 ? malloc(CHUNK * sizeof(double)) : NULL;
    void *tmp = my_rank == 0 ? malloc(CHUNK * sizeof(double)) : NULL;
    if (my_rank == 0 && (!acc || !tmp))
        par_abort(1); /* the other ranks wait in MPI_Send: no clean way out */
    reduce_array(s.data, s.n_data, 0, acc, tmp);
    reduce_array(s.steady, s.n_steady, 0, acc, tmp);
    reduce_array(s.samples, s.n_pixels, 1, acc, tmp);
    free(acc);
    free(tmp);
    return PTPB_OK;
}

#else /* one process, no MPI */

void par_init(int *argc, char ***argv) {}
void par_finalize(void) {}
void par_abort(int code) { exit(code); }
int par_or(int flags) { return flags; }
int64_t par_bcast_i64(int64_t v) { return v; }
int64_t par_sum_i64(int64_t v) { return v; }
ptpb_status par_reduce_film(ptpb_film *film)
{
    ptpb_film_sums s;
    return ptpb_film_get_sums(film, &s);
}

#endif

int par_rank(void) { return my_rank; }
int par_size(void) { return ranks; }
