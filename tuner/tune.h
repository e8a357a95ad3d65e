// Tuning a reward's constants: a derivative-free search over the selected
// parameters, each point scored by training a policy and evaluating it.
//
// Consumes: the TunableParams (tuner/params.h), an Objective and TuneOptions.
// Produces: a TuneSummary: every evaluation in order, the incumbent, the
// untuned and tuned rewards re-scored on held-out seeds, and why it stopped.
//
// The tuner knows nothing of training: the Objective does it (cli/tune.cc and
// design/ build one from design/assess.h). The score the search maximises is
//   objective = success_rate + robustness_weight * tanh(mean robustness)
// with robustness_weight 0.004 by default. Success moves in steps of 1 / n
// trials; tanh keeps the robustness term inside (-w, w), and 2 w = 0.008 is
// less than one step for n <= 100 (the example, 0.01, is not: a
// 0.51 with very bad robustness would lose to a 0.50 with good robustness).
// So one more successful trial always wins, the term only orders points with
// the same success rate, and it gives the search a slope where success is
// flat (all 0 % or all 100 %). A failed evaluation (training error, NaN
// rewards) scores kFailedObjective, below any real score.
//
// Common random numbers: every search evaluation uses the same training and
// evaluation seeds, so two points differ only by their parameters. The first
// evaluation is always the untuned reward. The best point (the incumbent) and
// the untuned reward are then both trained and evaluated once more with other
// seeds (the held-out seeds), and those are the numbers reported.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tuner/nlopt_search.h"
#include "tuner/params.h"

namespace rewardc::tuner {

// What a failed evaluation scores: below the worst real one (0 - robustness_weight).
inline constexpr double kFailedObjective = -1.0;

// The seeds of one evaluation.
struct Seeds {
  uint64_t train_seed = 1;
  uint64_t eval_seed = 0;
};

// One training + evaluation of a parameter point.
struct Outcome {
  bool ok = false;            // false: error set, the numbers mean nothing
  std::string error;          // one line
  double success_rate = 0.0;  // over the evaluation's trials
  double robustness = 0.0;    // the mean over goals of each goal's mean robustness
};

// values: one per TunableParam, in the same order. May throw; a throw counts
// as a failed Outcome.
using Objective = std::function<Outcome(const std::vector<double>& values, const Seeds& seeds)>;

struct TuneOptions {
  SearchOptions search;              // algorithm and budgets (evaluations, seconds)
  Seeds search_seeds{1, 0};          // every search evaluation
  Seeds heldout_seeds{7, 500'000};   // the final comparison: other training and initial states
  double robustness_weight = 0.004;  // see the file comment; in [0, 0.5)
  double stop_success_rate = 1.0;    // stop the search once an evaluation reaches it (> 1: never)
  bool heldout = true;               // run the held-out comparison

  std::string Validate() const;
};

struct Evaluation {
  int number = 0;              // 1-based
  std::vector<double> values;  // one per parameter
  Outcome outcome;
  double objective = kFailedObjective;
  double seconds = 0.0;
};

struct TuneSummary {
  std::string termination;  // ToString(Termination), or "invalid_options"
  std::string message;      // one line
  std::vector<TunableParam> params;
  std::vector<Evaluation> history;
  int incumbent = -1;                      // index into history of the best evaluation, -1 if none
  std::vector<double> tuned_values;        // the incumbent's values (the originals when none)
  Outcome untuned_heldout, tuned_heldout;  // when options.heldout
  double wall_seconds = 0.0;

  // A usable result: the search ended normally and evaluated something.
  bool ok() const;
  int evaluations() const { return static_cast<int>(history.size()); }
  // evaluation, one column per parameter (by name), objective, success_rate, robustness, ok,
  // seconds
  std::string HistoryCsv() const;
  // {"evaluations", "untuned_heldout_success_rate", "tuned_heldout_success_rate",
  //  "parameters": [{"name", "role", "line", "column", "old", "new", "lower", "upper", "scale"}],
  //  "termination", "message", "wall_seconds", ...}
  nlohmann::json ToJson() const;
  // The parameter table (name, old, new) and the summary lines, for a terminal.
  std::string BriefReport() const;
};

// objective = success_rate + weight * tanh(robustness); kFailedObjective
// when the outcome failed or is not finite.
double ObjectiveValue(const Outcome& outcome, double robustness_weight);

TuneSummary Tune(const std::vector<TunableParam>& params, const Objective& objective,
                 const TuneOptions& options);

}  // namespace rewardc::tuner
