#include "tuner/params.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <tuple>

#include <fmt/format.h>

namespace rewardc::tuner {
namespace {

// A number in prose: digits with an optional fraction and exponent. Signs are
// ignored (the comparison uses absolute values), as is a digit that is part
// of a word ("x2", "3D").
void CollectNumbers(const std::string& text, std::vector<double>* out) {
  size_t i = 0;
  while (i < text.size()) {
    const bool starts = std::isdigit(static_cast<unsigned char>(text[i])) ||
                        (text[i] == '.' && i + 1 < text.size() &&
                         std::isdigit(static_cast<unsigned char>(text[i + 1])));
    const bool in_word =
        i > 0 && (std::isalpha(static_cast<unsigned char>(text[i - 1])) || text[i - 1] == '_');
    if (!starts || in_word) {
      ++i;
      continue;
    }
    const char* begin = text.c_str() + i;
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    size_t len = static_cast<size_t>(end - begin);
    if (len == 0) len = 1;
    // a sentence-ending period is not a fraction: strtod takes "3." as 3, fine
    if (std::isfinite(v)) out->push_back(std::fabs(v));
    i += len;
  }
}

bool SameNumber(double a, double b) {
  return std::fabs(a - b) <= 1e-9 * std::max(1.0, std::fabs(b));
}

// The observable components a program reads, by name.
std::vector<std::string> ReadComponents(const runtime::Program& program) {
  std::vector<std::string> out;
  auto add = [&](const runtime::Operand& o) {
    if (o.source == runtime::Source::kObs && o.index < program.obs_names.size())
      out.push_back(program.obs_names[o.index]);
  };
  for (const runtime::Instr& in : program.varying_code) {
    const int k = runtime::Arity(in.code);
    add(in.a);
    if (k > 1) add(in.b);
    if (k > 2) add(in.c);
  }
  add(program.total.value);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

bool Overlap(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  for (const std::string& x : a) {
    if (std::find(b.begin(), b.end(), x) != b.end()) return true;
  }
  return false;
}

std::string Join(const std::vector<std::string>& xs) {
  std::string out;
  for (size_t i = 0; i < xs.size(); ++i) out += (i ? ", " : "") + xs[i];
  return out;
}

// "copter_pos[2]", or "copter_pos[0..2], target_pos[0..2]": runs of one
// observable's components joined
std::string Observables(const std::vector<std::string>& comps) {
  std::vector<std::string> parts;
  size_t i = 0;
  while (i < comps.size()) {
    const size_t open = comps[i].find('[');
    if (open == std::string::npos || comps[i].back() != ']') {
      parts.push_back(comps[i++]);
      continue;
    }
    const std::string field = comps[i].substr(0, open);
    const int first = std::atoi(comps[i].c_str() + open + 1);
    int last = first;
    size_t j = i + 1;
    while (j < comps.size() && comps[j] == fmt::format("{}[{}]", field, last + 1)) {
      ++last;
      ++j;
    }
    parts.push_back(last > first ? fmt::format("{}[{}..{}]", field, first, last) : comps[i]);
    i = j;
  }
  return Join(parts);
}

// The part of a prose text around where the number v is written: whole
// words, about 60 characters, "..." where it was cut.
std::string Excerpt(const std::string& text, double v) {
  constexpr size_t kBefore = 40, kAfter = 20;
  if (text.size() <= kBefore + kAfter) return text;
  size_t at = 0;  // the first number in the text that reads as v
  for (size_t i = 0; i < text.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(text[i]))) continue;
    if (i > 0 && (std::isdigit(static_cast<unsigned char>(text[i - 1])) || text[i - 1] == '.'))
      continue;
    if (SameNumber(std::strtod(text.c_str() + i, nullptr), v)) {
      at = i;
      break;
    }
  }
  size_t begin = at > kBefore ? at - kBefore : 0;
  size_t end = std::min(text.size(), at + kAfter);
  while (begin > 0 && begin < at && text[begin - 1] != ' ') ++begin;
  while (end < text.size() && text[end] != ' ') ++end;
  return (begin > 0 ? "..." : "") + text.substr(begin, end - begin) +
         (end < text.size() ? "..." : "");
}

// The goal bound a threshold or bound repeats, if any.
const GoalBound* RepeatedBound(const runtime::Param& p, const std::vector<GoalBound>& bounds) {
  if (p.compared_with.empty()) return nullptr;
  for (const GoalBound& b : bounds) {
    if (!SameNumber(std::fabs(p.original), b.value)) continue;
    if (b.observables.empty() || Overlap(b.observables, p.compared_with)) return &b;
  }
  return nullptr;
}

// How --params names p: a task constant by its name, a literal by its position.
std::string Handle(const runtime::Param& p) {
  return p.task_constant ? p.name : fmt::format("{}:{}", p.line, p.column);
}

FixedLiteral Fixed(const runtime::Param& p, int index, FixedReason why, std::string reason) {
  FixedLiteral f;
  f.index = index;
  f.name = p.name;
  f.role = p.role;
  f.task_constant = p.task_constant;
  f.line = p.line;
  f.column = p.column;
  f.value = p.original;
  f.why = why;
  f.reason = std::move(reason);
  return f;
}

}  // namespace

