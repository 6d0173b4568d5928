#include "sphdem/sph/runner.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "sphdem/sph/output.hpp"
#include "sphdem/sph/progress.hpp"

namespace sphdem::sph {

RunSummary run(Simulation& sim, const RunOptions& opt, std::ostream& log) {
  const Params& p = sim.params();
  const double t_end = opt.end_time > 0 ? opt.end_time : p.t_end;
  RunSummary s;
  s.out_dir = opt.out_dir.empty() ? p.output_dir : opt.out_dir;
  std::unique_ptr<SnapshotWriter> out;
  if (opt.write_output) out = std::make_unique<SnapshotWriter>(s.out_dir, p.name, p.dim);
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  if (!opt.quiet) {
    log << "sph: case '" << p.name << "' (" << p.source << "), " << p.dim << "D, "
        << sim.fluid_count() << " fluid + " << sim.wall_count() << " wall particles, kernel "
        << p.kernel << ", h = " << p.h << " m, c0 = " << p.c0 << " m/s, "
        << omp_get_max_threads() << " thread(s)\n"
        << "sph: first dt = " << sim.stable_dt() << " s, end time " << t_end << " s"
        << (out ? ", output to " + s.out_dir : std::string(", no output")) << "\n";
  }
  long n_out = 0;
  double next_out = 0;  // = n_out * interval, not accumulated, so snapshot times stay exact
  const double eps = 1e-12 * t_end;
  Progress progress(log, "sph", t_end,
                    std::to_string(sim.fluid_count()) + " fluid + " + std::to_string(sim.wall_count()) +
                        " wall particles",
                    ProgressOptions{opt.quiet, opt.terminal, p.log_interval});
  double last_snapshot = -1;
  auto snapshot = [&] {
    if (!out) return;
    last_snapshot = sim.time();
    const std::string path = out->write(sim.particles(), sim.time(), sim.step_count());
    ++s.snapshots;
    if (opt.verbose && !opt.quiet) {
      progress.clear();
      log << "sph: snapshot " << s.snapshots << " at t = " << sim.time() << " s: " << path << "\n";
    }
  };
  // Snapshots at t = 0 and at start + k * interval.
  auto next_time = [&] {
    return p.output_start > 0 ? p.output_start + n_out * p.output_interval : n_out * p.output_interval;
  };
  if (sim.time() >= next_out - eps) {
    snapshot();
    if (p.output_start > 0) next_out = next_time(); else next_out = ++n_out * p.output_interval;
  }
  while (sim.time() < t_end - eps) {
    // Land exactly on snapshot and end times.
    double cap = std::min(t_end, next_out) - sim.time();
    sim.step(cap);
    if (out && sim.time() >= next_out - eps) { snapshot(); ++n_out; next_out = next_time(); }
    progress.update(sim.time(), sim.step_count(), [&] {
      std::ostringstream ke;
      ke << "KE " << std::setprecision(4) << sim.kinetic_energy() << " J";
      return ke.str();
    });
  }
  progress.clear();
  // The end state is always written, also when the end time is not on the snapshot grid.
  if (out && std::abs(sim.time() - last_snapshot) > eps) snapshot();
  s.steps = sim.step_count();
  s.time = sim.time();
  s.wall_seconds = elapsed();
  s.particle_steps_per_second =
      static_cast<double>(sim.particles().size()) * s.steps / std::max(s.wall_seconds, 1e-12);
  if (!opt.quiet) {
    const auto& st = sim.stats();
    log << "sph: done: " << s.steps << " steps to t = " << s.time << " s in " << std::setprecision(3)
        << s.wall_seconds << " s wall (" << std::setprecision(3) << s.particle_steps_per_second / 1e6
        << " M particle-steps/s; neighbours " << st.neighbour_seconds << " s, density+walls "
        << st.density_seconds << " s, forces " << st.force_seconds << " s), " << s.snapshots
        << " snapshot(s)" << (out ? " in " + s.out_dir : std::string()) << "\n"
        << std::defaultfloat;
    if (opt.verbose)
      log << "sph: " << st.list_builds << " neighbour-list builds (every " << std::setprecision(3)
          << static_cast<double>(s.steps) / std::max<long>(st.list_builds, 1) << " steps on average), "
          << st.pairs_per_step << " list entries per step\n" << std::defaultfloat;
    if (st.wall_reflections > 0)
      log << "sph: note: " << st.wall_reflections
          << " time(s) a fluid particle crossed a wall plane and was reflected back (docs/physics.md, \"Walls\")\n";
  }
  return s;
}

}  // namespace sphdem::sph
