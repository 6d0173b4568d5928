// sphdem::coupling — the coupling scheme: the order in which one coupling interval's parts run
// (docs/architecture.md, "One coupled interval"). The parts themselves (fluid forces on the
// beads, the DEM interval, reaction and fluid fraction on the fluid, the SPH sub-steps, the
// momentum check) are CoupledSolver's; a scheme calls them. Schemes are chosen by a stable name
// (coupling.scheme), like drag laws (drag_registry.hpp).
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace sphdem::coupling {

class CoupledSolver;

class CouplingScheme {
 public:
  virtual ~CouplingScheme() = default;
  virtual const char* name() const = 0;
  // One coupling interval [t, t + dt_couple] of cs, from its state at t (CoupledSolver::advance
  // wraps it: counters, timings, the returned report).
  virtual void advance(CoupledSolver& cs) = 0;
};

// Paper eqs. 8-13 explicitly, one side after the other: forces on the beads from the state at t,
// the DEM side sub-steps the interval with them held constant, its impulse is scattered onto the
// fluid as the reaction and its end-of-interval bead positions set the fluid fraction, then the
// fluid sub-steps the interval.
class SequentialScheme final : public CouplingScheme {
 public:
  const char* name() const override { return "sequential"; }
  void advance(CoupledSolver& cs) override;
};

// The schemes by name; throws std::invalid_argument listing the names for an unknown one.
std::unique_ptr<CouplingScheme> make_coupling_scheme(const std::string& name);
const std::vector<std::string>& coupling_scheme_names();

}  // namespace sphdem::coupling
