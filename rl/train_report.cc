#include "rl/train_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "base/csv.h"

namespace rewardc::rl {
namespace {

void AppendNumber(std::string& out, double v) {
  if (std::isfinite(v)) out += fmt::format("{:.6g}", v);
}

// JSON has no NaN; missing values become null.
nlohmann::json Number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

}  // namespace

std::string LearningCurve::ToCsv(const std::vector<CurveColumn>& extra) const {
  std::string out = "step,episodes,episode_reward,episode_length";
  for (const std::string& name : component_names) out += "," + base::CsvField(name);
  for (const CurveColumn& column : extra) out += "," + base::CsvField(column.name);
  out += "\n";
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
    for (const CurveColumn& column : extra) {
      out += ",";
      AppendNumber(out, r < column.values.size() ? column.values[r] : std::nan(""));
    }
    out += "\n";
  }
  return out;
}

std::string LearningCurve::WriteCsv(const std::string& path) const {
  std::ofstream file(path, std::ios::binary);
  if (!file) return fmt::format("cannot open `{}` for writing", path);
  file << ToCsv();
  file.close();
  if (!file) return fmt::format("cannot write `{}`", path);
  return {};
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
  return {
      {"converged", converged},
      {"converged_step", converged_step},
      {"total_steps", total_steps},
      {"iterations", iterations},
      {"episodes", episodes},
      {"mean_episode_length", Number(mean_episode_length)},
      {"mean_episode_reward", Number(mean_episode_reward)},
      {"component_means", components},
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

std::string TrainSummary::FromJson(const nlohmann::json& j, TrainSummary* out) {
  if (!j.is_object()) return "a training summary must be a JSON object";
  auto number = [&](const char* key, double fallback) {
    if (!j.contains(key) || !j[key].is_number()) return fallback;
    return j[key].get<double>();
  };
  for (const char* key : {"converged", "total_steps", "mean_episode_length", "mean_episode_reward"}) {
    if (!j.contains(key)) return fmt::format("the training summary has no `{}`", key);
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
    for (const auto& [name, v] : j["component_means"].items()) {
      s.component_names.push_back(name);
      s.component_means.push_back(v.is_number() ? v.get<double>() : std::nan(""));
    }
  }
  s.wall_time_seconds = number("wall_time_seconds", 0);
  s.steps_per_second = number("steps_per_second", 0);
  s.final_learning_rate = number("final_learning_rate", 0);
  s.nonfinite_rewards = static_cast<int64_t>(number("nonfinite_rewards", 0));
  s.skipped_updates = static_cast<int64_t>(number("skipped_updates", 0));
  if (j.contains("message") && j["message"].is_string()) s.message = j["message"].get<std::string>();
  *out = std::move(s);
  return "";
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
