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

// The component names of a summary, in the program's order when recorded.
std::vector<std::string> ComponentNames(const json& summary) {
  std::vector<std::string> names{};
  const json& list = Get(summary, "component_names");
  if (list.is_array()) {
    for (const json& n : list) names.push_back(n.is_string() ? n.get<std::string>() : "?");
    return names;
  }
  const json& means = Get(summary, "component_means");
  if (means.is_object()) {
    for (const auto& [name, v] : means.items()) names.push_back(name);
  }
  return names;
}

// ----- training ---------------------------------------------------------------

}  // namespace

std::string TrainingSection(const std::string& folder, int level) {
  std::string out{};
  const json summary = ReadJson(FilePath(folder, "summary.json"));
  const std::optional<Csv> curve = ReadCsv(FilePath(folder, "curve.csv"));
  if (summary.is_discarded() && !curve) {
    return Para("No training in this folder (summary.json and curve.csv are missing).", "note");
  }
  if (summary.is_discarded()) {
    out += Para("summary.json is missing or unreadable; the curve alone is shown.", "note");
  } else {
    const bool converged = Bool(summary, "converged");
    out += KeyValues({
        {"environment steps", Count(Num(summary, "total_steps"))},
        {"PPO iterations", Count(Num(summary, "iterations"))},
        {"episodes", Count(Num(summary, "episodes"))},
        {"converged",
         converged ? "at step " + Count(Num(summary, "converged_step")) : std::string("no")},
        {"episode reward, last part", Escape(Number(Num(summary, "mean_episode_reward")))},
        {"episode length, last part (steps)", Escape(Number(Num(summary, "mean_episode_length")))},
        {"wall time", Escape(Duration(Num(summary, "wall_time_seconds")))},
        {"steps per second", Count(Num(summary, "steps_per_second"))},
        {"non-finite rewards (replaced by 0)", Count(Num(summary, "nonfinite_rewards"))},
        {"skipped updates", Count(Num(summary, "skipped_updates"))},
    });
    const std::string message = Str(summary, "message");
    if (!message.empty()) out += Para(message, "note");
  }
  const std::vector<std::string> names = ComponentNames(summary);

  // plots from the curve
  std::vector<std::string> figures{};
  const json& checkpoints = Get(summary, "checkpoints");
  if (curve) {
    const std::vector<double> steps = curve->Numbers(curve->Column("step"));
    const std::vector<double> reward = curve->Numbers(curve->Column("episode_reward"));
    const std::vector<double> length = curve->Numbers(curve->Column("episode_length"));
    const size_t window = std::max<size_t>(1, steps.size() / 20);
    {
      Plot p;
      p.title = "Learning curve: episode reward";
      p.x.label = "environment steps";
      p.y.label = "reward per episode";
      if (window > 1) {
        p.series.push_back({"per iteration", steps, reward, Colour::kBlue, Style::kFaint});
        p.series.push_back({fmt::format("moving average ({} iterations)", window), steps,
                            Smooth(reward, window), Colour::kBlue, Style::kLine});
      } else {
        p.series.push_back({"per iteration", steps, reward, Colour::kBlue, Style::kLine});
      }
      if (Bool(summary, "converged")) {
        p.lines.push_back({Num(summary, "converged_step"), "converged", true, Colour::kBlack});
      }
      figures.push_back(RenderPlot(p));
    }
    // the quick evaluations: the summary's checkpoints, or the curve's column
    {
      Plot p;
      p.title = "Success rate of the quick evaluations";
      p.x.label = "environment steps";
      p.y = {"success (share of trials)", 0.0, 1.0, true};
      std::vector<double> xs{}, ys{};
      int trials = 0;
      if (checkpoints.is_array()) {
        for (const json& c : checkpoints) {
          if (!std::isfinite(Num(c, "success_rate"))) continue;
          xs.push_back(Num(c, "step"));
          ys.push_back(Num(c, "success_rate"));
          trials = std::max<int>(trials, static_cast<int>(Int(c, "eval_trials")));
        }
      }
      if (xs.empty() && curve->Column("success_rate") >= 0) {
        const std::vector<double> s = curve->Numbers(curve->Column("success_rate"));
        for (size_t i = 0; i < s.size(); ++i) {
          if (!std::isfinite(s[i]) || (!ys.empty() && ys.back() == s[i])) continue;
          xs.push_back(steps[i]);
          ys.push_back(s[i]);
        }
      }
      if (!xs.empty()) {
        p.series.push_back({trials > 0 ? fmt::format("{} trials each", trials) : "", xs, ys,
                            Colour::kGreen, Style::kLinePoints});
        p.lines.push_back({0.95, "good (95%)", false, Colour::kGrey});
        figures.push_back(RenderPlot(p));
      }
    }
    // components per episode (or per step on curves without them)
    {
      Plot p;
      bool per_episode = false;
      std::vector<int> columns{};
      for (size_t k = 0; k < names.size(); ++k) {
        const int c = curve->Column("per_episode:" + names[k]);
        per_episode = per_episode || c >= 0;
        columns.push_back(c);
      }
      if (!per_episode) {
        columns.clear();
        for (const std::string& n : names) columns.push_back(curve->Column(n));
      }
      p.title = per_episode ? "Reward components per episode" : "Reward components per step";
      p.x.label = "environment steps";
      p.y.label = per_episode ? "component summed over an episode" : "mean per step";
      for (size_t k = 0; k < names.size(); ++k) {
        if (columns[k] < 0) continue;
        p.series.push_back({names[k], steps, Smooth(curve->Numbers(columns[k]), window), Cycle(k),
                            k % 2 == 1 ? Style::kDashed : Style::kLine});
      }
      if (window > 1) p.note = fmt::format("Moving averages over {} iterations.", window);
      if (!p.series.empty()) figures.push_back(RenderPlot(p));
    }
    {
      Plot p;
      p.title = "Episode length";
      p.x.label = "environment steps";
      p.y.label = "steps per episode";
      p.y.min = 0.0;
      if (window > 1) {
        p.series.push_back(
            {"training, per iteration", steps, length, Colour::kOrange, Style::kFaint});
        p.series.push_back({"training, moving average", steps, Smooth(length, window),
                            Colour::kOrange, Style::kLine});
      } else {
        p.series.push_back({"training", steps, length, Colour::kOrange, Style::kLine});
      }
      std::vector<double> xs{}, ys{};
      if (checkpoints.is_array()) {
        for (const json& c : checkpoints) {
          if (!std::isfinite(Num(c, "eval_episode_steps"))) continue;
          xs.push_back(Num(c, "step"));
          ys.push_back(Num(c, "eval_episode_steps"));
        }
      }
      if (!xs.empty()) {
        p.series.push_back(
            {"quick evaluations (deterministic policy)", xs, ys, Colour::kBlue, Style::kPoints});
      }
      figures.push_back(RenderPlot(p));
    }
  } else {
    out += Para("curve.csv is missing: no learning curve.", "note");
  }
  out += Plots(figures);

  // the reward terms at the checkpoints
  if (checkpoints.is_array() && !checkpoints.empty()) {
    out += Heading(level, "Reward terms at the checkpoints");
    out += Para(
        "Each term's mean per episode over the episodes that ended since the checkpoint before; "
        "success and trial length from the quick evaluation at that step.",
        "note");
    Table t;
    t.head = {"step", "success", "trial length (test)", "episode length"};
    t.numeric = {true, true, true, true};
    for (const std::string& n : names) {
      t.head.push_back("<code>" + Escape(n) + "</code>");
      t.numeric.push_back(true);
    }
    for (const json& c : checkpoints) {
      std::vector<std::string> row = {
          Count(Num(c, "step")), Escape(Percent(Num(c, "success_rate"))),
          Escape(Number(Num(c, "eval_episode_steps"))), Escape(Number(Num(c, "episode_length")))};
      const std::vector<double> values = NumArray(Get(c, "components"));
      for (size_t k = 0; k < names.size(); ++k) {
        row.push_back(Escape(Number(k < values.size() ? values[k] : kNaN)));
      }
      t.rows.push_back(std::move(row));
    }
    const std::vector<double> finals = NumArray(Get(summary, "component_episode_means"));
    if (!finals.empty()) {
      double magnitude = 0.0;
      for (double f : finals) magnitude += std::isfinite(f) ? std::abs(f) : 0.0;
      std::vector<std::string> final_row = {"<b>final</b>", "", "", ""};
      std::vector<std::string> share_row = {"<b>share</b>", "", "", ""};
      for (size_t k = 0; k < names.size(); ++k) {
        const double f = k < finals.size() ? finals[k] : kNaN;
        final_row.push_back("<b>" + Escape(Number(f)) + "</b>");
        share_row.push_back(
            Escape(magnitude > 0 && std::isfinite(f) ? Percent(std::abs(f) / magnitude) : "–"));
      }
      t.rows.push_back(std::move(final_row));
      t.rows.push_back(std::move(share_row));
    }
    out += t.Html();
    std::vector<std::string> notes{};
    const json& list = Get(summary, "reward_notes");
    if (list.is_array()) {
      for (const json& n : list) {
        if (n.is_string()) notes.push_back(n.get<std::string>());
      }
    }
    out += Notes(notes);
  }
  return out;
}

}  // namespace rewardc::report
