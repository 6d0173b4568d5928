#pragma once
// The SPH solver, templated on dimension and kernel so that the pair loops are statically
// dispatched. Schemes:
//  * density: summation rho_i = m_i sum_j W_ij; normalised summation (paper eq. 2); continuity
//    (paper eq. 3) with optional delta-SPH diffusion (Molteni & Colagrossi 2009).
//  * momentum: transport-velocity formulation (Adami, Hu & Adams 2013, JCP 241:292), or the
//    paper's stress form (eqs. 4-5) as the symmetric pressure gradient with the laminar
//    viscosity of Morris, Fox & Zhu (1997, JCP 136:214) and optional Monaghan (1992) artificial
//    viscosity.
//  * walls: dummy particles with pressure extrapolated from the fluid and a no-slip velocity
//    mirror (Adami, Hu & Adams 2012, JCP 231:7057).
//  * time: kick-drift-kick velocity Verlet (second order), dt from CFL, viscous and force
//    criteria.
// Fluid-fluid sums are gathers over a full neighbour list: every particle writes only its own
// values, so results do not depend on the number of threads.
//
// Distributed runs (a Distribution, docs/scaling.md): each rank integrates the particles it
// owns, rows [0, n_own_), and holds ghosts after them as neighbours only; the ghosts' fields are
// refreshed after every phase that changes what the next phase reads of a neighbour (sync()),
// the list rebuild migrates particles and plans the halo, and periodic boundaries are explicit
// ghost images (no minimum-image wraps). Without one (dist_ == nullptr) nothing of this runs.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "sphdem/sph/distribution.hpp"
#include "sphdem/sph/kernels.hpp"
#include "sphdem/sph/neighbours.hpp"
#include "sphdem/sph/simulation.hpp"
#include "sphdem/sph/threads.hpp"

namespace sphdem::sph {

template <int D, template <int> class KernelT>
class Solver final : public Simulation {
  using Kern = KernelT<D>;

 public:
  explicit Solver(const Params& p, std::shared_ptr<Distribution> dist = nullptr)
      : p_(p), kern_(p.h), dist_(std::move(dist)) {
    declare_fields();
    build_lattice();
    typename CellList<D>::Box box;
    for (int d = 0; d < D; ++d) {
      box.lo[d] = p_.lo[d];
      box.hi[d] = p_.hi[d];
      box.periodic[d] = p_.periodic[d] && !dist_;  // distributed: periodic images are ghosts
    }
    rc_ = Kern::support * p_.h;
    if (dist_) {
      // A periodic length must hold three supports for the serial minimum image; ghosts need the
      // same (an image must not be its own neighbour twice).
      for (int d = 0; d < D; ++d)
        if (p_.periodic[d] && !(p_.hi[d] - p_.lo[d] >= 3.0 * (rc_ + p_.skin)))
          throw std::invalid_argument(p_.source + ": periodic axis " + std::to_string(d) +
                                      " must be at least three kernel supports plus skins long");
      dist_->partition(ps_, rc_ + p_.skin);
      n_own_ = ps_.size();
      bind();
    }
    cells_.reset(box, rc_ + p_.skin);
    periodic_ = cells_.any_periodic();
    refresh_neighbours(true);
    pair_kernels();
    // Continuity keeps the initial density (hydrostatic or rest); summation recomputes it.
    if (p_.density == DensityMode::Continuity) {
      compute_density_rate();
    } else {
      compute_density();
      sync({"density"});
    }
    apply_eos();
    if (p_.taylor_green && p_.edac) set_taylor_green_pressure();
    sync({"pressure"});
    if (p_.edac) compute_pressure_rate();
    apply_walls();
    sync({"pressure", "density", "velocity"});
    compute_forces();
  }

  // Single phases on the current state, for the pair-loop benchmarks (benchmarks/bench_sph.cpp,
  // roofline); not part of the Simulation interface and not a way to advance a run.
  void bench_pair_kernels() { pair_kernels(); }
  void bench_pressure_rate() { compute_pressure_rate(); }
  void bench_forces() { compute_forces(); }
  // List entries in the rows the fluid loops run over (wall rows excluded).
  std::size_t fluid_row_entries() const {
    std::size_t e = 0;
    for (std::size_t i = 0; i < n_own_; ++i)
      if (is_fluid(i)) e += cells_.end(i) - cells_.begin(i);
    return e;
  }

  const Params& params() const override { return p_; }
  int dimension() const override { return D; }
  ParticleSet& particles() override { return ps_; }
  const ParticleSet& particles() const override { return ps_; }
  std::size_t fluid_count() const override { return n_fluid_total_; }
  std::size_t wall_count() const override { return n_total_ - n_fluid_total_; }
  std::size_t owned_count() const override { return n_own_; }
  Distribution* distribution() const override { return dist_.get(); }
  double time() const override { return t_; }
  long step_count() const override { return step_; }
  const RunStats& stats() const override { return stats_; }
  std::string thread_report() const override { return threads_.describe(); }

  double stable_dt() const override {
    double dt = p_.cfl * p_.h / (p_.c0 + vmax_);
    if (p_.nu > 0) dt = std::min(dt, p_.visc_number * p_.h * p_.h / p_.nu);
    if (amax_ > 0) dt = std::min(dt, p_.force_number * std::sqrt(p_.h / amax_));
    if (p_.dt_max > 0) dt = std::min(dt, p_.dt_max);
    return dt;
  }

