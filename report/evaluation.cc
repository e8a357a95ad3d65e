#include "report/sections.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "report/data.h"
#include "report/html.h"
#include "report/page.h"
#include "report/plot.h"

namespace rewardc::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ----- evaluation -------------------------------------------------------------

// What the report calls a few well-known quantities (the quadcopter's); any
// other quantity is called by its formula text.
std::string QuantityTitle(const std::string& quantity) {
  static const std::map<std::string, std::string> kNames = {
      {"copter_pos[2]", "Height over time"},
      {"norm(copter_pos - target_pos)", "Distance to the target over time"},
  };
  const auto it = kNames.find(quantity);
  return it != kNames.end() ? it->second : quantity + " over time";
}

// Robots whose traces show a path in the plane: (position, target, unit).
struct PathPlot {
  const char* position;
  const char* target;
  const char* unit;
  const char* title;
};
constexpr PathPlot kPathPlots[] = {
    {"copter_pos", "target_pos", "m", "x–y path and target of each trial"},
};

std::string TrialList(const std::vector<int>& trials) {
  std::string out{};
  for (size_t i = 0; i < trials.size(); ++i) out += (i ? ", " : "") + std::to_string(trials[i]);
  return out;
}

// One bounded quantity of the goals (or a margin without bounds).
struct SignalGroup {
  std::string quantity{};  // or the predicate's text for a margin
  std::string unit{};
  bool margin = false;
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  std::vector<std::string> goals{};  // names of the goals that bound it
  std::vector<size_t> signals{};     // indices into a trace's signals
};

