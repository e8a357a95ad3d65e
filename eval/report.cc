#include "eval/report.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>

namespace rewardc::eval {
namespace {

// JSON has no NaN or infinity; such values become null.
nlohmann::json Number(double x) {
  if (!std::isfinite(x)) return nullptr;
  return x;
}

// A number for the feedback: four significant digits.
std::string Num(double x) {
  if (std::isnan(x)) return "undefined";
  if (std::isinf(x)) return x > 0 ? "infinite" : "minus infinity";
  return fmt::format("{:.4g}", x);
}

// A share as a percentage, one decimal at most.
std::string Percent(double share) {
  const double rounded = std::round(share * 1000.0) / 10.0;
  return fmt::format("{:g}%", rounded);
}

std::string Capitalized(std::string text) {
  if (!text.empty()) text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
  return text;
}

const tasks::Goal* FindGoal(const tasks::TaskSpec& task, const std::string& name) {
  for (const tasks::Goal& goal : task.goals) {
    if (goal.name == name) return &goal;
  }
  return nullptr;
}

const tasks::Metric* FindMetric(const tasks::TaskSpec& task, const std::string& name) {
  for (const tasks::Metric& metric : task.metrics) {
    if (metric.name == name) return &metric;
  }
  return nullptr;
}

// "Goal 1 (reach the target and hover there)", or the bare name.
std::string GoalLabel(const tasks::TaskSpec& task, const std::string& name) {
  const tasks::Goal* goal = FindGoal(task, name);
  if (goal == nullptr || goal->text.empty()) return name;
  return fmt::format("{} ({})", name, goal->text);
}

// A cell of the reflection table: four significant digits, "-" when missing.
std::string Cell(double x) { return std::isfinite(x) ? fmt::format("{:.4g}", x) : "-"; }

std::string PercentCell(double share) { return std::isfinite(share) ? Percent(share) : "-"; }

// x rounded to 5 significant digits (shortest in JSON), null when not finite.
nlohmann::json Rounded(double x) {
  if (!std::isfinite(x)) return nullptr;
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 5);
  double r = x;
  if (ec == std::errc()) std::from_chars(buf, end, r);
  return r;
}

// Each component's final mean per episode: the summary's window, else the
// last checkpoint's.
std::vector<double> FinalEpisodeMeans(const rl::TrainSummary& training) {
  const size_t num_components = training.component_names.size();
  std::vector<double> finals(num_components, std::nan(""));
  for (size_t k = 0; k < num_components; ++k) {
    if (k < training.component_episode_means.size()) {
      finals[k] = training.component_episode_means[k];
    } else if (!training.checkpoints.empty() && k < training.checkpoints.back().components.size()) {
      finals[k] = training.checkpoints.back().components[k];
    }
  }
  return finals;
}

const char* BoundName(SignalInfo::Bound kind) {
  switch (kind) {
    case SignalInfo::Bound::kUpper: return "upper";
    case SignalInfo::Bound::kLower: return "lower";
    case SignalInfo::Bound::kNone: break;
  }
  return "none";
}

}  // namespace

std::vector<std::string> RewardNotes(const rl::TrainSummary& training) {
  std::vector<std::string> notes;
  const std::vector<rl::Checkpoint>& points = training.checkpoints;
  const size_t num_components = training.component_names.size();
  if (points.empty()) return notes;
  const std::vector<double> finals = FinalEpisodeMeans(training);
  // plain words: a term that never changed, a term that dominates
  for (size_t k = 0; k < num_components; ++k) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    bool all_finite = true;
    for (const rl::Checkpoint& c : points) {
      const double v = k < c.components.size() ? c.components[k] : std::nan("");
      all_finite = all_finite && std::isfinite(v);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    if (!all_finite) continue;
    const std::string& name = training.component_names[k];
    if (lo == 0.0 && hi == 0.0) {
      notes.push_back(fmt::format(
          "`{}` was 0 at every checkpoint: this term never contributed to the reward.", name));
    } else if (points.size() > 1 && hi - lo <= 1e-9 * std::max(std::abs(lo), std::abs(hi))) {
      notes.push_back(
          fmt::format("`{}` was {} at every checkpoint: the policy never changed it, so this term "
                      "gives it nothing to learn from.",
                      name, Num(hi)));
    }
  }
  if (num_components > 1) {
    size_t first = 0;
    for (size_t k = 1; k < num_components; ++k) {
      if (std::abs(finals[k]) > std::abs(finals[first])) first = k;
    }
    size_t second = first == 0 ? 1 : 0;
    for (size_t k = 0; k < num_components; ++k) {
      if (k != first && std::abs(finals[k]) > std::abs(finals[second])) second = k;
    }
    const double big = std::abs(finals[first]), next = std::abs(finals[second]);
    // a next largest term of 0 is reported by the notes above, when it stayed 0
    if (std::isfinite(big) && std::isfinite(next) && next > 0.0 && big > kDominanceRatio * next) {
      notes.push_back(fmt::format(
          "`{}` dominates the reward: its final mean per episode is {:.3g} times as large "
          "as that of the next largest term (`{}`), so the other terms barely affect what the "
          "policy learns.",
          training.component_names[first], big / next, training.component_names[second]));
    }
  }
  return notes;
}

