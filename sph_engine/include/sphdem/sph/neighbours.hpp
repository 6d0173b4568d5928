#pragma once
// Cell-linked-list neighbour search (Hockney & Eastwood 1988) with periodic images.
// Particles are binned into cells no smaller than the cutoff; the solver periodically
// reorders its particles by cell (see ParticleSet::permute with `order()`) so that the
// neighbours of a particle sit close together in memory. The neighbour list is a CSR array of
// all j with |x_i - x_j| < cutoff, self included, in a deterministic order (independent of the
// number of threads). Rows can be padded to a multiple of a vector width with entries j = i,
// so that the solver's 4-wide pair loops have no scalar remainder (the solver then keeps self
// out of the list and treats j = i as a null entry).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphdem/sph/simd.hpp"
#ifdef _OPENMP
#include <omp.h>
#endif

namespace sphdem::sph {

template <int D>
class CellList {
 public:
  struct Box {
    std::array<double, D> lo{}, hi{};
    std::array<bool, D> periodic{};
  };

  CellList() = default;
  CellList(const Box& box, double cutoff) { reset(box, cutoff); }

  void reset(const Box& box, double cutoff) {
    box_ = box;
    rc_ = cutoff;
    for (int d = 0; d < D; ++d) {
      if (box_.periodic[d]) {
        const double L = box_.hi[d] - box_.lo[d];
        if (!(L >= 3.0 * rc_))
          throw std::invalid_argument(
              "periodic axis " + std::to_string(d) + " of length " + std::to_string(L) +
              " m must be at least three kernel supports (" + std::to_string(3 * rc_) + " m)");
      }
    }
  }
  const Box& box() const { return box_; }
  double cutoff() const { return rc_; }

  // Minimum-image displacement along periodic axes.
  void wrap_dx(double* dx) const {
    for (int d = 0; d < D; ++d) {
      if (box_.periodic[d]) {
        const double L = box_.hi[d] - box_.lo[d];
        dx[d] -= L * std::nearbyint(dx[d] / L);
      }
    }
  }
  // The same for kLanes displacements at once (the pair loops and the list build).
  void wrap_dx(simd::Vec* dx) const {
    for (int d = 0; d < D; ++d) {
      if (box_.periodic[d]) {
        const double L = box_.hi[d] - box_.lo[d];
        dx[d] = dx[d] - simd::Vec::all(L) * round_nearest(dx[d] * simd::Vec::all(1.0 / L));
      }
    }
  }
  bool any_periodic() const {
    for (int d = 0; d < D; ++d) if (box_.periodic[d]) return true;
    return false;
  }

  // Bins n particles (x[d][i]) into cells. Non-periodic extents follow the particles.
  void bin(const std::array<const double*, D>& x, std::size_t n) {
    n_ = n;
    std::size_t total = 1;
    for (int d = 0; d < D; ++d) {
      if (box_.periodic[d]) {
        glo_[d] = box_.lo[d];
        const double L = box_.hi[d] - box_.lo[d];
        nc_[d] = static_cast<int>(std::floor(L / rc_));
        h_[d] = L / nc_[d];
      } else {
        double lo = 1e300, hi = -1e300;
        for (std::size_t i = 0; i < n; ++i) { lo = std::min(lo, x[d][i]); hi = std::max(hi, x[d][i]); }
        if (n == 0) { lo = 0; hi = 0; }
        if (!std::isfinite(lo) || !std::isfinite(hi))
          throw std::runtime_error("neighbour search: non-finite particle position");
        glo_[d] = lo - 1e-9 * (1.0 + std::abs(lo));
        h_[d] = rc_;
        const double cells = std::floor((hi - glo_[d]) / rc_) + 1.0;
        if (cells > 1e7) throw std::runtime_error("neighbour search: particles spread over too many cells (blow-up?)");
        nc_[d] = static_cast<int>(cells);
      }
      total *= static_cast<std::size_t>(nc_[d]);
    }
    if (total > 200'000'000) throw std::runtime_error("neighbour search: grid too large (blow-up?)");
    cell_of_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::size_t c = 0;
      for (int d = D - 1; d >= 0; --d) {
        int k = static_cast<int>(std::floor((x[d][i] - glo_[d]) / h_[d]));
        if (box_.periodic[d]) { k %= nc_[d]; if (k < 0) k += nc_[d]; }
        k = std::min(std::max(k, 0), nc_[d] - 1);
        c = c * nc_[d] + k;
      }
      cell_of_[i] = static_cast<std::uint32_t>(c);
    }
    cell_start_.assign(total + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++cell_start_[cell_of_[i] + 1];
    for (std::size_t c = 0; c < total; ++c) cell_start_[c + 1] += cell_start_[c];
    order_.resize(n);
    std::vector<std::size_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order_[fill[cell_of_[i]]++] = i;  // stable: keeps index order
    // 32-bit copy for the vector loop of build_list, padded so whole vectors can be read.
    order32_.assign(n + simd::kLanes, 0);
    for (std::size_t s = 0; s < n; ++s) order32_[s] = static_cast<std::uint32_t>(order_[s]);
  }

