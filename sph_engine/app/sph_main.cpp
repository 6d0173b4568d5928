// `sph`: the single-phase SPH program.
//   sph run CASE.toml [--out DIR] [--set key=value]... [--end T] [--threads N] [--quiet|--verbose]
//   sph check CASE.toml [--set key=value]...
//   sph schema [--markdown]
// Exit codes: 0 success, 1 bad input (case file, options), 2 numerical blow-up, 3 I/O or other
// run-time failure.
#include <omp.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "sphdem/sph/case_file.hpp"
#include "sphdem/sph/progress.hpp"
#include "sphdem/sph/runner.hpp"
#include "sphdem/sph/simulation.hpp"

using namespace sphdem::sph;

int main(int argc, char** argv) {
  CLI::App app{"sph: weakly compressible SPH fluid engine of sphdem"};
  app.require_subcommand(1);
  app.footer("Exit codes: 0 success, 1 bad input (case file, options), 2 numerical blow-up, 3 I/O or other\n"
             "run-time failure.");
  std::string case_path, out_dir;
  std::vector<std::string> sets;
  double end_time = 0;
  int threads = 0;
  bool quiet = false, verbose = false, markdown = false;

  auto* run_cmd = app.add_subcommand("run", "Run a case to its end time");
  run_cmd->add_option("case", case_path, "Case file (TOML)")->required();
  run_cmd->add_option("--out,-o", out_dir, "Output folder (default: the case's output.directory)");
  run_cmd->add_option("--set", sets, "Override a case key, e.g. --set sph.spacing=1e-4");
  const CLI::Validator positive([](std::string& v) { char* e = nullptr; const double x = std::strtod(v.c_str(), &e);
    return *e == 0 && x > 0 ? std::string() : "must be > 0, got " + v; }, "> 0");
  run_cmd->add_option("--end", end_time, "Override time.end [s]")->check(positive);
  run_cmd->add_option("--threads,-j", threads, "OpenMP threads (default: OMP_NUM_THREADS or all)")->check(positive);
  run_cmd->add_flag("--quiet,-q", quiet, "Only errors");
  run_cmd->add_flag("--verbose,-v", verbose, "Also every snapshot written and neighbour-list statistics");
  auto* check_cmd = app.add_subcommand("check", "Validate a case and print what would run");
  check_cmd->add_option("case", case_path, "Case file (TOML)")->required();
  check_cmd->add_option("--set", sets, "Override a case key");
  auto* schema_cmd = app.add_subcommand("schema", "Print the case-file schema");
  schema_cmd->add_flag("--markdown", markdown, "As the Markdown of docs/case-file.md");
  // Bad options are bad input: exit 1 (CLI11 would return its own codes, 100+).
  try { app.parse(argc, argv); } catch (const CLI::ParseError& e) { return app.exit(e) == 0 ? 0 : 1; }

  if (*schema_cmd) {
    std::cout << case_schema_markdown();
    return 0;
  }
  if (threads > 0) omp_set_num_threads(threads);
  std::unique_ptr<Simulation> sim;
  try {
    const CaseFile cf = CaseFile::load(case_path, sets);
    const Params p = Params::from_case(cf);
    sim = make_simulation(p);
    if (*check_cmd) {
      std::cout << "case '" << p.name << "': " << p.dim << "D, " << sim->fluid_count() << " fluid and "
                << sim->wall_count() << " wall particles; first dt " << sim->stable_dt()
                << " s; about " << static_cast<long>(p.t_end / sim->stable_dt()) << " steps to "
                << p.t_end << " s\n";
      return 0;
    }
  } catch (const CaseError& e) {
    std::cerr << "sph: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "sph: error: " << case_path << ": " << e.what() << "\n";
    return 1;
  }
  try {
    RunOptions opt;
    opt.out_dir = out_dir;
    opt.end_time = end_time;
    opt.quiet = quiet;
    opt.verbose = verbose;
    opt.terminal = stdout_is_terminal();
    run(*sim, opt, std::cout);
  } catch (const BlowUp& e) {
    std::cerr << "sph: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "sph: error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