std::vector<std::string> TrajectoryPlots(const json& trials) {
  std::vector<std::string> figures{};
  const json& traces = Get(trials, "traces");
  if (!traces.is_array() || traces.empty()) return figures;
  const double dt = Num(trials, "control_dt");
  // group the signals by what they measure
  std::vector<SignalGroup> groups{};
  size_t index = 0;
  const json& goals = Get(trials, "goals");
  if (goals.is_array()) {
    for (const json& g : goals) {
      const json& signals = Get(g, "signals");
      if (!signals.is_array()) continue;
      for (const json& s : signals) {
        const std::string kind = Str(s, "kind");
        const bool margin = kind != "upper" && kind != "lower";
        std::string key = margin ? Str(s, "text") : Str(s, "quantity");
        if (key.empty()) key = fmt::format("signal {} of {}", index + 1, Str(g, "name"));
        auto it = std::find_if(groups.begin(), groups.end(), [&](const SignalGroup& x) {
          return x.quantity == key && x.margin == margin;
        });
        if (it == groups.end()) {
          groups.push_back({key, Str(s, "unit"), margin});
          it = groups.end() - 1;
        }
        const double bound = Num(s, "bound");
        if (kind == "upper") it->upper = std::min(it->upper, bound);
        if (kind == "lower") it->lower = std::max(it->lower, bound);
        const std::string goal = Str(g, "name");
        if (std::find(it->goals.begin(), it->goals.end(), goal) == it->goals.end()) {
          it->goals.push_back(goal);
        }
        it->signals.push_back(index++);
      }
    }
  }
  std::vector<int> passing{}, failing{};
  for (const json& t : traces) (Bool(t, "success") ? passing : failing).push_back(Int(t, "trial"));
  const auto trial_series = [&](Plot* p, const std::function<void(const json&, Series*)>& fill) {
    bool labelled_pass = false, labelled_fail = false;
    for (const json& t : traces) {
      const bool ok = Bool(t, "success");
      Series s;
      s.colour = ok ? Colour::kBlue : Colour::kVermillion;
      s.style = ok ? Style::kLine : Style::kDashed;
      if (ok && !labelled_pass) {
        s.label = "passing trials (" + TrialList(passing) + ")";
        labelled_pass = true;
      } else if (!ok && !labelled_fail) {
        s.label = "failing trials (" + TrialList(failing) + ")";
        labelled_fail = true;
      }
      fill(t, &s);
      p->series.push_back(std::move(s));
    }
    // failing trials drawn last, over the passing ones
    std::stable_partition(p->series.begin(), p->series.end(),
                          [](const Series& s) { return s.colour == Colour::kBlue; });
  };
  for (const SignalGroup& g : groups) {
    Plot p;
    p.title = g.margin ? "Margin of " + g.quantity + " over time" : QuantityTitle(g.quantity);
    p.x.label = "time (s)";
    p.y.label =
        g.margin ? "margin (≥ 0 holds)" : g.quantity + (g.unit.empty() ? "" : " (" + g.unit + ")");
    std::string goals_text{};
    for (size_t i = 0; i < g.goals.size(); ++i) goals_text += (i ? ", " : "") + g.goals[i];
    if (g.margin) {
      p.bands.push_back(
          {0.0, std::numeric_limits<double>::infinity(), "holds (" + goals_text + ")"});
      p.lines.push_back({0.0, "0", false, Colour::kBlack});
    } else {
      std::string range{};
      if (std::isfinite(g.lower) && std::isfinite(g.upper)) {
        range = Number(g.lower) + " ≤ " + g.quantity + " ≤ " + Number(g.upper);
      } else if (std::isfinite(g.upper)) {
        range = g.quantity + " ≤ " + Number(g.upper);
      } else {
        range = g.quantity + " ≥ " + Number(g.lower);
      }
      p.bands.push_back({g.lower, g.upper, "allowed by " + goals_text + ": " + range});
      if (std::isfinite(g.lower))
        p.lines.push_back({g.lower, Number(g.lower), false, Colour::kGreen});
      if (std::isfinite(g.upper))
        p.lines.push_back({g.upper, Number(g.upper), false, Colour::kGreen});
    }
    const size_t signal = g.signals.front();
    trial_series(&p, [&](const json& t, Series* s) {
      const json& signals = Get(t, "signals");
      if (!signals.is_array() || signal >= signals.size()) return;
      s->y = NumArray(signals[signal]);
      for (size_t i = 0; i < s->y.size(); ++i) s->x.push_back(static_cast<double>(i) * dt);
    });
    figures.push_back(RenderPlot(p));
  }
  // paths in the plane
  const json& observables = Get(trials, "observables");
  for (const PathPlot& path : kPathPlots) {
    int position = -1, target = -1;
    if (observables.is_array()) {
      for (size_t i = 0; i < observables.size(); ++i) {
        const std::string name = Str(observables[i], "name");
        if (name == path.position && Int(observables[i], "dim") >= 2)
          position = static_cast<int>(i);
        if (name == path.target && Int(observables[i], "dim") >= 2) target = static_cast<int>(i);
      }
    }
    if (position < 0 || target < 0) continue;
    Plot p;
    p.title = path.title;
    p.x.label = fmt::format("x ({})", path.unit);
    p.y.label = fmt::format("y ({})", path.unit);
    p.equal_aspect = true;
    const auto component = [](const json& t, int obs, int k) {
      const json& o = Get(t, "observables");
      if (!o.is_array() || obs >= static_cast<int>(o.size()) || !o[obs].is_array() ||
          k >= static_cast<int>(o[obs].size())) {
        return std::vector<double>();
      }
      return NumArray(o[obs][k]);
    };
    trial_series(&p, [&](const json& t, Series* s) {
      s->x = component(t, position, 0);
      s->y = component(t, position, 1);
      const std::vector<double> tx = component(t, target, 0), ty = component(t, target, 1);
      if (!tx.empty() && !ty.empty()) {
        p.marks.push_back({tx[0], ty[0], "", s->colour, Mark::Shape::kCross});
      }
      if (!s->x.empty() && !s->y.empty()) {
        p.marks.push_back({s->x[0], s->y[0], "", Colour::kBlack, Mark::Shape::kCircle});
      }
    });
    p.note = "Crosses: each trial's target, in its trial's colour; circles: the starts.";
    figures.push_back(RenderPlot(p));
  }
  return figures;
}

}  // namespace

