#include "tuner/params.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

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

}  // namespace

std::string SelectOptions::Validate() const {
  if (!(factor > 1) || !std::isfinite(factor)) return "factor must be finite and > 1";
  if (!(zero_range > 0) || !std::isfinite(zero_range)) return "zero_range must be finite and > 0";
  if (roles.empty() && explicit_params.empty())
    return "no roles and no explicit parameters: nothing to select";
  return "";
}

std::vector<double> PromptNumbers(const tasks::PromptParts& prompt) {
  std::vector<double> out;
  CollectNumbers(prompt.environment, &out);
  for (const std::string& g : prompt.goals) CollectNumbers(g, &out);
  for (const std::string& r : prompt.rules) CollectNumbers(r, &out);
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

std::string SelectParams(const std::vector<runtime::Param>& params, const tasks::TaskSpec& task,
                         const SelectOptions& options, std::vector<TunableParam>* out) {
  out->clear();
  std::string error = options.Validate();
  if (!error.empty()) return error;
  std::vector<int> chosen;
  if (!options.explicit_params.empty()) {
    for (const std::string& want : options.explicit_params) {
      std::vector<int> hits;
      for (size_t i = 0; i < params.size(); ++i) {
        const runtime::Param& p = params[i];
        const std::string pos = fmt::format("{}:{}", p.line, p.column);
        if (want == p.name || want == pos || want == p.role + "@" + pos)
          hits.push_back(static_cast<int>(i));
      }
      if (hits.empty()) return fmt::format("no parameter `{}` (see `rewardc params`)", want);
      if (hits.size() > 1) {
        std::string where;
        for (int h : hits) where += fmt::format(" {}:{}", params[h].line, params[h].column);
        return fmt::format("`{}` names {} literals; choose by line:col:{}", want, hits.size(),
                           where);
      }
      if (std::find(chosen.begin(), chosen.end(), hits[0]) == chosen.end())
        chosen.push_back(hits[0]);
    }
  } else {
    const std::vector<double> fixed =
        options.exclude_prompt_constants ? PromptNumbers(task.prompt) : std::vector<double>{};
    for (size_t i = 0; i < params.size(); ++i) {
      const runtime::Param& p = params[i];
      if (std::find(options.roles.begin(), options.roles.end(), p.role) == options.roles.end())
        continue;
      const bool in_prompt = std::any_of(fixed.begin(), fixed.end(), [&](double f) {
        return SameNumber(std::fabs(p.original), f);
      });
      if (in_prompt) continue;
      chosen.push_back(static_cast<int>(i));
    }
    if (chosen.empty())
      return "no parameter to tune: no literal has the selected roles outside the prompt's numbers";
  }
  for (int i : chosen) {
    const runtime::Param& p = params[i];
    TunableParam t = MakeBounds(p.original, options);
    t.index = i;
    t.name = p.name;
    t.role = p.role;
    t.line = p.line;
    t.column = p.column;
    out->push_back(std::move(t));
  }
  return "";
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
