// Derivative-free box-constrained minimisation, behind one algorithm option.
//
// Consumes: a function of n variables, a start point and a box. Produces: a
// SearchSummary with the best point seen, how many evaluations ran and why
// the search stopped. NLopt does the work; this file's .cc is the only one
// that includes it, and every exception NLopt can throw comes back as a
// termination reason, never as an exception.
//
// Minimize's evaluations run one after another: NLopt calls the function
// once per point and waits for its value, the population algorithms too.
// MinimizeLockStep runs several independent searches (multi-starts) side by
// side and hands their points to the caller together, one point per search
// and round, so that what evaluates them (tuner/tune.h: as work items on the
// ranks of mpirun) has a batch to spread.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "base/status.h"

namespace rewardc::tuner {

enum class Algorithm {
  kBobyqa,  // local, quadratic models in a trust region (Powell); the default
  kSbplx,   // local, Nelder-Mead on subspaces (Rowan's Subplex)
  kCobyla,  // local, linear models in a trust region (Powell)
  kCrs2,    // global, controlled random search with local mutation (Kaelo and Ali)
  kEsch,    // global, an evolutionary strategy (da Silva Santos et al.)
};

// "bobyqa" | "sbplx" | "cobyla" | "crs2" | "esch"
std::string ToString(Algorithm a);
// False for an unknown name.
bool ParseAlgorithm(const std::string& name, Algorithm* out);

enum class Termination {
  kMaxEvaluations,   // the evaluation budget is spent
  kMaxTime,          // the wall-time budget is spent
  kStoppedByCaller,  // the function asked to stop (for example: the target was reached)
  kConverged,        // NLopt's tolerances on x or f were met
  kRoundoffLimited,  // NLopt: roundoff errors stopped progress (the best point is still valid)
  kForcedStop,       // NLopt stopped for a reason of its own
  kInvalidArgument,  // NLopt rejected the problem (bounds, dimension, algorithm)
  kOutOfMemory,      // std::bad_alloc inside NLopt
  kFailure,          // any other NLopt failure (std::runtime_error)
};

// "max_evaluations", "max_time", "stopped_by_caller", "converged", ...
std::string ToString(Termination t);
// True when the best point is a normal result (budget, convergence, a stop
// the caller asked for, or roundoff); false for errors.
bool IsUsable(Termination t);

struct SearchOptions {
  Algorithm algorithm = Algorithm::kBobyqa;
  int max_evaluations = 40;  // NLopt maxeval; at least 1
  double max_seconds = 0.0;  // NLopt maxtime; 0: no limit
  double initial_step =
      0.5;  // first step, as a fraction of each range: from a log range's centre to its bounds
  double x_tolerance = 1e-3;   // absolute, in the variables' own units
  double failure_value = 1e3;  // what a thrown or non-finite evaluation counts as
  uint64_t seed = 1;           // NLopt's generator (CRS2, ESCH); fixed so runs repeat
  int population = 0;          // CRS2 / ESCH population; 0: NLopt's default

  // An error message for the first bad field, empty when valid.
  base::Status Validate() const;
};

// The function to minimise. Set *stop to end the search after this
// evaluation. It may throw (std::exception); that evaluation then counts as
// failure_value and the search goes on.
using SearchFunction = std::function<double(const std::vector<double>& x, bool* stop)>;

struct SearchSummary {
  Termination termination = Termination::kFailure;
  std::string message;         // one line, NLopt's words where it gave any
  std::vector<double> best_x;  // the best point evaluated (x0 when none was)
  double best_value = 0.0;     // f(best_x); +inf when nothing was evaluated
  int evaluations = 0;         // calls of the function
  int failed_evaluations = 0;  // of those, thrown or non-finite
  double wall_seconds = 0.0;

  bool ok() const { return IsUsable(termination); }
};

// Minimises f over lower <= x <= upper from x0 (clamped into the box).
// Options are validated first (an invalid set gives kInvalidArgument).
SearchSummary Minimize(const SearchFunction& f, const std::vector<double>& x0,
                       const std::vector<double>& lower, const std::vector<double>& upper,
                       const SearchOptions& options);

// One search of a lock-step multi-start: where it starts and its options
// (each its own seed).
struct StartPoint {
  std::vector<double> x0;
  SearchOptions options;
};

// The function of a lock-step search, for one round: xs[i] is the point the
// search runs[i] asks for (the searches still going, in start order). It
// returns one value per point and may set (*stop)[i] (sized like xs, all
// false) to end that search after this evaluation. A non-finite value
// counts as that search's failure_value. It must not throw.
using BatchSearchFunction =
    std::function<std::vector<double>(const std::vector<std::vector<double>>& xs,
                                      const std::vector<int>& runs, std::vector<bool>* stop)>;

// Minimize from each start, all in lock-step: each round every search still
// going runs until it asks for its next point (or ends), then f evaluates
// those points together and each search gets its value. Returns one summary
// per start. The results are those of each search run alone with f's values
// (the searches share nothing; each gets its own seed), whatever thread runs
// what: each search runs on a thread of its own, because NLopt's interface
// is a callback that must return the value (a search cannot be paused and
// resumed any other way without changing its algorithm; base/lock_step.h), but only one of
// them runs at a time, in start order, and f runs on the calling thread.
std::vector<SearchSummary> MinimizeLockStep(const BatchSearchFunction& f,
                                            const std::vector<StartPoint>& starts,
                                            const std::vector<double>& lower,
                                            const std::vector<double>& upper);

// The version of the NLopt library this process runs with, e.g. "NLopt 2.7.1".
std::string NloptVersion();

}  // namespace rewardc::tuner
