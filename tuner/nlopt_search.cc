// The only file that includes NLopt. Its exceptions end here: each one is
// caught in Minimize and becomes a Termination in the summary.
#include "tuner/nlopt_search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <new>
#include <stdexcept>

#include <fmt/format.h>
#include <nlopt.hpp>

#include "base/lock_step.h"

namespace rewardc::tuner {
namespace {

using Clock = std::chrono::steady_clock;

// What the NLopt callback needs, passed through its void* data.
struct CallbackState {
  const SearchFunction* f = nullptr;
  const SearchOptions* options = nullptr;
  Clock::time_point start;
  SearchSummary* summary = nullptr;
  bool stop_requested = false;  // the function set *stop
  bool out_of_time = false;     // our own wall-time check, before an evaluation starts
};

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// NLopt's objective signature. It never lets the caller's exceptions through
// (NLopt's C core cannot unwind them); it only throws nlopt::forced_stop,
// which NLopt's C++ wrapper turns into a clean stop.
double Callback(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  (void)grad;  // derivative-free algorithms only: never asked for a gradient
  auto* s = static_cast<CallbackState*>(data);
  // NLopt checks maxtime only after an evaluation; ours can take a minute, so
  // we also refuse to start one once the budget is spent
  if (s->options->max_seconds > 0 && Seconds(s->start) >= s->options->max_seconds) {
    s->out_of_time = true;
    throw nlopt::forced_stop();
  }
  double value = s->options->failure_value;
  bool stop = false;
  bool failed = false;
  try {
    value = (*s->f)(x, &stop);
    if (!std::isfinite(value)) {
      value = s->options->failure_value;
      failed = true;
    }
  } catch (const std::exception&) {
    failed = true;
  } catch (...) {
    failed = true;
  }
  SearchSummary& sum = *s->summary;
  ++sum.evaluations;
  if (failed) ++sum.failed_evaluations;
  if (value < sum.best_value) {
    sum.best_value = value;
    sum.best_x = x;
  }
  if (stop) {
    s->stop_requested = true;
    throw nlopt::forced_stop();
  }
  return value;
}

nlopt::algorithm ToNlopt(Algorithm a) {
  switch (a) {
    case Algorithm::kBobyqa: return nlopt::LN_BOBYQA;
    case Algorithm::kSbplx: return nlopt::LN_SBPLX;
    case Algorithm::kCobyla: return nlopt::LN_COBYLA;
    case Algorithm::kCrs2: return nlopt::GN_CRS2_LM;
    case Algorithm::kEsch: return nlopt::GN_ESCH;
  }
  return nlopt::LN_BOBYQA;
}

bool IsGlobal(Algorithm a) { return a == Algorithm::kCrs2 || a == Algorithm::kEsch; }

Termination FromResult(nlopt::result r) {
  switch (r) {
    case nlopt::MAXEVAL_REACHED: return Termination::kMaxEvaluations;
    case nlopt::MAXTIME_REACHED: return Termination::kMaxTime;
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
    case nlopt::FTOL_REACHED:
    case nlopt::XTOL_REACHED: return Termination::kConverged;
    case nlopt::ROUNDOFF_LIMITED: return Termination::kRoundoffLimited;
    case nlopt::FORCED_STOP: return Termination::kForcedStop;
    case nlopt::INVALID_ARGS: return Termination::kInvalidArgument;
    case nlopt::OUT_OF_MEMORY: return Termination::kOutOfMemory;
    default: return Termination::kFailure;
  }
}

const char* ResultText(nlopt::result r) {
  switch (r) {
    case nlopt::MAXEVAL_REACHED: return "evaluation budget spent";
    case nlopt::MAXTIME_REACHED: return "time budget spent";
    case nlopt::SUCCESS: return "converged";
    case nlopt::STOPVAL_REACHED: return "stop value reached";
    case nlopt::FTOL_REACHED: return "converged: change in f below tolerance";
    case nlopt::XTOL_REACHED: return "converged: step in x below tolerance";
    default: return "stopped";
  }
}

}  // namespace

std::string ToString(Algorithm a) {
  switch (a) {
    case Algorithm::kBobyqa: return "bobyqa";
    case Algorithm::kSbplx: return "sbplx";
    case Algorithm::kCobyla: return "cobyla";
    case Algorithm::kCrs2: return "crs2";
    case Algorithm::kEsch: return "esch";
  }
  return "?";
}

bool ParseAlgorithm(const std::string& name, Algorithm* out) {
  for (Algorithm a : {Algorithm::kBobyqa, Algorithm::kSbplx, Algorithm::kCobyla, Algorithm::kCrs2,
                      Algorithm::kEsch}) {
    if (name == ToString(a)) {
      *out = a;
      return true;
    }
  }
  return false;
}

std::string ToString(Termination t) {
  switch (t) {
    case Termination::kMaxEvaluations: return "max_evaluations";
    case Termination::kMaxTime: return "max_time";
    case Termination::kStoppedByCaller: return "stopped_by_caller";
    case Termination::kConverged: return "converged";
    case Termination::kRoundoffLimited: return "roundoff_limited";
    case Termination::kForcedStop: return "forced_stop";
    case Termination::kInvalidArgument: return "invalid_argument";
    case Termination::kOutOfMemory: return "out_of_memory";
    case Termination::kFailure: return "failure";
  }
  return "?";
}

bool IsUsable(Termination t) {
  return t == Termination::kMaxEvaluations || t == Termination::kMaxTime ||
         t == Termination::kStoppedByCaller || t == Termination::kConverged ||
         t == Termination::kRoundoffLimited;
}

base::Status SearchOptions::Validate() const {
  if (max_evaluations < 1) return base::Status::Error("max_evaluations must be at least 1");
  if (!(max_seconds >= 0) || !std::isfinite(max_seconds))
    return base::Status::Error("max_seconds must be finite and >= 0 (0: no limit)");
  if (!(initial_step > 0 && initial_step <= 1))
    return base::Status::Error("initial_step must be in (0, 1]");
  if (!(x_tolerance >= 0) || !std::isfinite(x_tolerance))
    return base::Status::Error("x_tolerance must be finite and >= 0");
  if (!std::isfinite(failure_value)) return base::Status::Error("failure_value must be finite");
  if (population < 0) return base::Status::Error("population must be >= 0 (0: NLopt's default)");
  return base::Status::Ok();
}

SearchSummary Minimize(const SearchFunction& f, const std::vector<double>& x0,
                       const std::vector<double>& lower, const std::vector<double>& upper,
                       const SearchOptions& options) {
  SearchSummary summary;
  summary.best_value = std::numeric_limits<double>::infinity();
  summary.best_x = x0;
  const Clock::time_point start = Clock::now();
  const size_t n = x0.size();
  // the problem, checked before NLopt sees it
  std::string error = options.Validate().message();
  if (error.empty() && n == 0) error = "nothing to search: no variables";
  if (error.empty() && (lower.size() != n || upper.size() != n))
    error = "bounds and start point differ in size";
  for (size_t i = 0; error.empty() && i < n; ++i) {
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || !(lower[i] < upper[i]))
      error = "variable " + std::to_string(i) + " has an empty or infinite range";
  }
  if (!error.empty()) {
    summary.termination = Termination::kInvalidArgument;
    summary.message = error;
    return summary;
  }
  std::vector<double> x(n);
  std::vector<double> step(n);
  for (size_t i = 0; i < n; ++i) {
    x[i] = std::clamp(x0[i], lower[i], upper[i]);
    step[i] = options.initial_step * (upper[i] - lower[i]);
  }
  summary.best_x = x;

