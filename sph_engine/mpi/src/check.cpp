#include "sphdem/sph/mpi/check.hpp"

#include <stdexcept>

#include "collective.hpp"

namespace sphdem::sph::mpi {

void check(int rc, const std::string& what) {
  if (rc == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int len = 0;
  if (MPI_Error_string(rc, text, &len) != MPI_SUCCESS) len = 0;
  throw std::runtime_error(what + ": MPI error " + std::to_string(rc) + " (" + std::string(text, len) + ")");
}

int comm_rank(MPI_Comm comm) {
  int r = 0;
  check(MPI_Comm_rank(comm, &r), "MPI_Comm_rank");
  return r;
}

int comm_size(MPI_Comm comm) {
  int s = 0;
  check(MPI_Comm_size(comm, &s), "MPI_Comm_size");
  return s;
}

void agree(const std::string& local_error, const std::string& context, MPI_Comm comm) {
  int bad = local_error.empty() ? 0 : 1, any = 0;
  check(MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, comm), context + ": error check");
  if (!any) return;
  if (bad) throw std::runtime_error(local_error);
  throw std::runtime_error(context + ": another rank failed (its message names the cause)");
}

}  // namespace sphdem::sph::mpi
