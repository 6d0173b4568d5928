#include "sphdem/sph/mpi/reduce.hpp"

#include <bit>
#include <cmath>
#include <limits>

#include "sphdem/sph/mpi/check.hpp"

namespace sphdem::sph::mpi {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double nan_min(double a, double b) { return (std::isnan(a) || std::isnan(b)) ? kNaN : (b < a ? b : a); }
double nan_max(double a, double b) { return (std::isnan(a) || std::isnan(b)) ? kNaN : (b > a ? b : a); }

template <double (*Op)(double, double)>
void elementwise(void* in, void* inout, int* len, MPI_Datatype*) {
  auto* a = static_cast<const double*>(in);
  auto* b = static_cast<double*>(inout);
  for (int i = 0; i < *len; ++i) b[i] = Op(a[i], b[i]);
}
void op_min(void* in, void* inout, int* len, MPI_Datatype* t) { elementwise<&nan_min>(in, inout, len, t); }
void op_max(void* in, void* inout, int* len, MPI_Datatype* t) { elementwise<&nan_max>(in, inout, len, t); }

// MPI_MIN/MAX leave NaN to the implementation; these propagate it. Created once, after
// MPI_Init (first use), left to MPI_Finalize.
template <MPI_User_function* F>
MPI_Op user_op() {
  static MPI_Op op = [] {
    MPI_Op o;
    check(MPI_Op_create(F, 1, &o), "MPI_Op_create");
    return o;
  }();
  return op;
}
MPI_Op min_op() { return user_op<&op_min>(); }
MPI_Op max_op() { return user_op<&op_max>(); }

}  // namespace

double global_min(double local, MPI_Comm comm) {
  double r = 0;
  check(MPI_Allreduce(&local, &r, 1, MPI_DOUBLE, min_op(), comm), "global_min");
  return r;
}
double global_max(double local, MPI_Comm comm) {
  double r = 0;
  check(MPI_Allreduce(&local, &r, 1, MPI_DOUBLE, max_op(), comm), "global_max");
  return r;
}
double global_sum(double local, MPI_Comm comm) {
  double r = 0;
  check(MPI_Allreduce(&local, &r, 1, MPI_DOUBLE, MPI_SUM, comm), "global_sum");
  return r;
}
double global_min(const double* v, std::size_t n, MPI_Comm comm) {
  double m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) m = nan_min(m, v[i]);
  return global_min(m, comm);
}
double global_max(const double* v, std::size_t n, MPI_Comm comm) {
  double m = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) m = nan_max(m, v[i]);
  return global_max(m, comm);
}

void ExactSum::add(double x) {
  const auto b = std::bit_cast<std::uint64_t>(x);
  const bool neg = b >> 63;
  const unsigned e = static_cast<unsigned>((b >> 52) & 0x7ff);
  const std::uint64_t frac = b & ((std::uint64_t{1} << 52) - 1);
  if (e == 0x7ff) {
    ++w_[kDigits + (frac ? 0 : neg ? 2 : 1)];
    return;
  }
  if (e == 0 && frac == 0) return;
  // x = m 2^(pos - 1074), pos >= 0: the exponent of the smallest subnormal is the origin.
  const std::uint64_t m = e ? frac | (std::uint64_t{1} << 52) : frac;
  const unsigned pos = (e ? e : 1) - 1;
  const unsigned k = pos / 32, sh = pos % 32;
  const unsigned __int128 t = static_cast<unsigned __int128>(m) << sh;
  const auto d0 = static_cast<std::int64_t>(static_cast<std::uint64_t>(t) & 0xffffffffu);
  const auto d1 = static_cast<std::int64_t>(static_cast<std::uint64_t>(t >> 32) & 0xffffffffu);
  const auto d2 = static_cast<std::int64_t>(static_cast<std::uint64_t>(t >> 64));
  if (neg) {
    w_[k] -= d0;
    w_[k + 1] -= d1;
    w_[k + 2] -= d2;
  } else {
    w_[k] += d0;
    w_[k + 1] += d1;
    w_[k + 2] += d2;
  }
  // Each addition moves a digit by less than 2^32: 2^30 of them stay below 2^62.
  if (++pending_ >= (1u << 30)) normalize();
}

void ExactSum::normalize() {
  for (int i = 0; i + 1 < kDigits; ++i) {
    const std::int64_t c = w_[i] >> 32;  // floor division by 2^32
    w_[i] -= c * (std::int64_t{1} << 32);
    w_[i + 1] += c;
  }
  pending_ = 0;
}

void ExactSum::add(const ExactSum& o) {
  ExactSum b = o;
  b.normalize();
  normalize();
  for (int i = 0; i < kWords; ++i) w_[i] += b.w_[i];
  normalize();
}

void ExactSum::allreduce(MPI_Comm comm) {
  normalize();  // digits in [0, 2^32): a sum over < 2^31 ranks cannot overflow
  check(MPI_Allreduce(MPI_IN_PLACE, w_.data(), kWords, MPI_INT64_T, MPI_SUM, comm), "ExactSum::allreduce");
  normalize();
}

double ExactSum::value() const {
  const std::int64_t nan = w_[kDigits], pinf = w_[kDigits + 1], ninf = w_[kDigits + 2];
  if (nan > 0 || (pinf > 0 && ninf > 0)) return kNaN;
  if (pinf > 0) return std::numeric_limits<double>::infinity();
  if (ninf > 0) return -std::numeric_limits<double>::infinity();
  ExactSum a = *this;
  a.normalize();
  const bool neg = a.w_[kDigits - 1] < 0;
  if (neg) {
    for (int i = 0; i < kDigits; ++i) a.w_[i] = -a.w_[i];
    a.normalize();
  }
  int top = kDigits - 1;
  while (top >= 0 && a.w_[top] == 0) --top;
  if (top < 0) return 0.0;
  auto digit = [&](int i) { return static_cast<std::uint64_t>(a.w_[i]); };
  auto bit = [&](int i) -> std::uint64_t { return (digit(i >> 5) >> (i & 31)) & 1u; };
  int B = 32 * top + (63 - std::countl_zero(digit(top)));  // leading one, in 2^-1074 units
  double r;
  if (B < 53) {  // at most 53 bits: exact (subnormal or the lowest binade)
    const std::uint64_t M = digit(0) | (kDigits > 1 ? digit(1) << 32 : 0);
    r = std::ldexp(static_cast<double>(M), -1074);
  } else {
    std::uint64_t mant = 0;
    for (int i = B; i >= B - 52; --i) mant = (mant << 1) | bit(i);
    const int rb = B - 53;
    const bool round = bit(rb);
    bool sticky = (digit(rb >> 5) & ((std::uint64_t{1} << (rb & 31)) - 1)) != 0;
    for (int i = 0; i < (rb >> 5) && !sticky; ++i) sticky = a.w_[i] != 0;
    if (round && (sticky || (mant & 1))) {  // to nearest, ties to even
      ++mant;
      if (mant >> 53) {
        mant >>= 1;
        ++B;
      }
    }
    r = std::ldexp(static_cast<double>(mant), B - 52 - 1074);  // +inf beyond the range
  }
  return neg ? -r : r;
}

double deterministic_sum(const double* v, std::size_t n, MPI_Comm comm) {
  ExactSum s;
  s.add(v, n);
  s.allreduce(comm);
  return s.value();
}

double deterministic_sum(double local, MPI_Comm comm) { return deterministic_sum(&local, 1, comm); }

}  // namespace sphdem::sph::mpi