std::string EvaluationSection(const std::string& folder, int level) {
  const json eval = ReadJson(FilePath(folder, "eval.json"));
  if (eval.is_discarded()) {
    return Para("No evaluation in this folder (eval.json is missing or unreadable).", "note");
  }
  std::string out{};
  const double success = Num(eval, "success_rate");
  const std::string verdict = Str(eval, "verdict");
  out += KeyValues({
      {"success (every goal met)",
       Escape(Percent(success)) +
           (verdict.empty() ? "" : Badge(verdict, verdict == "good" ? "good" : "bad"))},
      {"good from", Escape(Percent(Num(eval, "good_threshold")))},
      {"trials", Count(Num(eval, "trials"))},
      {"seed of the initial states", Count(Num(eval, "seed"))},
      {"steps per trial, mean", Escape(Number(Num(eval, "mean_episode_steps")))},
      {"trials ended early by failure", Escape(Percent(Num(eval, "terminated_share")))},
      {"non-finite goal signal values", Count(Num(eval, "nonfinite_signals"))},
  });
  // per goal
  const json& goals = Get(eval, "goals");
  std::vector<std::string> figures{};
  if (goals.is_array() && !goals.empty()) {
    Table t;
    t.head = {"goal",
              "success",
              "robustness mean",
              "robustness worst",
              "worst trial",
              "violated trials",
              "mean time of violation (s)",
              "first to fail"};
    t.numeric = {false, true, true, true, true, true, true, true};
    BarChart bars;
    bars.title = "Success per goal";
    bars.y_label = "share of trials";
    bars.percent = true;
    bars.stacks.push_back({"", Colour::kBlue, {}});
    for (const json& g : goals) {
      t.rows.push_back({Escape(Str(g, "name")), Escape(Percent(Num(g, "success_rate"))),
                        Escape(Number(Num(g, "robustness_mean"))),
                        Escape(Number(Num(g, "robustness_min"))), Count(Num(g, "worst_trial")),
                        Count(Num(g, "violated_trials")),
                        Escape(Number(Num(g, "violation_time_mean"))),
                        Escape(Percent(Num(g, "first_failure_share")))});
      bars.categories.push_back(Str(g, "name"));
      bars.stacks[0].values.push_back(Num(g, "success_rate"));
      bars.notes.push_back(Percent(Num(g, "success_rate")));
      bars.colours.push_back(Colour::kBlue);
    }
    bars.categories.push_back("all goals");
    bars.stacks[0].values.push_back(success);
    bars.notes.push_back(Percent(success));
    bars.colours.push_back(Colour::kGreen);
    bars.lines.push_back({Num(eval, "good_threshold"), "good", false, Colour::kGrey});
    out += t.Html();
    figures.push_back(RenderBars(bars));
  }
  // robustness over the trials, from trials.json
  const json trials = ReadJson(FilePath(folder, "trials.json"));
  const json& outcomes = Get(trials, "outcomes");
  if (outcomes.is_array() && goals.is_array()) {
    for (size_t g = 0; g < goals.size(); ++g) {
      std::vector<double> values{};
      int64_t non_finite = 0;
      for (const json& o : outcomes) {
        const std::vector<double> r = NumArray(Get(o, "robustness"));
        if (g >= r.size()) continue;
        if (std::isfinite(r[g])) {
          values.push_back(r[g]);
        } else {
          ++non_finite;
        }
      }
      Plot p;
      p.title = "Robustness of " + Str(goals[g], "name") + " over the trials";
      p.x.label = "robustness (margin by which the goal held; < 0: violated)";
      p.y.label = "trials";
      if (!values.empty()) {
        double lo = std::min(0.0, *std::min_element(values.begin(), values.end()));
        double hi = std::max(0.0, *std::max_element(values.begin(), values.end()));
        if (hi - lo <= 0) hi = lo + 1.0;
        const int bins = 20;
        const double width = (hi - lo) / bins;
        std::vector<double> edges(bins + 1), below(bins, 0.0), above(bins, 0.0);
        for (int b = 0; b <= bins; ++b) edges[b] = lo + b * width;
        for (double v : values) {
          const int b = std::clamp(static_cast<int>((v - lo) / width), 0, bins - 1);
          (v < 0 ? below : above)[b] += 1.0;
        }
        p.series.push_back(
            {"violated (< 0)", edges, below, Colour::kVermillion, Style::kHistogram});
        p.series.push_back({"held (≥ 0)", edges, above, Colour::kBlue, Style::kHistogram});
        p.lines.push_back({0.0, "0", true, Colour::kBlack, false});
      }
      if (non_finite > 0) {
        p.note = fmt::format("{} trial(s) had robustness −∞ (a non-finite signal); not drawn.",
                             non_finite);
      }
      figures.push_back(RenderPlot(p));
    }
  }
  std::vector<std::string> trajectories = TrajectoryPlots(trials);
  out += Plots(figures);
  if (!trajectories.empty()) {
    out += Heading(level, "Trajectories of a few trials");
    out += Para(
        "Each goal's quantities over time against their bounds (shaded: allowed), for the "
        "trials whose traces the evaluation kept: passing trials solid blue, failing ones "
        "dashed orange-red.",
        "note");
    out += Plots(trajectories);
  } else if (trials.is_discarded()) {
    out += Para(
        "No trials.json here (an older run, or traces not kept): no robustness "
        "histograms or trajectories.",
        "note");
  }
  // metrics
  const json& metrics = Get(eval, "metric_details");
  if (metrics.is_array() && !metrics.empty()) {
    out += Heading(level, "Objective metrics");
    Table t;
    t.head = {"metric", "over trials", "value", "non-finite values left out"};
    t.numeric = {false, false, true, true};
    for (const json& m : metrics) {
      const std::string aggregate = Str(m, "aggregate");
      t.rows.push_back({"<code>" + Escape(Str(m, "name")) + "</code>",
                        Escape(aggregate == "max"   ? "largest of each trial, averaged"
                               : aggregate == "min" ? "smallest of each trial, averaged"
                                                    : "mean over every step"),
                        Escape(Number(Num(m, "value"))), Count(Num(m, "nonfinite"))});
    }
    out += t.Html();
  }
  return out;
}

}  // namespace rewardc::report
