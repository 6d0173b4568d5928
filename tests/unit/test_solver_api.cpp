// Solver invariants and the coupling API: density of a lattice at rest, exact momentum
// conservation in a periodic box, force scattering that conserves the total force, sampling
// of a linear field, and blow-up detection.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "sphdem/sph/case_file.hpp"
#include "sphdem/sph/simulation.hpp"

using namespace sphdem::sph;

namespace {
std::unique_ptr<Simulation> make(const std::string& text, std::vector<std::string> sets = {}) {
  return make_simulation(Params::from_case(CaseFile::parse(text, "test.toml", sets)));
}
const char* kBox = R"(
[case]
dimension = 2
[domain]
lo = [0.0, 0.0]
hi = [0.01, 0.01]
[fluid]
sound_speed = 0.1
eos = "linear"
[sph]
spacing = 5e-4
[time]
end = 1.0
[walls]
sides = ["x_min", "x_max", "y_min", "y_max"]
[[fluid_block]]
lo = [0.0, 0.0]
hi = [0.01, 0.01]
)";
const char* kPeriodic = R"(
[case]
dimension = 2
[domain]
lo = [0.0, 0.0]
hi = [0.01, 0.01]
periodic = [true, true]
[fluid]
sound_speed = 0.1
eos = "linear"
[sph]
spacing = 5e-4
[time]
end = 1.0
[initial]
perturbation = 0.2
[[fluid_block]]
lo = [0.0, 0.0]
hi = [0.01, 0.01]
velocity = [0.001, 0.0005]
)";
}  // namespace

TEST(Solver, LatticeAtRestHasRestDensity) {
  for (const char* k : {"cubic_spline", "quintic_spline", "wendland_c2"}) {
    auto sim = make(kBox, {std::string("sph.kernel=\"") + k + "\""});
    const auto& ps = sim->particles();
    const double* rho = ps.ptr("density");
    const double* kind = ps.ptr("kind");
    const double* x = ps.ptr("position", 0);
    const double* y = ps.ptr("position", 1);
    double centre = 0, worst = 0;
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (kind[i] == 0 && std::abs(x[i] - 0.00525) < 1e-6 && std::abs(y[i] - 0.00525) < 1e-6) centre = rho[i];
    ASSERT_GT(centre, 0.0);
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (kind[i] == 0) worst = std::max(worst, std::abs(rho[i] / centre - 1.0));
    // Walls complete the kernel support: particles next to them see the density of the centre.
    EXPECT_LT(worst, 1e-12) << k;
    // and the lattice sum itself is close to the rest density (kernel-dependent at h = dx).
    EXPECT_NEAR(centre / 1000.0, 1.0, 0.05) << k;
    EXPECT_EQ(sim->fluid_count(), 400u);
  }
}

TEST(Solver, PeriodicBoxConservesMomentumToRoundOff) {
  for (const char* mom : {"tvf", "stress_morris"}) {
    auto sim = make(kPeriodic, {std::string("sph.momentum=\"") + mom + "\""});
    const auto m0 = sim->momentum();
    for (int s = 0; s < 50; ++s) sim->step();
    const auto m1 = sim->momentum();
    const double scale = 1000.0 * 1e-4 * 0.001;  // mass x speed
    EXPECT_NEAR(m1[0], m0[0], 1e-12 * scale) << mom;
    EXPECT_NEAR(m1[1], m0[1], 1e-12 * scale) << mom;
  }
}

TEST(Solver, ScatterConservesTotalForceAndSampleIsExactForLinearField) {
  auto sim = make(kPeriodic, {"initial.perturbation=0.0"});
  const double pts[6] = {0.0031, 0.0047, 0, 0.0099, 0.0001, 0};  // second near a periodic corner
  const double f[6] = {1.5e-6, -2e-6, 0, 3e-6, 1e-6, 0};
  EXPECT_EQ(sim->scatter_forces(pts, f, 2), 0u);
  const auto tot = sim->external_force_total();
  EXPECT_NEAR(tot[0], 4.5e-6, 1e-18);
  EXPECT_NEAR(tot[1], -1e-6, 1e-18);
  // Uniform velocity is reproduced exactly by the Shepard-normalised sample.
  FluidSample s[2];
  sim->sample(pts, 2, s);
  EXPECT_NEAR(s[0].velocity[0], 0.001, 1e-15);
  EXPECT_NEAR(s[0].velocity[1], 0.0005, 1e-15);
  EXPECT_NEAR(s[1].velocity[0], 0.001, 1e-15);
  EXPECT_NEAR(s[0].kernel_sum, 1.0, 1e-3);
  EXPECT_NEAR(s[0].density, 1000.0, 1.0);
  EXPECT_GT(s[0].neighbours, 20);
  sim->clear_external_forces();
  EXPECT_EQ(sim->external_force_total()[0], 0.0);
  // A point with no fluid around loses its force and says so (periodic images count as fluid).
  auto box = make(kBox);
  const double far[3] = {0.5, 0.5, 0};
  EXPECT_EQ(box->scatter_forces(far, f, 1), 1u);
  EXPECT_EQ(box->external_force_total()[0], 0.0);
}

