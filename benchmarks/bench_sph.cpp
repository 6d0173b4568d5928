// Benchmarks of whole SPH steps. Counters: particle-steps per second (all particles, walls
// included, and fluid only) and nanoseconds per neighbour-list entry of the force loop.
//   build/benchmarks/bench_sph --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "sphdem/sph/case_file.hpp"
#include "sphdem/sph/simulation.hpp"

using namespace sphdem::sph;

namespace {
std::string spacing(double L, long n) {
  char b[64];
  std::snprintf(b, sizeof b, "sph.spacing=%.17g", L / static_cast<double>(n));
  return b;
}
const char* kBox3D = R"(
[case]
dimension = 3
[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.01, 0.01, 0.01]
periodic = [true, true, true]
[fluid]
sound_speed = 0.1
eos = "linear"
[sph]
spacing = 2.5e-4
[time]
end = 1.0
[initial]
perturbation = 0.1
[[fluid_block]]
lo = [0.0, 0.0, 0.0]
hi = [0.01, 0.01, 0.01]
velocity = [0.001, 0.0, 0.0]
)";

void run_steps(benchmark::State& state, std::unique_ptr<Simulation> sim) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  for (int i = 0; i < 20; ++i) sim->step();  // settle lists and caches
  const long s0 = sim->step_count();
  for (auto _ : state) sim->step();
  const double steps = static_cast<double>(sim->step_count() - s0);
  const double n = static_cast<double>(sim->particles().size());
  state.counters["particles"] = n;
  state.counters["fluid"] = static_cast<double>(sim->fluid_count());
  state.counters["p_steps/s"] = benchmark::Counter(n * steps, benchmark::Counter::kIsRate);
  state.counters["fluid_p_steps/s"] =
      benchmark::Counter(static_cast<double>(sim->fluid_count()) * steps, benchmark::Counter::kIsRate);
  state.counters["pairs/particle"] = sim->stats().pairs_per_step / n;
  // Share of the step in the neighbour-list builds (binning, reordering, list), over the whole
  // run including the settling steps (issue 5: at most 15 %).
  const auto& st = sim->stats();
  state.counters["list_share"] = st.neighbour_seconds / std::max(st.wall_seconds, 1e-30);
  state.counters["builds/step"] = static_cast<double>(st.list_builds) / static_cast<double>(sim->step_count());
  // ns per list entry over the whole step (all loops), a conservative per-pair figure.
  state.counters["ns/pair"] = benchmark::Counter(sim->stats().pairs_per_step * steps * 1e-9,
                                                 benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Cavity2D(benchmark::State& state) {
  auto cf = CaseFile::load(std::string(SPHDEM_SOURCE_DIR) + "/cases/cavity/cavity.toml",
                           {spacing(0.01, state.range(1))});
  run_steps(state, make_simulation(Params::from_case(cf)));
}
void BM_CavityEdac2D(benchmark::State& state) {
  auto cf = CaseFile::load(std::string(SPHDEM_SOURCE_DIR) + "/cases/cavity/cavity.toml",
                           {spacing(0.01, state.range(1)), "sph.pressure=\"edac\""});
  run_steps(state, make_simulation(Params::from_case(cf)));
}
void BM_Box3D(benchmark::State& state) {
  auto cf = CaseFile::parse(kBox3D, "box3d.toml", {spacing(0.01, state.range(1))});
  run_steps(state, make_simulation(Params::from_case(cf)));
}
}  // namespace

BENCHMARK(BM_Cavity2D)->ArgsProduct({{1, 2}, {40, 100, 316}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CavityEdac2D)->ArgsProduct({{1, 2}, {100}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Box3D)->ArgsProduct({{1, 2}, {30, 47}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
