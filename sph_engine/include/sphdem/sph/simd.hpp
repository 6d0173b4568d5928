#pragma once
// A four-lane double vector for the pair loops. The solver's neighbour rows are padded to a
// multiple of four entries, so every pair loop runs in whole vectors and is written once
// against this type: with AVX2 + FMA it maps onto 256-bit intrinsics, elsewhere onto plain
// four-element arrays (which the compiler vectorises as it can). Neighbour data is gathered
// with scalar loads and inserts: on the machines measured here (docs/performance.md) that is
// twice as fast as the hardware gather instruction.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define SPHDEM_SIMD_AVX2 1
#endif

namespace sphdem::sph::simd {

constexpr int kLanes = 4;

#ifdef SPHDEM_SIMD_AVX2
struct V4 {
  __m256d v;
  V4() = default;
  V4(__m256d x) : v(x) {}
  static V4 zero() { return _mm256_setzero_pd(); }
  static V4 all(double a) { return _mm256_set1_pd(a); }
  static V4 load(const double* p) { return _mm256_loadu_pd(p); }
  static V4 gather(const double* p, const std::uint32_t* j) {
    return _mm256_setr_pd(p[j[0]], p[j[1]], p[j[2]], p[j[3]]);
  }
  void store(double* p) const { _mm256_storeu_pd(p, v); }
  friend V4 operator+(V4 a, V4 b) { return _mm256_add_pd(a.v, b.v); }
  friend V4 operator-(V4 a, V4 b) { return _mm256_sub_pd(a.v, b.v); }
  friend V4 operator*(V4 a, V4 b) { return _mm256_mul_pd(a.v, b.v); }
  friend V4 operator/(V4 a, V4 b) { return _mm256_div_pd(a.v, b.v); }
  V4& operator+=(V4 b) { v = _mm256_add_pd(v, b.v); return *this; }
  friend V4 fma(V4 a, V4 b, V4 c) { return _mm256_fmadd_pd(a.v, b.v, c.v); }  // a b + c
  friend V4 max(V4 a, V4 b) { return _mm256_max_pd(a.v, b.v); }
  friend V4 round_nearest(V4 a) { return _mm256_round_pd(a.v, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC); }
  double sum() const {
    const __m128d lo = _mm256_castpd256_pd128(v), hi = _mm256_extractf128_pd(v, 1);
    const __m128d s = _mm_add_pd(lo, hi);
    return _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)));
  }
};
struct M4 {  // lane mask
  __m256d m;
  friend M4 operator&(M4 a, M4 b) { return {_mm256_and_pd(a.m, b.m)}; }
};
inline M4 operator<(V4 a, V4 b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LT_OQ)}; }
inline V4 select(M4 m, V4 a, V4 b) { return _mm256_blendv_pd(b.v, a.v, m.m); }
// Lanes whose index differs from i (the padding entries of a row are j = i).
inline M4 index_ne(const std::uint32_t* j, std::uint32_t i) {
  const __m128i e = _mm_cmpeq_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(j)), _mm_set1_epi32(static_cast<int>(i)));
  return {_mm256_castsi256_pd(_mm256_xor_si256(_mm256_cvtepi32_epi64(e), _mm256_set1_epi64x(-1)))};
}
// 1/sqrt(a) for a > 0: the single-precision estimate (relative error below 4e-4) refined by
// three Newton steps in double, each squaring the error, to round-off (about 1 ulp); about
// half the cost of sqrt and a division.
inline V4 rsqrt(V4 a) {
  V4 y = _mm256_cvtps_pd(_mm_rsqrt_ps(_mm256_cvtpd_ps(a.v)));
  const V4 ha = V4::all(0.5) * a, c = V4::all(1.5);
  for (int it = 0; it < 3; ++it) y = y * (c - ha * y * y);
  return y;
}
// 1/a for finite a != 0 within the single-precision range, likewise: estimate plus three
// Newton steps y (2 - a y).
inline V4 recip(V4 a) {
  V4 y = _mm256_cvtps_pd(_mm_rcp_ps(_mm256_cvtpd_ps(a.v)));
  for (int it = 0; it < 3; ++it) y = y * _mm256_fnmadd_pd(a.v, y.v, _mm256_set1_pd(2.0));
  return y;
}
// Four consecutive doubles at p[j[l]] for the four lanes l, transposed: c[f] holds field f of
// the four records.
inline void load_transposed(const double* const p[4], V4* c) {
  const __m256d r0 = _mm256_loadu_pd(p[0]), r1 = _mm256_loadu_pd(p[1]);
  const __m256d r2 = _mm256_loadu_pd(p[2]), r3 = _mm256_loadu_pd(p[3]);
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  c[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  c[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  c[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  c[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}
#else
struct V4 {
  double v[kLanes];
  static V4 zero() { return all(0.0); }
  static V4 all(double a) { V4 r; for (double& x : r.v) x = a; return r; }
  static V4 load(const double* p) { V4 r; for (int l = 0; l < kLanes; ++l) r.v[l] = p[l]; return r; }
  static V4 gather(const double* p, const std::uint32_t* j) {
    V4 r; for (int l = 0; l < kLanes; ++l) r.v[l] = p[j[l]]; return r;
  }
  void store(double* p) const { for (int l = 0; l < kLanes; ++l) p[l] = v[l]; }
#define SPHDEM_V4_OP(op)                                                     \
  friend V4 operator op(V4 a, V4 b) {                                        \
    V4 r; for (int l = 0; l < kLanes; ++l) r.v[l] = a.v[l] op b.v[l]; return r; \
  }
  SPHDEM_V4_OP(+) SPHDEM_V4_OP(-) SPHDEM_V4_OP(*) SPHDEM_V4_OP(/)
#undef SPHDEM_V4_OP
  V4& operator+=(V4 b) { for (int l = 0; l < kLanes; ++l) v[l] += b.v[l]; return *this; }
  friend V4 fma(V4 a, V4 b, V4 c) { V4 r; for (int l = 0; l < kLanes; ++l) r.v[l] = std::fma(a.v[l], b.v[l], c.v[l]); return r; }
  friend V4 max(V4 a, V4 b) { V4 r; for (int l = 0; l < kLanes; ++l) r.v[l] = a.v[l] > b.v[l] ? a.v[l] : b.v[l]; return r; }
  friend V4 round_nearest(V4 a) { V4 r; for (int l = 0; l < kLanes; ++l) r.v[l] = std::nearbyint(a.v[l]); return r; }
  double sum() const { return (v[0] + v[2]) + (v[1] + v[3]); }
};
struct M4 {
  bool m[kLanes];
  friend M4 operator&(M4 a, M4 b) { M4 r; for (int l = 0; l < kLanes; ++l) r.m[l] = a.m[l] && b.m[l]; return r; }
};
inline M4 operator<(V4 a, V4 b) { M4 r; for (int l = 0; l < kLanes; ++l) r.m[l] = a.v[l] < b.v[l]; return r; }
inline V4 select(M4 m, V4 a, V4 b) { V4 r; for (int l = 0; l < kLanes; ++l) r.v[l] = m.m[l] ? a.v[l] : b.v[l]; return r; }
inline M4 index_ne(const std::uint32_t* j, std::uint32_t i) { M4 r; for (int l = 0; l < kLanes; ++l) r.m[l] = j[l] != i; return r; }
inline V4 rsqrt(V4 a) { V4 r; for (int l = 0; l < kLanes; ++l) r.v[l] = 1.0 / std::sqrt(a.v[l]); return r; }
inline V4 recip(V4 a) { V4 r; for (int l = 0; l < kLanes; ++l) r.v[l] = 1.0 / a.v[l]; return r; }
inline void load_transposed(const double* const p[4], V4* c) {
  for (int f = 0; f < 4; ++f)
    for (int l = 0; l < kLanes; ++l) c[f].v[l] = p[l][f];
}
#endif

// Per-particle data that a pair loop reads of its neighbours j, packed as records of F doubles:
// the first 4 (F / 4) fields in blocks of four (one load each, transposed), the rest as plain
// arrays (gathered). Reading 4 neighbours' 9 fields (2D momentum) then takes 12 loads instead
// of 36.
template <int F>
class Packed {
 public:
  static constexpr int kBlocks = F / 4, kRest = F % 4;
  void resize(std::size_t n) {
    blocks_.resize(n * 4 * kBlocks);
    for (auto& r : rest_) r.resize(n);
  }
  void set(std::size_t i, int f, double value) {
    if (f < 4 * kBlocks) blocks_[(i * kBlocks + f / 4) * 4 + f % 4] = value;
    else rest_[f - 4 * kBlocks][i] = value;
  }
  // All F fields of the four particles j[0..3]: out[f] is field f.
  void load(const std::uint32_t* j, V4* out) const {
    for (int b = 0; b < kBlocks; ++b) {
      const double* p[4];
      for (int l = 0; l < kLanes; ++l) p[l] = blocks_.data() + (static_cast<std::size_t>(j[l]) * kBlocks + b) * 4;
      load_transposed(p, out + 4 * b);
    }
    for (int r = 0; r < kRest; ++r) out[4 * kBlocks + r] = V4::gather(rest_[r].data(), j);
  }

 private:
  std::vector<double> blocks_;
  std::array<std::vector<double>, kRest> rest_;
};

}  // namespace sphdem::sph::simd