TEST(Solver, ExternalForceAcceleratesTheFluid) {
  std::string text = kPeriodic;
  text.replace(text.find("velocity = [0.001, 0.0005]"), 26, "velocity = [0.0, 0.0]");
  auto sim = make(text, {"initial.perturbation=0.0"});
  const double pts[3] = {0.005, 0.005, 0};
  const double f[3] = {1e-5, 0, 0};
  sim->scatter_forces(pts, f, 1);
  double t = 0;
  for (int s = 0; s < 20; ++s) t += sim->step();
  // The fluid's momentum grows by F t exactly (the force is held constant).
  EXPECT_NEAR(sim->momentum()[0], 1e-5 * t, 1e-12 * 1e-5 * t);
}

TEST(Solver, BlowUpIsDetectedAndNamed) {
  std::string text = kBox;
  text.replace(text.rfind("hi = [0.01, 0.01]"), 17, "hi = [0.01, 0.01]\nvelocity = [100.0, 0.0]");
  auto sim = make(text, {"walls.sides=[]", "fluid.sound_speed=1000.0"});
  try {
    for (int s = 0; s < 200000; ++s) sim->step();
    FAIL() << "no blow-up detected";
  } catch (const BlowUp& e) {
    const std::string m = e.what();
    EXPECT_TRUE(m.find("left the domain") != std::string::npos || m.find("density") != std::string::npos) << m;
    EXPECT_NE(m.find("particle "), std::string::npos) << m;
    EXPECT_NE(m.find("step "), std::string::npos) << m;
  }
}

// sph.pair_gradients = "recomputed" computes F in each loop instead of loading the value stored
// once per step: the runs agree to round-off (the same arithmetic, with the scalar loops' kernel
// evaluated by its scalar form), for every momentum and density scheme, with walls and periodic,
// and the recomputed run holds no per-pair store.
TEST(Solver, RecomputedPairGradientsAgreeWithStoredOnes) {
  const std::vector<std::pair<const char*, std::vector<std::string>>> variants = {
      {kBox, {"sph.pressure=\"edac\"", "walls.velocity={ y_max = [0.01, 0.0] }"}},
      {kBox, {"sph.momentum=\"stress_morris\"", "sph.density=\"continuity\"", "walls.velocity={ y_max = [0.01, 0.0] }"}},
      {kPeriodic, {"sph.density=\"normalised_summation\""}},
      {kPeriodic, {"sph.momentum=\"stress_morris\""}}};
  for (const auto& [text, sets] : variants) {
    auto a = make(text, sets);
    auto sets_b = sets;
    sets_b.push_back("sph.pair_gradients=\"recomputed\"");
    auto b = make(text, sets_b);
    for (int s = 0; s < 60; ++s) {  // the same dt for both (it depends on the state)
      const double dt = 0.5 * a->stable_dt();
      a->step(dt);
      b->step(dt);
    }
    ASSERT_EQ(a->step_count(), b->step_count());
    const auto& pa = a->particles();
    const auto& pb = b->particles();
    double vmax = 0, dv = 0, dx = 0;
    for (int d = 0; d < 2; ++d) {
      const double *va = pa.ptr("velocity", d), *vb = pb.ptr("velocity", d);
      const double *xa = pa.ptr("position", d), *xb = pb.ptr("position", d);
      for (std::size_t i = 0; i < pa.size(); ++i) {
        vmax = std::max(vmax, std::abs(va[i]));
        dv = std::max(dv, std::abs(va[i] - vb[i]));
        dx = std::max(dx, std::abs(xa[i] - xb[i]));
      }
    }
    const std::string what = sets.empty() ? "" : sets[0];
    EXPECT_GT(vmax, 0.0) << what;
    EXPECT_LT(dv, 1e-12 * vmax) << what;
    auto store_bytes = [](const Simulation& sim) {
      for (const auto& m : sim.memory_usage())
        if (m.what == "pair kernel gradients") return m.bytes;
      return std::size_t(-1);
    };
    EXPECT_GT(store_bytes(*a), 0u) << what;
    EXPECT_EQ(store_bytes(*b), 0u) << what << ": the recomputed mode must not allocate the pair store";
    std::printf("%s: max |dv| = %.3g of max |v|, max |dx| = %.3g m\n", what.c_str(), dv / vmax, dx);
    EXPECT_LT(dx, 1e-15) << what << " (m; spacing 5e-4 m)";
    EXPECT_EQ(a->time(), b->time()) << what;
  }
}
