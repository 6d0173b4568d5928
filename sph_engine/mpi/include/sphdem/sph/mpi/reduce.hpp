#pragma once
// Global reductions over the ranks of a communicator (all collective).
//  * min / max: exact, so the same bits for any rank count (the time step: every rank takes
//    the global minimum of its stable dt). A NaN on any rank gives NaN (a blow-up is not
//    hidden by the minimum).
//  * sum: MPI_SUM, fast; its rounding depends on the rank count and the reduction tree.
//  * deterministic_sum: the correctly rounded sum of all values of all ranks (exact
//    accumulation in ExactSum, one rounding at the end), hence the same bits for any
//    distribution of the values over any number of ranks; for diagnostics that must agree
//    between runs on 1 and P ranks. Cost: one allreduce of ExactSum::kWords 64-bit integers.
#include <mpi.h>

#include <array>
#include <cstddef>
#include <cstdint>

namespace sphdem::sph::mpi {

double global_min(double local, MPI_Comm comm);
double global_max(double local, MPI_Comm comm);
double global_sum(double local, MPI_Comm comm);
// Of arrays: min/max of the n local values (n may be 0: +inf / -inf) over all ranks.
double global_min(const double* v, std::size_t n, MPI_Comm comm);
double global_max(const double* v, std::size_t n, MPI_Comm comm);

// Exact sum of doubles: a fixed-point integer of 2^-1074 units (the smallest subnormal) spread
// over 32-bit digits held in signed 64-bit words, so that 2^30 additions fit between carry
// propagations and sums of up to 2^31 ranks' accumulators cannot overflow. Inf and NaN are
// counted apart: NaN, or +inf with -inf, gives NaN.
class ExactSum {
 public:
  static constexpr int kDigits = 68;          // 68 * 32 bits cover 2^-1074 .. 2^1102
  static constexpr int kWords = kDigits + 3;  // + counts of NaN, +inf, -inf

  void add(double x);
  void add(const double* v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) add(v[i]);
  }
  void add(const ExactSum& o);
  // The sum rounded once to the nearest double (ties to even); +-inf beyond the double range.
  double value() const;
  // Allreduce over comm: afterwards every rank holds the sum of all ranks' accumulators.
  void allreduce(MPI_Comm comm);

 private:
  void normalize();
  std::array<std::int64_t, kWords> w_{};
  std::uint32_t pending_ = 0;  // additions since the last carry propagation
};

// Correctly rounded sum of the n local values of every rank (collective).
double deterministic_sum(const double* v, std::size_t n, MPI_Comm comm);
double deterministic_sum(double local, MPI_Comm comm);

}  // namespace sphdem::sph::mpi