std::string RenderRewardReflection(const rl::TrainSummary& training) {
  const std::vector<rl::Checkpoint>& points = training.checkpoints;
  const size_t num_components = training.component_names.size();
  if (points.empty()) return "";
  // rows: label, one cell per checkpoint, then the final mean and the share
  struct Row {
    std::string label;
    std::vector<std::string> cells;
    std::string final_mean, share;
  };
  std::vector<Row> rows;
  Row header{"step", {}, "final", "share"};
  Row success{"success (test)", {}, "", ""};
  Row test_length{"trial length (test)", {}, "", ""};
  Row length{"episode length", {}, "", ""};
  int trials = 0;
  bool any_test = false;
  for (const rl::Checkpoint& c : points) {
    header.cells.push_back(fmt::format("{}", c.step));
    success.cells.push_back(PercentCell(c.success_rate));
    test_length.cells.push_back(Cell(c.eval_episode_steps));
    length.cells.push_back(Cell(c.episode_length));
    any_test = any_test || std::isfinite(c.success_rate);
    trials = std::max(trials, c.eval_trials);
  }
  rows.push_back(header);
  if (any_test) {
    rows.push_back(success);
    rows.push_back(test_length);
  }
  rows.push_back(length);
  // each component: its values over the checkpoints and its final mean
  const std::vector<double> finals = FinalEpisodeMeans(training);
  double magnitude = 0.0;
  for (double f : finals) magnitude += std::isfinite(f) ? std::abs(f) : 0.0;
  for (size_t k = 0; k < num_components; ++k) {
    Row row{training.component_names[k], {}, Cell(finals[k]), "-"};
    for (const rl::Checkpoint& c : points) {
      row.cells.push_back(Cell(k < c.components.size() ? c.components[k] : std::nan("")));
    }
    if (magnitude > 0.0 && std::isfinite(finals[k])) {
      row.share = PercentCell(std::abs(finals[k]) / magnitude);
    }
    rows.push_back(std::move(row));
  }

  // column widths: the labels left-aligned, numbers right-aligned
  size_t label_width = 0;
  std::vector<size_t> widths(points.size(), 0);
  size_t final_width = 0, share_width = 0;
  for (const Row& row : rows) {
    label_width = std::max(label_width, row.label.size());
    for (size_t i = 0; i < row.cells.size(); ++i)
      widths[i] = std::max(widths[i], row.cells[i].size());
    final_width = std::max(final_width, row.final_mean.size());
    share_width = std::max(share_width, row.share.size());
  }
  std::string text;
  text += fmt::format(
      "Reward terms during training: each term's mean per episode at {} checkpoints (over the "
      "episodes that ended since the checkpoint before), its final mean per episode (last part "
      "of training) and its share of the terms' summed magnitudes.{}\n",
      points.size(),
      any_test ? fmt::format(" Success and trial length come from {} test trials of the policy "
                             "at each checkpoint; lengths are in steps.",
                             trials)
               : " Lengths are in steps.");
  for (const Row& row : rows) {
    std::string line = fmt::format("{:<{}}", row.label, label_width);
    for (size_t i = 0; i < row.cells.size(); ++i) {
      line += fmt::format("  {:>{}}", row.cells[i], widths[i]);
    }
    if (num_components > 0) {
      line +=
          fmt::format("  | {:>{}}  {:>{}}", row.final_mean, final_width, row.share, share_width);
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    text += line + "\n";
  }

  for (const std::string& note : RewardNotes(training)) text += "Note: " + note + "\n";
  return text;
}

nlohmann::json TrialsToJson(const EvalReport& report) {
  nlohmann::json j;
  j["task"] = report.task;
  j["control_dt"] = report.control_dt;
  j["trials"] = report.trials;
  j["success_rate"] = report.success_rate;
  nlohmann::json goals = nlohmann::json::array();
  std::vector<const SignalInfo*> infos;  // per signal, goal after goal
  static const SignalInfo kUnknown;      // a signal without a description: its margin
  for (const GoalReport& g : report.goals) {
    nlohmann::json signals = nlohmann::json::array();
    for (int k = 0; k < g.num_signals; ++k) {
      const SignalInfo& s = static_cast<size_t>(k) < g.signals.size() ? g.signals[k] : kUnknown;
      signals.push_back({{"text", s.text},
                         {"quantity", s.quantity},
                         {"unit", s.unit},
                         {"bound", Number(s.bound)},
                         {"kind", BoundName(s.kind)}});
      infos.push_back(&s);
    }
    goals.push_back({{"name", g.name}, {"signals", std::move(signals)}});
  }
  j["goals"] = std::move(goals);
  nlohmann::json outcomes = nlohmann::json::array();
  for (const TrialResult& t : report.trial_results) {
    nlohmann::json robustness = nlohmann::json::array();
    for (const GoalTrial& g : t.goals) robustness.push_back(Rounded(g.robustness));
    outcomes.push_back({{"trial", t.index},
                        {"success", t.success},
                        {"terminated", t.terminated},
                        {"steps", t.steps},
                        {"robustness", std::move(robustness)}});
  }
  j["outcomes"] = std::move(outcomes);
  nlohmann::json observables = nlohmann::json::array();
  for (size_t o = 0; o < report.trace_observables.size(); ++o) {
    observables.push_back(
        {{"name", report.trace_observables[o]}, {"dim", report.trace_observable_dims[o]}});
  }
  j["observables"] = std::move(observables);
  nlohmann::json traces = nlohmann::json::array();
  for (const TrialTrace& t : report.traces) {
    nlohmann::json signals = nlohmann::json::array();
    for (size_t s = 0; s < t.signals.size(); ++s) {
      const SignalInfo* info = s < infos.size() ? infos[s] : nullptr;
      nlohmann::json values = nlohmann::json::array();
      for (double margin : t.signals[s]) {
        double v = margin;  // the margin, or the quantity it measures
        if (info != nullptr && info->kind == SignalInfo::Bound::kUpper) v = info->bound - margin;
        if (info != nullptr && info->kind == SignalInfo::Bound::kLower) v = margin + info->bound;
        values.push_back(Rounded(v));
      }
      signals.push_back(std::move(values));
    }
    nlohmann::json obs = nlohmann::json::array();
    for (const auto& components : t.observables) {
      nlohmann::json per_component = nlohmann::json::array();
      for (const std::vector<double>& series : components) {
        nlohmann::json values = nlohmann::json::array();
        for (double v : series) values.push_back(Rounded(v));
        per_component.push_back(std::move(values));
      }
      obs.push_back(std::move(per_component));
    }
    traces.push_back({{"trial", t.trial},
                      {"success", t.success},
                      {"terminated", t.terminated},
                      {"steps", t.steps},
                      {"signals", std::move(signals)},
                      {"observables", std::move(obs)}});
  }
  j["traces"] = std::move(traces);
  return j;
}

std::string AggregateName(tasks::MetricAggregate aggregate) {
  switch (aggregate) {
    case tasks::MetricAggregate::kMean: return "mean";
    case tasks::MetricAggregate::kMax: return "max";
    case tasks::MetricAggregate::kMin: return "min";
  }
  return "mean";
}

nlohmann::json ToJson(const EvalReport& report, bool include_trials) {
  nlohmann::json j;
  j["task"] = report.task;
  j["trials"] = report.trials;
  j["seed"] = report.seed;
  j["num_envs"] = report.num_envs;
  j["control_dt"] = report.control_dt;
  j["success_rate"] = report.success_rate;
  j["good_threshold"] = report.good_threshold;
  j["verdict"] = report.verdict();
  j["mean_episode_steps"] = report.mean_episode_steps;
  j["terminated_share"] = report.terminated_share;
  j["nonfinite_signals"] = report.nonfinite_signals;
  nlohmann::json goals = nlohmann::json::array();
  for (const GoalReport& g : report.goals) {
    goals.push_back({{"name", g.name},
                     {"success_rate", g.success_rate},
                     {"robustness_mean", Number(g.robustness_mean)},
                     {"robustness_min", Number(g.robustness_min)},
                     {"worst_trial", g.worst_trial},
                     {"worst_trial_time", g.worst_trial_time},
                     {"violated_trials", g.violated_trials},
                     {"violation_time_mean", g.violation_time_mean},
                     {"first_failure_share", g.first_failure_share}});
  }
  j["goals"] = std::move(goals);
  nlohmann::json metrics = nlohmann::json::object();
  nlohmann::json details = nlohmann::json::array();
  for (const MetricReport& m : report.metrics) {
    metrics[m.name] = Number(m.value);
    details.push_back({{"name", m.name},
                       {"aggregate", AggregateName(m.aggregate)},
                       {"value", Number(m.value)},
                       {"nonfinite", m.nonfinite}});
  }
  j["metrics"] = std::move(metrics);
  j["metric_details"] = std::move(details);
  if (include_trials) {
    nlohmann::json trials = nlohmann::json::array();
    for (const TrialResult& t : report.trial_results) {
      nlohmann::json goals_of_trial = nlohmann::json::array();
      for (const GoalTrial& g : t.goals) {
        goals_of_trial.push_back({{"satisfied", g.satisfied},
                                  {"robustness", Number(g.robustness)},
                                  {"worst_time", g.worst_time},
                                  {"worst_signal", g.worst_signal},
                                  {"decision_time", g.decision_time}});
      }
      trials.push_back({{"index", t.index},
                        {"steps", t.steps},
                        {"terminated", t.terminated},
                        {"success", t.success},
                        {"first_failed_goal", t.first_failed_goal},
                        {"goals", std::move(goals_of_trial)}});
    }
    j["trial_results"] = std::move(trials);
  }
  return j;
}

std::string RenderFeedback(const EvalReport& report, const tasks::TaskSpec& task,
                           const rl::TrainSummary* training) {
  std::string text;
  const auto line = [&text](const std::string& s) {
    text += s;
    text += '\n';
  };

  // 1. the verdict
  line(fmt::format(
      "Overall assessment: {}. {} met every goal in {} of the trials ({} or more counts as good).",
      report.verdict(), training ? "The policy trained with this reward function" : "The policy",
      Percent(report.success_rate), Percent(report.good_threshold)));
  line("");

  // 2. the training process
  if (training != nullptr) {
    if (training->converged) {
      line(
          fmt::format("Training: the episode reward converged after {} environment steps ({} in "
                      "total).",
                      training->converged_step, training->total_steps));
    } else {
      line(fmt::format("Training: the episode reward did not converge within {} environment steps.",
                       training->total_steps));
    }
    line(fmt::format("Episodes lasted {} steps on average.", Num(training->mean_episode_length)));
    line(fmt::format("The average reward per episode was {}.", Num(training->mean_episode_reward)));
    line("");
    const std::string reflection = RenderRewardReflection(*training);
    if (!reflection.empty()) {
      text += reflection;
      line("");
    }
  }

  // 3. the objective metrics
  if (!report.metrics.empty()) {
    line(fmt::format("Objective metrics over {} trials (averaged over every step unless noted):",
                     report.trials));
    for (const MetricReport& m : report.metrics) {
      const tasks::Metric* spec = FindMetric(task, m.name);
      const std::string label =
          Capitalized(spec != nullptr && !spec->text.empty() ? spec->text : m.name);
      std::string note;
      if (m.aggregate == tasks::MetricAggregate::kMax)
        note = " (largest value of each trial, averaged)";
      if (m.aggregate == tasks::MetricAggregate::kMin)
        note = " (smallest value of each trial, averaged)";
      line(fmt::format("{}{}: {}", label, note, Num(m.value)));
    }
    line("");
  }

  // 4. the success rate of each goal
  line(fmt::format("Success rate of each goal over {} trials:", report.trials));
  for (const GoalReport& g : report.goals) {
    line(fmt::format("{}: {}", GoalLabel(task, g.name), Percent(g.success_rate)));
  }
  line("");

  // 5. what the STL monitors add
  if (!report.goals.empty()) {
    line(
        "Details from the goal monitors (robustness is the margin by which a goal held in a "
        "trial; negative means it was violated by that much):");
    for (const GoalReport& g : report.goals) {
      line(fmt::format("{} robustness: mean {}, worst {} (trial {}).", g.name,
                       Num(g.robustness_mean), Num(g.robustness_min), g.worst_trial));
      if (g.violated_trials > 0) {
        line(fmt::format(
            "{} was violated in {} trials. The deciding moment (the deepest "
            "violation, or the closest approach for something that must eventually "
            "happen) came at {} s on average, and at {} s in the worst trial.",
            g.name, g.violated_trials, Num(g.violation_time_mean), Num(g.worst_trial_time)));
      } else {
        line(fmt::format("{} was never violated; its smallest margin came at {} s of trial {}.",
                         g.name, Num(g.worst_trial_time), g.worst_trial));
      }
      line(fmt::format("{} was the first goal to fail in {} of the trials.", g.name,
                       Percent(g.first_failure_share)));
    }
    line(fmt::format("{} of the trials ended early by failure; a trial lasted {} steps on average.",
                     Percent(report.terminated_share), Num(report.mean_episode_steps)));
    line("");
  }

  // 6. the request
  line("Please redesign the reward function so that it addresses this feedback.");
  return text;
}

}  // namespace rewardc::eval
