#pragma once
// The exit codes of every sphdem program (sph, sph-mpi, sphdem-coupler, sphdem-coupler-mpi):
// one table, printed by each program's --help and listed in docs/reliability.md. A code means
// the same in every program; `peer_failed` occurs only in coupled runs (the other process of
// the run, e.g. YADE, failed: script error, crash, hang).
#include <string>

namespace sphdem::sph {

enum class ExitCode : int {
  ok = 0,
  bad_input = 1,        // case file, options, script missing, checkpoint of another case, output folder in use
  blow_up = 2,          // numerical blow-up (the last good state is saved as a snapshot)
  peer_failed = 3,      // coupled runs: the DEM side failed (its message, traceback or log tail is printed)
  runtime_failure = 4,  // I/O (full disk, unwritable folder) or another run-time failure
  stopped = 5,          // stopped by SIGINT/SIGTERM after writing a checkpoint (continue with --restart)
};

constexpr int code(ExitCode c) { return static_cast<int>(c); }

// The --help footer of the programs.
inline std::string exit_code_table() {
  return "Exit codes (every sphdem program): 0 success; 1 bad input (case file, options, DEM script,\n"
         "checkpoint, output folder in use); 2 numerical blow-up (the last good state is saved as a\n"
         "snapshot); 3 the DEM side of a coupled run failed (its message, traceback or log tail is\n"
         "printed); 4 I/O or other run-time failure (earlier checkpoints are intact); 5 stopped by\n"
         "SIGINT/SIGTERM after writing a checkpoint (continue with --restart).";
}

}  // namespace sphdem::sph
