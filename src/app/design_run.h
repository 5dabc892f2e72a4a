#pragma once
// One inverse design run and its final measurement, shared by `reflector design` and
// `reflector experiment`: the Designer run on its worker until it finishes or a stop flag is
// raised, then the start and the best design measured alike (raysMax rays, one seed), so the
// initial and final Error_used of a report are comparable. SIGINT/SIGTERM raise the flag while
// a StopSignalGuard lives.

#include <atomic>
#include <functional>
#include <vector>

#include "geometry/lattice.h"
#include "optimize/design.h"
#include "optimize/objective.h"
#include "problem/problem.h"

namespace reflector {

// Routes SIGINT and SIGTERM to stopSignalReceived() while it lives, then restores the handlers.
class StopSignalGuard {
 public:
  StopSignalGuard();
  ~StopSignalGuard();
  StopSignalGuard(const StopSignalGuard&) = delete;
  StopSignalGuard& operator=(const StopSignalGuard&) = delete;

 private:
  void (*previousInt_)(int);
  void (*previousTerm_)(int);
};
// True once SIGINT or SIGTERM arrived under the current guard.
bool stopSignalReceived();

// Runs the designer on its worker to the end; a stop signal (stopSignalReceived) turns into a
// stop request. Rethrows what ended the run, if anything did.
void runDesignerToEnd(Designer& designer);

struct DesignMeasurement {
  Lattice lattice;              // of the best design
  std::vector<double> heights;  // of the best design, clamped into the case (mm)
  Evaluation initial;           // the start shape at the start lattice
  Evaluation final;             // the best design
};
// The final accuracy: the start and the designer's best design measured with the problem's
// lamp and material against target at settings.optimizer.raysMax rays and one seed.
DesignMeasurement measureDesign(const Problem& problem, const CGammaMatrix& target, const Designer& designer,
                                const DesignSettings& settings);

struct DesignRun {
  DesignSnapshot snapshot;  // at the end of the run
  DesignMeasurement measurement;
};
// A whole run for a problem without checkpoint or resume: the target simulated with the
// settings' method (targetDistribution), the designer run to the end (onPass called on the
// running thread after every pass), the result measured.
DesignRun runMeasuredDesign(const Problem& problem, const DesignSettings& settings,
                            const std::function<void(const DesignSnapshot&)>& onPass = {});

}  // namespace reflector
