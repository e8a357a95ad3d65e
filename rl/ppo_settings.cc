#include "rl/ppo_settings.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <type_traits>

namespace rewardc::rl {
namespace {

std::string TypeName(const tasks::Value& value) {
  switch (value.index()) {
    case 0: return "a boolean";
    case 1: return "a number";
    case 2: return "a string";
    default: return "a list";
  }
}

// True when x is a whole number that fits T.
template <typename T>
bool FitsInteger(double x) {
  return std::isfinite(x) && x == std::floor(x) &&
         x >= static_cast<double>(std::numeric_limits<T>::min()) &&
         x <= static_cast<double>(std::numeric_limits<T>::max());
}

// One key: how to set it from a Value and how to read it back.
struct Entry {
  std::function<base::Status(std::string_view key, const tasks::Value&, TaskPpoSettings&)> set;
  std::function<tasks::Value(const TaskPpoSettings&)> get;
};

// An entry for a bool, integer or floating-point field; get(settings)
// returns a reference to the field (const for const settings).
template <typename Get>
Entry Scalar(Get get) {
  Entry entry;
  entry.set = [get](std::string_view key, const tasks::Value& value,
                    TaskPpoSettings& s) -> base::Status {
    auto& field = get(s);
    using T = std::remove_reference_t<decltype(field)>;
    if constexpr (std::is_same_v<T, bool>) {
      const bool* b = std::get_if<bool>(&value);
      if (b == nullptr)
        return base::Status::Error(
            fmt::format("`{}` must be a boolean, not {}", key, TypeName(value)));
      field = *b;
    } else {
      const double* x = std::get_if<double>(&value);
      if (x == nullptr)
        return base::Status::Error(
            fmt::format("`{}` must be a number, not {}", key, TypeName(value)));
      if constexpr (std::is_integral_v<T>) {
        if (!FitsInteger<T>(*x))
          return base::Status::Error(fmt::format("`{}` must be a whole number, not {}", key, *x));
      }
      field = static_cast<T>(*x);
    }
    return {};
  };
  entry.get = [get](const TaskPpoSettings& s) -> tasks::Value {
    const auto& field = get(s);
    using T = std::remove_cvref_t<decltype(field)>;
    if constexpr (std::is_same_v<T, bool>) {
      return tasks::Value{field};
    } else {
      return tasks::Value{static_cast<double>(field)};
    }
  };
  return entry;
}

#define REWARDC_PPO_FIELD(name, expr)                     \
  {                                                       \
    name, Scalar([](auto& s) -> auto& { return s.expr; }) \
  }

const std::map<std::string, Entry, std::less<>>& Entries() {
  static const auto* entries = [] {
    auto* m = new std::map<std::string, Entry, std::less<>>{
        REWARDC_PPO_FIELD("num_envs", num_envs),
        REWARDC_PPO_FIELD("total_steps", config.total_steps),
        REWARDC_PPO_FIELD("rollout_steps", config.rollout_steps),
        REWARDC_PPO_FIELD("reward_scale", config.reward_scale),
        REWARDC_PPO_FIELD("gamma", config.gamma),
        REWARDC_PPO_FIELD("lambda", config.lambda),
        REWARDC_PPO_FIELD("learning_epochs", config.learning_epochs),
        REWARDC_PPO_FIELD("mini_batches", config.mini_batches),
        REWARDC_PPO_FIELD("learning_rate", config.learning_rate),
        REWARDC_PPO_FIELD("ratio_clip", config.ratio_clip),
        REWARDC_PPO_FIELD("clip_values", config.clip_values),
        REWARDC_PPO_FIELD("value_clip", config.value_clip),
        REWARDC_PPO_FIELD("value_loss_scale", config.value_loss_scale),
        REWARDC_PPO_FIELD("entropy_loss_scale", config.entropy_loss_scale),
        REWARDC_PPO_FIELD("grad_norm_clip", config.grad_norm_clip),
        REWARDC_PPO_FIELD("kl_early_stop", config.kl_early_stop),
        REWARDC_PPO_FIELD("kl_adaptive_lr", config.kl_adaptive_lr),
        REWARDC_PPO_FIELD("kl_threshold", config.kl_threshold),
        REWARDC_PPO_FIELD("kl_factor", config.kl_factor),
        REWARDC_PPO_FIELD("lr_factor", config.lr_factor),
        REWARDC_PPO_FIELD("min_lr", config.min_lr),
        REWARDC_PPO_FIELD("max_lr", config.max_lr),
        REWARDC_PPO_FIELD("anneal_lr", config.anneal_lr),
        REWARDC_PPO_FIELD("normalize_observations", config.normalize_observations),
        REWARDC_PPO_FIELD("normalize_values", config.normalize_values),
        REWARDC_PPO_FIELD("shared", config.network.shared),
        REWARDC_PPO_FIELD("initial_log_std", config.network.initial_log_std),
        REWARDC_PPO_FIELD("num_threads", config.num_threads),
        REWARDC_PPO_FIELD("grad_chunk_size", config.grad_chunk_size),
        REWARDC_PPO_FIELD("report_fraction", config.report_fraction),
        REWARDC_PPO_FIELD("smoothing_fraction", config.convergence.smoothing_fraction),
        REWARDC_PPO_FIELD("band_fraction", config.convergence.band_fraction),
        REWARDC_PPO_FIELD("tail_fraction", config.convergence.tail_fraction),
    };
    // network widths: a list of whole numbers
    m->emplace("hidden",
               Entry{[](std::string_view key, const tasks::Value& value,
                        TaskPpoSettings& s) -> base::Status {
                       const auto* list = std::get_if<std::vector<double>>(&value);
                       if (list == nullptr) {
                         return base::Status::Error(fmt::format(
                             "`{}` must be a list of layer widths, not {}", key, TypeName(value)));
                       }
                       std::vector<int> widths;
                       for (double w : *list) {
                         if (!FitsInteger<int>(w)) {
                           return base::Status::Error(
                               fmt::format("`{}` must list whole numbers, not {}", key, w));
                         }
                         widths.push_back(static_cast<int>(w));
                       }
                       s.config.network.hidden = std::move(widths);
                       return {};
                     },
                     [](const TaskPpoSettings& s) -> tasks::Value {
                       return std::vector<double>(s.config.network.hidden.begin(),
                                                  s.config.network.hidden.end());
                     }});
    // hidden activation by name
    m->emplace("activation",
               Entry{[](std::string_view key, const tasks::Value& value,
                        TaskPpoSettings& s) -> base::Status {
                       const auto* name = std::get_if<std::string>(&value);
                       if (name == nullptr) {
                         return base::Status::Error(
                             fmt::format("`{}` must be a string, not {}", key, TypeName(value)));
                       }
                       const std::optional<Activation> a = ParseActivation(*name);
                       if (!a)
                         return base::Status::Error(
                             fmt::format("unknown activation `{}` for `{}`", *name, key));
                       s.config.network.activation = *a;
                       return {};
                     },
                     [](const TaskPpoSettings& s) -> tasks::Value {
                       return std::string(ActivationName(s.config.network.activation));
                     }});
    return m;
  }();
  return *entries;
}

#undef REWARDC_PPO_FIELD

}  // namespace

base::Status SetPpoField(std::string_view key, const tasks::Value& value,
                         TaskPpoSettings* settings) {
  const auto& entries = Entries();
  const auto it = entries.find(key);
  if (it == entries.end()) return base::Status::Error(fmt::format("unknown PPO setting `{}`", key));
  return it->second.set(key, value, *settings);
}

base::Status ApplyPpoValues(const tasks::ValueMap& values, TaskPpoSettings* settings) {
  for (const auto& [key, value] : values) {
    if (base::Status set = SetPpoField(key, value, settings); !set) return set;
  }
  return base::Status::Ok();
}

base::Expected<TaskPpoSettings> ReadPpoConfig(const tasks::TaskSpec& spec,
                                              const TaskPpoSettings& defaults) {
  TaskPpoSettings settings = defaults;
  base::Status status = ApplyPpoValues(spec.ppo, &settings);
  if (status && settings.num_envs < 1) {
    status = base::Status::Error("`num_envs` must be at least 1");
  }
  if (status) status = ValidatePpoConfig(settings.config, settings.num_envs);
  if (!status) {
    return base::Unexpected(fmt::format("{}: [ppo]: {}", spec.path.string(), status.message()));
  }
  return settings;
}

tasks::ValueMap PpoValues(const TaskPpoSettings& settings) {
  tasks::ValueMap values;
  for (const auto& [key, entry] : Entries()) values.emplace(key, entry.get(settings));
  return values;
}

std::vector<std::string> PpoFieldNames() {
  std::vector<std::string> names;
  for (const auto& [key, entry] : Entries()) names.push_back(key);
  return names;
}

tasks::Value ParsePpoValueText(std::string_view text) {
  const auto trim = [](std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
  };
  // a whole-text number, or nothing
  const auto number = [](std::string_view s) -> std::optional<double> {
    double x = 0.0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
    if (ec != std::errc() || end != s.data() + s.size() || s.empty()) return std::nullopt;
    return x;
  };
  const std::string_view t = trim(text);
  if (t == "true") return true;
  if (t == "false") return false;
  if (const auto x = number(t)) return *x;
  if (t.size() >= 2 && t.front() == '[' && t.back() == ']') {
    std::vector<double> list;
    std::string_view rest = trim(t.substr(1, t.size() - 2));
    while (!rest.empty()) {
      const size_t comma = rest.find(',');
      const auto x = number(trim(rest.substr(0, comma)));
      if (!x) return std::string(text);
      list.push_back(*x);
      if (comma == std::string_view::npos) break;
      rest = trim(rest.substr(comma + 1));
    }
    return list;
  }
  return std::string(text);
}

}  // namespace rewardc::rl