std::string ToString(FixedReason r) {
  switch (r) {
    case FixedReason::kNotNamed: return "not_named";
    case FixedReason::kRole: return "role";
    case FixedReason::kGoalBound: return "goal_bound";
    case FixedReason::kSameProduct: return "same_product";
  }
  return "?";
}

base::Status SelectOptions::Validate() const {
  if (!(factor > 1) || !std::isfinite(factor))
    return base::Status::Error("factor must be finite and > 1");
  if (!(zero_range > 0) || !std::isfinite(zero_range))
    return base::Status::Error("zero_range must be finite and > 0");
  if (roles.empty() && explicit_params.empty())
    return base::Status::Error("no roles and no explicit parameters: nothing to select");
  return base::Status::Ok();
}

std::vector<double> PromptNumbers(const tasks::PromptParts& prompt) {
  std::vector<double> out;
  CollectNumbers(prompt.environment, &out);
  for (const std::string& g : prompt.goals) CollectNumbers(g, &out);
  for (const std::string& r : prompt.rules) CollectNumbers(r, &out);
  return out;
}

std::vector<GoalBound> FormulaBounds(const std::vector<GoalPredicate>& predicates) {
  std::vector<GoalBound> out;
  for (const GoalPredicate& p : predicates) {
    if (p.signal == nullptr) continue;
    const std::vector<std::string> reads = ReadComponents(*p.signal);
    for (const runtime::Param& c : p.signal->params)
      out.push_back({std::fabs(c.original), reads, p.where});
  }
  return out;
}

std::vector<GoalBound> PromptBounds(const tasks::PromptParts& prompt) {
  // numbers in prose: no observable named
  std::vector<GoalBound> out;
  auto prose = [&](const std::string& text, const char* what) {
    std::vector<double> numbers;
    CollectNumbers(text, &numbers);
    for (double v : numbers)
      out.push_back({v, {}, fmt::format("the prompt's {} \"{}\"", what, Excerpt(text, v))});
  };
  for (const std::string& g : prompt.goals) prose(g, "goal");
  for (const std::string& r : prompt.rules) prose(r, "rule");
  return out;
}

TunableParam MakeBounds(double v0, const SelectOptions& options) {
  TunableParam p;
  p.original = v0;
  if (v0 == 0) {
    p.scale = Scale::kLinear;
    p.lower = -options.zero_range;
    p.upper = options.zero_range;
  } else {
    p.scale = Scale::kLog;
    const double a = std::fabs(v0) / options.factor, b = std::fabs(v0) * options.factor;
    p.lower = v0 > 0 ? a : -b;
    p.upper = v0 > 0 ? b : -a;
  }
  return p;
}

