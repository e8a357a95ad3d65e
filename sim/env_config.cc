#include "sim/env_config.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <variant>

#include <fmt/format.h>

namespace rewardc::sim {

void ReportEnvError(std::vector<std::string>* errors, std::string message) {
  if (errors != nullptr) errors->push_back(std::move(message));
}

void CheckKnownEnvKeys(const tasks::ValueMap& env, std::string_view robot,
                       std::initializer_list<std::string_view> known,
                       std::vector<std::string>* errors) {
  for (const auto& [key, value] : env) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      ReportEnvError(errors, fmt::format("the {} env has no setting `{}`", robot, key));
    }
  }
}

void ReadBool(const tasks::ValueMap& env, const std::string& key, bool* out,
              std::vector<std::string>* errors) {
  auto it = env.find(key);
  if (it == env.end()) return;
  if (const bool* b = std::get_if<bool>(&it->second)) {
    *out = *b;
  } else {
    ReportEnvError(errors, fmt::format("env key `{}` must be true or false", key));
  }
}

void ReadNumber(const tasks::ValueMap& env, const std::string& key, double* out,
                std::vector<std::string>* errors) {
  auto it = env.find(key);
  if (it == env.end()) return;
  if (const double* d = std::get_if<double>(&it->second)) {
    *out = *d;
  } else {
    ReportEnvError(errors, fmt::format("env key `{}` must be a number", key));
  }
}

void ReadPositive(const tasks::ValueMap& env, const std::string& key, double* out,
                  std::vector<std::string>* errors) {
  double value = *out;
  ReadNumber(env, key, &value, errors);
  if (!(value > 0.0)) {
    ReportEnvError(errors, fmt::format("env key `{}` must be positive", key));
    return;
  }
  *out = value;
}

void ReadEitherOr(const tasks::ValueMap& env, const std::string& key, std::string_view first,
                  std::string_view second, bool* is_second, std::vector<std::string>* errors) {
  const auto it = env.find(key);
  if (it == env.end()) return;
  const std::string* word = std::get_if<std::string>(&it->second);
  if (word != nullptr && (*word == first || *word == second)) {
    *is_second = *word == second;
  } else {
    ReportEnvError(errors,
                   fmt::format("env key `{}` must be \"{}\" or \"{}\"", key, first, second));
  }
}

void ReadNonNegative(const tasks::ValueMap& env, const std::string& key, double* out,
                     std::vector<std::string>* errors) {
  double value = *out;
  ReadNumber(env, key, &value, errors);
  if (!(value >= 0.0)) {
    ReportEnvError(errors, fmt::format("env key `{}` must be zero or positive", key));
    return;
  }
  *out = value;
}

void ReadWholeNumber(const tasks::ValueMap& env, const std::string& key, int lo, int hi, int* out,
                     std::vector<std::string>* errors) {
  const auto it = env.find(key);
  if (it == env.end()) return;
  const double* d = std::get_if<double>(&it->second);
  if (d == nullptr || !(*d >= lo && *d <= hi) || *d != std::floor(*d)) {
    ReportEnvError(errors,
                   fmt::format("env key `{}` must be a whole number from {} to {}", key, lo, hi));
    return;
  }
  *out = static_cast<int>(*d);
}

void ReadList(const tasks::ValueMap& env, const std::string& key, int n, double* out,
              std::vector<std::string>* errors) {
  auto it = env.find(key);
  if (it == env.end()) return;
  const auto* list = std::get_if<std::vector<double>>(&it->second);
  if (list == nullptr || static_cast<int>(list->size()) != n) {
    ReportEnvError(errors, fmt::format("env key `{}` must be a list of {} numbers", key, n));
    return;
  }
  for (int k = 0; k < n; ++k) out[k] = (*list)[k];
}

void ReadInterval(const tasks::ValueMap& env, const std::string& key, Interval* out,
                  std::vector<std::string>* errors) {
  double v[2] = {out->lo, out->hi};
  ReadList(env, key, 2, v, errors);
  if (v[0] > v[1]) {
    ReportEnvError(errors, fmt::format("env key `{}` must be [lo, hi] with lo <= hi", key));
    return;
  }
  *out = Interval{v[0], v[1]};
}

std::vector<std::string> MatchObservables(const tasks::TaskSpec& spec, std::string_view robot,
                                          int (*dim)(std::string_view name),
                                          std::vector<std::string>* errors) {
  return MatchObservables(spec.observables, robot, dim, errors);
}

std::vector<std::string> MatchObservables(const std::vector<tasks::Observable>& declared,
                                          std::string_view robot, int (*dim)(std::string_view name),
                                          std::vector<std::string>* errors) {
  std::vector<std::string> names;
  for (const tasks::Observable& obs : declared) {
    const int d = dim(obs.name);
    if (d == 0) {
      ReportEnvError(errors, fmt::format("the {} env has no observable `{}`", robot, obs.name));
    } else if (d != obs.dim) {
      ReportEnvError(errors, fmt::format("observable `{}` has {} components, the task declares {}",
                                         obs.name, d, obs.dim));
    } else {
      names.push_back(obs.name);
    }
  }
  return names;
}

}  // namespace rewardc::sim
