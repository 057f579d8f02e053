/* LD_PRELOADed by test_cli.sh: an MPI library that grants only MPI_THREAD_SINGLE, which Open MPI
   itself never does, so that fallens' refusal of it can be seen. Uses MPI's profiling interface:
   PMPI_Init_thread is the library's own entry point. */
#include <mpi.h>

int MPI_Init_thread(int* argc, char*** argv, int required, int* provided) {
  (void)required;
  const int rc = PMPI_Init_thread(argc, argv, MPI_THREAD_SINGLE, provided);
  *provided = MPI_THREAD_SINGLE;
  return rc;
}
