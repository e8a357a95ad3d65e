// What a training run reports: a learning curve (one row per PPO iteration)
// and a summary, with the convergence test that the summary quotes, and the
// checkpoints the feedback's reward reflection shows.
//
// Consumes: the per-iteration statistics the trainer collects, and the quick
// evaluations its caller runs during training. Produces: CSV text for the
// curve, JSON and a short text report for the summary.
//
// Convergence, as used here: take the curve's mean episode reward, smooth it
// with a trailing moving average (a window of smoothing_fraction of the
// rows), and call its last value the final value. The run converged at the
// first step from which the smoothed curve stays within a band of the final
// value up to the end; the band is band_fraction of the smoothed curve's
// range (max - min). The run "converged" when that stretch covers at least
// tail_fraction of the training steps. A curve that is still climbing at the
// end leaves the band early in its tail and so does not count; a flat curve
// (nothing learned, nothing lost) counts as converged at its first row.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/status.h"

namespace rewardc::rl {

struct CurveRow {
  int64_t step = 0;                // env steps (summed over envs) at the end of the iteration
  int64_t episodes = 0;            // episodes that ended during the iteration
  double episode_reward = 0.0;     // mean return of those episodes; carried from the previous
                                   // row when none ended (NaN before the first one)
  double episode_length = 0.0;     // their mean length in steps, carried the same way
  std::vector<double> components;  // per-step mean of each reward component over the iteration
  // Per episode: each component summed over an episode, averaged over the
  // episodes that ended during the iteration; carried like episode_reward.
  std::vector<double> episode_components{};
};

// One evaluation of the policy during training (the caller runs them; see
// design/assess.h): its deterministic actions over a few seeded trials.
struct QuickEval {
  int64_t step = 0;  // env steps trained when it ran
  int trials = 0;
  double success_rate = 0.0;        // share of trials meeting every goal
  double mean_episode_steps = 0.0;  // control steps per trial
};

// A column a writer of the curve adds after the components: its name and
// one value per row (NaN: an empty cell).
struct CurveColumn {
  std::string name;
  std::vector<double> values;
};

struct LearningCurve {
  std::vector<std::string> component_names;  // column names of CurveRow::components
  std::vector<CurveRow> rows;
  std::vector<QuickEval> quick_evals;  // in step order; added by the caller

  // Header `step,episodes,episode_reward,episode_length,<components...>`,
  // then `per_episode:<component>` for each component when the rows have
  // them, then `success_rate` when there are quick evaluations (the latest
  // one at or before the row's step), then the extra columns; one line per
  // row; NaN is written as an empty cell. Names are quoted as CSV wants
  // (base/csv.h): a component name may hold commas and quotes.
  std::string ToCsv(const std::vector<CurveColumn>& extra = {}) const;
};

struct ConvergenceOptions {
  double smoothing_fraction = 0.1;  // moving-average window, as a fraction of the rows (>= 1 row)
  double band_fraction = 0.1;       // band half-width, as a fraction of the smoothed range
  double tail_fraction = 0.2;       // the in-band stretch must cover this fraction of the steps
};

struct Convergence {
  bool converged = false;
  int64_t step = -1;         // where the final in-band stretch begins, -1 without data
  double final_value = 0.0;  // last smoothed episode reward
  double band = 0.0;         // half-width used
};

Convergence DetectConvergence(const LearningCurve& curve, const ConvergenceOptions& options);

// Seconds spent per phase, summed over the run.
struct TrainTimings {
  double env_step = 0.0;  // VecEnv::Step and ResetDone
  double reward = 0.0;    // RewardFunction::Evaluate
  double forward = 0.0;   // rollout inference: normalisation, networks, sampling, bootstraps
  double update = 0.0;    // GAE, normalisers, gradients, clipping, Adam
};

// The training at one point: what the feedback's reward reflection lists.
struct Checkpoint {
  int64_t step = 0;
  double episode_reward = 0.0;      // mean return of the episodes since the previous checkpoint
  double episode_length = 0.0;      // their mean length (steps)
  std::vector<double> components;   // (C) each component per episode, the same episodes
  double success_rate = 0.0;        // of the quick evaluation at this step (NaN: none)
  double eval_episode_steps = 0.0;  // its trials' mean length (NaN: none)
  int eval_trials = 0;              // its trials (0: none)
};

// About `count` checkpoints from the first row to the last: at the steps of
// the curve's quick evaluations when it has any, otherwise at evenly spaced
// rows. A checkpoint's episode values average the episodes that ended after
// the previous checkpoint (weighted by their count), or carry the row's when
// none did.
std::vector<Checkpoint> SelectCheckpoints(const LearningCurve& curve, int count = 10);

struct TrainSummary {
  bool converged = false;       // see the convergence rule above
  int64_t converged_step = -1;  // first step of the final in-band stretch (-1 if none)
  int64_t total_steps = 0;      // env steps taken, summed over envs
  int iterations = 0;           // rollout + update cycles
  int64_t episodes = 0;         // episodes that ended
  // Averages over the last report_fraction of training (episodes that ended there):
  double mean_episode_length = 0.0;
  double mean_episode_reward = 0.0;
  std::vector<std::string> component_names;
  std::vector<double> component_means;          // per-step mean of each component, same window
  std::vector<double> component_episode_means;  // each component per episode, same window
  std::vector<Checkpoint> checkpoints;          // SelectCheckpoints of the curve
  double wall_time_seconds = 0.0;
  double steps_per_second = 0.0;
  TrainTimings timings;
  double final_learning_rate = 0.0;
  int64_t nonfinite_rewards = 0;  // NaN / Inf rewards, replaced by 0
  int64_t skipped_updates = 0;    // minibatches whose gradient was not finite
  std::string message;            // one line on how the run ended

  nlohmann::json ToJson() const;
  // Reads what ToJson wrote.
  static base::Expected<TrainSummary> FromJson(const nlohmann::json& j);
  // A few lines for a terminal.
  std::string BriefReport() const;
};

}  // namespace rewardc::rl