  double step(double dt_cap) override {
    // The thread count of this step (threads.hpp: fixed, or chosen from the steps' wall times).
    if (threads_.adaptive() && omp_get_max_threads() != threads_.begin()) omp_set_num_threads(threads_.begin());
    const auto t0 = clock::now();
    double dt = stable_dt();
    if (dt_cap > 0) dt = std::min(dt, dt_cap);
    std::size_t n = n_own_;
    const bool tvf = p_.momentum == MomentumMode::TransportVelocity;
    const bool cont = p_.density == DensityMode::Continuity;
    // Kick (half) and drift.
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_fluid(i)) continue;
      for (int d = 0; d < D; ++d) {
        v_[d][i] += 0.5 * dt * a_[d][i];
        const double vt = tvf ? v_[d][i] + 0.5 * dt * at_[d][i] : v_[d][i];
        if (tvf) vt_[d][i] = vt;
        x_[d][i] += dt * vt;
      }
      if (cont) rho_[i] += 0.5 * dt * drho_[i];
      if (dp_) p_field_[i] += 0.5 * dt * dp_[i];
    }
    move_walls(dt);
    if (!dist_) wrap_periodic();  // distributed: at list rebuilds only (ghosts carry their image shift)
    reflect_at_walls();
    ++step_;
    t_ += dt;
    const auto ta = clock::now();
    double disp = max_displacement();
    if (dist_) disp = dist_->max(disp);  // the rebuild is collective
    if (2.0 * disp > p_.skin) {
      refresh_neighbours(true);
    } else if (dist_) {
      std::vector<std::string> moved{"position", "velocity"};
      if (tvf) moved.emplace_back("transport_velocity");
      if (cont) moved.emplace_back("density");
      if (dp_) moved.emplace_back("pressure");
      sync(moved);
    }
    n = n_own_;  // a rebuild migrates particles
    const auto tb = clock::now();
    pair_kernels();
    const auto t1 = clock::now();
    if (cont) {
      compute_density_rate();
#pragma omp parallel for schedule(static)
      for (std::size_t i = 0; i < n; ++i)
        if (is_fluid(i)) rho_[i] += 0.5 * dt * drho_[i];
    } else {
      compute_density();
    }
    if (dp_) {
      sync({"density"});  // the pressure rate reads the neighbours' volumes
      compute_pressure_rate();
#pragma omp parallel for schedule(static)
      for (std::size_t i = 0; i < n; ++i)
        if (is_fluid(i)) p_field_[i] += 0.5 * dt * dp_[i];
      sync({"pressure"});
    } else {
      apply_eos();
      sync({"density", "pressure"});
    }
    apply_walls();
    if (n_total_ > n_fluid_total_) sync({"pressure", "density", "velocity"});  // the walls' extrapolated state
    const auto t2 = clock::now();
    compute_forces();
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_fluid(i)) continue;
      for (int d = 0; d < D; ++d) v_[d][i] += 0.5 * dt * a_[d][i];
    }
    if (t_ < p_.damping_time) {  // settling phase
      const double f = std::exp(-dt / (0.1 * p_.damping_time));
#pragma omp parallel for schedule(static)
      for (std::size_t i = 0; i < n; ++i)
        if (is_fluid(i)) for (int d = 0; d < D; ++d) v_[d][i] *= f;
    }
    check_state();
    const auto t3 = clock::now();
    stats_.steps = step_;
    stats_.time = t_;
    stats_.integrate_seconds += secs(t0, ta);
    stats_.neighbour_seconds += secs(ta, tb);
    stats_.kernel_seconds += secs(tb, t1);
    stats_.density_seconds += secs(t1, t2);
    stats_.force_seconds += secs(t2, t3);
    stats_.wall_seconds += secs(t0, t3);
    threads_.end(secs(t0, t3));
    stats_.pairs_per_step += (static_cast<double>(cells_.pair_count()) - stats_.pairs_per_step) / step_;
    return dt;
  }

  // Distributed: summed exactly over all ranks, so that the value does not depend on the rank
  // count; serial: in particle order.
  double kinetic_energy() const override {
    double e = 0;
    std::vector<double> terms;
    for (std::size_t i = 0; i < n_own_; ++i) {
      if (!is_fluid(i)) continue;
      double v2 = 0;
      for (int d = 0; d < D; ++d) v2 += v_[d][i] * v_[d][i];
      const double k = 0.5 * m_[i] * v2;
      if (dist_) terms.push_back(k);
      else e += k;
    }
    return dist_ ? exact_sum(terms) : e;
  }
  std::array<double, 3> momentum() const override {
    std::array<double, 3> m{};
    std::array<std::vector<double>, D> terms;
    for (std::size_t i = 0; i < n_own_; ++i)
      if (is_fluid(i))
        for (int d = 0; d < D; ++d) {
          if (dist_) terms[d].push_back(m_[i] * v_[d][i]);
          else m[d] += m_[i] * v_[d][i];
        }
    if (dist_)
      for (int d = 0; d < D; ++d) m[d] = exact_sum(terms[d]);
    return m;
  }

  // out = -M^-1 g; false if M is not safely invertible (|det| below 1e-6 of the product of its
  // diagonal, or a non-negative diagonal: M is negative definite for a full support).
  static bool corrected_gradient(const double (&M)[D][D], const double (&g)[D], double* out) {
    for (int d = 0; d < D; ++d)
      if (!(M[d][d] < 0)) return false;
    if constexpr (D == 2) {
      const double det = M[0][0] * M[1][1] - M[0][1] * M[1][0];
      if (!(std::abs(det) > 1e-6 * M[0][0] * M[1][1])) return false;
      out[0] = -(M[1][1] * g[0] - M[0][1] * g[1]) / det;
      out[1] = -(M[0][0] * g[1] - M[1][0] * g[0]) / det;
    } else {
      const double c00 = M[1][1] * M[2][2] - M[1][2] * M[2][1], c01 = M[1][2] * M[2][0] - M[1][0] * M[2][2],
                   c02 = M[1][0] * M[2][1] - M[1][1] * M[2][0];
      const double det = M[0][0] * c00 + M[0][1] * c01 + M[0][2] * c02;
      if (!(std::abs(det) > 1e-6 * std::abs(M[0][0] * M[1][1] * M[2][2]))) return false;
      const double inv[3][3] = {
          {c00, M[0][2] * M[2][1] - M[0][1] * M[2][2], M[0][1] * M[1][2] - M[0][2] * M[1][1]},
          {c01, M[0][0] * M[2][2] - M[0][2] * M[2][0], M[0][2] * M[1][0] - M[0][0] * M[1][2]},
          {c02, M[0][1] * M[2][0] - M[0][0] * M[2][1], M[0][0] * M[1][1] - M[0][1] * M[1][0]}};
      for (int a = 0; a < 3; ++a) out[a] = -(inv[a][0] * g[0] + inv[a][1] * g[1] + inv[a][2] * g[2]) / det;
    }
    return true;
  }

  // Wall particles take part with their extrapolated pressure and no-slip mirror velocity
  // (Adami et al. 2012), so samples stay second order up to a wall.
  void sample(const double* pts, std::size_t n, FluidSample* out) const override {
    if (dist_) return sample_distributed(pts, n, out);
    const double h = p_.h;
    const Kern kern(h);
    std::array<const double*, D> x;
    for (int d = 0; d < D; ++d) x[d] = x_[d];
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) {
      FluidSample s;
      double sw = 0, sv[D] = {}, srho = 0, sp = 0;
      cells_.for_each_near(pts + 3 * k, x, [&](std::size_t j, const double*, double r) {
        const double W = kern.W(r);
        if (W <= 0) return;
        const double w = W * m_[j] / rho_[j];
        sw += w;
        for (int d = 0; d < D; ++d) sv[d] += w * v_[d][j];
        srho += W * m_[j];
        sp += w * p_field_[j];
        if (is_fluid(j)) ++s.neighbours;
      });
      s.kernel_sum = sw;
      if (sw > 0 && s.neighbours > 0) {
        for (int d = 0; d < D; ++d) s.velocity[d] = sv[d] / sw;
        s.density = srho / sw;
        s.pressure = sp / sw;
        // Gradient of (p - p_sample) with the kernel-gradient correction (Bonet & Lok 1999):
        // grad p = -M^-1 sum_j V_j (p_j - p) F dx_j, M = sum_j V_j F dx_j dx_j^T, exact for a
        // linear field. The plain form (divided by the Shepard sum) was 0.3 % steep in a
        // hydrostatic tank, which is a 30 % error of the net weight of a bead 1 % denser than
        // the fluid (docs/validation.md, coupled stress tests). Falls back to the plain form
        // when M is near singular (too few neighbours, e.g. spray).
        double g[D] = {}, M[D][D] = {};
        cells_.for_each_near(pts + 3 * k, x, [&](std::size_t j, const double* dxp, double r) {
          const double VF = kern.F(r) * m_[j] / rho_[j];
          for (int d = 0; d < D; ++d) {
            g[d] += VF * (p_field_[j] - s.pressure) * dxp[d];
            for (int e = 0; e < D; ++e) M[d][e] += VF * dxp[d] * dxp[e];
          }
        });
        if (!corrected_gradient(M, g, s.grad_p.data()))
          for (int d = 0; d < D; ++d) s.grad_p[d] = g[d] / sw;
      } else {
        s.kernel_sum = 0;
      }
      out[k] = s;
    }
  }

  std::size_t scatter_forces(const double* pts, const double* forces, std::size_t n) override {
    if (dist_) return scatter_distributed(pts, forces, n);
    std::size_t lost = 0;
    const double h = p_.h;
    const Kern kern(h);
    std::array<const double*, D> x;
    for (int d = 0; d < D; ++d) x[d] = x_[d];
    std::vector<std::pair<std::size_t, double>> w;
    for (std::size_t k = 0; k < n; ++k) {  // serial: many points may touch one particle
      w.clear();
      double sw = 0;
      cells_.for_each_near(pts + 3 * k, x, [&](std::size_t j, const double*, double r) {
        if (!is_fluid(j)) return;
        const double wj = kern.W(r) * m_[j] / rho_[j];
        if (wj > 0) { w.emplace_back(j, wj); sw += wj; }
      });
      if (sw <= 0) { ++lost; continue; }
      // The acceleration of the pending half-kick is updated too, so that the impulse over the
      // next step is exactly F dt.
      for (auto& [j, wj] : w)
        for (int d = 0; d < D; ++d) {
          const double df = forces[3 * k + d] * (wj / sw);
          fext_[d][j] += df;
          a_[d][j] += df / m_[j];
        }
    }
    return lost;
  }
  void clear_external_forces() override {
    for (int d = 0; d < D; ++d)
      for (std::size_t i = 0; i < n_own_; ++i) {
        if (is_fluid(i)) a_[d][i] -= fext_[d][i] / m_[i];
        fext_[d][i] = 0.0;
      }
  }
  std::array<double, 3> external_force_total() const override {
    std::array<double, 3> s{};
    if (dist_) {
      for (int d = 0; d < D; ++d) s[d] = exact_sum(std::vector<double>(fext_[d], fext_[d] + n_own_));
      return s;
    }
    for (std::size_t i = 0; i < n_own_; ++i)
      for (int d = 0; d < D; ++d) s[d] += fext_[d][i];
    return s;
  }
  // Distributed: f holds the owned particles' fractions (owned_count() values).
  void set_fluid_fraction(const double* f) override {
    for (std::size_t i = 0; i < n_own_; ++i) {
      if (!is_fluid(i)) continue;
      if (!(f[i] > 0 && f[i] <= 1.0 + 1e-12))
        throw std::invalid_argument("fluid fraction out of (0, 1] at particle " + std::to_string(i));
      m_[i] = m0_[i] * f[i];
      frac_[i] = f[i];
    }
    sync({"mass", "fluid_fraction"});  // the neighbour fields it changes
  }
  void set_fluid_fraction_constant_mass(const double* f, bool start) override {
    const bool cont = p_.density == DensityMode::Continuity;
    for (std::size_t i = 0; i < n_own_; ++i) {
      if (!is_fluid(i)) continue;
      if (!(f[i] > 0 && f[i] <= 1.0 + 1e-12))
        throw std::invalid_argument("fluid fraction out of (0, 1] at particle " + std::to_string(i));
      if (start) {
        m_[i] = m0_[i] * f[i];
        if (cont) rho_[i] *= f[i] / frac_[i];
      }
      frac_[i] = f[i];
    }
    mass_weighted_sum_ = true;
    if (start) sync(cont ? std::vector<std::string>{"mass", "density", "fluid_fraction"}
                         : std::vector<std::string>{"mass", "fluid_fraction"});
    else sync({"fluid_fraction"});
  }
  SolverState solver_state() const override {
    SolverState s;
    s.time = t_;
    s.step = step_;
    s.vmax = vmax_;
    s.amax = amax_;
    s.stats = stats_;
    const std::size_t n = n_own_;
    s.list_positions.resize(D * n);
    for (int d = 0; d < D; ++d) std::copy(x_built_[d].begin(), x_built_[d].begin() + n, s.list_positions.begin() + d * n);
    return s;
  }
  // Distributed: particles() holds any share of the saved particles on each rank (no ghosts, e.g.
  // a checkpoint of another rank count read piecewise); they are migrated to their owners and the
  // list is built afresh, so the run continues to round-off, not bit for bit.
  void restore_state(const SolverState& s) override {
    if (dist_) {
      dist_->forget_ghosts();  // every row is one of the caller's (it may have resized the set)
      bind();
      n_own_ = ps_.size();
      t_ = s.time;
      step_ = s.step;
      vmax_ = s.vmax;
      amax_ = s.amax;
      stats_ = s.stats;
      refresh_neighbours(true);
      return;
    }
    const std::size_t n = ps_.size();
    n_own_ = n;
    if (s.list_positions.size() != D * n)
      throw std::invalid_argument("restore_state: " + std::to_string(s.list_positions.size()) +
                                  " list positions for " + std::to_string(n) + " particles in " +
                                  std::to_string(D) + "D");
    bind();
    n_fluid_ = 0;
    for (std::size_t i = 0; i < n; ++i) n_fluid_ += is_fluid(i);
    t_ = s.time;
    step_ = s.step;
    vmax_ = s.vmax;
    amax_ = s.amax;
    stats_ = s.stats;
    // The list as it was built: same binning and candidate order from the same positions
    // (pf_ and the packed records are recomputed by every step before use).
    std::array<const double*, D> xb;
    for (int d = 0; d < D; ++d) {
      x_built_[d].assign(s.list_positions.begin() + d * n, s.list_positions.begin() + (d + 1) * n);
      xb[d] = x_built_[d].data();
    }
    cells_.bin(xb, n);
    build_pair_list(xb);
  }
  std::vector<MemoryItem> memory_usage() const override {
    std::vector<MemoryItem> m;
    std::size_t fields = 0;
    for (const auto& f : ps_.fields()) fields += f.data.capacity() * sizeof(double);
    m.push_back({"particle fields", fields});
    m.push_back({"neighbour list and cells", cells_.bytes()});
    m.push_back({"pair kernel gradients", pf_.capacity() * sizeof(simd::PairReal)});
    m.push_back({"neighbour records", tvf_pack_.bytes() + edac_pack_.bytes() + stress_pack_.bytes() + cont_pack_.bytes()});
    std::size_t work = rho_new_.capacity() * sizeof(double) + kind_.capacity();
    for (const auto& xb : x_built_) work += xb.capacity() * sizeof(double);
    m.push_back({"work arrays", work});
    return m;
  }
  std::vector<double> fluid_positions() const override {
    std::vector<double> r;
    r.reserve(3 * n_fluid_);
    for (std::size_t i = 0; i < n_own_; ++i) {
      if (!is_fluid(i)) continue;
      for (int d = 0; d < 3; ++d) r.push_back(d < D ? x_[d][i] : 0.0);
    }
    return r;
  }

 private:
  using clock = std::chrono::steady_clock;
  static double secs(clock::time_point a, clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  }

  void declare_fields() {
    auto vec = [&](const char* n, const char* u, const char* d, bool out = true) {
      ps_.declare(FieldSpec{n, D, u, d, out});
    };
    auto sca = [&](const char* n, const char* u, const char* d, bool out = true) {
      ps_.declare(FieldSpec{n, 1, u, d, out});
    };
    sca("id", "-", "particle identity, stable across reorderings");
    sca("kind", "-", "0 fluid, 1 wall");
    vec("position", "m", "particle position");
    vec("velocity", "m/s", "velocity (walls: no-slip mirror velocity used by the viscous term)");
    vec("acceleration", "m/s^2", "momentum-equation acceleration");
    vec("wall_velocity", "m/s", "prescribed wall velocity", false);
    vec("external_force", "N", "force from the coupling layer (paper eq. 11)");
    sca("density", "kg/m^3", "density (walls: from the extrapolated pressure)");
    sca("pressure", "Pa", "pressure (walls: extrapolated from the fluid)");
    sca("mass", "kg", "mass");
    sca("rest_mass", "kg", "mass before fluid-fraction scaling", false);
    sca("fluid_fraction", "-", "local fluid fraction (1 for pure fluid)");
    if (p_.momentum == MomentumMode::TransportVelocity) {
      vec("transport_velocity", "m/s", "advection velocity of the transport-velocity formulation");
      vec("transport_acceleration", "m/s^2", "background-pressure acceleration", false);
    }
    if (p_.density == DensityMode::Continuity) sca("density_rate", "kg/m^3/s", "continuity rate", false);
    if (p_.edac) sca("pressure_rate", "Pa/s", "EDAC pressure rate", false);
  }

  void bind() {
    for (int d = 0; d < D; ++d) {
      x_[d] = ps_.ptr("position", d);
      v_[d] = ps_.ptr("velocity", d);
      a_[d] = ps_.ptr("acceleration", d);
      vw_[d] = ps_.ptr("wall_velocity", d);
      fext_[d] = ps_.ptr("external_force", d);
      if (ps_.has("transport_velocity")) {
        vt_[d] = ps_.ptr("transport_velocity", d);
        at_[d] = ps_.ptr("transport_acceleration", d);
      }
    }
    rho_ = ps_.ptr("density");
    p_field_ = ps_.ptr("pressure");
    m_ = ps_.ptr("mass");
    m0_ = ps_.ptr("rest_mass");
    frac_ = ps_.ptr("fluid_fraction");
    drho_ = ps_.has("density_rate") ? ps_.ptr("density_rate") : nullptr;
    dp_ = ps_.has("pressure_rate") ? ps_.ptr("pressure_rate") : nullptr;
    kindf_ = ps_.ptr("kind");
    kind_.resize(ps_.size());
    for (std::size_t i = 0; i < ps_.size(); ++i) kind_[i] = static_cast<unsigned char>(kindf_[i]);
  }

  void build_lattice() {
    struct P { std::array<double, 3> x, v; int kind; };
    std::vector<P> pts;
    const double dx = p_.dx;
    // Fluid blocks: lattice points at lo + (k + 1/2) dx inside the block.
    for (const auto& b : p_.blocks) {
      std::array<long, 3> nk{1, 1, 1};
      for (int d = 0; d < D; ++d) nk[d] = static_cast<long>(std::floor((b.hi[d] - b.lo[d]) / dx + 1e-6));
      for (long k2 = 0; k2 < nk[2]; ++k2)
        for (long k1 = 0; k1 < nk[1]; ++k1)
          for (long k0 = 0; k0 < nk[0]; ++k0) {
            P q{};
            const long kk[3] = {k0, k1, k2};
            for (int d = 0; d < D; ++d) q.x[d] = b.lo[d] + (kk[d] + 0.5) * dx;
            q.v = b.velocity;
            q.kind = 0;
            pts.push_back(q);
          }
    }
    // Walls: lattice continued outward by `layers` on walled sides.
    const int L = p_.wall_layers;
    std::array<long, 3> lo{0, 0, 0}, hi{1, 1, 1};
    for (int d = 0; d < D; ++d) {
      const long n = static_cast<long>(std::llround((p_.hi[d] - p_.lo[d]) / dx));
      lo[d] = p_.wall[2 * d] ? -L : 0;
      hi[d] = p_.wall[2 * d + 1] ? n + L : n;
    }
    for (int d = 0; d < D; ++d) {
      wall_lo_[d] = p_.lo[d] + lo[d] * dx;
      wall_hi_[d] = p_.lo[d] + hi[d] * dx;
    }
    for (int s = 0; s < 2 * D; ++s)
      for (int d = 0; d < D; ++d) moving_walls_ = moving_walls_ || (p_.wall[s] && p_.wall_velocity[s][d] != 0.0);
    for (long k2 = lo[2]; k2 < hi[2]; ++k2)
      for (long k1 = lo[1]; k1 < hi[1]; ++k1)
        for (long k0 = lo[0]; k0 < hi[0]; ++k0) {
          const long kk[3] = {k0, k1, k2};
          const long n[3] = {static_cast<long>(std::llround((p_.hi[0] - p_.lo[0]) / dx)),
                             static_cast<long>(std::llround((p_.hi[1] - p_.lo[1]) / dx)),
                             static_cast<long>(std::llround((p_.hi[2] - p_.lo[2]) / dx))};
          // Corners belong to the wall of the highest axis: a lid on y_max (z_max in 3D)
          // then slides over the corners, as a real lid over the side walls does, and the
          // wall velocity has no jump inside the lid (which would act as a mass source).
          int side = -1;
          for (int d = D - 1; d >= 0 && side < 0; --d) {
            if (kk[d] < 0) side = 2 * d;
            else if (kk[d] >= n[d]) side = 2 * d + 1;
          }
          if (side < 0) continue;
          P q{};
          for (int d = 0; d < D; ++d) q.x[d] = p_.lo[d] + (kk[d] + 0.5) * dx;
          q.v = p_.wall_velocity[side];
          q.kind = 1;
          pts.push_back(q);
        }
    // Random perturbation of fluid particles (stress tests).
    if (p_.perturbation > 0) {
      std::mt19937_64 rng(static_cast<std::uint64_t>(p_.seed));
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      for (auto& q : pts)
        if (q.kind == 0)
          for (int d = 0; d < D; ++d) q.x[d] += p_.perturbation * dx * u(rng);
    }
    ps_.resize(pts.size());
    bind();
    const double vol = std::pow(dx, D);
    n_fluid_ = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      ps_.ptr("id")[i] = static_cast<double>(i);
      kindf_[i] = pts[i].kind;
      kind_[i] = static_cast<unsigned char>(pts[i].kind);
      if (pts[i].kind == 0) ++n_fluid_;
      for (int d = 0; d < D; ++d) {
        x_[d][i] = pts[i].x[d];
        v_[d][i] = pts[i].v[d];
        vw_[d][i] = pts[i].v[d];
        if (vt_[d]) vt_[d][i] = pts[i].v[d];
      }
      double rho = p_.rho0;
      if (p_.hydrostatic && pts[i].kind == 0) rho = hydrostatic_density(pts[i].x);
      if constexpr (D == 2) {
        if (p_.taylor_green && pts[i].kind == 0) {
          const double L = p_.hi[0] - p_.lo[0], k = 2.0 * std::numbers::pi / L, U = p_.tg_amplitude;
          const double X = pts[i].x[0] - p_.lo[0], Y = pts[i].x[1] - p_.lo[1];
          const double u = -U * std::cos(k * X) * std::sin(k * Y), w = U * std::sin(k * X) * std::cos(k * Y);
          v_[0][i] = u;
          v_[1][i] = w;
          if (vt_[0]) { vt_[0][i] = u; vt_[1][i] = w; }
        }
      }
      rho_[i] = rho;
      m0_[i] = m_[i] = (p_.density == DensityMode::Continuity ? rho : p_.rho0) * vol;
      frac_[i] = 1.0;
    }
    if (n_fluid_ == 0) throw std::invalid_argument(p_.source + ": the fluid blocks contain no particles");
    n_own_ = ps_.size();
    n_total_ = ps_.size();
    n_fluid_total_ = n_fluid_;
    wrap_periodic();
  }

  double hydrostatic_density(const std::array<double, 3>& x) const {
    // Free surface at the top (against gravity) of the block that contains x.
    double gmag = 0;
    for (int d = 0; d < D; ++d) gmag += p_.gravity[d] * p_.gravity[d];
    gmag = std::sqrt(gmag);
    if (gmag == 0) return p_.rho0;
    for (const auto& b : p_.blocks) {
      bool in = true;
      for (int d = 0; d < D; ++d) in = in && x[d] >= b.lo[d] && x[d] <= b.hi[d];
      if (!in) continue;
      double depth = 0;  // distance below the block's top face along -g
      for (int d = 0; d < D; ++d) {
        const double gd = -p_.gravity[d] / gmag;  // unit vector up
        const double top = gd > 0 ? b.hi[d] : b.lo[d];
        depth += (top - x[d]) * gd;
      }
      return p_.eos.density(p_.eos.pressure(p_.rho0) + p_.rho0 * gmag * depth);
    }
    return p_.rho0;
  }

  // The Taylor-Green pressure -rho U^2 (cos 2kx + cos 2ky) / 4 (k = 2 pi / L), where pressure is
  // a field of its own (EDAC); with an equation of state it follows from the density instead.
  void set_taylor_green_pressure() {
    if constexpr (D == 2) {
      const double L = p_.hi[0] - p_.lo[0], k = 2.0 * std::numbers::pi / L, U = p_.tg_amplitude;
      for (std::size_t i = 0; i < ps_.size(); ++i)
        if (is_fluid(i))
          p_field_[i] = p_.eos.pressure(p_.rho0) - p_.rho0 * U * U *
                        (std::cos(2 * k * (x_[0][i] - p_.lo[0])) + std::cos(2 * k * (x_[1][i] - p_.lo[1]))) / 4.0;
    }
  }

  void wrap_periodic() {
    const std::size_t n = n_own_;
    for (int d = 0; d < D; ++d) {
      if (!p_.periodic[d]) continue;
      const double L = p_.hi[d] - p_.lo[d];
#pragma omp parallel for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        double& q = x_[d][i];
        if (q < p_.lo[d]) q += L;
        else if (q >= p_.hi[d]) q -= L;
      }
    }
  }

  void refresh_neighbours(bool reorder) {
    if (dist_) return refresh_distributed(reorder);
    std::array<const double*, D> x;
    for (int d = 0; d < D; ++d) x[d] = x_[d];
    cells_.bin(x, ps_.size());
    if (reorder) {
      ps_.permute(cells_.order());
      for (std::size_t i = 0; i < ps_.size(); ++i) kind_[i] = static_cast<unsigned char>(kindf_[i]);
      cells_.permuted();
    }
    build_pair_list(x);
    for (int d = 0; d < D; ++d) x_built_[d].assign(x_[d], x_[d] + ps_.size());
    ++stats_.list_builds;
  }
  // The list from binned positions x (also restore_state's rebuild).
  void build_pair_list(const std::array<const double*, D>& x) {
    // Walls only ever sum over fluid neighbours. Self is left out (the density sums add it
    // analytically) and rows are padded with j = i to a multiple of the vector width: every
    // pair loop then runs in whole vectors, and j = i is an exact null entry (W = F = 0).
    cells_.build_list(x, typename CellList<D>::Filter{true, kind_.data()}, kRowPad);
  }

  // Largest displacement of a particle since the lists were built (periodic images folded).
  double max_displacement() const {
    const std::size_t n = n_own_;
    double m2 = 0;
#pragma omp parallel for schedule(static) reduction(max : m2)
    for (std::size_t i = 0; i < n; ++i) {
      double dx[D], r2 = 0;
      for (int d = 0; d < D; ++d) dx[d] = x_[d][i] - x_built_[d][i];
      if (periodic_) cells_.wrap_dx(dx);
      for (int d = 0; d < D; ++d) r2 += dx[d] * dx[d];
      m2 = std::max(m2, r2);
    }
    return std::sqrt(m2);
  }

  // F = (1/r) dW/dr of every entry of the fluid rows at the current positions, computed once
  // per step and shared by the rate and force loops (zero beyond the support). Wall rows and
  // the normalised density compute their W where they use it, so no W is stored.
  void pair_kernels() {
    const std::size_t np = inline_f_ ? 0 : cells_.extent();
    if (pf_.size() < np || pf_.size() > np + np / 4) { pf_.resize(np); pf_.shrink_to_fit(); }
    rho_new_.resize(ps_.size());
    // The plain summation density is summed here, on the fly.
    const bool sum = p_.density == DensityMode::Summation;
    if (sum && mass_weighted_sum_) {  // unequal masses (fluid fraction, constant mass)
      if (inline_f_) periodic_ ? pair_kernels_impl<true, true, false, true>() : pair_kernels_impl<false, true, false, true>();
      else periodic_ ? pair_kernels_impl<true, true, true, true>() : pair_kernels_impl<false, true, true, true>();
      return;
    }
    if (inline_f_) {
      if (!sum) return;
      periodic_ ? pair_kernels_impl<true, true, false>() : pair_kernels_impl<false, true, false>();
      return;
    }
    if (periodic_) sum ? pair_kernels_impl<true, true, true>() : pair_kernels_impl<true, false, true>();
    else sum ? pair_kernels_impl<false, true, true>() : pair_kernels_impl<false, false, true>();
  }
  // MassW: the summation density sum_j m_j W_ij instead of m_i sum_j W_ij (the two are the same
  // for equal masses; with the masses eq. 13 set from the fluid fraction they differ, and a
  // light particle among heavier ones would otherwise see itself rarefied).
  template <bool Periodic, bool Sum, bool Store, bool MassW = false>
  void pair_kernels_impl() {
    using simd::Vec;
    const std::size_t n = n_own_;
    const std::uint32_t* __restrict list = cells_.list();
    const std::size_t* __restrict start = cells_.starts();
    const std::size_t* __restrict stop = cells_.stops();
    simd::PairReal* __restrict pf = pf_.data();
    double* __restrict rho_new = rho_new_.data();
    const unsigned char* __restrict kind = kind_.data();
    std::array<const double* __restrict, D> x;
    for (int d = 0; d < D; ++d) x[d] = x_[d];
    const double h = p_.h, rc = rc_;
#pragma omp parallel
    {
      // Thread-local copies: the compiler then keeps the kernel constants in registers
      // (through a shared object it must reload them after every store).
      const Kern kern(h);
      [[maybe_unused]] const double w0 = kern.W(0.0);  // the self term (not in the list)
      const Vec rc2 = Vec::all(rc * rc), zero = Vec::zero();
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        if (kind[i] != 0) continue;
        Vec xi[D];
        for (int d = 0; d < D; ++d) xi[d] = Vec::all(x[d][i]);
        Vec wsum = zero;
        for (std::size_t k = start[i]; k < stop[i]; k += simd::kLanes) {
          const std::uint32_t* j = list + k;
          Vec dx[D];
          for (int d = 0; d < D; ++d) dx[d] = xi[d] - Vec::gather(x[d], j);
          if constexpr (Periodic) cells_.wrap_dx(dx);
          Vec r2 = dx[0] * dx[0];
          for (int d = 1; d < D; ++d) r2 = fma(dx[d], dx[d], r2);
          Vec w, f;
          kern.WF4(r2, w, f);
          // Padding entries (j = i) and entries beyond the support are exact zeros.
          const simd::Mask in = (r2 < rc2) & simd::index_ne(j, static_cast<std::uint32_t>(i));
          if constexpr (Sum) {
            if constexpr (MassW) wsum = fma(Vec::gather(m_, j), select(in, w, zero), wsum);
            else wsum += select(in, w, zero);
          }
          if constexpr (Store) select(in, f, zero).store(pf + k);
        }
        if constexpr (Sum) {
          if constexpr (MassW) rho_new[i] = m_[i] * w0 + wsum.sum();
          else rho_new[i] = m_[i] * (w0 + wsum.sum());
        }
      }
    }
  }

  // F of kLanes list entries: computed here from r^2 (InlineF), or loaded from pair_kernels'
  // store. Inline, padding entries (r = 0) and entries beyond the support need no mask: the
  // first multiply an exactly zero displacement in every pair term, the second have F = 0.
  template <bool InlineF>
  static simd::Vec pair_f(simd::Vec r2, const simd::PairReal* stored, const Kern& kern) {
    if constexpr (InlineF) {
      simd::Vec w, f;
      kern.WF4(r2, w, f);
      return f;
    } else {
      return simd::Vec::load(stored);
    }
  }

  // Displacement x_i - x_j with periodic images.
  void disp(std::size_t i, std::size_t j, double* dx) const {
    for (int d = 0; d < D; ++d) dx[d] = x_[d][i] - x_[d][j];
    if (periodic_) cells_.wrap_dx(dx);
  }

  // Summation density (rho_i = m_i sum_j W_ij) is summed by pair_kernels; the normalised
  // summation of paper eq. 2, sum_j m_j W_ij / sum_j (m_j / rho_j) W_ij, is summed here.
  void compute_density() {
    const std::size_t n = n_own_;
    if (p_.density == DensityMode::NormalisedSummation) {
      const Kern kern(p_.h);
      const double w0 = kern.W(0.0);  // the self term (not in the list)
      const std::uint32_t* __restrict list = cells_.list();
      const std::size_t* __restrict start = cells_.starts();
    const std::size_t* __restrict stop = cells_.stops();
      using simd::Vec;
      const Vec rc2 = Vec::all(rc_ * rc_), zero = Vec::zero();
#pragma omp parallel for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        if (!is_fluid(i)) continue;
        Vec s = zero, sv = zero, xi[D];
        for (int d = 0; d < D; ++d) xi[d] = Vec::all(x_[d][i]);
        for (std::size_t k = start[i]; k < stop[i]; k += simd::kLanes) {
          const std::uint32_t* j = list + k;
          Vec dx[D];
          for (int d = 0; d < D; ++d) dx[d] = xi[d] - Vec::gather(x_[d], j);
          if (periodic_) cells_.wrap_dx(dx);
          Vec r2 = dx[0] * dx[0];
          for (int d = 1; d < D; ++d) r2 = fma(dx[d], dx[d], r2);
          Vec w, f;
          kern.WF4(r2, w, f);
          w = select((r2 < rc2) & simd::index_ne(j, static_cast<std::uint32_t>(i)), w, zero);
          const Vec mj = Vec::gather(m_, j);
          s = fma(mj, w, s);
          sv = fma(mj / Vec::gather(rho_, j), w, sv);
        }
        rho_new_[i] = (m_[i] * w0 + s.sum()) / (m_[i] / rho_[i] * w0 + sv.sum());
      }
    }
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i)
      if (is_fluid(i)) rho_[i] = rho_new_[i];
  }

  // The delta-SPH diffusion acts on the density the equation of state sees, rho / eps (the
  // intrinsic density; rho is the superficial one with a fluid fraction eps < 1), and returns
  // eps times its rate: its rest state is then the equilibrium rho / eps = hydrostatic, not a
  // uniform rho that fills each bead's fluid-fraction dip (docs/physics-coupling-choices.md,
  // "Fluid fraction"). Bit for bit the plain form where eps = 1. Ghost rows (distributed runs)
  // carry no fraction and count as eps = 1.
  double frac_or_one(std::size_t i) const { return frac_[i] > 0 ? frac_[i] : 1.0; }
  double intrinsic_density(std::size_t i) const { return rho_[i] / frac_or_one(i); }

  // Continuity (paper eq. 3), d rho_i/dt = rho_i sum_j V_j (u_i - u_j).dx F, with the optional
  // delta-SPH diffusion; a branch-free vector loop over packed records (padding entries have
  // dx = 0 and add exact zeros).
  void compute_density_rate() {
    const std::size_t n = ps_.size();  // records of owned particles and ghosts
    const double ramp = wall_factor();
    // Neighbour records: position, divergence velocity (fluid: the advection velocity, which is
    // the transport velocity under TVF since that is what moves the particles; walls: their own
    // velocity, not the no-slip mirror, Adami et al. 2012), volume, density, 1 for fluid.
    auto& pk = cont_pack_;
    pk.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      for (int d = 0; d < D; ++d) {
        pk.set(i, d, x_[d][i]);
        pk.set(i, D + d, is_fluid(i) ? (vt_[d] ? vt_[d][i] : v_[d][i]) : ramp * vw_[d][i]);
      }
      pk.set(i, 2 * D, m_[i] / rho_[i]);
      pk.set(i, 2 * D + 1, intrinsic_density(i));
      pk.set(i, 2 * D + 2, is_fluid(i) ? 1.0 : 0.0);
    }
    const bool diff = p_.delta > 0;
    if (inline_f_) diff ? cont_dispatch<true, true>() : cont_dispatch<false, true>();
    else diff ? cont_dispatch<true, false>() : cont_dispatch<false, false>();
  }
  template <bool Diffusion, bool InlineF>
  void cont_dispatch() {
    if (periodic_) density_rate_loop<true, Diffusion, InlineF>();
    else density_rate_loop<false, Diffusion, InlineF>();
  }
  template <bool Periodic, bool Diffusion, bool InlineF>
  void density_rate_loop() {
    using simd::Vec;
    const std::size_t n = n_own_;
    const double h = p_.h;
    const std::uint32_t* __restrict list = cells_.list();
    const std::size_t* __restrict start = cells_.starts();
    const std::size_t* __restrict stop = cells_.stops();
    const simd::PairReal* __restrict pf = pf_.data();
    const auto& pk = cont_pack_;
    const double dcoef = 2.0 * p_.delta * h * p_.c0;
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_fluid(i)) continue;
      [[maybe_unused]] const Kern kern = kern_;
      const Vec zero = Vec::zero(), rhoi = Vec::all(intrinsic_density(i));
      [[maybe_unused]] const Vec eta2 = Vec::all(0.01 * h * h);
      // Fourtakas et al. (2019): diffuse only the departure from the hydrostatic density
      // difference rho0 g.(x_j - x_i) / c0^2, so that a fluid at rest stays at rest.
      [[maybe_unused]] Vec ghyd[D];
      for (int d = 0; d < D; ++d) ghyd[d] = Vec::all(-p_.rho0 * p_.gravity[d] / (p_.c0 * p_.c0));
      Vec xi[D], ui[D], sdiv = zero, sdiff = zero;
      for (int d = 0; d < D; ++d) {
        xi[d] = Vec::all(x_[d][i]);
        ui[d] = Vec::all(vt_[d] ? vt_[d][i] : v_[d][i]);
      }
      for (std::size_t k = start[i]; k < stop[i]; k += simd::kLanes) {
        Vec q[2 * D + 3];
        pk.load(list + k, q);
        Vec dx[D];
        for (int d = 0; d < D; ++d) dx[d] = xi[d] - q[d];
        if constexpr (Periodic) cells_.wrap_dx(dx);
        Vec r2 = dx[0] * dx[0], vdotx = (ui[0] - q[D]) * dx[0];
        for (int d = 1; d < D; ++d) { r2 = fma(dx[d], dx[d], r2); vdotx = fma(ui[d] - q[D + d], dx[d], vdotx); }
        const Vec F = pair_f<InlineF>(r2, pf + k, kern), Vj = q[2 * D];
        sdiv = fma(Vj * vdotx, F, sdiv);
        if constexpr (Diffusion) {
          Vec drho_h = ghyd[0] * dx[0];
          for (int d = 1; d < D; ++d) drho_h = fma(ghyd[d], dx[d], drho_h);
          // Only fluid neighbours diffuse (q[2D + 2] is 1 for fluid, 0 for walls).
          const Vec w = q[2 * D + 2] * Vj * (q[2 * D + 1] - rhoi - drho_h);
          sdiff = sdiff - w * r2 * F * recip(r2 + eta2);
        }
      }
      drho_[i] = rho_[i] * sdiv.sum() + frac_or_one(i) * dcoef * sdiff.sum();
    }
  }

  // EDAC (Ramachandran & Puri 2019, eq. 11): dp/dt = -rho c0^2 div(v) + nu_e lap(p), with the
  // divergence of the advection velocity (walls with their own velocity) and the Morris form of
  // the Laplacian, 2 sum_j V_j (p_i - p_j) F_ij r^2 / (r^2 + eta^2); nu_e = alpha h c0 / 8.
  void compute_pressure_rate() {
    if (inline_f_) periodic_ ? pressure_rate_impl<true, true>() : pressure_rate_impl<false, true>();
    else periodic_ ? pressure_rate_impl<true, false>() : pressure_rate_impl<false, false>();
  }
  template <bool Periodic, bool InlineF>
  void pressure_rate_impl() {
    const std::size_t n = n_own_;
    const double h = p_.h, c2 = p_.c0 * p_.c0;
    const double nue = p_.edac_alpha * h * p_.c0 / 8.0, ramp = wall_factor();
    // Neighbour records: position, divergence velocity (fluid: advection velocity; walls: their
    // own velocity, so the pair loop is branch-free), volume, pressure. The padding entries
    // (j = i) and entries beyond the support add exact zeros (F = 0).
    auto& pk = edac_pack_;
    pk.resize(ps_.size());
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < ps_.size(); ++i) {
      for (int d = 0; d < D; ++d) {
        pk.set(i, d, x_[d][i]);
        pk.set(i, D + d, is_fluid(i) ? (vt_[d] ? vt_[d][i] : v_[d][i]) : ramp * vw_[d][i]);
      }
      pk.set(i, 2 * D, m_[i] / rho_[i]);
      pk.set(i, 2 * D + 1, p_field_[i]);
    }
    const std::uint32_t* __restrict list = cells_.list();
    const std::size_t* __restrict start = cells_.starts();
    const std::size_t* __restrict stop = cells_.stops();
    const simd::PairReal* __restrict pf = pf_.data();
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_fluid(i)) continue;
      using simd::Vec;
      Vec div = Vec::zero(), lap = Vec::zero(), xi[D], ui[D];
      for (int d = 0; d < D; ++d) {
        xi[d] = Vec::all(x_[d][i]);
        ui[d] = Vec::all(vt_[d] ? vt_[d][i] : v_[d][i]);
      }
      const Vec pi = Vec::all(p_field_[i]), eta2 = Vec::all(0.01 * h * h);
      [[maybe_unused]] const Kern kern = kern_;
      for (std::size_t k = start[i]; k < stop[i]; k += simd::kLanes) {
        Vec q[2 * D + 2];
        pk.load(list + k, q);
        Vec dx[D];
        for (int d = 0; d < D; ++d) dx[d] = xi[d] - q[d];
        if constexpr (Periodic) cells_.wrap_dx(dx);
        Vec vdotx = (ui[0] - q[D]) * dx[0];
        for (int d = 1; d < D; ++d) vdotx = fma(ui[d] - q[D + d], dx[d], vdotx);
        Vec r2 = dx[0] * dx[0];
        for (int d = 1; d < D; ++d) r2 = fma(dx[d], dx[d], r2);
        const Vec Vj = q[2 * D], F = pair_f<InlineF>(r2, pf + k, kern);
        div = fma(Vj * vdotx, F, div);
        // Morris's factor r^2 / (r^2 + eta^2) = 1 - eta^2 / (r^2 + eta^2), eta^2 = 0.01 h^2.
        const Vec morris = Vec::all(1.0) - eta2 * recip(r2 + eta2);
        lap = fma(Vj * (pi - q[2 * D + 1]), F * morris, lap);
      }
      dp_[i] = rho_[i] * c2 * div.sum() + nue * 2.0 * lap.sum();
    }
  }

  void apply_eos() {
    const std::size_t n = n_own_;
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i)
      if (is_fluid(i)) p_field_[i] = p_.eos.pressure(rho_[i] / frac_[i]);
  }

  // Adami, Hu & Adams (2012) eq. 27: wall pressure from the fluid, including the hydrostatic
  // part (g - a_wall) . sum rho_f r_wf W; walls move at constant velocity so a_wall = 0.
  // Moving walls slide along themselves: their particles advance with the prescribed velocity
  // and wrap around the wall's own extent (a conveyor), so the fluid sees a lattice that moves
  // with the wall rather than a static one it must slide over. Only tangential motion exists.
  void move_walls(double dt) {
    if (!moving_walls_) return;
    const double ramp = 0.5 * (wall_factor() + wall_factor_at(t_ + dt));
    for (std::size_t i = 0; i < n_own_; ++i) {
      if (!is_wall(i)) continue;
      for (int d = 0; d < D; ++d) {
        if (vw_[d][i] == 0.0) continue;
        double& q = x_[d][i];
        q += dt * ramp * vw_[d][i];
        if (!p_.periodic[d]) {
          const double L = wall_hi_[d] - wall_lo_[d];
          if (q >= wall_hi_[d]) q -= L;
          else if (q < wall_lo_[d]) q += L;
        }
      }
    }
  }
  // Safety net, not a boundary model: a fluid particle that drifts across the plane of a box
  // wall (its dummy particles failed to hold it, as happens rarely at the corner where the
  // lid drags fluid into the side wall at h = 1.2 dx) is mirrored back inside, with its
  // normal velocity reversed. Counted in the run statistics and reported at the end of a run.
  void reflect_at_walls() {
    long count = 0;
    const std::size_t n = n_own_;
    for (int d = 0; d < D; ++d) {
      if (p_.periodic[d]) continue;
      for (int side = 0; side < 2; ++side) {
        if (!p_.wall[2 * d + side]) continue;
        const double plane = side == 0 ? p_.lo[d] : p_.hi[d], sign = side == 0 ? 1.0 : -1.0;
#pragma omp parallel for schedule(static) reduction(+ : count)
        for (std::size_t i = 0; i < n; ++i) {
          if (!is_fluid(i) || sign * (x_[d][i] - plane) >= 0.0) continue;
          x_[d][i] = 2.0 * plane - x_[d][i];
          v_[d][i] = sign * std::abs(v_[d][i]);
          if (vt_[d]) vt_[d][i] = sign * std::abs(vt_[d][i]);
          ++count;
        }
      }
    }
    stats_.wall_reflections += count;
  }

  double wall_factor_at(double t) const {
    if (p_.wall_ramp <= 0 || t >= p_.wall_ramp) return 1.0;
    return 0.5 * (1.0 - std::cos(std::numbers::pi * t / p_.wall_ramp));
  }

  double wall_factor() const {
    if (p_.wall_ramp <= 0 || t_ >= p_.wall_ramp) return 1.0;
    return 0.5 * (1.0 - std::cos(std::numbers::pi * t_ / p_.wall_ramp));
  }

  void apply_walls() {
    const std::size_t n = n_own_;
    const double h = p_.h, ramp = wall_factor();
    const Kern kern(h);
    const std::uint32_t* __restrict list = cells_.list();
    const std::size_t* __restrict start = cells_.starts();
    const std::size_t* __restrict stop = cells_.stops();
    using simd::Vec;
    const Vec rc2 = Vec::all(rc_ * rc_), zero = Vec::zero();
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_wall(i)) continue;
      // Wall rows hold fluid neighbours only (and padding j = i, masked out).
      Vec vsw = zero, vsp = zero, vsrg = zero, vsv[D], xi[D];
      for (int d = 0; d < D; ++d) { vsv[d] = zero; xi[d] = Vec::all(x_[d][i]); }
      for (std::size_t k = start[i]; k < stop[i]; k += simd::kLanes) {
        const std::uint32_t* j = list + k;
        Vec dx[D];
        for (int d = 0; d < D; ++d) dx[d] = xi[d] - Vec::gather(x_[d], j);
        if (periodic_) cells_.wrap_dx(dx);
        Vec r2 = dx[0] * dx[0], gdx = Vec::all(p_.gravity[0]) * dx[0];
        for (int d = 1; d < D; ++d) { r2 = fma(dx[d], dx[d], r2); gdx = fma(Vec::all(p_.gravity[d]), dx[d], gdx); }
        Vec w, f;
        kern.WF4(r2, w, f);
        w = select((r2 < rc2) & simd::index_ne(j, static_cast<std::uint32_t>(i)), w, zero);
        vsw += w;
        vsp = fma(Vec::gather(p_field_, j), w, vsp);
        vsrg = fma(Vec::gather(rho_, j) * gdx, w, vsrg);
        for (int d = 0; d < D; ++d) vsv[d] = fma(Vec::gather(v_[d], j), w, vsv[d]);
      }
      const double sw = vsw.sum(), sp = vsp.sum(), srg = vsrg.sum();
      double sv[D];
      for (int d = 0; d < D; ++d) sv[d] = vsv[d].sum();
      if (sw > 0) {
        p_field_[i] = (sp + srg) / sw;
        // Free surfaces (walls.no_tension): a wall pushes but cannot pull. Under a draining film
        // in tension the extrapolated pressure turns negative and the wall would suck its fluid
        // neighbours into itself (the dam break at a/dx = 40 lost particles into the left wall).
        if (p_.wall_no_tension) p_field_[i] = std::max(p_field_[i], p_.eos.pressure(p_.rho0));
        for (int d = 0; d < D; ++d) v_[d][i] = 2.0 * ramp * vw_[d][i] - sv[d] / sw;
      } else {
        p_field_[i] = p_.eos.pressure(p_.rho0);
        for (int d = 0; d < D; ++d) v_[d][i] = ramp * vw_[d][i];
      }
      rho_[i] = p_.eos.density(p_field_[i]);
    }
  }

  void compute_forces() {
    if (p_.momentum == MomentumMode::TransportVelocity) forces_tvf();
    else forces_stress();
  }

  void forces_tvf() {
    const std::size_t n = ps_.size();  // records of owned particles and ghosts
    // Neighbour records: position, velocity, B = rho (v_transport - v) (zero on walls; A = v B^T
    // is the TVF stress of Adami 2013), density, volume V = m / rho, pressure.
    auto& pk = tvf_pack_;
    pk.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      for (int d = 0; d < D; ++d) {
        pk.set(i, d, x_[d][i]);
        pk.set(i, D + d, v_[d][i]);
        pk.set(i, 2 * D + d, is_fluid(i) ? 0.5 * rho_[i] * (vt_[d][i] - v_[d][i]) : 0.0);
      }
      pk.set(i, 3 * D, rho_[i]);
      pk.set(i, 3 * D + 1, m_[i] / rho_[i]);
      pk.set(i, 3 * D + 2, p_field_[i]);
    }
    // An inviscid scene (nu = 0) compiles the viscous term out of the pair loop.
    const bool visc = p_.nu > 0;
    if (inline_f_) {
      if (periodic_) visc ? forces_tvf_loop<true, true, true>() : forces_tvf_loop<true, false, true>();
      else visc ? forces_tvf_loop<false, true, true>() : forces_tvf_loop<false, false, true>();
    } else {
      if (periodic_) visc ? forces_tvf_loop<true, true, false>() : forces_tvf_loop<true, false, false>();
      else visc ? forces_tvf_loop<false, true, false>() : forces_tvf_loop<false, false, false>();
    }
  }
  // Branch-free pair loop: the padding entries (j = i) and entries beyond the support add exact
  // zeros (F = 0).
  template <bool Periodic, bool Viscous, bool InlineF>
  void forces_tvf_loop() {
    const std::size_t n = n_own_;
    const double nu = p_.nu, pb = p_.p_tvf;
    const std::uint32_t* __restrict list = cells_.list();
    const std::size_t* __restrict start = cells_.starts();
    const std::size_t* __restrict stop = cells_.stops();
    const simd::PairReal* __restrict pf = pf_.data();
    const auto& pk = tvf_pack_;
    double vmax = 0, amax = 0;
#pragma omp parallel for schedule(static) reduction(max : vmax, amax)
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_fluid(i)) continue;
      using simd::Vec;
      const double mi = m_[i], rho_i = rho_[i], Vi = mi / rho_i;
      const Vec rhoi = Vec::all(rho_i), pi = Vec::all(p_field_[i]), Vi2 = Vec::all(Vi * Vi);
      const Vec two_nu_rhoi = Vec::all(2.0 * nu * rho_i);
      [[maybe_unused]] const Kern kern = kern_;
      Vec xi[D], vi[D], Bi[D], acc[D], tacc[D];
      for (int d = 0; d < D; ++d) {
        xi[d] = Vec::all(x_[d][i]); vi[d] = Vec::all(v_[d][i]); Bi[d] = Vec::all(0.5 * rho_i * (vt_[d][i] - v_[d][i]));
        acc[d] = Vec::zero(); tacc[d] = Vec::zero();
      }
      for (std::size_t k = start[i]; k < stop[i]; k += simd::kLanes) {
        Vec q[3 * D + 3];
        pk.load(list + k, q);
        Vec dx[D];
        for (int d = 0; d < D; ++d) dx[d] = xi[d] - q[d];
        if constexpr (Periodic) cells_.wrap_dx(dx);
        const Vec rhoj = q[3 * D], Vj = q[3 * D + 1];
        [[maybe_unused]] Vec r2;
        if constexpr (InlineF) { r2 = dx[0] * dx[0]; for (int d = 1; d < D; ++d) r2 = fma(dx[d], dx[d], r2); }
        const Vec vvF = fma(Vj, Vj, Vi2) * pair_f<InlineF>(r2, pf + k, kern);
        const Vec inv = recip(rhoi + rhoj);
        const Vec pij = fma(rhoj, pi, rhoi * q[3 * D + 2]) * inv;  // Adami (2013) eq. 14
        [[maybe_unused]] const Vec eta = Viscous ? two_nu_rhoi * rhoj * inv : Vec::zero();
        Vec bi = Bi[0] * dx[0], bj = q[2 * D] * dx[0];
        for (int d = 1; d < D; ++d) { bi = fma(Bi[d], dx[d], bi); bj = fma(q[2 * D + d], dx[d], bj); }
        for (int a = 0; a < D; ++a) {
          const Vec vja = q[D + a];
          Vec c;
          if constexpr (Viscous) c = eta * (vi[a] - vja) - pij * dx[a] + fma(vi[a], bi, vja * bj);
          else c = fma(vi[a], bi, vja * bj) - pij * dx[a];
          acc[a] = fma(vvF, c, acc[a]);
          tacc[a] = fma(vvF, dx[a], tacc[a]);
        }
      }
      double ai[3] = {}, atv[3] = {};
      for (int d = 0; d < D; ++d) { ai[d] = acc[d].sum(); atv[d] = tacc[d].sum(); }
      double a2 = 0, v2 = 0;
      for (int d = 0; d < D; ++d) {
        a_[d][i] = ai[d] / mi + p_.gravity[d] + fext_[d][i] / mi;
        at_[d][i] = -pb * atv[d] / mi;
        a2 += a_[d][i] * a_[d][i];
        v2 += v_[d][i] * v_[d][i];
      }
      amax = std::max(amax, a2);
      vmax = std::max(vmax, v2);
    }
    amax_ = std::sqrt(amax);
    vmax_ = std::sqrt(vmax);
    if (dist_) {  // the next dt is global
      double m[2] = {amax_, vmax_};
      dist_->max_in_place(m, 2);
      amax_ = m[0];
      vmax_ = m[1];
    }
  }

  void forces_stress() {
    // Neighbour records: position, velocity, mass, p / rho^2, density.
    const std::size_t n = ps_.size();  // owned particles and ghosts
    auto& pk = stress_pack_;
    pk.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      for (int d = 0; d < D; ++d) {
        pk.set(i, d, x_[d][i]);
        pk.set(i, D + d, v_[d][i]);
      }
      pk.set(i, 2 * D, m_[i]);
      pk.set(i, 2 * D + 1, p_field_[i] / (rho_[i] * rho_[i]));
      pk.set(i, 2 * D + 2, rho_[i]);
    }
    // Terms a scene does not need are compiled out: viscosity when nu = 0, artificial viscosity
    // when alpha = 0.
    const bool visc = p_.nu > 0, av = p_.alpha_av > 0;
    if (inline_f_) {
      if (visc) av ? stress_dispatch<true, true, true>() : stress_dispatch<true, false, true>();
      else av ? stress_dispatch<false, true, true>() : stress_dispatch<false, false, true>();
    } else {
      if (visc) av ? stress_dispatch<true, true, false>() : stress_dispatch<true, false, false>();
      else av ? stress_dispatch<false, true, false>() : stress_dispatch<false, false, false>();
    }
  }
  template <bool Viscous, bool AV, bool InlineF>
  void stress_dispatch() {
    if (periodic_) forces_stress_loop<true, Viscous, AV, InlineF>();
    else forces_stress_loop<false, Viscous, AV, InlineF>();
  }
  // The paper's eqs. 4-5: symmetric pressure gradient sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) F dx,
  // the Morris et al. (1997) eq. 8 viscosity (mu_i + mu_j)/(rho_i rho_j) r^2 F/(r^2 + eta^2) v_ij,
  // and Monaghan's (1992) artificial viscosity for approaching pairs, as a branch-free vector
  // loop: padding entries (j = i) have dx = 0 and v_ij = 0 and add exact zeros, entries beyond the
  // support have F = 0.
  template <bool Periodic, bool Viscous, bool AV, bool InlineF>
  void forces_stress_loop() {
    using simd::Vec;
    const std::size_t n = n_own_;
    const double h = p_.h;
    const std::uint32_t* __restrict list = cells_.list();
    const std::size_t* __restrict start = cells_.starts();
    const std::size_t* __restrict stop = cells_.stops();
    const simd::PairReal* __restrict pf = pf_.data();
    const auto& pk = stress_pack_;
    double vmax = 0, amax = 0;
#pragma omp parallel for schedule(static) reduction(max : vmax, amax)
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_fluid(i)) continue;
      [[maybe_unused]] const Kern kern = kern_;
      const double rho_i = rho_[i];
      const Vec rhoi = Vec::all(rho_i), Pi = Vec::all(p_field_[i] / (rho_i * rho_i));
      const Vec eta2 = Vec::all(0.01 * h * h), zero = Vec::zero();
      [[maybe_unused]] const Vec nu = Vec::all(p_.nu), av_coef = Vec::all(-p_.alpha_av * p_.c0 * h);
      Vec xi[D], vi[D], acc[D];
      for (int d = 0; d < D; ++d) { xi[d] = Vec::all(x_[d][i]); vi[d] = Vec::all(v_[d][i]); acc[d] = zero; }
      for (std::size_t k = start[i]; k < stop[i]; k += simd::kLanes) {
        Vec q[2 * D + 3];
        pk.load(list + k, q);
        Vec dx[D], vij[D];
        for (int d = 0; d < D; ++d) { dx[d] = xi[d] - q[d]; vij[d] = vi[d] - q[D + d]; }
        if constexpr (Periodic) cells_.wrap_dx(dx);
        Vec r2 = dx[0] * dx[0], vdotx = vij[0] * dx[0];
        for (int d = 1; d < D; ++d) { r2 = fma(dx[d], dx[d], r2); vdotx = fma(vij[d], dx[d], vdotx); }
        const Vec F = pair_f<InlineF>(r2, pf + k, kern), mj = q[2 * D], rhoj = q[2 * D + 2];
        Vec press = Pi + q[2 * D + 1];
        [[maybe_unused]] Vec inv_r2e;
        if constexpr (AV || Viscous) inv_r2e = recip(r2 + eta2);
        if constexpr (AV)
          press = press + select(vdotx < zero, av_coef * vdotx * inv_r2e * recip(Vec::all(0.5) * (rhoi + rhoj)), zero);
        const Vec pF = mj * press * F;
        if constexpr (Viscous) {
          const Vec visc = mj * nu * (rhoi + rhoj) * recip(rhoi * rhoj) * r2 * F * inv_r2e;
          for (int a = 0; a < D; ++a) acc[a] = fma(visc, vij[a], acc[a] - pF * dx[a]);
        } else {
          for (int a = 0; a < D; ++a) acc[a] = acc[a] - pF * dx[a];
        }
      }
      double a2 = 0, v2 = 0;
      for (int d = 0; d < D; ++d) {
        a_[d][i] = acc[d].sum() + p_.gravity[d] + fext_[d][i] / m_[i];
        a2 += a_[d][i] * a_[d][i];
        v2 += v_[d][i] * v_[d][i];
      }
      amax = std::max(amax, a2);
      vmax = std::max(vmax, v2);
    }
    amax_ = std::sqrt(amax);
    vmax_ = std::sqrt(vmax);
    if (dist_) {  // the next dt is global
      double m[2] = {amax_, vmax_};
      dist_->max_in_place(m, 2);
      amax_ = m[0];
      vmax_ = m[1];
    }
  }

  // Blow-up detection: non-finite values, density far from rest, particles leaving the domain.
  // Distributed, every rank stops with the message of the lowest rank that found one.
  void check_state() const {
    std::string msg = blow_up_message();
    if (dist_) msg = dist_->first_error(msg);
    if (!msg.empty()) throw BlowUp(msg);
  }
  std::string blow_up_message() const {
    const std::size_t n = n_own_;
    // A parallel scan for the first bad particle (the same one for any thread count), then the
    // message from it alone.
    std::size_t first_bad = n;
#pragma omp parallel for schedule(static) reduction(min : first_bad)
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_fluid(i) || i >= first_bad) continue;
      bool ok = rho_[i] > 0.5 * p_.rho0 * frac_[i] && rho_[i] < 2.0 * p_.rho0;
      for (int d = 0; d < D; ++d) {
        ok = ok && std::isfinite(x_[d][i]) && std::isfinite(v_[d][i]);
        if (!p_.periodic[d]) {
          const double L = p_.hi[d] - p_.lo[d];
          const double lo = p_.wall[2 * d] ? p_.lo[d] - p_.wall_layers * p_.dx : p_.lo[d] - L;
          const double hi = p_.wall[2 * d + 1] ? p_.hi[d] + p_.wall_layers * p_.dx : p_.hi[d] + L;
          ok = ok && x_[d][i] >= lo && x_[d][i] <= hi;
        }
      }
      if (!ok) first_bad = std::min(first_bad, i);
    }
    if (first_bad == n) return {};
    for (std::size_t i = first_bad; i < n; ++i) {
      if (!is_fluid(i)) continue;
      const char* what = nullptr;
      double val = 0;
      for (int d = 0; d < D && !what; ++d) {
        if (!std::isfinite(x_[d][i])) { what = "position"; val = x_[d][i]; }
        else if (!std::isfinite(v_[d][i])) { what = "velocity"; val = v_[d][i]; }
        else if (!p_.periodic[d]) {
          const double L = p_.hi[d] - p_.lo[d];
          const double lo = p_.wall[2 * d] ? p_.lo[d] - p_.wall_layers * p_.dx : p_.lo[d] - L;
          const double hi = p_.wall[2 * d + 1] ? p_.hi[d] + p_.wall_layers * p_.dx : p_.hi[d] + L;
          static const char* const axis_msg[3] = {"position x (left the domain)", "position y (left the domain)",
                                                  "position z (left the domain)"};
          if (x_[d][i] < lo || x_[d][i] > hi) { what = axis_msg[d]; val = x_[d][i]; }
        }
      }
      if (!what && !(rho_[i] > 0.5 * p_.rho0 * frac_[i] && rho_[i] < 2.0 * p_.rho0)) {
        what = "density (outside 0.5..2 rho0)";
        val = rho_[i];
      }
      if (what) {
        std::ostringstream o;
        o << "blow-up at step " << step_ << " (t = " << t_ << " s): particle " << static_cast<long>(ps_.ptr("id")[i])
          << " has " << what << " = " << val << " at x = (";
        for (int d = 0; d < D; ++d) o << (d ? ", " : "") << x_[d][i];
        o << ") m";
        // A film in tension against a wall is the usual cause of a low density in free-surface runs.
        const bool any_wall = std::find(p_.wall.begin(), p_.wall.end(), true) != p_.wall.end();
        if (rho_[i] <= 0.5 * p_.rho0 * frac_[i] && any_wall && !p_.wall_no_tension)
          o << "; with a free surface, set walls.no_tension = true (walls must not pull the fluid)";
        o << "; reduce time.cfl or check the set-up";
        if (dist_) o << " (rank " << dist_->rank() << " of " << dist_->size() << ")";
        return o.str();
      }
    }
    return {};
  }

  // --- Distributed runs (dist_ set) ---

  // Ghost values of the listed fields from their owners; nothing in a serial run.
  void sync(std::initializer_list<const char*> fields) {
    if (!dist_) return;
    std::vector<std::string> f;
    for (const char* n : fields)
      if (ps_.has(n)) f.emplace_back(n);
    dist_->refresh(ps_, f);
  }
  void sync(const std::vector<std::string>& fields) {
    if (dist_) dist_->refresh(ps_, fields);
  }
  // Correctly rounded sum of the values of all ranks (the same bits for any rank count).
  double exact_sum(const std::vector<double>& v) const { return dist_->sum(v.data(), v.size()); }

  // The rebuild: ghosts dropped, periodic coordinates wrapped, particles migrated to their
  // owners, owned particles reordered by cell, the halo planned and attached; the list is then
  // built over owned particles and ghosts (rows of ghosts are built but never used).
  void refresh_distributed(bool reorder) {
    dist_->drop_ghosts(ps_);
    n_own_ = ps_.size();
    bind();
    wrap_periodic();
    dist_->migrate(ps_);
    n_own_ = ps_.size();
    bind();
    std::array<const double*, D> x;
    for (int d = 0; d < D; ++d) x[d] = x_[d];
    if (reorder && n_own_ > 1) {
      // Owned particles by cell (before the halo is planned: its send lists index them).
      std::vector<std::size_t> perm;
      {
        CellList<D> own;
        own.reset(cells_.box(), cells_.cutoff());
        own.bin(x, n_own_);
        perm = own.order();
      }
      ps_.permute(perm);
    }
    dist_->attach_ghosts(ps_, ghost_fields_);  // planned from the owned particles in their final order
    bind();
    for (int d = 0; d < D; ++d) x[d] = x_[d];
    n_fluid_ = 0;
    for (std::size_t i = 0; i < n_own_; ++i) n_fluid_ += is_fluid(i);
    n_total_ = static_cast<std::size_t>(dist_->sum(static_cast<double>(n_own_)));
    n_fluid_total_ = static_cast<std::size_t>(dist_->sum(static_cast<double>(n_fluid_)));
    cells_.bin(x, ps_.size());
    build_pair_list(x);
    for (int d = 0; d < D; ++d) x_built_[d].assign(x_[d], x_[d] + ps_.size());
    ++stats_.list_builds;
  }

  // Sampling split over ranks: each rank sums over the fluid and wall particles it owns (the
  // sets of all ranks together are the serial neighbourhood), the partial sums are added over
  // ranks, then the gradient's partial sums likewise. Every rank gets every sample.
  void sample_distributed(const double* pts, std::size_t n, FluidSample* out) const {
    const Kern kern(p_.h);
    std::array<const double*, D> x;
    for (int d = 0; d < D; ++d) x[d] = x_[d];
    constexpr int S1 = D + 5;  // sw, sv[D], srho, sp, neighbours, (unused)
    std::vector<double> a(S1 * n, 0.0);
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) {
      double* q = a.data() + S1 * k;
      cells_.for_each_near(pts + 3 * k, x, [&](std::size_t j, const double*, double r) {
        if (j >= n_own_) return;
        const double W = kern.W(r);
        if (W <= 0) return;
        const double w = W * m_[j] / rho_[j];
        q[0] += w;
        for (int d = 0; d < D; ++d) q[1 + d] += w * v_[d][j];
        q[D + 1] += W * m_[j];
        q[D + 2] += w * p_field_[j];
        if (is_fluid(j)) q[D + 3] += 1.0;
      });
    }
    dist_->sum_in_place(a.data(), a.size());
    constexpr int S2 = D + D * D;  // g[D], M[D][D]
    std::vector<double> b(S2 * n, 0.0);
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) {
      const double* q = a.data() + S1 * k;
      if (!(q[0] > 0 && q[D + 3] > 0)) continue;
      const double pk = q[D + 2] / q[0];
      double* g = b.data() + S2 * k;
      cells_.for_each_near(pts + 3 * k, x, [&](std::size_t j, const double* dxp, double r) {
        if (j >= n_own_) return;
        const double VF = kern.F(r) * m_[j] / rho_[j];
        for (int d = 0; d < D; ++d) {
          g[d] += VF * (p_field_[j] - pk) * dxp[d];
          for (int e = 0; e < D; ++e) g[D + D * d + e] += VF * dxp[d] * dxp[e];
        }
      });
    }
    dist_->sum_in_place(b.data(), b.size());
    for (std::size_t k = 0; k < n; ++k) {
      const double* q = a.data() + S1 * k;
      FluidSample s;
      s.neighbours = static_cast<int>(q[D + 3]);
      if (q[0] > 0 && s.neighbours > 0) {
        const double sw = q[0];
        s.kernel_sum = sw;
        for (int d = 0; d < D; ++d) s.velocity[d] = q[1 + d] / sw;
        s.density = q[D + 1] / sw;
        s.pressure = q[D + 2] / sw;
        const double* gq = b.data() + S2 * k;
        double g[D], M[D][D];
        for (int d = 0; d < D; ++d) {
          g[d] = gq[d];
          for (int e = 0; e < D; ++e) M[d][e] = gq[D + D * d + e];
        }
        if (!corrected_gradient(M, g, s.grad_p.data()))
          for (int d = 0; d < D; ++d) s.grad_p[d] = g[d] / sw;
      }
      out[k] = s;
    }
  }

  // Forces split over ranks: the weight sums over each point's fluid neighbours are added over
  // ranks, then every rank applies F_k w_j / sum to the particles it owns. Every rank passes the
  // same points and forces; returns the points that found no fluid on any rank.
  std::size_t scatter_distributed(const double* pts, const double* forces, std::size_t n) {
    const Kern kern(p_.h);
    std::array<const double*, D> x;
    for (int d = 0; d < D; ++d) x[d] = x_[d];
    std::vector<double> sw(n, 0.0);
    for (std::size_t k = 0; k < n; ++k)
      cells_.for_each_near(pts + 3 * k, x, [&](std::size_t j, const double*, double r) {
        if (j < n_own_ && is_fluid(j)) sw[k] += std::max(kern.W(r), 0.0) * m_[j] / rho_[j];
      });
    dist_->sum_in_place(sw.data(), n);
    std::size_t lost = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (!(sw[k] > 0)) { ++lost; continue; }
      cells_.for_each_near(pts + 3 * k, x, [&](std::size_t j, const double*, double r) {
        if (j >= n_own_ || !is_fluid(j)) return;
        const double wj = kern.W(r) * m_[j] / rho_[j];
        if (!(wj > 0)) return;
        for (int d = 0; d < D; ++d) {
          const double df = forces[3 * k + d] * (wj / sw[k]);
          fext_[d][j] += df;
          a_[d][j] += df / m_[j];
        }
      });
    }
    return lost;
  }

  static constexpr std::size_t kRowPad = simd::kLanes;  // doubles per vector
  Params p_;
  Kern kern_;  // copied into the pair loops (a local copy keeps its constants in registers)
  std::shared_ptr<Distribution> dist_;  // nullptr: serial
  ParticleSet ps_;
  std::size_t n_own_ = 0;  // owned particles: rows [0, n_own_); ghosts after them
  std::size_t n_total_ = 0, n_fluid_total_ = 0;  // over all ranks
  // What the pair loops, the walls and sampling read of a neighbour (the ghosts' other fields
  // stay 0); `id` for messages and tests.
  std::vector<std::string> ghost_fields_ = [this] {
    // fluid_fraction: the delta-SPH diffusion reads the neighbours' rho / eps.
    std::vector<std::string> f{"id", "kind", "position", "velocity", "wall_velocity", "density", "pressure", "mass",
                               "fluid_fraction"};
    if (p_.momentum == MomentumMode::TransportVelocity) f.emplace_back("transport_velocity");
    return f;
  }();
  CellList<D> cells_;
  double rc_ = 0;
  std::size_t n_fluid_ = 0;
  ThreadTuner threads_{ThreadTuner::from_environment()};
  double t_ = 0, vmax_ = 0, amax_ = 0;
  long step_ = 0;
  bool periodic_ = false;
  RunStats stats_;
  std::array<double*, D> x_{}, v_{}, a_{}, vt_{}, at_{}, vw_{}, fext_{};
  double *rho_ = nullptr, *p_field_ = nullptr, *m_ = nullptr, *m0_ = nullptr, *frac_ = nullptr,
         *drho_ = nullptr, *dp_ = nullptr, *kindf_ = nullptr;
  std::vector<unsigned char> kind_;  // Kind (particles.hpp) per row, as a byte for the loops
  bool is_fluid(std::size_t i) const { return kind_[i] == static_cast<unsigned char>(Kind::Fluid); }
  bool is_wall(std::size_t i) const { return kind_[i] == static_cast<unsigned char>(Kind::Wall); }
  std::vector<double> rho_new_;
  std::vector<simd::PairReal> pf_;  // F of every list entry of the fluid rows (pair_kernels)
  simd::Packed<3 * D + 3> tvf_pack_;  // neighbour records of the TVF momentum loop
  simd::Packed<2 * D + 2> edac_pack_;  // and of the EDAC pressure-rate loop
  simd::Packed<2 * D + 3> stress_pack_;  // and of the stress-form momentum loop
  simd::Packed<2 * D + 3> cont_pack_;    // and of the continuity loop
  std::array<std::vector<double>, D> x_built_;
  std::array<double, D> wall_lo_{}, wall_hi_{};
  bool moving_walls_ = false;
  bool inline_f_ = !p_.store_pair_gradients;  // sph.pair_gradients = "recomputed"
  // Summation density over the neighbours' masses (set with the constant-mass fluid fraction).
  bool mass_weighted_sum_ = false;
};

}  // namespace sphdem::sph
