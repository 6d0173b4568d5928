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

// Both sides advance the same interval at once: the forces on the beads for [t, t + dt] come
// from the state at t and are held constant (YADE setPermF), and the fluid's reaction is minus
// the impulse they give, so both are known before YADE steps. The forces are sent, YADE
// sub-steps while the fluid takes its SPH steps with that reaction and the fluid fraction of the
// bead positions at t ("lagged") or t + v dt ("predicted"), then the coupler blocks for the bead
// states. The impulse the DEM side reports must equal the predicted one bit for bit (blocked
// DOFs and fixed beads are learnt in a sequential interval: one whose force has a component
// whose blocking is not known yet runs sequentially), so the momentum balance stays exact.
// After an interval in which a bead moved more than coupling.concurrent_max_shift h the next
// interval runs sequentially (logged when it changes).
class ConcurrentScheme final : public CouplingScheme {
 public:
  const char* name() const override { return "concurrent"; }
  void advance(CoupledSolver& cs) override;
};

// The schemes by name; throws std::invalid_argument listing the names for an unknown one.
std::unique_ptr<CouplingScheme> make_coupling_scheme(const std::string& name);
const std::vector<std::string>& coupling_scheme_names();

}  // namespace sphdem::coupling