  // order()[k] is the particle that sorts k-th by cell (input to ParticleSet::permute).
  const std::vector<std::size_t>& order() const { return order_; }

  // Builds the CSR neighbour list of every particle; call after bin() with the same positions.
  void build_list(const std::array<const double*, D>& x) {
    build_list(x, [](std::size_t, std::size_t) { return true; });
  }
  // As above, keeping only the pairs for which keep(i, j) is true.
  // With pad > 1 every row is filled up with j = i to a multiple of pad entries.
  template <class Keep>
  void build_list(const std::array<const double*, D>& x, Keep&& keep, std::size_t pad = 1) {
    const std::size_t n = n_;
    start_.assign(n + 1, 0);
    const double rc2 = rc_ * rc_;
    // One pass into per-thread buffers (a static schedule gives each thread a contiguous block
    // of particles), then a prefix sum and a copy: the order is the same for any thread count.
    int nt = 1;
#ifdef _OPENMP
    nt = omp_get_max_threads();
#endif
    auto& buf = thread_buf_;  // kept between builds: no page faults on every rebuild
    buf.resize(static_cast<std::size_t>(nt));
    std::vector<std::size_t> first(static_cast<std::size_t>(nt), n), used(static_cast<std::size_t>(nt), 0);
#pragma omp parallel num_threads(nt)
    {
      int tid = 0;
#ifdef _OPENMP
      tid = omp_get_thread_num();
#endif
      auto& out = buf[static_cast<std::size_t>(tid)];
      std::size_t cnt = 0;
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        if (first[tid] == n) first[tid] = i;
        const std::size_t before = cnt;
        std::array<int, D> ci;
        std::size_t c = cell_of_[i];
        for (int d = 0; d < D; ++d) { ci[d] = static_cast<int>(c % nc_[d]); c /= nc_[d]; }
        std::array<std::size_t, 27> cells;
        const int nc = cells_around(ci, cells);
        std::size_t cand = 0;
        for (int q = 0; q < nc; ++q) cand += cell_start_[cells[q] + 1] - cell_start_[cells[q]];
        if (out.size() < cnt + cand + pad) out.resize(std::max(2 * out.size(), cnt + cand + pad + 1024));
        std::uint32_t* o = out.data();
        // Candidates in runs of consecutive cells (a row of cells along axis 0 is contiguous in
        // the cell order), tested kLanes at a time; hits are compacted branch-free, in the
        // same order as a scalar scan.
        using simd::Vec;
        Vec xi[D];
        for (int d = 0; d < D; ++d) xi[d] = Vec::all(x[d][i]);
        const Vec rc2v = Vec::all(rc2);
        for (int q = 0; q < nc;) {
          int q2 = q + 1;
          while (q2 < nc && cells[q2] == cells[q2 - 1] + 1) ++q2;
          const std::size_t a = cell_start_[cells[q]], b = cell_start_[cells[q2 - 1] + 1];
          q = q2;
          for (std::size_t s = a; s < b; s += simd::kLanes) {
            const std::uint32_t* jj = order32_.data() + s;
            Vec dx[D];
            for (int d = 0; d < D; ++d) dx[d] = xi[d] - Vec::gather(x[d], jj);
            wrap_dx(dx);
            Vec r2 = Vec::zero();
            for (int d = 0; d < D; ++d) r2 = fma(dx[d], dx[d], r2);
            const int valid = static_cast<int>(std::min<std::size_t>(simd::kLanes, b - s));
            const unsigned hit = simd::bits((r2 < rc2v) & simd::first_lanes(valid));
            for (int l = 0; l < valid; ++l) {
              const std::size_t j = jj[l];
              o[cnt] = jj[l];
              cnt += ((hit >> l) & 1u) & static_cast<unsigned>(static_cast<bool>(keep(i, j)));
            }
          }
        }
        while ((cnt - before) % pad != 0) o[cnt++] = static_cast<std::uint32_t>(i);
        start_[i + 1] = cnt - before;
      }
      used[static_cast<std::size_t>(tid)] = cnt;
    }
    for (std::size_t i = 0; i < n; ++i) start_[i + 1] += start_[i];
    list_.resize(start_[n]);
    for (int t = 0; t < nt; ++t) {
      if (used[t] == 0) continue;
      std::copy(buf[t].begin(), buf[t].begin() + static_cast<std::ptrdiff_t>(used[t]),
                list_.begin() + static_cast<std::ptrdiff_t>(start_[first[t]]));
    }
  }

