#pragma once
// MPI return codes as exceptions. Only communicators whose error handler is MPI_ERRORS_RETURN
// give codes back (the Halo sets it on its own duplicate); with the default handler an MPI
// error aborts the job before any code is seen.
#include <mpi.h>

#include <string>

namespace sphdem::sph::mpi {

// Throws std::runtime_error("<what>: <MPI error text>") unless rc == MPI_SUCCESS.
void check(int rc, const std::string& what);

// Rank and size of comm (thrown on an MPI error).
int comm_rank(MPI_Comm comm);
int comm_size(MPI_Comm comm);

}  // namespace sphdem::sph::mpi