  CallbackState state;
  state.f = &f;
  state.options = &options;
  state.start = start;
  state.summary = &summary;
  try {
    nlopt::srand(options.seed);
    nlopt::opt opt(ToNlopt(options.algorithm), static_cast<unsigned>(n));
    opt.set_lower_bounds(lower);
    opt.set_upper_bounds(upper);
    opt.set_min_objective(Callback, &state);
    opt.set_maxeval(options.max_evaluations);
    if (options.max_seconds > 0) opt.set_maxtime(options.max_seconds);
    opt.set_xtol_abs(options.x_tolerance);
    if (IsGlobal(options.algorithm)) {
      // CRS2's default population, 10 (n + 1), would spend a 40-evaluation
      // budget on random points alone; keep it to about half the budget
      const int pop =
          options.population > 0
              ? options.population
              : std::max<int>(static_cast<int>(n) + 2, std::min<int>(10 * (static_cast<int>(n) + 1),
                                                                     options.max_evaluations / 2));
      opt.set_population(static_cast<unsigned>(pop));
    } else {
      opt.set_initial_step(step);
    }
    double best = 0;
    const nlopt::result r = opt.optimize(x, best);
    summary.termination = FromResult(r);
    summary.message = ResultText(r);
  } catch (const nlopt::roundoff_limited& e) {
    summary.termination = Termination::kRoundoffLimited;
    summary.message = std::string("roundoff limited progress: ") + e.what();
  } catch (const nlopt::forced_stop& e) {
    if (state.stop_requested) {
      summary.termination = Termination::kStoppedByCaller;
      summary.message = "stopped: the objective asked to stop";
    } else if (state.out_of_time) {
      summary.termination = Termination::kMaxTime;
      summary.message = "time budget spent";
    } else {
      summary.termination = Termination::kForcedStop;
      summary.message = std::string("forced stop: ") + e.what();
    }
  } catch (const std::invalid_argument& e) {
    summary.termination = Termination::kInvalidArgument;
    summary.message = std::string("invalid argument: ") + e.what();
  } catch (const std::bad_alloc&) {
    summary.termination = Termination::kOutOfMemory;
    summary.message = "out of memory";
  } catch (const std::runtime_error& e) {
    summary.termination = Termination::kFailure;
    summary.message = std::string("nlopt failure: ") + e.what();
  }
  summary.wall_seconds = Seconds(start);
  return summary;
}

