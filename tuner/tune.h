// Tuning a reward's constants: a derivative-free search over the selected
// parameters, each point scored by training a policy and evaluating it.
//
// Consumes: the TunableParams (tuner/params.h), an Objective and TuneOptions.
// Produces: a TuneSummary: every evaluation in order (with the training
// length it used), the incumbent, the untuned and tuned rewards re-scored on
// held-out seeds, the env steps spent, and why it stopped.
//
// The tuner knows nothing of training: the Objective does it (cli/tune.cc and
// design/ build one from design/assess.h), for the parameter values, seeds
// and number of env steps it is given. The score the search maximises is
//   objective = success_rate + robustness_weight * tanh(mean robustness)
// with robustness_weight 0.004 by default. Success moves in steps of 1 / n
// trials; tanh keeps the robustness term inside (-w, w), and 2 w = 0.008 is
// less than one step for n <= 100 (the example, 0.01, is not: a
// 0.51 with very bad robustness would lose to a 0.50 with good robustness).
// So one more successful trial always wins, the term only orders points with
// the same success rate, and it gives the search a slope where success is
// flat (all 0 % or all 100 %). The halving schedule ranks points by this
// order (success, then robustness) only, so there the weight's size does not
// matter; BOBYQA fits models to the values and is unchanged by scaling them,
// so a flat success rate leaves it the robustness to follow. A failed
// evaluation (training error, NaN rewards) scores kFailedObjective, below any
// real score.
//
// Schedules (what one evaluation costs):
//  - halving (the default): successive halving over training length. A
//    bracket trains n points (the untuned reward and a scrambled Halton
//    design over the box) for full / eta^(rungs-1) steps each, keeps the best
//    1 / eta of them for eta times as many steps, and so on up to full
//    length. Short trainings carry the signal that matters most here: a
//    reward whose penalties swamp its goal terms teaches the policy to end
//    its episodes early, which shows in the robustness long before anything
//    succeeds. Further brackets search a box narrowed around the best point
//    so far, until the budget is spent. Only full-length evaluations can
//    become the incumbent.
//  - full: every evaluation is a full training; NLopt (tuner/nlopt_search.h)
//    proposes the points. The search before the halving schedule existed.
//    With starts M > 1 it is a multi-start: M independent NLopt searches
//    share the budget and advance in lock-step (MinimizeLockStep), so each
//    round's M points (times their training seeds) are one batch. The local
//    algorithms (BOBYQA, SBPLX, COBYLA) start from the untuned point and
//    from M - 1 points drawn around it inside the box; the global ones (CRS2,
//    ESCH) all start from the untuned point with M different NLopt seeds.
//    Start 0 is the one-start search (its point and seed), and M = 1 is
//    exactly the search of before. The history lists a round's points in
//    start order (each evaluation says its start); a point two starts ask for
//    trains once. The incumbent is the best over all starts (ties: the lower
//    start, then the earlier evaluation); a failed evaluation is the worst
//    value for the search that asked for it and no other.
// The budget counts full trainings' worth of env steps (a training of a
// ninth of the length costs a ninth), the held-out trainings excluded.
//
// Common random numbers: every search evaluation uses the same training and
// evaluation seeds, so two points differ only by their parameters (and a
// short training is the start of a long one: PPO's settings do not depend on
// the length). The first evaluation is always the untuned reward. The best
// point (the incumbent) and the untuned reward are then both trained at full
// length and evaluated once more with other seeds (the held-out seeds), and
// those are the numbers reported.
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
  int64_t steps = 0;          // env steps the training ran (0: as many as asked for)
  double seconds = 0.0;       // the training's and evaluation's own time (0: not known)
};

// values: one per TunableParam, in the same order; steps: env steps to train
// for. May throw; a throw counts as a failed Outcome.
using Objective =
    std::function<Outcome(const std::vector<double>& values, const Seeds& seeds, int64_t steps)>;

// One training + evaluation the search asks for.
struct Request {
  std::vector<double> values;  // one per TunableParam
  Seeds seeds;
  int64_t steps = 0;
};

