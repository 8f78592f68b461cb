/* parallel.h - the ranks of an MPI job for `ptpb render` (apps/parallel.c). Built with
 * MPI (CMake option PTPB_MPI, defines PTPB_HAVE_MPI) and started by an MPI launcher
 * (mpirun sets OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK): the job's ranks; else one
 * rank and no MPI call at all, so the plain command is unchanged. The library knows no
 * MPI: these functions are what ptpb_work's callbacks and the final reduction use. */
#ifndef PTPB_APPS_PARALLEL_H
#define PTPB_APPS_PARALLEL_H

#include <stdint.h>

#include "ptpb.h"

/* MPI_Init when launched by an MPI launcher; call once, before anything else. */
void par_init(int *argc, char ***argv);
void par_finalize(void);
/* Stop every rank (MPI_Abort) with this exit code; a plain exit with one rank. */
void par_abort(int code);
int par_rank(void);
int par_size(void);
/* The OR of every rank's flags (returned on every rank). */
int par_or(int flags);
/* Rank 0's value, on every rank. */
int64_t par_bcast_i64(int64_t v);
/* The sum over the ranks, on every rank. */
int64_t par_sum_i64(int64_t v);
/* Sum every rank's film sums into rank 0's `film` (data, steady, samples), in double,
 * rank 0 first and then ranks 1, 2, ... in order, whatever the arrival order; the other
 * ranks' films are only read. Collective: every rank calls it with a film of the same
 * shape. */
ptpb_status par_reduce_film(ptpb_film *film);

#endif
