#include "tuner/tune.h"

#include <chrono>
#include <cmath>
#include <exception>
#include <map>

#include <fmt/format.h>

#include "base/csv.h"

namespace rewardc::tuner {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// Runs the objective; a throw or a non-finite number becomes a failed outcome.
Outcome RunObjective(const Objective& objective, const std::vector<double>& values,
                     const Seeds& seeds) {
  Outcome out;
  try {
    out = objective(values, seeds);
  } catch (const std::exception& e) {
    out = Outcome{};
    out.error = std::string("the objective threw: ") + e.what();
  } catch (...) {
    out = Outcome{};
    out.error = "the objective threw";
  }
  if (out.ok && (!std::isfinite(out.success_rate) || !std::isfinite(out.robustness))) {
    out.ok = false;
    out.error = "the objective returned a non-finite success rate or robustness";
  }
  return out;
}

std::string Percent(const Outcome& o) {
  return o.ok ? fmt::format("{:.0f} %", 100 * o.success_rate) : "failed";
}

nlohmann::json OutcomeJson(const Outcome& o) {
  nlohmann::json j = {{"ok", o.ok}, {"success_rate", o.success_rate}, {"robustness", o.robustness}};
  if (!o.ok) j["error"] = o.error;
  return j;
}

}  // namespace

std::string TuneOptions::Validate() const {
  std::string error = search.Validate();
  if (!error.empty()) return error;
  if (!(robustness_weight >= 0 && robustness_weight < 0.5))
    return "robustness_weight must be in [0, 0.5): the tie-breaker must not outweigh one success "
           "step";
  if (!std::isfinite(stop_success_rate)) return "stop_success_rate must be finite";
  return "";
}

double ObjectiveValue(const Outcome& outcome, double robustness_weight) {
  if (!outcome.ok) return kFailedObjective;
  const double v = outcome.success_rate + robustness_weight * std::tanh(outcome.robustness);
  return std::isfinite(v) ? v : kFailedObjective;
}

TuneSummary Tune(const std::vector<TunableParam>& params, const Objective& objective,
                 const TuneOptions& options) {
  const Clock::time_point start = Clock::now();
  TuneSummary summary;
  summary.params = params;
  for (const TunableParam& p : params) summary.tuned_values.push_back(p.original);
  std::string error = options.Validate();
  if (error.empty() && params.empty()) error = "no parameters to tune";
  if (!error.empty()) {
    summary.termination = "invalid_options";
    summary.message = error;
    return summary;
  }
  const size_t n = params.size();
  std::vector<double> x0(n), lower(n), upper(n);
  for (size_t i = 0; i < n; ++i) {
    x0[i] = ToSearch(params[i], params[i].original);
    lower[i] = SearchLower(params[i]);
    upper[i] = SearchUpper(params[i]);
  }

  // one evaluation: search coordinates -> rounded values -> outcome, cached
  // by value, so NLopt asking for a point twice costs no second training
  std::map<std::vector<double>, int> seen;  // values -> index into history
  bool reached = false;
  bool spent = false;  // a new point was asked for with the budget spent
  auto evaluate = [&](const std::vector<double>& x) -> double {
    std::vector<double> values(n);
    for (size_t i = 0; i < n; ++i) values[i] = ToValue(params[i], x[i]);
    if (auto it = seen.find(values); it != seen.end())
      return -summary.history[it->second].objective;
    if (static_cast<int>(summary.history.size()) >= options.search.max_evaluations) {
      spent = true;
      return -kFailedObjective;  // not evaluated; the search stops here
    }
    Evaluation e;
    e.number = static_cast<int>(summary.history.size()) + 1;
    e.values = values;
    const Clock::time_point t0 = Clock::now();
    e.outcome = RunObjective(objective, values, options.search_seeds);
    e.seconds = Seconds(t0);
    e.objective = ObjectiveValue(e.outcome, options.robustness_weight);
    seen[values] = static_cast<int>(summary.history.size());
    summary.history.push_back(e);
    if (summary.incumbent < 0 || e.objective > summary.history[summary.incumbent].objective)
      summary.incumbent = static_cast<int>(summary.history.size()) - 1;
    if (e.outcome.ok && e.outcome.success_rate >= options.stop_success_rate) reached = true;
    return -e.objective;  // NLopt minimises
  };

  // the untuned reward first: the reference every point is compared with
  evaluate(x0);
  SearchOptions search = options.search;
  if (reached) {
    summary.termination = ToString(Termination::kStoppedByCaller);
    summary.message = "the untuned reward already reaches the target success rate";
  } else if (search.max_evaluations <= 1) {
    summary.termination = ToString(Termination::kMaxEvaluations);
    summary.message = "evaluation budget spent";
  } else {
    // the budget counts trainings, which we enforce ourselves (`spent`):
    // NLopt's own count includes points it asks for twice (the start point
    // again, or one rounded to the same values), which cost nothing here
    search.max_evaluations = 4 * options.search.max_evaluations + 10;
    if (search.max_seconds > 0)
      search.max_seconds = std::max(1e-3, search.max_seconds - Seconds(start));
    const SearchSummary s = Minimize(
        [&](const std::vector<double>& x, bool* stop) {
          const double v = evaluate(x);
          *stop = reached || spent;
          return v;
        },
        x0, lower, upper, search);
    summary.termination = ToString(s.termination);
    summary.message = s.message;
    if (spent) {
      summary.termination = ToString(Termination::kMaxEvaluations);
      summary.message = "evaluation budget spent";
    } else if (s.termination == Termination::kStoppedByCaller) {
      summary.termination = "target_reached";
      summary.message =
          fmt::format("an evaluation reached {:.0f} % success", 100 * options.stop_success_rate);
    }
  }
  if (summary.incumbent >= 0) summary.tuned_values = summary.history[summary.incumbent].values;

  // held-out seeds: the untuned reward and the incumbent, trained afresh
  if (options.heldout) {
    summary.untuned_heldout =
        RunObjective(objective, summary.history.front().values, options.heldout_seeds);
    if (summary.incumbent <= 0) {
      summary.tuned_heldout = summary.untuned_heldout;  // the incumbent is the untuned reward
    } else {
      summary.tuned_heldout = RunObjective(objective, summary.tuned_values, options.heldout_seeds);
    }
  }
  summary.wall_seconds = Seconds(start);
  return summary;
}