// Runs several requests at once (design/tune_round.h: as work items on the
// ranks of mpirun) and returns one Outcome per request, in request order.
// Each outcome must depend on its request alone, never on the batch it came
// in or where it ran: that keeps a tuning the same on any number of ranks.
// May throw; a throw fails the whole batch.
using BatchObjective = std::function<std::vector<Outcome>(const std::vector<Request>& requests)>;

// The objective run on each request in turn.
BatchObjective OneAtATime(const Objective& objective);

enum class Schedule {
  kHalving,  // successive halving over training length (the file comment)
  kFull,     // every evaluation a full training, points from NLopt
};
// "halving" | "full"
std::string ToString(Schedule s);
// False for an unknown name.
bool ParseSchedule(const std::string& name, Schedule* out);

struct HalvingOptions {
  int eta = 3;    // keep the best 1 / eta of a rung, for eta times the steps; >= 2
  int rungs = 3;  // training lengths full / eta^(rungs - 1), ..., full / eta, full; >= 1
  // points of a bracket: at most max(min_points, 9 * parameters); it has fewer
  // when the remaining budget does not pay for them
  int min_points = 27;
  double shrink = 3.0;  // each further bracket's box: the first's log width / shrink^k; > 1
  uint64_t seed = 1;    // the design's scrambling

  base::Status Validate() const;
};

// The worst-case cost in full trainings of a bracket of n points (no point
// evaluated before) over rungs of these lengths.
double BracketCost(int n, int eta, const std::vector<int64_t>& rung_steps, int64_t full_steps);

// n points of a scrambled Halton sequence in the box lower..upper (each
// inner vector one point, in the box's coordinates); the same for the same
// stream.
std::vector<std::vector<double>> HaltonPoints(const std::vector<double>& lower,
                                              const std::vector<double>& upper, int n,
                                              uint64_t seed, uint64_t stream);

struct TuneOptions {
  Schedule schedule = Schedule::kHalving;
  double budget = 15.0;    // full trainings' worth of env steps for the search; >= 1
  int64_t full_steps = 0;  // env steps of a full training; > 0
  // trainings run whole PPO iterations: shorter lengths are rounded to
  // multiples of this (num_envs * rollout_steps), so the budget counts the
  // steps really trained; >= 1
  int64_t step_multiple = 1;
  HalvingOptions halving;
  // the full schedule's algorithm, and the seconds of either (max_seconds);
  // max_evaluations is set from budget
  SearchOptions search;
  Seeds search_seeds{1, 0};          // every search evaluation
  Seeds heldout_seeds{7, 500'000};   // the final comparison: other training and initial states
  double robustness_weight = 0.004;  // see the file comment; in [0, 0.5)
  double stop_success_rate = 1.0;    // stop the search once an evaluation reaches it (> 1: never)
  bool heldout = true;               // run the held-out comparison
  // training seeds per point: seed k (0-based) trains with train_seed + k
  // and the same eval_seed; a point's success rate and robustness are the
  // means over its seeds, it fails when one of them fails, and the budget
  // counts every seed's training; 1..64
  int seeds_per_point = 1;
  // TuneBatch: at most this many points per batch (0: a whole rung). It
  // decides only how many trainings run at once, never the result: a
  // sequential objective wants 1, so that a rung that reaches the target
  // trains nothing after it; many ranks want 0
  int batch_points = 0;
  // the full schedule's independent NLopt searches, in lock-step (the file
  // comment); 1: one search; 1..64
  int starts = 1;

  base::Status Validate() const;
};

// Where start k (0-based) of a multi-start begins and with which NLopt seed:
// start 0 at x0 with options.search.seed; a later one, for a local
// algorithm, at a point drawn uniformly within 30 % of each range around x0
// and at least 15 % of the range inside the box, with a first step no
// larger than its distance to the nearest bound (else BOBYQA would move it
// back to the centre); for a global one at x0. Its seed from
// (options.search.seed, options.search_seeds.train_seed, k). The same for
// the same options, on any machine.
StartPoint MultiStart(const std::vector<double>& x0, const std::vector<double>& lower,
                      const std::vector<double>& upper, const TuneOptions& options, int k);

// The halving schedule's training lengths: full / eta^(rungs - 1), ...,
// full, each rounded to a multiple of step_multiple (at least one), equal
// neighbours merged; the last is full_steps.
std::vector<int64_t> RungSteps(const TuneOptions& options);

struct Evaluation {
  int number = 0;              // 1-based
  std::vector<double> values;  // one per parameter
  Outcome outcome;
  double objective = kFailedObjective;
  double seconds = 0.0;
  int64_t steps = 0;  // env steps trained (outcome.steps, or those asked for)
  bool full = true;   // a full-length training (only these can be the incumbent)
  int bracket = 0;    // halving: bracket and rung (0-based); full schedule: 0, 0
  int rung = 0;
  int start = 0;  // the full schedule's multi-start that asked for it first (0-based)
};

struct TuneSummary {
  std::string termination;  // ToString(Termination), or "invalid_options"
  std::string message;      // one line
  std::vector<TunableParam> params;
  std::vector<FixedLiteral> fixed;  // what the selection left as written (set by the caller)
  std::string schedule;             // ToString(Schedule)
  int64_t full_steps = 0;           // env steps of a full training
  std::vector<int64_t> rung_steps;  // halving: the training length of each rung
  double budget = 0.0;              // in full trainings
  int starts = 1;                   // the full schedule's multi-starts
  std::vector<SearchSummary> start_searches;  // with starts > 1: how each search ended
  std::vector<Evaluation> history;
  int incumbent = -1;                      // index into history of the best evaluation, -1 if none
  std::vector<double> tuned_values;        // the incumbent's values (the originals when none)
  Outcome untuned_heldout, tuned_heldout;  // when options.heldout
  double wall_seconds = 0.0;
  int64_t heldout_steps = 0;  // env steps of the held-out trainings

