#pragma once
// Shared pieces of the MPI tests: random clouds made the same on every rank from a seed, a
// particle set holding a slice of them, and gathering values of all ranks.
#include <mpi.h>

#include <array>
#include <cstddef>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphdem/sph/mpi/decomposition.hpp"
#include "sphdem/sph/particles.hpp"

namespace sphdem::sph::mpi::test {

inline int rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
inline int size() {
  int s = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

inline Domain domain(int dim, std::array<double, 3> lo, std::array<double, 3> hi, std::array<bool, 3> periodic) {
  Domain d;
  d.dim = dim;
  d.box.lo = lo;
  d.box.hi = hi;
  d.periodic = periodic;
  return d;
}

// n uniform random points in the box (component-major: x[d][i]), identical on every rank.
inline std::vector<std::vector<double>> cloud(const Domain& dom, std::size_t n, unsigned seed) {
  std::mt19937_64 g(seed);
  std::vector<std::vector<double>> x(dom.dim, std::vector<double>(n));
  for (std::size_t i = 0; i < n; ++i)
    for (int d = 0; d < dom.dim; ++d) {
      std::uniform_real_distribution<double> u(dom.box.lo[d], dom.box.hi[d]);
      x[d][i] = u(g);
    }
  return x;
}

// Field values that are a function of the particle id only, to check that fields travel;
// exact in binary, so that FMA contraction cannot make two evaluations differ.
inline double rho_of(double id) { return 1000.0 + 0.25 * id; }
inline double vel_of(double id, int c) { return id * 0.125 + 1000.0 * c; }

// A particle set with the cloud's particles i = rank, rank + P, ... (not their owners'), fields
// id, position, density (1 comp), velocity (3 comps), in an order unlike the registry sorting.
inline ParticleSet slice(const std::vector<std::vector<double>>& x, int dim, int r, int P) {
  ParticleSet ps;
  ps.declare(FieldSpec{"velocity", 3, "m/s", "", true});
  ps.declare(FieldSpec{"id", 1, "-", "", true});
  ps.declare(FieldSpec{"position", dim, "m", "", true});
  ps.declare(FieldSpec{"density", 1, "kg/m^3", "", true});
  const std::size_t n = x[0].size();
  std::vector<std::size_t> mine;
  for (std::size_t i = static_cast<std::size_t>(r); i < n; i += static_cast<std::size_t>(P)) mine.push_back(i);
  // Reverse, so that sorting by id on arrival is visible.
  std::vector<std::size_t> order(mine.rbegin(), mine.rend());
  ps.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const double id = static_cast<double>(order[k]);
    ps.ptr("id")[k] = id;
    for (int d = 0; d < dim; ++d) ps.ptr("position", d)[k] = x[d][order[k]];
    ps.ptr("density")[k] = rho_of(id);
    for (int c = 0; c < 3; ++c) ps.ptr("velocity", c)[k] = vel_of(id, c);
  }
  return ps;
}

// All ranks' values, in rank order (every rank gets the result).
inline std::vector<double> allgather(const std::vector<double>& v, MPI_Comm comm = MPI_COMM_WORLD) {
  int P = 0;
  MPI_Comm_size(comm, &P);
  int n = static_cast<int>(v.size());
  std::vector<int> cnt(P), dis(P);
  MPI_Allgather(&n, 1, MPI_INT, cnt.data(), 1, MPI_INT, comm);
  int tot = 0;
  for (int q = 0; q < P; ++q) {
    dis[q] = tot;
    tot += cnt[q];
  }
  std::vector<double> out(tot);
  MPI_Allgatherv(v.data(), n, MPI_DOUBLE, out.data(), cnt.data(), dis.data(), MPI_DOUBLE, comm);
  return out;
}

// The message of the exception f() throws ("no exception" if none).
inline std::string what(auto f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no exception";
}

}  // namespace sphdem::sph::mpi::test
