#include "rl/train_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "base/csv.h"

namespace rewardc::rl {
namespace {

void AppendNumber(std::string& out, double v) {
  if (std::isfinite(v)) out += fmt::format("{:.6g}", v);
}

// JSON has no NaN; missing values become null.
nlohmann::json Number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

nlohmann::json Numbers(const std::vector<double>& values) {
  nlohmann::json out = nlohmann::json::array();
  for (double v : values) out.push_back(Number(v));
  return out;
}

// A number or null (NaN) from JSON.
double NumberOr(const nlohmann::json& j, double fallback) {
  return j.is_number() ? j.get<double>() : fallback;
}

std::vector<double> NumbersFrom(const nlohmann::json& j) {
  std::vector<double> out;
  if (!j.is_array()) return out;
  for (const nlohmann::json& v : j) out.push_back(NumberOr(v, std::nan("")));
  return out;
}

}  // namespace

std::string LearningCurve::ToCsv(const std::vector<CurveColumn>& extra) const {
  const bool per_episode = !component_names.empty() && !rows.empty() &&
                           std::all_of(rows.begin(), rows.end(), [&](const CurveRow& row) {
                             return row.episode_components.size() == component_names.size();
                           });
  std::string out = "step,episodes,episode_reward,episode_length";
  for (const std::string& name : component_names) out += "," + base::CsvField(name);
  if (per_episode) {
    for (const std::string& name : component_names) {
      out += "," + base::CsvField("per_episode:" + name);
    }
  }
  if (!quick_evals.empty()) out += ",success_rate";
  for (const CurveColumn& column : extra) out += "," + base::CsvField(column.name);
  out += "\n";
  size_t next_eval = 0;
  double success = std::nan("");
  for (size_t r = 0; r < rows.size(); ++r) {
    const CurveRow& row = rows[r];
    out += fmt::format("{},{},", row.step, row.episodes);
    AppendNumber(out, row.episode_reward);
    out += ",";
    AppendNumber(out, row.episode_length);
    for (double c : row.components) {
      out += ",";
      AppendNumber(out, c);
    }
    if (per_episode) {
      for (double c : row.episode_components) {
        out += ",";
        AppendNumber(out, c);
      }
    }
    if (!quick_evals.empty()) {
      while (next_eval < quick_evals.size() && quick_evals[next_eval].step <= row.step) {
        success = quick_evals[next_eval++].success_rate;
      }
      out += ",";
      AppendNumber(out, success);
    }
    for (const CurveColumn& column : extra) {
      out += ",";
      AppendNumber(out, r < column.values.size() ? column.values[r] : std::nan(""));
    }
    out += "\n";
  }
  return out;
}

std::vector<Checkpoint> SelectCheckpoints(const LearningCurve& curve, int count) {
  std::vector<Checkpoint> out;
  if (curve.rows.empty() || count < 1) return out;
  const size_t n = curve.rows.size();
  const size_t num_components = curve.component_names.size();
  // the rows that end a checkpoint's stretch
  std::vector<size_t> ends;
  std::vector<const QuickEval*> evals;
  if (!curve.quick_evals.empty()) {
    for (const QuickEval& e : curve.quick_evals) {
      // the last row at or before the evaluation's step
      size_t r = 0;
      while (r + 1 < n && curve.rows[r + 1].step <= e.step) ++r;
      if (!ends.empty() && ends.back() == r) {
        evals.back() = &e;  // two evaluations in one row: the later one
        continue;
      }
      ends.push_back(r);
      evals.push_back(&e);
    }
  } else {
    const size_t k = std::min<size_t>(static_cast<size_t>(count), n);
    for (size_t i = 1; i <= k; ++i) {
      const size_t r = (i * n + k - 1) / k - 1;  // ceil(i * n / k) - 1: the last row comes last
      if (ends.empty() || ends.back() != r) ends.push_back(r);
    }
    evals.assign(ends.size(), nullptr);
  }
  size_t begin = 0;
  for (size_t i = 0; i < ends.size(); ++i) {
    const CurveRow& last = curve.rows[ends[i]];
    Checkpoint c;
    c.step = last.step;
    int64_t episodes = 0;
    double reward = 0.0, length = 0.0;
    std::vector<double> components(num_components, 0.0);
    bool have_components = true;
    for (size_t r = begin; r <= ends[i]; ++r) {
      const CurveRow& row = curve.rows[r];
      if (row.episodes <= 0) continue;
      episodes += row.episodes;
      reward += row.episodes * row.episode_reward;
      length += row.episodes * row.episode_length;
      have_components = have_components && row.episode_components.size() == num_components;
      for (size_t k = 0; have_components && k < num_components; ++k) {
        components[k] += row.episodes * row.episode_components[k];
      }
    }
    if (episodes > 0) {
      c.episode_reward = reward / episodes;
      c.episode_length = length / episodes;
      if (have_components) {
        for (double& v : components) v /= static_cast<double>(episodes);
      } else {
        components.assign(num_components, std::nan(""));
      }
      c.components = std::move(components);
    } else {  // nothing ended in the stretch: what the curve carries
      c.episode_reward = last.episode_reward;
      c.episode_length = last.episode_length;
      c.components = last.episode_components.size() == num_components
                         ? last.episode_components
                         : std::vector<double>(num_components, std::nan(""));
    }
    c.success_rate = evals[i] != nullptr ? evals[i]->success_rate : std::nan("");
    c.eval_episode_steps = evals[i] != nullptr ? evals[i]->mean_episode_steps : std::nan("");
    c.eval_trials = evals[i] != nullptr ? evals[i]->trials : 0;
    out.push_back(std::move(c));
    begin = ends[i] + 1;
  }
  return out;
}

Convergence DetectConvergence(const LearningCurve& curve, const ConvergenceOptions& options) {
  Convergence result;
  std::vector<double> values;
  std::vector<int64_t> steps;
  for (const CurveRow& row : curve.rows) {
    if (!std::isfinite(row.episode_reward)) continue;  // before the first episode ended
    values.push_back(row.episode_reward);
    steps.push_back(row.step);
  }
  if (values.empty() || curve.rows.empty()) return result;

  // trailing moving average
  const size_t n = values.size();
  const size_t window = std::max<size_t>(
      1, static_cast<size_t>(std::lround(options.smoothing_fraction * static_cast<double>(n))));
  std::vector<double> smooth(n);
  double sum = 0.0;
  for (size_t i = 0; i < n; ++i) {
    sum += values[i];
    if (i >= window) sum -= values[i - window];
    smooth[i] = sum / static_cast<double>(std::min(i + 1, window));
  }
  const auto [lo, hi] = std::minmax_element(smooth.begin(), smooth.end());
  result.final_value = smooth.back();
  // a tiny floor so a perfectly flat curve is in its own band
  result.band = std::max(options.band_fraction * (*hi - *lo), 1e-9 * (1.0 + std::abs(*hi)));

  size_t first = n - 1;
  while (first > 0 && std::abs(smooth[first - 1] - result.final_value) <= result.band) --first;
  result.step = steps[first];
  // the stretch starts where the previous (out-of-band) row ended
  const int64_t start = first == 0 ? 0 : steps[first - 1];
  const int64_t total = curve.rows.back().step;
  result.converged =
      static_cast<double>(total - start) >= options.tail_fraction * static_cast<double>(total);
  return result;
}

nlohmann::json TrainSummary::ToJson() const {
  nlohmann::json components = nlohmann::json::object();
  for (size_t i = 0; i < component_names.size() && i < component_means.size(); ++i) {
    components[component_names[i]] = Number(component_means[i]);
  }
  nlohmann::json checkpoints_json = nlohmann::json::array();
  for (const Checkpoint& c : checkpoints) {
    checkpoints_json.push_back({{"step", c.step},
                                {"episode_reward", Number(c.episode_reward)},
                                {"episode_length", Number(c.episode_length)},
                                {"components", Numbers(c.components)},
                                {"success_rate", Number(c.success_rate)},
                                {"eval_episode_steps", Number(c.eval_episode_steps)},
                                {"eval_trials", c.eval_trials}});
  }
  return {
      {"converged", converged},
      {"converged_step", converged_step},
      {"total_steps", total_steps},
      {"iterations", iterations},
      {"episodes", episodes},
      {"mean_episode_length", Number(mean_episode_length)},
      {"mean_episode_reward", Number(mean_episode_reward)},
      {"component_means", components},
      {"component_names", component_names},
      {"component_episode_means", Numbers(component_episode_means)},
      {"checkpoints", checkpoints_json},
      {"wall_time_seconds", wall_time_seconds},
      {"steps_per_second", steps_per_second},
      {"timings_seconds",
       {{"env_step", timings.env_step},
        {"reward", timings.reward},
        {"forward", timings.forward},
        {"update", timings.update}}},
      {"final_learning_rate", final_learning_rate},
      {"nonfinite_rewards", nonfinite_rewards},
      {"skipped_updates", skipped_updates},
      {"message", message},
  };
}

base::Expected<TrainSummary> TrainSummary::FromJson(const nlohmann::json& j) {
  if (!j.is_object()) return base::Unexpected("a training summary must be a JSON object");
  auto number = [&](const char* key, double fallback) {
    if (!j.contains(key) || !j[key].is_number()) return fallback;
    return j[key].get<double>();
  };
  for (const char* key :
       {"converged", "total_steps", "mean_episode_length", "mean_episode_reward"}) {
    if (!j.contains(key)) {
      return base::Unexpected(fmt::format("the training summary has no `{}`", key));
    }
  }
  TrainSummary s;
  s.converged = j["converged"].is_boolean() && j["converged"].get<bool>();
  s.converged_step = static_cast<int64_t>(number("converged_step", -1));
  s.total_steps = static_cast<int64_t>(number("total_steps", 0));
  s.iterations = static_cast<int>(number("iterations", 0));
  s.episodes = static_cast<int64_t>(number("episodes", 0));
  s.mean_episode_length = number("mean_episode_length", 0);
  s.mean_episode_reward = number("mean_episode_reward", 0);
  if (j.contains("component_means") && j["component_means"].is_object()) {
    const nlohmann::json& means = j["component_means"];
    // the program's order when it is recorded, the object's (sorted) otherwise
    if (j.contains("component_names") && j["component_names"].is_array()) {
      for (const nlohmann::json& name : j["component_names"]) {
        if (!name.is_string()) continue;
        const std::string n = name.get<std::string>();
        s.component_names.push_back(n);
        s.component_means.push_back(means.contains(n) ? NumberOr(means[n], std::nan(""))
                                                      : std::nan(""));
      }
    } else {
      for (const auto& [name, v] : means.items()) {
        s.component_names.push_back(name);
        s.component_means.push_back(NumberOr(v, std::nan("")));
      }
    }
  }
  if (j.contains("component_episode_means")) {
    s.component_episode_means = NumbersFrom(j["component_episode_means"]);
  }
  if (j.contains("checkpoints") && j["checkpoints"].is_array()) {
    for (const nlohmann::json& c : j["checkpoints"]) {
      if (!c.is_object()) continue;
      Checkpoint k;
      k.step = static_cast<int64_t>(NumberOr(c.value("step", nlohmann::json()), 0));
      k.episode_reward = NumberOr(c.value("episode_reward", nlohmann::json()), std::nan(""));
      k.episode_length = NumberOr(c.value("episode_length", nlohmann::json()), std::nan(""));
      k.components = NumbersFrom(c.value("components", nlohmann::json()));
      k.success_rate = NumberOr(c.value("success_rate", nlohmann::json()), std::nan(""));
      k.eval_episode_steps =
          NumberOr(c.value("eval_episode_steps", nlohmann::json()), std::nan(""));
      k.eval_trials = static_cast<int>(NumberOr(c.value("eval_trials", nlohmann::json()), 0));
      s.checkpoints.push_back(std::move(k));
    }
  }
  s.wall_time_seconds = number("wall_time_seconds", 0);
  s.steps_per_second = number("steps_per_second", 0);
  s.final_learning_rate = number("final_learning_rate", 0);
  s.nonfinite_rewards = static_cast<int64_t>(number("nonfinite_rewards", 0));
  s.skipped_updates = static_cast<int64_t>(number("skipped_updates", 0));
  if (j.contains("message") && j["message"].is_string())
    s.message = j["message"].get<std::string>();
  return s;
}

std::string TrainSummary::BriefReport() const {
  std::string out = fmt::format(
      "{}\nsteps {} in {:.2f} s ({:.0f} steps/s), {} iterations, {} episodes\n"
      "last part of training: episode reward {:.4g}, episode length {:.4g}\n",
      message, total_steps, wall_time_seconds, steps_per_second, iterations, episodes,
      mean_episode_reward, mean_episode_length);
  out += converged ? fmt::format("converged at step {}\n", converged_step) : "not converged\n";
  for (size_t i = 0; i < component_names.size() && i < component_means.size(); ++i) {
    out += fmt::format("  {:<24} {:.4g}\n", component_names[i], component_means[i]);
  }
  return out;
}

}  // namespace rewardc::rl