  // A usable result: the search ended normally and evaluated something.
  bool ok() const;
  int evaluations() const { return static_cast<int>(history.size()); }
  int64_t search_steps() const;  // env steps of the search's trainings
  int64_t total_steps() const { return search_steps() + heldout_steps; }
  // evaluation, one column per parameter (by name), objective, success_rate, robustness, ok,
  // seconds, steps, bracket, rung (and start, with starts > 1)
  std::string HistoryCsv() const;
  // {"evaluations", "untuned_heldout_success_rate", "tuned_heldout_success_rate",
  //  "parameters": [{"name", "role", "line", "column", "old", "new", "lower", "upper", "scale"}],
  //  "fixed": [{"name", "role", "line", "column", "value", "reason", "why"}],
  //  "termination", "message", "wall_seconds", "schedule", "full_training_steps",
  //  "search_training_steps", "heldout_training_steps", "total_training_steps",
  //  "history": [{"number", "values", "steps", "full", "bracket", "rung", "objective",
  //               "success_rate", "robustness", "ok", "seconds"}], ...}
  // (with starts > 1 also "starts", each history entry's "start", and
  // "start_results": each search's termination, message and evaluations)
  nlohmann::json ToJson() const;
  // The parameter table (name, old, new) and the summary lines, for a terminal.
  std::string BriefReport() const;
};

// objective = success_rate + weight * tanh(robustness); kFailedObjective
// when the outcome failed or is not finite.
double ObjectiveValue(const Outcome& outcome, double robustness_weight);

TuneSummary Tune(const std::vector<TunableParam>& params, const Objective& objective,
                 const TuneOptions& options);

// The same search with its evaluations in batches: the seeds of a point
// together; every point of a halving rung together (a rung's points do not
// depend on each other's scores); the untuned and the tuned reward's
// held-out trainings together. The full schedule's NLopt algorithms propose
// one point at a time (NLopt's interface calls back once per point, CRS2's
// and ESCH's populations included), so there a batch is one point's seeds
// per start: with starts M, the M points of a lock-step round together.
// The summary is the one Tune gives for the same objective: a rung whose
// evaluation reaches the target records the evaluations before it and that
// one, as the sequential search would, and drops the rest.
TuneSummary TuneBatch(const std::vector<TunableParam>& params, const BatchObjective& objective,
                      const TuneOptions& options);

}  // namespace rewardc::tuner