bool TuneSummary::ok() const {
  if (history.empty()) return false;
  for (Termination t :
       {Termination::kMaxEvaluations, Termination::kMaxTime, Termination::kStoppedByCaller,
        Termination::kConverged, Termination::kRoundoffLimited}) {
    if (termination == ToString(t)) return true;
  }
  return termination == "target_reached";
}

std::string TuneSummary::HistoryCsv() const {
  std::string csv = "evaluation";
  for (const TunableParam& p : params) csv += "," + base::CsvField(p.name);
  csv += ",objective,success_rate,robustness,ok,seconds\n";
  for (const Evaluation& e : history) {
    csv += std::to_string(e.number);
    for (double v : e.values) csv += fmt::format(",{}", v);
    csv += fmt::format(",{},{},{},{},{:.3f}\n", e.objective, e.outcome.success_rate,
                       e.outcome.robustness, e.outcome.ok ? 1 : 0, e.seconds);
  }
  return csv;
}

nlohmann::json TuneSummary::ToJson() const {
  nlohmann::json ps = nlohmann::json::array();
  for (size_t i = 0; i < params.size(); ++i) {
    const TunableParam& p = params[i];
    ps.push_back({{"name", p.name},
                  {"role", p.role},
                  {"line", p.line},
                  {"column", p.column},
                  {"old", p.original},
                  {"new", tuned_values[i]},
                  {"lower", p.lower},
                  {"upper", p.upper},
                  {"scale", p.scale == Scale::kLog ? "log" : "linear"}});
  }
  nlohmann::json j = {
      {"evaluations", evaluations()},
      {"termination", termination},
      {"message", message},
      {"wall_seconds", wall_seconds},
      {"parameters", ps},
      {"incumbent", incumbent >= 0 ? nlohmann::json(history[incumbent].number) : nlohmann::json()}};
  if (!history.empty()) {
    j["untuned_search_objective"] = history.front().objective;
    j["untuned_search_success_rate"] = history.front().outcome.success_rate;
  }
  if (incumbent >= 0) {
    j["tuned_search_objective"] = history[incumbent].objective;
    j["tuned_search_success_rate"] = history[incumbent].outcome.success_rate;
  }
  j["untuned_heldout_success_rate"] =
      untuned_heldout.ok ? nlohmann::json(untuned_heldout.success_rate) : nlohmann::json();
  j["tuned_heldout_success_rate"] =
      tuned_heldout.ok ? nlohmann::json(tuned_heldout.success_rate) : nlohmann::json();
  j["untuned_heldout"] = OutcomeJson(untuned_heldout);
  j["tuned_heldout"] = OutcomeJson(tuned_heldout);
  return j;
}

std::string TuneSummary::BriefReport() const {
  std::string out =
      fmt::format("{:<24} {:>8} {:>12} {:>12}  {}\n", "parameter", "at", "old", "new", "range");
  for (size_t i = 0; i < params.size(); ++i) {
    const TunableParam& p = params[i];
    const bool changed = tuned_values[i] != p.original;
    out += fmt::format("{:<24} {:>8} {:>12} {:>12}  [{}, {}] {}\n", p.name,
                       fmt::format("{}:{}", p.line, p.column), fmt::format("{}", p.original),
                       changed ? fmt::format("{}", tuned_values[i]) : "=", p.lower, p.upper,
                       p.scale == Scale::kLog ? "log" : "linear");
  }
  out += fmt::format("termination: {} ({})\n", termination, message);
  out += fmt::format("evaluations: {} in {:.1f} s\n", evaluations(), wall_seconds);
  if (!history.empty() && incumbent >= 0) {
    out += fmt::format("search seeds: untuned {} -> tuned {} (objective {:.4f} -> {:.4f})\n",
                       Percent(history.front().outcome), Percent(history[incumbent].outcome),
                       history.front().objective, history[incumbent].objective);
  }
  out += fmt::format("held-out seeds: untuned {} -> tuned {}\n", Percent(untuned_heldout),
                     Percent(tuned_heldout));
  return out;
}

}  // namespace rewardc::tuner
