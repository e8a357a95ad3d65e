#include "base/files.h"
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

// ----- tuning -----------------------------------------------------------------

}  // namespace

std::string TuningSection(const std::string& folder, int level) {
  const json tune = ReadJson(FilePath(folder, "tune.json"));
  if (tune.is_discarded()) return Para("No tuning here (tune.json is missing).", "note");
  std::string out{};
  const double untuned = Num(tune, "untuned_heldout_success_rate");
  const double tuned = Num(tune, "tuned_heldout_success_rate");
  out += KeyValues({
      {"algorithm", Escape(Str(tune, "algorithm"))},
      {"evaluations (trainings)", Count(Num(tune, "evaluations"))},
      {"best evaluation", Count(Num(tune, "incumbent"))},
      {"stopped because", Escape(Str(tune, "termination"))},
      {"held-out success, untuned", Escape(Percent(untuned))},
      {"held-out success, tuned", Escape(Percent(tuned))},
      {"steps per training", Count(Num(tune, "steps_per_training"))},
      {"trials per evaluation", Count(Num(tune, "trials"))},
      {"wall time", Escape(Duration(Num(tune, "wall_seconds")))},
  });
  const std::string message = Str(tune, "message");
  if (!message.empty()) out += Para(message, "note");
  const std::string objective = Str(tune, "objective");
  if (!objective.empty()) out += Para("Objective: " + objective + ".", "note");
  const json& params = Get(tune, "parameters");
  std::vector<std::string> names{};
  if (params.is_array() && !params.empty()) {
    Table t;
    t.head = {"parameter", "role", "at", "untuned", "tuned", "lower", "upper", "scale"};
    t.numeric = {false, false, true, true, true, true, true, false};
    for (const json& p : params) {
      names.push_back(Str(p, "name"));
      t.rows.push_back({"<code>" + Escape(Str(p, "name")) + "</code>", Escape(Str(p, "role")),
                        fmt::format("{}:{}", Int(p, "line"), Int(p, "column")),
                        Escape(Number(Num(p, "old"), 6)), Escape(Number(Num(p, "new"), 6)),
                        Escape(Number(Num(p, "lower"))), Escape(Number(Num(p, "upper"))),
                        Escape(Str(p, "scale"))});
    }
    out += t.Html();
  }
  std::vector<std::string> figures{};
  const std::optional<Csv> history = ReadCsv(FilePath(folder, "history.csv"));
  const int64_t incumbent = Int(tune, "incumbent", -1);
  if (history && history->header.size() >= 6) {
    const size_t num_params = history->header.size() - 6;
    const std::vector<double> number = history->Numbers(0);
    const std::vector<double> objective_v = history->Numbers(static_cast<int>(num_params) + 1);
    const std::vector<double> ok = history->Numbers(static_cast<int>(num_params) + 4);
    std::vector<double> good_x, good_y, failed_x, failed_y, best(number.size(), kNaN);
    double running = -std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < number.size(); ++i) {
      const bool failed = !(ok[i] > 0.5);
      (failed ? failed_x : good_x).push_back(number[i]);
      (failed ? failed_y : good_y).push_back(objective_v[i]);
      if (!failed && std::isfinite(objective_v[i])) running = std::max(running, objective_v[i]);
      best[i] = std::isfinite(running) ? running : kNaN;
    }
    Plot p;
    p.title = "Objective per evaluation";
    p.x.label = "evaluation (1: the untuned reward)";
    p.x.integer = true;
    p.y.label = "objective (≈ success rate)";
    p.series.push_back({"evaluation", good_x, good_y, Colour::kBlue, Style::kPoints});
    if (!failed_x.empty()) {
      p.series.push_back(
          {"failed evaluation", failed_x, failed_y, Colour::kVermillion, Style::kPoints});
    }
    p.series.push_back({"best so far (incumbent)", number, best, Colour::kOrange, Style::kStep});
    for (size_t i = 0; i < number.size(); ++i) {
      if (static_cast<int64_t>(number[i]) == incumbent) {
        p.marks.push_back({number[i], objective_v[i], "best", Colour::kOrange, Mark::Shape::kStar});
      }
    }
    figures.push_back(RenderPlot(p));
    for (size_t k = 0; k < num_params; ++k) {
      const std::vector<double> values = history->Numbers(static_cast<int>(k) + 1);
      Plot q;
      const std::string name = k < names.size() ? names[k] : history->header[k + 1];
      q.title = "Parameter " + name + " over the evaluations";
      q.x.label = "evaluation";
      q.x.integer = true;
      q.y.label = "value";
      q.series.push_back({"tried value", number, values, Colour::kPurple, Style::kLinePoints});
      if (params.is_array() && k < params.size()) {
        const double lower = Num(params[k], "lower"), upper = Num(params[k], "upper");
        if (std::isfinite(lower) && std::isfinite(upper))
          q.bands.push_back({lower, upper, "search range"});
        q.lines.push_back({Num(params[k], "old"), "untuned", false, Colour::kGrey});
      }
      for (size_t i = 0; i < number.size(); ++i) {
        if (static_cast<int64_t>(number[i]) == incumbent) {
          q.marks.push_back({number[i], values[i], "best", Colour::kOrange, Mark::Shape::kStar});
        }
      }
      figures.push_back(RenderPlot(q));
    }
  } else {
    out += Para("history.csv is missing or unreadable: no plots of the search.", "note");
  }
  if (std::isfinite(untuned) || std::isfinite(tuned)) {
    BarChart bars;
    bars.title = "Held-out success: untuned vs tuned";
    bars.y_label = "share of trials";
    bars.percent = true;
    bars.categories = {"untuned", "tuned"};
    bars.stacks.push_back({"", Colour::kGrey, {untuned, tuned}});
    bars.colours = {Colour::kGrey, Colour::kOrange};
    bars.notes = {std::isfinite(untuned) ? Percent(untuned) : "failed",
                  std::isfinite(tuned) ? Percent(tuned) : "failed"};
    figures.push_back(RenderBars(bars));
  }
  out += Plots(figures);
  if (const base::Expected<std::string> source = base::ReadFile(FilePath(folder, "tuned.py"))) {
    out +=
        "<details><summary>The tuned reward (tuned.py)</summary>\n" + Pre(*source) + "</details>\n";
  }
  (void)level;
  return out;
}

}  // namespace rewardc::report