  std::size_t size() const { return n_; }
  std::size_t begin(std::size_t i) const { return start_[i]; }
  std::size_t end(std::size_t i) const { return start_[i + 1]; }
  std::uint32_t at(std::size_t k) const { return list_[k]; }
  const std::uint32_t* list() const { return list_.data(); }
  const std::size_t* starts() const { return start_.data(); }
  std::size_t pair_count() const { return list_.size(); }

  // Visits every particle j within the cutoff of an arbitrary point p (for interpolation).
  template <class Fn>
  void for_each_near(const double* p, const std::array<const double*, D>& x, Fn&& fn) const {
    std::array<int, D> ci;
    for (int d = 0; d < D; ++d) {
      double q = p[d];
      if (box_.periodic[d]) {
        const double L = box_.hi[d] - box_.lo[d];
        q -= L * std::floor((q - box_.lo[d]) / L);
      }
      int k = static_cast<int>(std::floor((q - glo_[d]) / h_[d]));
      if (box_.periodic[d]) { k %= nc_[d]; if (k < 0) k += nc_[d]; }
      ci[d] = k;
    }
    const double rc2 = rc_ * rc_;
    std::array<std::size_t, 27> cells;
    const int nc = cells_around(ci, cells);
    for (int q = 0; q < nc; ++q) {
      for (std::size_t s = cell_start_[cells[q]]; s < cell_start_[cells[q] + 1]; ++s) {
        const std::size_t j = order_[s];
        double dx[D];
        for (int d = 0; d < D; ++d) dx[d] = p[d] - x[d][j];
        wrap_dx(dx);
        double r2 = 0;
        for (int d = 0; d < D; ++d) r2 += dx[d] * dx[d];
        if (r2 < rc2) fn(j, dx, std::sqrt(r2));
      }
    }
  }

 private:
  // The existing cells among the 3^D around cell ci (periodic axes wrapped), in a fixed order;
  // ci may lie outside the grid along non-periodic axes. Returns how many were written.
  int cells_around(const std::array<int, D>& ci, std::array<std::size_t, 27>& cells) const {
    int nc = 0;
    std::array<int, D> off;
    off.fill(-1);
    while (true) {
      bool valid = true;
      std::size_t cc = 0;
      for (int d = D - 1; d >= 0; --d) {
        int k = ci[d] + off[d];
        if (box_.periodic[d]) { if (k < 0) k += nc_[d]; else if (k >= nc_[d]) k -= nc_[d]; }
        else if (k < 0 || k >= nc_[d]) { valid = false; break; }
        cc = cc * nc_[d] + k;
      }
      if (valid) cells[nc++] = cc;
      int d = 0;
      while (d < D && off[d] == 1) { off[d] = -1; ++d; }
      if (d == D) break;
      ++off[d];
    }
    return nc;
  }

  Box box_{};
  double rc_ = 0;
  std::size_t n_ = 0;
  std::array<double, D> glo_{}, h_{};
  std::array<int, D> nc_{};
  std::vector<std::uint32_t> cell_of_, order32_;
  std::vector<std::size_t> cell_start_, order_;
  std::vector<std::size_t> start_;
  std::vector<std::uint32_t> list_;
  std::vector<std::vector<std::uint32_t>> thread_buf_;
};

}  // namespace sphdem::sph