base::Status SelectParams(const std::vector<runtime::Param>& params, const tasks::TaskSpec& task,
                          const SelectOptions& options, std::vector<TunableParam>* out,
                          std::vector<FixedLiteral>* fixed) {
  out->clear();
  std::vector<FixedLiteral> kept;
  if (base::Status valid = options.Validate(); !valid) return valid;
  std::vector<int> chosen;
  if (!options.explicit_params.empty()) {
    for (const std::string& want : options.explicit_params) {
      std::vector<int> hits;
      for (size_t i = 0; i < params.size(); ++i) {
        const runtime::Param& p = params[i];
        const std::string pos = fmt::format("{}:{}", p.line, p.column);
        // a task constant's position is in another file: it goes by its name
        if (want == p.name || (!p.task_constant && (want == pos || want == p.role + "@" + pos)))
          hits.push_back(static_cast<int>(i));
      }
      if (hits.empty())
        return base::Status::Error(fmt::format("no parameter `{}` (see `rewardc params`)", want));
      if (hits.size() > 1) {
        std::string where;
        for (int h : hits) where += fmt::format(" {}:{}", params[h].line, params[h].column);
        return base::Status::Error(
            fmt::format("`{}` names {} literals; choose by line:col:{}", want, hits.size(), where));
      }
      if (std::find(chosen.begin(), chosen.end(), hits[0]) == chosen.end())
        chosen.push_back(hits[0]);
    }
    for (size_t i = 0; i < params.size(); ++i) {
      if (std::find(chosen.begin(), chosen.end(), static_cast<int>(i)) == chosen.end())
        kept.push_back(Fixed(params[i], static_cast<int>(i), FixedReason::kNotNamed,
                             "not named in the explicit parameters (--params)"));
    }
  } else {
    std::vector<GoalBound> bounds;
    if (options.fix_goal_bounds) {
      bounds = options.formula_bounds;
      for (GoalBound& b : PromptBounds(task.prompt)) bounds.push_back(std::move(b));
    }
    std::vector<std::pair<int, int>> products;  // product id -> the param tuned for it
    for (size_t i = 0; i < params.size(); ++i) {
      const runtime::Param& p = params[i];
      const int index = static_cast<int>(i);
      // a goal bound is reported as such whatever its role: it is the reason
      // that matters to someone reading the list
      if (const GoalBound* b = RepeatedBound(p, bounds)) {
        kept.push_back(Fixed(p, index, FixedReason::kGoalBound,
                             fmt::format("a goal bound: compared with {}, as in {} (tune it with "
                                         "--params {})",
                                         Observables(p.compared_with), b->where, Handle(p))));
        continue;
      }
      if (std::find(options.roles.begin(), options.roles.end(), p.role) == options.roles.end()) {
        const bool vowel = !p.role.empty() && std::strchr("aeiou", p.role[0]) != nullptr;
        kept.push_back(
            Fixed(p, index, FixedReason::kRole,
                  p.role == "weight"
                      ? std::string("weights are not among the selected roles (--roles)")
                      : fmt::format("{} {}, not a weight (tune it with --roles {} or --params {})",
                                    vowel ? "an" : "a", p.role, p.role, Handle(p))));
        continue;
      }
      if (options.one_per_product && p.product >= 0) {
        auto it = std::find_if(products.begin(), products.end(),
                               [&](const std::pair<int, int>& x) { return x.first == p.product; });
        if (it != products.end()) {
          const runtime::Param& first = params[it->second];
          kept.push_back(Fixed(p, index, FixedReason::kSameProduct,
                               fmt::format("scales the same term as the weight at {}, which is "
                                           "tuned: one factor per term is enough",
                                           Where(first.task_constant, first.line, first.column))));
          continue;
        }
        products.emplace_back(p.product, index);
      }
      chosen.push_back(index);
    }
    if (chosen.empty()) {
      std::string why = "no parameter to tune: no literal has the selected roles";
      if (!kept.empty()) why += " (" + kept.front().reason + ", ...)";
      if (fixed) *fixed = kept;
      return base::Status::Error(why + "; see `rewardc params` and name literals with --params");
    }
  }
  for (int i : chosen) {
    const runtime::Param& p = params[i];
    TunableParam t = MakeBounds(p.original, options);
    t.index = i;
    t.name = p.name;
    t.role = p.role;
    t.task_constant = p.task_constant;
    t.line = p.line;
    t.column = p.column;
    out->push_back(std::move(t));
  }
  std::sort(kept.begin(), kept.end(), [](const FixedLiteral& a, const FixedLiteral& b) {
    return std::tie(a.task_constant, a.line, a.column) <
           std::tie(b.task_constant, b.line, b.column);
  });
  if (fixed) *fixed = kept;
  return base::Status::Ok();
}

