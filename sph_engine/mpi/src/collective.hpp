#pragma once
// Internal helpers of the MPI layer.
#include <mpi.h>

#include <string>

namespace sphdem::sph::mpi {

// Collective error check: every rank of comm calls it; if any rank passes a non-empty
// local_error, all ranks throw std::runtime_error (that rank with its own message, the others
// naming the context), so that no rank is left waiting in a later collective.
void agree(const std::string& local_error, const std::string& context, MPI_Comm comm);

}  // namespace sphdem::sph::mpi
