#pragma once
// Drives a Simulation to its end time with snapshots, progress lines and a final summary.
#include <iosfwd>
#include <string>

#include "sphdem/sph/simulation.hpp"

namespace sphdem::sph {

struct RunOptions {
  std::string out_dir;      // overrides the case's output.directory when not empty
  double end_time = 0;      // overrides time.end when > 0
  bool quiet = false;
  bool verbose = false;     // also each snapshot and the list rebuilds
  bool terminal = false;    // progress as one line rewritten in place (interactive terminal)
  bool write_output = true;
};

struct RunSummary {
  long steps = 0;
  double time = 0, wall_seconds = 0, particle_steps_per_second = 0;
  std::string out_dir;
  int snapshots = 0;
};

RunSummary run(Simulation& sim, const RunOptions& opt, std::ostream& log);

}  // namespace sphdem::sph
