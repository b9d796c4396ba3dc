/* The few MPI calls dropsph makes, behind a plain C interface (ints,
 * doubles, bytes), so that the Rust side needs no bindings generator and
 * works with any MPI library's mpi.h (OpenMPI, MPICH, Intel MPI).
 * Compiled by build.rs with `mpicc` when the `mpi` feature is on. */
#include <mpi.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int dsph_mpi_init(int *rank, int *size) {
    int provided = 0, inited = 0;
    MPI_Initialized(&inited);
    if (!inited && MPI_Init_thread(NULL, NULL, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
        return 1;
    MPI_Comm_rank(MPI_COMM_WORLD, rank);
    MPI_Comm_size(MPI_COMM_WORLD, size);
    return 0;
}

void dsph_mpi_finalize(void) {
    int fin = 0;
    MPI_Finalized(&fin);
    if (!fin) MPI_Finalize();
}

void dsph_mpi_abort(int code) { MPI_Abort(MPI_COMM_WORLD, code); }

void dsph_mpi_barrier(void) { MPI_Barrier(MPI_COMM_WORLD); }

double dsph_mpi_wtime(void) { return MPI_Wtime(); }

/* op: 0 sum, 1 max, 2 min */
static MPI_Op op_of(int op) { return op == 0 ? MPI_SUM : op == 1 ? MPI_MAX : MPI_MIN; }

void dsph_mpi_allreduce_f64(double *buf, int n, int op) {
    MPI_Allreduce(MPI_IN_PLACE, buf, n, MPI_DOUBLE, op_of(op), MPI_COMM_WORLD);
}

void dsph_mpi_allreduce_i64(int64_t *buf, int n, int op) {
    MPI_Allreduce(MPI_IN_PLACE, buf, n, MPI_INT64_T, op_of(op), MPI_COMM_WORLD);
}

/* Each rank sends scounts[r] bytes (from sbuf at sdispls[r]) to rank r;
 * rcounts must have been exchanged with dsph_mpi_alltoall_i64 first. */
int dsph_mpi_alltoallv(const char *sbuf, const int *scounts, const int *sdispls,
                       char *rbuf, const int *rcounts, const int *rdispls) {
    return MPI_Alltoallv(sbuf, scounts, sdispls, MPI_BYTE, rbuf, rcounts, rdispls,
                         MPI_BYTE, MPI_COMM_WORLD) != MPI_SUCCESS;
}

void dsph_mpi_alltoall_i32(const int *send, int *recv) {
    MPI_Alltoall(send, 1, MPI_INT, recv, 1, MPI_INT, MPI_COMM_WORLD);
}

void dsph_mpi_allgather_i32(int mine, int *all) {
    MPI_Allgather(&mine, 1, MPI_INT, all, 1, MPI_INT, MPI_COMM_WORLD);
}

int dsph_mpi_allgatherv(const char *sbuf, int scount, char *rbuf, const int *rcounts,
                        const int *rdispls) {
    return MPI_Allgatherv(sbuf, scount, MPI_BYTE, rbuf, rcounts, rdispls, MPI_BYTE,
                          MPI_COMM_WORLD) != MPI_SUCCESS;
}

int dsph_mpi_bcast(char *buf, int n, int root) {
    return MPI_Bcast(buf, n, MPI_BYTE, root, MPI_COMM_WORLD) != MPI_SUCCESS;
}