std::string SelectionReport(const std::vector<TunableParam>& tuned,
                            const std::vector<FixedLiteral>& fixed) {
  std::string out = tuned.empty() ? std::string("nothing to tune\n")
                                  : fmt::format("tuning {} parameter{}:\n", tuned.size(),
                                                tuned.size() == 1 ? "" : "s");
  if (!tuned.empty())
    out += fmt::format("  {:<24} {:>7}  {:<9} {:>10}  {}\n", "parameter", "at", "role", "value",
                       "range");
  for (const TunableParam& p : tuned) {
    out +=
        fmt::format("  {:<24} {:>7}  {:<9} {:>10}  [{}, {}] {}\n", p.name,
                    Where(p.task_constant, p.line, p.column), p.role, fmt::format("{}", p.original),
                    p.lower, p.upper, p.scale == Scale::kLog ? "log" : "linear");
  }
  if (fixed.empty()) return out;
  out += fmt::format("kept as written ({}):\n", fixed.size());
  for (const FixedLiteral& f : fixed) {
    out += fmt::format("  {:>10} {:>7}  {:<9} {}{}\n", fmt::format("{}", f.value),
                       Where(f.task_constant, f.line, f.column), f.role,
                       f.task_constant ? f.name + ": " : "", f.reason);
  }
  return out;
}

std::string Where(bool task_constant, int line, int column) {
  return fmt::format("{}{}:{}", task_constant ? "task " : "", line, column);
}

double RoundSignificant(double v, int digits) {
  if (v == 0 || !std::isfinite(v)) return v;
  const double scale =
      std::pow(10.0, digits - 1 - static_cast<int>(std::floor(std::log10(std::fabs(v)))));
  const double r = std::round(v * scale) / scale;
  // through text, so the double is the one "0.3427" reads back as
  return std::strtod(fmt::format("{:.{}g}", r, digits).c_str(), nullptr);
}

double ToSearch(const TunableParam& p, double value) {
  if (p.scale == Scale::kLinear) return value;
  return std::log10(std::fabs(value) / std::fabs(p.original));
}

double ToValue(const TunableParam& p, double t) {
  double v = p.scale == Scale::kLinear
                 ? t
                 : std::copysign(std::fabs(p.original) * std::pow(10.0, t), p.original);
  v = std::clamp(v, p.lower, p.upper);
  if (t == ToSearch(p, p.original))
    return p.original;  // the start point is the untuned value exactly
  return RoundSignificant(v, 4);
}

double SearchLower(const TunableParam& p) {
  return ToSearch(p, p.scale == Scale::kLog && p.original < 0 ? p.upper : p.lower);
}
double SearchUpper(const TunableParam& p) {
  return ToSearch(p, p.scale == Scale::kLog && p.original < 0 ? p.lower : p.upper);
}

}  // namespace rewardc::tuner
