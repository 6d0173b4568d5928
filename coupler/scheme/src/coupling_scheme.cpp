#include "sphdem/coupling/coupling_scheme.hpp"

#include <stdexcept>

#include "sphdem/coupling/coupled_solver.hpp"

namespace sphdem::coupling {

void SequentialScheme::advance(CoupledSolver& cs) {
  if (!cs.has_beads()) {
    cs.step_fluid();
    return;
  }
  cs.send_forces();
  cs.dem_step();
  cs.set_reaction(cs.peer()->impulse());
  cs.take_bead_states();
  cs.couple_fluid();
  cs.step_fluid();
  cs.check_momentum();
}

const std::vector<std::string>& coupling_scheme_names() {
  static const std::vector<std::string> names{"sequential"};
  return names;
}

std::unique_ptr<CouplingScheme> make_coupling_scheme(const std::string& name) {
  if (name == "sequential") return std::make_unique<SequentialScheme>();
  std::string known;
  for (const auto& n : coupling_scheme_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown coupling scheme '" + name + "' (known: " + known + ")");
}

}  // namespace sphdem::coupling
