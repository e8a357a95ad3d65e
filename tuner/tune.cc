#include "tuner/tune.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>

#include <fmt/format.h>

#include "base/csv.h"
#include "base/rng.h"

namespace rewardc::tuner {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// A throw or a non-finite number becomes a failed outcome.
Outcome Checked(Outcome out) {
  if (out.ok && (!std::isfinite(out.success_rate) || !std::isfinite(out.robustness))) {
    out.ok = false;
    out.error = "the objective returned a non-finite success rate or robustness";
  }
  return out;
}

// Runs the batch; a throw fails every request of it.
std::vector<Outcome> RunBatch(const BatchObjective& objective,
                              const std::vector<Request>& requests) {
  std::vector<Outcome> out;
  std::string error;
  try {
    out = objective(requests);
  } catch (const std::exception& e) {
    error = std::string("the objective threw: ") + e.what();
  } catch (...) {
    error = "the objective threw";
  }
  if (error.empty() && out.size() != requests.size())
    error = "the objective returned a wrong number of outcomes";
  if (!error.empty()) {
    out.assign(requests.size(), Outcome{});
    for (Outcome& o : out) o.error = error;
  }
  for (Outcome& o : out) o = Checked(std::move(o));
  return out;
}

// Each point's outcome over options.seeds_per_point training seeds (one
// batch for every point and seed): the means, the sum of the steps and
// seconds, failed when a seed failed.
std::vector<Outcome> RunPoints(const BatchObjective& objective,
                               const std::vector<std::vector<double>>& points, const Seeds& seeds,
                               int64_t steps, int seeds_per_point) {
  const size_t s = static_cast<size_t>(std::max(1, seeds_per_point));
  std::vector<Request> requests;
  for (const std::vector<double>& values : points) {
    for (size_t k = 0; k < s; ++k)
      requests.push_back({values, {seeds.train_seed + k, seeds.eval_seed}, steps});
  }
  const std::vector<Outcome> outcomes = RunBatch(objective, requests);
  std::vector<Outcome> out(points.size());
  for (size_t p = 0; p < points.size(); ++p) {
    Outcome& o = out[p];
    o.ok = true;
    for (size_t k = 0; k < s; ++k) {
      const Outcome& one = outcomes[p * s + k];
      o.steps += one.steps > 0 ? one.steps : steps;
      o.seconds += one.seconds;
      if (!one.ok && o.ok) {
        o.ok = false;
        o.error = s == 1 ? one.error
                         : fmt::format("training seed {}: {}", seeds.train_seed + k, one.error);
      }
      o.success_rate += one.success_rate / static_cast<double>(s);
      o.robustness += one.robustness / static_cast<double>(s);
    }
    if (!o.ok) o.success_rate = o.robustness = 0.0;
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

std::string ToString(Schedule s) { return s == Schedule::kHalving ? "halving" : "full"; }

bool ParseSchedule(const std::string& name, Schedule* out) {
  for (Schedule s : {Schedule::kHalving, Schedule::kFull}) {
    if (name == ToString(s)) {
      *out = s;
      return true;
    }
  }
  return false;
}

base::Status HalvingOptions::Validate() const {
  if (eta < 2) return base::Status::Error("halving eta must be at least 2");
  if (rungs < 1 || rungs > 6) return base::Status::Error("halving rungs must be in 1..6");
  if (min_points < 1) return base::Status::Error("halving min_points must be at least 1");
  if (!(shrink > 1) || !std::isfinite(shrink))
    return base::Status::Error("halving shrink must be finite and > 1");
  return base::Status::Ok();
}

double BracketCost(int n, int eta, const std::vector<int64_t>& rung_steps, int64_t full_steps) {
  double cost = 0;
  int alive = n;
  for (int64_t steps : rung_steps) {
    cost += alive * static_cast<double>(steps) / static_cast<double>(full_steps);
    alive = (alive + eta - 1) / eta;
  }
  return cost;
}

std::vector<int64_t> RungSteps(const TuneOptions& options) {
  const HalvingOptions& h = options.halving;
  const int64_t m = std::max<int64_t>(1, options.step_multiple);
  std::vector<int64_t> out;
  for (int r = 0; r + 1 < h.rungs; ++r) {
    const double length =
        static_cast<double>(options.full_steps) / std::pow(h.eta, h.rungs - 1 - r);
    const int64_t steps =
        std::min(options.full_steps, std::max<int64_t>(1, std::llround(length / m)) * m);
    if (out.empty() || out.back() != steps) out.push_back(steps);
  }
  if (!out.empty() && out.back() >= options.full_steps) out.pop_back();
  out.push_back(options.full_steps);
  return out;
}

std::vector<std::vector<double>> HaltonPoints(const std::vector<double>& lower,
                                              const std::vector<double>& upper, int n,
                                              uint64_t seed, uint64_t stream) {
  static constexpr int kPrimes[] = {2,  3,  5,  7,  11, 13, 17, 19, 23, 29, 31, 37, 41,
                                    43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89, 97};
  const size_t d = lower.size();
  // a random shift per dimension (Cranley-Patterson rotation) and a random
  // start index scramble the sequence, so two streams give different designs
  base::Rng rng = base::Rng::ForStream(seed, stream);
  std::vector<double> shift(d);
  for (double& x : shift) x = rng.Uniform();
  const uint64_t start = 1 + rng.Below(1000);
  std::vector<std::vector<double>> out(n, std::vector<double>(d));
  for (int i = 0; i < n; ++i) {
    for (size_t k = 0; k < d; ++k) {
      const int base = kPrimes[k % (sizeof kPrimes / sizeof kPrimes[0])];
      // the radical inverse of the index in this dimension's prime base
      double f = 1, u = 0;
      for (uint64_t m = start + i; m > 0; m /= base) {
        f /= base;
        u += f * static_cast<double>(m % base);
      }
      u += shift[k];
      u -= std::floor(u);
      out[i][k] = lower[k] + u * (upper[k] - lower[k]);
    }
  }
  return out;
}

base::Status TuneOptions::Validate() const {
  if (base::Status valid = search.Validate(); !valid) return valid;
  if (base::Status valid = halving.Validate(); !valid) return valid;
  if (!(budget >= 1) || !std::isfinite(budget))
    return base::Status::Error("the budget must be at least one full training");
  if (seeds_per_point < 1 || seeds_per_point > 64)
    return base::Status::Error("seeds_per_point must be in 1..64");
  if (full_steps < 1) return base::Status::Error("full_steps must be at least 1");
  if (step_multiple < 1) return base::Status::Error("step_multiple must be at least 1");
  if (!(robustness_weight >= 0 && robustness_weight < 0.5))
    return base::Status::Error(
        "robustness_weight must be in [0, 0.5): the tie-breaker must not outweigh one success "
        "step");
  if (!std::isfinite(stop_success_rate))
    return base::Status::Error("stop_success_rate must be finite");
  if (starts < 1 || starts > 64) return base::Status::Error("starts must be in 1..64");
  if (starts > 1 && schedule != Schedule::kFull)
    return base::Status::Error(
        "multi-starts are NLopt searches: they need the full schedule (the halving schedule "
        "batches a rung's points already)");
  return base::Status::Ok();
}

StartPoint MultiStart(const std::vector<double>& x0, const std::vector<double>& lower,
                      const std::vector<double>& upper, const TuneOptions& options, int k) {
  StartPoint p{x0, options.search};
  if (k == 0) return p;
  // a stream of its own per (session seed, start): the draws of start k do
  // not depend on how many starts there are
  base::Rng rng =
      base::Rng::ForStream(options.search.seed ^ (options.search_seeds.train_seed << 20),
                           0x6d756c7469ULL + static_cast<uint64_t>(k));
  p.options.seed = rng.NextU64();
  const Algorithm a = options.search.algorithm;
  if (a == Algorithm::kCrs2 || a == Algorithm::kEsch) return p;
  // BOBYQA moves a start closer to a bound than its first step onto that
  // distance (Powell's rule), which with the default step of half the range
  // is the box's centre: so the point keeps 15 % of the range from the
  // bounds and the first step is at most its distance to the nearest one
  double step = options.search.initial_step;
  for (size_t i = 0; i < x0.size(); ++i) {
    const double range = upper[i] - lower[i];
    const double centre = std::clamp(x0[i], lower[i], upper[i]);
    const double x = std::clamp(centre + range * rng.Uniform(-0.3, 0.3), lower[i] + 0.15 * range,
                                upper[i] - 0.15 * range);
    p.x0[i] = x;
    step = std::min(step, std::min(x - lower[i], upper[i] - x) / range);
  }
  p.options.initial_step = step;
  return p;
}

double ObjectiveValue(const Outcome& outcome, double robustness_weight) {
  if (!outcome.ok) return kFailedObjective;
  const double v = outcome.success_rate + robustness_weight * std::tanh(outcome.robustness);
  return std::isfinite(v) ? v : kFailedObjective;
}

namespace {

// The search's state: evaluations, the cache, the incumbent and the budget.
class Search {
 public:
  Search(const std::vector<TunableParam>& params, const BatchObjective& objective,
         const TuneOptions& options, TuneSummary* summary)
      : params_(params), objective_(objective), options_(options), s_(*summary) {}

  // Better: higher objective, then higher robustness (what tanh may have
  // rounded together), then earlier.
  bool Better(const Evaluation& a, const Evaluation& b) const {
    if (a.objective != b.objective) return a.objective > b.objective;
    if (a.outcome.ok && b.outcome.ok && a.outcome.robustness != b.outcome.robustness)
      return a.outcome.robustness > b.outcome.robustness;
    if (a.start != b.start) return a.start < b.start;
    return a.number < b.number;
  }

  // Search coordinates -> rounded values -> an evaluation of `steps` steps,
  // from the cache when these values were trained this long before (NLopt
  // asking for a point twice, or a point promoted to a length it had).
  // Returns its index in the history, or -1 when the budget (or the time) is
  // spent: nothing was trained.
  int Evaluate(const std::vector<double>& x, int64_t steps, int bracket, int rung) {
    return EvaluateBatch({x}, steps, bracket, rung).front();
  }

  // Evaluate for each point, the new ones in one batch. What it records is
  // what one Evaluate after another would: the points in order until the
  // budget or the time is spent (-1 from there on), and none after the
  // first that reaches the target (-1 for those too; their trainings are
  // dropped). starts: the multi-start of each point (empty: all 0).
  std::vector<int> EvaluateBatch(const std::vector<std::vector<double>>& xs, int64_t steps,
                                 int bracket, int rung, const std::vector<int>& starts = {}) {
    std::vector<int> out(xs.size(), -1);
    std::vector<std::vector<double>> values(xs.size());
    std::vector<std::vector<double>> fresh;  // the points to train, in order, each once
    std::vector<long> slot(xs.size(), -1);   // xs[i] is fresh[slot[i]] (or cached: -1)
    const double cost = static_cast<double>(steps) / static_cast<double>(options_.full_steps) *
                        options_.seeds_per_point;
    double planned = spent_;
    size_t asked = 0;  // xs[0 .. asked) are cached or planned
    for (; asked < xs.size(); ++asked) {
      values[asked].resize(xs[asked].size());
      for (size_t k = 0; k < xs[asked].size(); ++k)
        values[asked][k] = ToValue(params_[k], xs[asked][k]);
      if (seen_.count({values[asked], steps}) > 0) continue;
      const auto again = std::find(fresh.begin(), fresh.end(), values[asked]);
      if (again != fresh.end()) {
        slot[asked] = again - fresh.begin();
        continue;
      }
      if (planned + cost > options_.budget + 1e-9) {
        out_of_budget_ = true;
        break;
      }
      if (options_.search.max_seconds > 0 && Seconds(start_) >= options_.search.max_seconds) {
        out_of_time_ = true;
        break;
      }
      slot[asked] = static_cast<long>(fresh.size());
      fresh.push_back(values[asked]);
      planned += cost;
    }
    const Clock::time_point t0 = Clock::now();
    const std::vector<Outcome> outcomes =
        fresh.empty()
            ? std::vector<Outcome>{}
            : RunPoints(objective_, fresh, options_.search_seeds, steps, options_.seeds_per_point);
    const double wall = Seconds(t0);
    std::vector<int> recorded(fresh.size(), -1);  // history index of fresh[j]
    for (size_t i = 0; i < asked; ++i) {
      if (auto it = seen_.find({values[i], steps}); it != seen_.end()) {
        out[i] = it->second;
        continue;
      }
      const size_t j = static_cast<size_t>(slot[i]);
      if (recorded[j] < 0) {
        if (reached_) break;  // the sequential search would have stopped before this one
        recorded[j] = Record(values[i], outcomes[j], steps, cost, bracket, rung,
                             outcomes[j].seconds > 0 ? outcomes[j].seconds
                                                     : wall / static_cast<double>(fresh.size()),
                             i < starts.size() ? starts[i] : 0);
      }
      out[i] = recorded[j];
    }
    if (reached_) {
      // nothing after the evaluation that reached the target
      bool after = false;
      for (int& i : out) {
        if (after) i = -1;
        if (i >= 0 && s_.history[i].full && s_.history[i].outcome.ok &&
            s_.history[i].outcome.success_rate >= options_.stop_success_rate)
          after = true;
      }
    }
    return out;
  }

  double spent() const { return spent_; }
  bool reached() const { return reached_; }
  bool out_of_budget() const { return out_of_budget_; }
  bool out_of_time() const { return out_of_time_; }
  Clock::time_point start() const { return start_; }

 private:
  int Record(const std::vector<double>& values, const Outcome& outcome, int64_t steps, double cost,
             int bracket, int rung, double seconds, int start) {
    Evaluation e;
    e.number = static_cast<int>(s_.history.size()) + 1;
    e.values = values;
    e.bracket = bracket;
    e.rung = rung;
    e.start = start;
    e.full = steps >= options_.full_steps;
    e.outcome = outcome;
    e.seconds = seconds;
    e.steps = e.outcome.steps > 0 ? e.outcome.steps : steps;
    e.objective = ObjectiveValue(e.outcome, options_.robustness_weight);
    spent_ += cost;  // what was asked for: the budget's unit
    const int index = static_cast<int>(s_.history.size());
    seen_[{values, steps}] = index;
    s_.history.push_back(e);
    if (e.full && (s_.incumbent < 0 || Better(e, s_.history[s_.incumbent]))) s_.incumbent = index;
    if (e.full && e.outcome.ok && e.outcome.success_rate >= options_.stop_success_rate)
      reached_ = true;
    return index;
  }

  const std::vector<TunableParam>& params_;
  const BatchObjective& objective_;
  const TuneOptions& options_;
  TuneSummary& s_;
  const Clock::time_point start_ = Clock::now();
  std::map<std::pair<std::vector<double>, int64_t>, int> seen_;
  double spent_ = 0;
  bool reached_ = false, out_of_budget_ = false, out_of_time_ = false;
};

// The full schedule: NLopt proposes, every evaluation a full training.
void RunFull(Search& search, const std::vector<double>& x0, const std::vector<double>& lower,
             const std::vector<double>& upper, const TuneOptions& options, TuneSummary* summary) {
  // the untuned reward first: the reference every point is compared with
  search.Evaluate(x0, options.full_steps, 0, 0);
  if (search.reached()) {
    summary->termination = ToString(Termination::kStoppedByCaller);
    summary->message = "the untuned reward already reaches the target success rate";
    return;
  }
  // points the budget pays for (each trains seeds_per_point times)
  const int trainings =
      static_cast<int>(std::floor(options.budget / options.seeds_per_point + 1e-9));
  if (trainings <= 1) {
    summary->termination = ToString(Termination::kMaxEvaluations);
    summary->message = "evaluation budget spent";
    return;
  }
  // the budget counts trainings, which Search enforces: NLopt's own count
  // includes points it asks for twice (the start point again, or one rounded
  // to the same values), which cost nothing here
  SearchOptions nlopt = options.search;
  nlopt.max_evaluations = 4 * trainings + 10;
  if (nlopt.max_seconds > 0)
    nlopt.max_seconds = std::max(1e-3, nlopt.max_seconds - Seconds(search.start()));
  std::vector<StartPoint> starts;
  for (int k = 0; k < options.starts; ++k) {
    starts.push_back(MultiStart(x0, lower, upper, options, k));
    starts.back().options.max_evaluations = nlopt.max_evaluations;
    starts.back().options.max_seconds = nlopt.max_seconds;
  }
  bool spent = false;
  // one lock-step round: the searches' points in start order, in batches of
  // batch_points (0: all); what cannot be trained any more (budget, time,
  // the target reached before it) ends its search
  const BatchSearchFunction round = [&](const std::vector<std::vector<double>>& xs,
                                        const std::vector<int>& runs, std::vector<bool>* stop) {
    std::vector<double> values(xs.size(), -kFailedObjective);
    const size_t chunk =
        options.batch_points > 0 ? static_cast<size_t>(options.batch_points) : xs.size();
    bool ended = false;
    for (size_t from = 0; from < xs.size(); from += chunk) {
      const size_t to = std::min(xs.size(), from + chunk);
      std::vector<int> index(to - from, -1);
      if (!ended && !search.reached()) {
        const std::vector<std::vector<double>> part(xs.begin() + from, xs.begin() + to);
        const std::vector<int> of(runs.begin() + from, runs.begin() + to);
        index = search.EvaluateBatch(part, options.full_steps, 0, 0, of);
      }
      for (size_t i = from; i < to; ++i) {
        const int e = index[i - from];
        if (e < 0) {
          // not evaluated; the search stops here
          if (!search.reached()) spent = true;
          ended = true;
          (*stop)[i] = true;
          continue;
        }
        values[i] = -summary->history[e].objective;  // NLopt minimises
      }
    }
    for (size_t i = 0; i < xs.size(); ++i) (*stop)[i] = (*stop)[i] || search.reached();
    return values;
  };
  const std::vector<SearchSummary> runs = MinimizeLockStep(round, starts, lower, upper);
  // the search that found the incumbent speaks for the multi-start
  size_t speaker = 0;
  if (summary->incumbent >= 0)
    speaker =
        std::min(runs.size() - 1, static_cast<size_t>(summary->history[summary->incumbent].start));
  const SearchSummary& s = runs[speaker];
  if (options.starts > 1) summary->start_searches = runs;
  summary->termination = ToString(s.termination);
  summary->message = options.starts > 1 ? fmt::format("{} starts; start {} (the best point's): {}",
                                                      options.starts, speaker, s.message)
                                        : s.message;
  if (spent && search.out_of_time()) {
    summary->termination = ToString(Termination::kMaxTime);
    summary->message = "time budget spent";
  } else if (spent) {
    summary->termination = ToString(Termination::kMaxEvaluations);
    summary->message = "evaluation budget spent";
  } else if (search.reached()) {
    summary->termination = "target_reached";
    summary->message =
        fmt::format("an evaluation reached {:.0f} % success", 100 * options.stop_success_rate);
  }
}

// The halving schedule (the file comment of tune.h).
void RunHalving(Search& search, const std::vector<double>& x0, const std::vector<double>& lower,
                const std::vector<double>& upper, const TuneOptions& options,
                TuneSummary* summary) {
  const HalvingOptions& h = options.halving;
  const size_t n = x0.size();
  summary->rung_steps = RungSteps(options);
  const std::vector<int64_t>& rungs = summary->rung_steps;
  const int last = static_cast<int>(rungs.size()) - 1;
  const int cap = std::max(h.min_points, 9 * static_cast<int>(n));
  bool stopped = false;
  for (int bracket = 0; !stopped; ++bracket) {
    // as many points as the rest of the budget pays for (at worst)
    const double left = (options.budget - search.spent()) / options.seeds_per_point;
    int points = 0;
    while (points < cap && BracketCost(points + 1, h.eta, rungs, options.full_steps) <= left + 1e-9)
      ++points;
    if (points == 0) break;
    // the start: the untuned reward, then the incumbent
    std::vector<double> centre = x0;
    std::vector<double> lo = lower, hi = upper;
    if (bracket > 0 && summary->incumbent >= 0) {
      const std::vector<double>& best = summary->history[summary->incumbent].values;
      const double narrow = std::pow(h.shrink, bracket);
      for (size_t k = 0; k < n; ++k) {
        centre[k] = std::clamp(ToSearch(summary->params[k], best[k]), lower[k], upper[k]);
        const double half = (upper[k] - lower[k]) / 2 / narrow;
        lo[k] = std::max(lower[k], centre[k] - half);
        hi[k] = std::min(upper[k], centre[k] + half);
      }
    }
    std::vector<std::vector<double>> xs = {centre};
    for (std::vector<double>& x : HaltonPoints(lo, hi, points - 1, h.seed, bracket))
      xs.push_back(std::move(x));
    for (int rung = 0; rung <= last && !stopped; ++rung) {
      std::vector<int> scored;  // history indices of this rung's evaluations
      // the rung's points do not depend on each other: one batch (or
      // batches of batch_points)
      const size_t chunk = options.batch_points > 0 ? options.batch_points : xs.size();
      for (size_t from = 0; from < xs.size() && !stopped; from += chunk) {
        const std::vector<std::vector<double>> part(xs.begin() + from,
                                                    xs.begin() + std::min(xs.size(), from + chunk));
        for (const int i : search.EvaluateBatch(part, rungs[rung], bracket, rung)) {
          if (i < 0) {
            stopped = true;
            break;
          }
          scored.push_back(i);
          if (search.reached()) {
            stopped = true;
            break;
          }
        }
      }
      if (stopped || rung == last) break;
      // the best 1 / eta go on, in their order of merit
      std::vector<int> order(scored.size());
      for (size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
        return search.Better(summary->history[scored[a]], summary->history[scored[b]]);
      });
      const size_t keep = (xs.size() + h.eta - 1) / h.eta;
      std::vector<std::vector<double>> next;
      for (size_t k = 0; k < keep && k < order.size(); ++k) next.push_back(xs[order[k]]);
      xs = std::move(next);
    }
  }
  if (search.reached()) {
    summary->termination = "target_reached";
    summary->message =
        fmt::format("an evaluation reached {:.0f} % success", 100 * options.stop_success_rate);
  } else if (search.out_of_time()) {
    summary->termination = ToString(Termination::kMaxTime);
    summary->message = "time budget spent";
  } else {
    summary->termination = ToString(Termination::kMaxEvaluations);
    summary->message = fmt::format("training budget spent ({:.3g} of {:.3g} full trainings)",
                                   search.spent(), options.budget);
  }
  // a budget too small for a bracket: the untuned reward alone, at full length
  if (summary->history.empty()) search.Evaluate(x0, options.full_steps, 0, last);
}

}  // namespace

BatchObjective OneAtATime(const Objective& objective) {
  return [objective](const std::vector<Request>& requests) {
    std::vector<Outcome> out;
    for (const Request& r : requests) {
      const Clock::time_point t0 = Clock::now();
      Outcome o;
      try {
        o = objective(r.values, r.seeds, r.steps);
      } catch (const std::exception& e) {
        o = Outcome{};
        o.error = std::string("the objective threw: ") + e.what();
      } catch (...) {
        o = Outcome{};
        o.error = "the objective threw";
      }
      if (o.seconds <= 0) o.seconds = Seconds(t0);
      out.push_back(std::move(o));
    }
    return out;
  };
}

TuneSummary Tune(const std::vector<TunableParam>& params, const Objective& objective,
                 const TuneOptions& options) {
  TuneOptions one = options;
  one.batch_points = 1;  // nothing runs at once: a batch would only train more
  return TuneBatch(params, OneAtATime(objective), one);
}

TuneSummary TuneBatch(const std::vector<TunableParam>& params, const BatchObjective& objective,
                      const TuneOptions& options) {
  const Clock::time_point start = Clock::now();
  TuneSummary summary;
  summary.params = params;
  summary.schedule = ToString(options.schedule);
  summary.full_steps = options.full_steps;
  summary.budget = options.budget;
  summary.starts = options.starts;
  for (const TunableParam& p : params) summary.tuned_values.push_back(p.original);
  std::string error = options.Validate().message();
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
  Search search(params, objective, options, &summary);
  if (options.schedule == Schedule::kFull) {
    RunFull(search, x0, lower, upper, options, &summary);
  } else {
    RunHalving(search, x0, lower, upper, options, &summary);
  }
  if (summary.incumbent >= 0) summary.tuned_values = summary.history[summary.incumbent].values;

  // held-out seeds: the untuned reward and the incumbent, trained afresh at
  // full length (one batch)
  if (options.heldout) {
    std::vector<std::vector<double>> points = {summary.history.front().values};
    // the incumbent may be the untuned reward
    if (summary.tuned_values != points.front()) points.push_back(summary.tuned_values);
    const std::vector<Outcome> heldout = RunPoints(objective, points, options.heldout_seeds,
                                                   options.full_steps, options.seeds_per_point);
    for (const Outcome& o : heldout) summary.heldout_steps += o.steps;
    summary.untuned_heldout = heldout.front();
    summary.tuned_heldout = heldout.back();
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

int64_t TuneSummary::search_steps() const {
  int64_t n = 0;
  for (const Evaluation& e : history) n += e.steps;
  return n;
}

std::string TuneSummary::HistoryCsv() const {
  std::string csv = "evaluation";
  for (const TunableParam& p : params) csv += "," + base::CsvField(p.name);
  csv += ",objective,success_rate,robustness,ok,seconds,steps,bracket,rung";
  csv += starts > 1 ? ",start\n" : "\n";
  for (const Evaluation& e : history) {
    csv += std::to_string(e.number);
    for (double v : e.values) csv += fmt::format(",{}", v);
    csv += fmt::format(",{},{},{},{},{:.3f},{},{},{}", e.objective, e.outcome.success_rate,
                       e.outcome.robustness, e.outcome.ok ? 1 : 0, e.seconds, e.steps, e.bracket,
                       e.rung);
    csv += starts > 1 ? fmt::format(",{}\n", e.start) : "\n";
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
    if (p.task_constant) ps.back()["task_constant"] = true;  // a reward's literals: absent
  }
  nlohmann::json fx = nlohmann::json::array();
  for (const FixedLiteral& f : fixed) {
    fx.push_back({{"name", f.name},
                  {"role", f.role},
                  {"line", f.line},
                  {"column", f.column},
                  {"value", f.value},
                  {"why", ToString(f.why)},
                  {"reason", f.reason}});
    if (f.task_constant) fx.back()["task_constant"] = true;
  }
  nlohmann::json hs = nlohmann::json::array();
  for (const Evaluation& e : history) {
    nlohmann::json h = {{"number", e.number},
                        {"values", e.values},
                        {"steps", e.steps},
                        {"full", e.full},
                        {"bracket", e.bracket},
                        {"rung", e.rung},
                        {"objective", e.objective},
                        {"ok", e.outcome.ok},
                        {"success_rate", e.outcome.success_rate},
                        {"robustness", e.outcome.robustness},
                        {"seconds", e.seconds}};
    if (!e.outcome.ok) h["error"] = e.outcome.error;
    if (starts > 1) h["start"] = e.start;
    hs.push_back(std::move(h));
  }
  nlohmann::json j = {
      {"evaluations", evaluations()},
      {"termination", termination},
      {"message", message},
      {"wall_seconds", wall_seconds},
      {"parameters", ps},
      {"fixed", fx},
      {"schedule", schedule},
      {"budget_full_trainings", budget},
      {"full_training_steps", full_steps},
      {"rung_steps", rung_steps},
      {"search_training_steps", search_steps()},
      {"heldout_training_steps", heldout_steps},
      {"total_training_steps", total_steps()},
      {"history", hs},
      {"incumbent", incumbent >= 0 ? nlohmann::json(history[incumbent].number) : nlohmann::json()}};
  if (starts > 1) {
    // absent for one start, as before multi-starts
    j["starts"] = starts;
    nlohmann::json each = nlohmann::json::array();
    for (size_t k = 0; k < start_searches.size(); ++k) {
      each.push_back({{"start", k},
                      {"termination", ToString(start_searches[k].termination)},
                      {"message", start_searches[k].message},
                      {"nlopt_evaluations", start_searches[k].evaluations},
                      {"best_objective", -start_searches[k].best_value}});
    }
    j["start_results"] = each;
  }
  if (!history.empty()) {
    // the untuned reward's first evaluation (halving: a short training; see its steps)
    j["untuned_search_objective"] = history.front().objective;
    j["untuned_search_success_rate"] = history.front().outcome.success_rate;
    j["untuned_search_steps"] = history.front().steps;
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
  int full = 0;
  for (const Evaluation& e : history) full += e.full ? 1 : 0;
  out += fmt::format(
      "evaluations: {} ({} at full length) in {:.1f} s; {:.3g} M env steps of training ({:.3g} "
      "full trainings, the held-out ones included)\n",
      evaluations(), full, wall_seconds, total_steps() / 1e6,
      full_steps > 0 ? static_cast<double>(total_steps()) / full_steps : 0.0);
  if (!history.empty() && incumbent >= 0) {
    out += fmt::format("search seeds: untuned {} -> tuned {} (objective {:.4f} -> {:.4f})",
                       Percent(history.front().outcome), Percent(history[incumbent].outcome),
                       history.front().objective, history[incumbent].objective);
    if (!history.front().full)
      out += fmt::format(" (the untuned figure after {} steps)", history.front().steps);
    out += "\n";
  }
  out += fmt::format("held-out seeds: untuned {} -> tuned {}\n", Percent(untuned_heldout),
                     Percent(tuned_heldout));
  return out;
}

}  // namespace rewardc::tuner
