#include "eval/report.h"

#include <cctype>
#include <cmath>
#include <string>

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

}  // namespace

std::string AggregateName(tasks::MetricAggregate aggregate) {
  switch (aggregate) {
    case tasks::MetricAggregate::kMean:
      return "mean";
    case tasks::MetricAggregate::kMax:
      return "max";
    case tasks::MetricAggregate::kMin:
      return "min";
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