std::vector<SearchSummary> MinimizeLockStep(const BatchSearchFunction& f,
                                            const std::vector<StartPoint>& starts,
                                            const std::vector<double>& lower,
                                            const std::vector<double>& upper) {
  struct Answer {
    double value = std::numeric_limits<double>::quiet_NaN();
    bool stop = true;  // a search without an answer ends
  };
  base::LockStep<std::vector<double>, Answer> lock_step(starts.size());
  std::vector<SearchSummary> out(starts.size());
  lock_step.Run(
      [&](size_t k) {
        const SearchFunction ask = [&, k](const std::vector<double>& x, bool* stop) {
          const Answer a = lock_step.Ask(k, x);
          *stop = a.stop;
          return a.value;  // a non-finite one counts as a failure in Callback
        };
        out[k] = Minimize(ask, starts[k].x0, lower, upper, starts[k].options);
      },
      [&](const std::vector<size_t>& runs, std::vector<std::vector<double>>& xs) {
        std::vector<int> ids(runs.begin(), runs.end());
        std::vector<bool> stop(xs.size(), false);
        std::vector<double> values = f(xs, ids, &stop);
        values.resize(xs.size(), std::numeric_limits<double>::quiet_NaN());
        std::vector<Answer> answers(xs.size());
        for (size_t i = 0; i < xs.size(); ++i) answers[i] = {values[i], stop[i]};
        return answers;
      });
  return out;
}

std::string NloptVersion() {
  int major = 0, minor = 0, bugfix = 0;
  nlopt::version(major, minor, bugfix);
  return fmt::format("NLopt {}.{}.{}", major, minor, bugfix);
}

}  // namespace rewardc::tuner
