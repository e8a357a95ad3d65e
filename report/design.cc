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

// ----- reward source with its diagnostics ---------------------------------------

struct Diag {
  int number = 0;  // 1-based, as listed
  bool error = false;
  std::string code{}, message{};
  std::vector<std::string> notes{};
  int line = 0, column = 0, end_line = 0, end_column = 0;
};

// The byte offset where each code point of line starts, plus the end.
std::vector<size_t> CodePoints(const std::string& line) {
  std::vector<size_t> starts{};
  for (size_t i = 0; i < line.size();) {
    starts.push_back(i);
    const unsigned char c = static_cast<unsigned char>(line[i]);
    size_t n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 1;
    for (size_t k = 1; k < n; ++k) {
      if (i + k >= line.size() || (static_cast<unsigned char>(line[i + k]) & 0xC0) != 0x80) {
        n = 1;
        break;
      }
    }
    i += n;
  }
  starts.push_back(line.size());
  return starts;
}

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines{};
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      if (start < text.size()) lines.push_back(text.substr(start));
      break;
    }
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

// The reward's lines numbered as in the answer, each diagnostic underlined
// over the code points it covers, its number after its end.
std::string SourceWithDiagnostics(const std::string& code, int first_line,
                                  const std::vector<Diag>& diags) {
  std::vector<std::string> lines = SplitLines(code);
  if (lines.size() > 5000) lines.resize(5000);
  std::string out = "<pre class=\"src\">";
  for (size_t i = 0; i < lines.size(); ++i) {
    const int line_no = first_line + static_cast<int>(i);
    const std::vector<size_t> cps = CodePoints(lines[i]);
    const int length = static_cast<int>(cps.size()) - 1;  // code points
    // each diagnostic's [from, to) on this line, in 1-based columns; past the
    // end of the line means the line's end (shown as one marked space)
    struct Cover {
      int from, to;
      const Diag* diag;
    };
    std::vector<Cover> covers{};
    int width = length;
    for (const Diag& d : diags) {
      if (line_no < d.line || line_no > std::max(d.line, d.end_line)) continue;
      int from = line_no == d.line ? d.column : 1;
      int to = line_no == d.end_line ? d.end_column : length + 1;
      from = std::max(from, 1);
      if (to <= from) to = from + 1;
      width = std::max(width, to - 1);
      covers.push_back({from, to, &d});
    }
    std::set<int> cuts = {1, width + 1};
    for (const Cover& c : covers) {
      cuts.insert(c.from);
      cuts.insert(c.to);
    }
    std::string html = fmt::format("<span class=\"ln\">{}</span>", line_no);
    for (auto it = cuts.begin(); it != cuts.end() && std::next(it) != cuts.end(); ++it) {
      const int a = *it, b = *std::next(it);
      std::string text{};
      for (int col = a; col < b; ++col) {
        if (col <= length) {
          text += lines[i].substr(cps[col - 1], cps[col] - cps[col - 1]);
        } else {
          text += ' ';
        }
      }
      bool any = false, error = false;
      std::string title{};
      std::vector<int> ending{};
      for (const Cover& c : covers) {
        if (c.from <= a && b <= c.to) {
          any = true;
          error = error || c.diag->error;
          title += (title.empty() ? "" : "; ") + c.diag->code + ": " + c.diag->message;
          if (b == c.to && line_no == std::max(c.diag->line, c.diag->end_line)) {
            ending.push_back(c.diag->number);
          }
        }
      }
      if (!any) {
        html += Escape(text);
        continue;
      }
      html += "<span class=\"" + std::string(error ? "u-error" : "u-warning") + "\" title=\"" +
              Escape(title) + "\">" + Escape(text) + "</span>";
      for (int n : ending) html += fmt::format("<sup class=\"dn\">{}</sup>", n);
    }
    out += html + "\n";
  }
  return out + "</pre>\n";
}

std::vector<Diag> ReadDiagnostics(const json& j) {
  std::vector<Diag> out{};
  const json& list = Get(j, "diagnostics");
  if (!list.is_array()) return out;
  for (const json& d : list) {
    Diag x;
    x.number = static_cast<int>(out.size()) + 1;
    x.error = Str(d, "severity") == "error";
    x.code = Str(d, "code");
    x.message = Str(d, "message");
    const json& notes = Get(d, "notes");
    if (notes.is_array()) {
      for (const json& n : notes) {
        if (n.is_string()) x.notes.push_back(n.get<std::string>());
      }
    }
    x.line = static_cast<int>(Int(d, "line"));
    x.column = static_cast<int>(Int(d, "column"));
    x.end_line = static_cast<int>(Int(d, "end_line", x.line));
    x.end_column = static_cast<int>(Int(d, "end_column", x.column + 1));
    out.push_back(std::move(x));
  }
  return out;
}

std::string DiagnosticList(const std::vector<Diag>& diags, int first_line, int last_line) {
  if (diags.empty()) return "";
  std::string out = "<ol class=\"diags\">\n";
  for (const Diag& d : diags) {
    const bool shown = d.line >= first_line && d.line <= last_line;
    out += fmt::format("<li><span class=\"{}\">{}[{}]</span> line {}, column {}: {}",
                       d.error ? "error" : "warning", d.error ? "error" : "warning", Escape(d.code),
                       d.line, d.column, Escape(d.message));
    if (!shown) out += Escape(" (outside the code shown)");
    for (const std::string& n : d.notes) out += "<br>" + Escape(n);
    out += "</li>\n";
  }
  return out + "</ol>\n";
}

// The answer line that is reward.py's first: round.json says, older rounds
// are searched for it.
int RewardFirstLine(const json& round, const std::string& reward, const std::string& answer) {
  const int64_t recorded = Int(round, "reward_first_line", 0);
  if (recorded > 0) return static_cast<int>(recorded);
  const std::vector<std::string> code = SplitLines(reward);
  const std::vector<std::string> lines = SplitLines(answer);
  if (code.empty()) return 1;
  for (size_t i = 0; i < lines.size(); ++i) {
    std::string l = lines[i];
    while (!l.empty() && (l.back() == ' ' || l.back() == '\t' || l.back() == '\r')) l.pop_back();
    if (l == code[0]) return static_cast<int>(i) + 1;
  }
  return 1;
}

// ----- design sessions ----------------------------------------------------------

Colour KindColour(const std::string& kind) {
  if (kind == "initial") return Colour::kSky;
  if (kind == "repair") return Colour::kOrange;
  return Colour::kBlue;  // refine
}

// Trainings a round's candidate was judged by (design --train-seeds): 1
// for the sessions before that option and for one seed.
int64_t TrainSeeds(const json& r) { return std::max<int64_t>(1, Int(r, "train_seeds", 1)); }

// "success 95 %", or with several training seeds "success 95 % mean, 80 %
// worst of 3 seeds".
std::string SuccessText(const json& r) {
  if (TrainSeeds(r) <= 1) return "success " + Percent(Num(r, "success_rate"));
  return fmt::format("success {} mean, {} worst of {} seeds", Percent(Num(r, "success_rate")),
                     Percent(Num(r, "worst_success_rate")), TrainSeeds(r));
}

// seeds.json: each training seed's success, robustness and verdict (or error).
std::string SeedsSection(const json& seeds) {
  std::string out = Heading(3, "Training seeds");
  out += Para(fmt::format("The candidate is ranked by its mean success over the seeds ({}); the "
                          "worst seed is shown beside it.",
                          Escape(Percent(Num(seeds, "mean_success_rate")))),
              "sub");
  Table t;
  t.head = {"seed", "folder", "success", "robustness", "verdict"};
  t.numeric = {true, false, true, true, false};
  for (const json& s : Get(seeds, "seeds")) {
    const bool failed = !Str(s, "error").empty();
    t.rows.push_back({Count(Num(s, "seed")),
                      Str(s, "folder").empty() ? "this folder" : Escape(Str(s, "folder")),
                      failed ? "failed" : Escape(Percent(Num(s, "success_rate"))),
                      failed ? "–" : Escape(Number(Num(s, "robustness"))),
                      failed ? Escape(Str(s, "error")) : Escape(Str(s, "verdict"))});
  }
  t.rows.push_back({"mean", "", Escape(Percent(Num(seeds, "mean_success_rate"))),
                    Escape(Number(Num(seeds, "mean_robustness"))), ""});
  t.rows.push_back({"worst", "", Escape(Percent(Num(seeds, "worst_success_rate"))), "", ""});
  return out + t.Html();
}

std::string RoundSection(const std::string& dir, const json& r, bool best) {
  const std::string folder_name = Str(r, "folder");
  const std::string folder = (fs::path(dir) / folder_name).string();
  const int64_t number = Int(r, "round");
  const std::string kind = Str(r, "kind");
  std::string out = fmt::format("<section class=\"round\" id=\"round-{}\">\n", number);
  std::string badges{};
  if (Bool(r, "evaluated")) {
    const std::string verdict = Str(r, "verdict");
    badges += Badge(SuccessText(r), verdict == "good" ? "good" : "bad");
  } else if (!Bool(r, "compiled")) {
    badges += Badge("did not compile", "bad");
  }
  if (best) badges += (badges.empty() ? "" : " ") + Badge("best", "best");
  out += Heading(2,
                 fmt::format("Round {}: {} (iteration {}, candidate {})", number, kind,
                             Int(r, "iteration"), Int(r, "candidate")),
                 "", badges);
  out += Para(Str(r, "message") + " — folder " + folder_name, "sub");
  const json round_json = ReadJson((fs::path(folder) / "round.json").string());
  const base::Expected<std::string> reward =
      base::ReadFile((fs::path(folder) / "reward.py").string());
  const base::Expected<std::string> answer =
      base::ReadFile((fs::path(folder) / "answer.txt").string());
  const std::vector<Diag> diags =
      ReadDiagnostics(ReadJson((fs::path(folder) / "diagnostics.json").string()));
  out += Heading(3, "Reward");
  if (reward && !reward->empty()) {
    const int first = RewardFirstLine(round_json, *reward, answer.value_or(""));
    const int last = first + static_cast<int>(SplitLines(*reward).size()) - 1;
    out += SourceWithDiagnostics(*reward, first, diags);
    out += DiagnosticList(diags, first, last);
  } else {
    out += Para("No reward code in this round's answer.", "note");
    out += DiagnosticList(diags, 0, -1);
  }
  if (answer) {
    out += "<details><summary>The model's whole answer (answer.txt)</summary>\n" + Pre(*answer) +
           "</details>\n";
  }
  if (const base::Expected<std::string> feedback =
          base::ReadFile((fs::path(folder) / "feedback.txt").string())) {
    out += Heading(3, "Feedback given to the model");
    out += Pre(*feedback, "fb");
  }
  const json seeds = ReadJson((fs::path(folder) / "seeds.json").string());
  if (Get(seeds, "seeds").is_array()) out += SeedsSection(seeds);
  if (Bool(r, "compiled")) {
    out += Heading(3, "Training");
    out += TrainingSection(folder, 4);
    out += Heading(3, "Evaluation");
    out += EvaluationSection(folder, 4);
    if (fs::exists(fs::path(folder) / "tune.json")) {
      out += Heading(3, "Tuning");
      out += TuningSection(folder, 4);
    }
  }
  return out + "</section>\n";
}

}  // namespace

std::string DesignBody(const std::string& dir) {
  const json session = ReadJson(FilePath(dir, "session.json"));
  const json result = ReadJson(FilePath(dir, "result.json"));
  std::string out{};
  const std::string task =
      Str(session, "task_id").empty() ? Str(session, "task") : Str(session, "task_id");
  out += Heading(1, "Design session: " + task);
  const std::string model = Str(session, "llm_description").empty()
                                ? Str(session, "llm")
                                : Str(session, "llm_description");
  out += Para("Folder " + FolderName(dir) + " · model: " + model, "sub");
  const json& rounds = Get(result, "rounds");
  if (!rounds.is_array() || rounds.empty()) {
    out += Para("No round has finished yet (result.json is missing or lists no rounds).", "note");
    return out;
  }
  const int64_t best = Int(result, "best_round", -1);
  // design --train-seeds: success columns are means over seeds, with the worst beside them
  int64_t seed_count = 1;
  for (const json& r : rounds) seed_count = std::max(seed_count, TrainSeeds(r));
  const bool several = seed_count > 1;
  // overview
  double prompt_tokens = 0, completion_tokens = 0;
  std::vector<json> timings{};
  for (const json& r : rounds) {
    timings.push_back(ReadJson((fs::path(dir) / Str(r, "folder") / "timings.json").string()));
    prompt_tokens += Num(Get(r, "tokens"), "prompt");
    completion_tokens += Num(Get(r, "tokens"), "completion");
  }
  const std::string stop = Str(result, "stop_reason");
  std::vector<std::pair<std::string, std::string>> overview = {
      {"stopped because", Escape(stop == "good"             ? "a reward reached the good threshold"
                                 : stop == "max_iterations" ? "the refinement iterations ran out"
                                 : stop == "error"          ? "of an error"
                                                            : stop)},
      {"best round",
       best >= 0 ? fmt::format("<a href=\"#round-{}\">round {}</a>, success {}", best, best,
                               Escape(Percent(Num(result, "best_success_rate")))) +
                       (several && Get(result, "best_worst_success_rate").is_number()
                            ? fmt::format(" mean, {} worst of {} training seeds",
                                          Escape(Percent(Num(result, "best_worst_success_rate"))),
                                          seed_count)
                            : std::string())
                 : std::string("none (no reward compiled and was evaluated)")},
      {"rounds", Count(static_cast<double>(rounds.size()))},
      {"tokens (prompt + completion)", Count(prompt_tokens) + " + " + Count(completion_tokens)},
      {"refinement iterations, samples, repairs",
       fmt::format("{}, {}, {}", Int(session, "iterations"), Int(session, "samples"),
                   Int(session, "repairs"))},
      {"training steps per reward",
       Int(session, "steps") > 0 ? Count(Num(session, "steps")) : std::string("the task's")},
      {"evaluation trials", Count(Num(session, "eval_trials"))},
  };
  if (several && !Str(result, "ranked_by").empty())
    overview.push_back({"candidates ranked by", Escape(Str(result, "ranked_by"))});
  out += KeyValues(overview);
  const std::string error = Str(result, "error");
  if (!error.empty()) out += Para("The session stopped with an error: " + error, "note");

  // per round: table and plots
  Table t;
  t.head = {"round",    "kind",         "iteration",  "candidate",     "errors",
            "warnings", "success",      "robustness", "prompt tokens", "completion tokens",
            "time",     "what happened"};
  t.numeric = {true, false, true, true, true, true, true, true, true, true, true, false};
  if (several) {
    t.head[6] = "mean success";
    t.head.insert(t.head.begin() + 7, "worst seed");
    t.numeric.insert(t.numeric.begin() + 7, true);
  }
  BarChart success;
  success.title = "Success rate per round";
  success.x_label = "round";
  success.y_label = "share of trials meeting every goal";
  if (several) {
    success.title = fmt::format("Mean success rate over {} training seeds per round", seed_count);
    success.y_label = "share of trials meeting every goal, mean over seeds";
  }
  success.percent = true;
  success.stacks.push_back({"", Colour::kBlue, {}});
  BarChart tokens;
  tokens.title = "Tokens per round";
  tokens.x_label = "round";
  tokens.y_label = "tokens";
  tokens.stacks = {{"prompt", Colour::kSky, {}}, {"completion", Colour::kBlue, {}}};
  BarChart times;
  times.title = "Time per round";
  times.x_label = "round";
  times.y_label = "seconds";
  times.stacks = {{"model", Colour::kPurple, {}},
                  {"compile", Colour::kBlack, {}},
                  {"training", Colour::kOrange, {}},
                  {"evaluation", Colour::kGreen, {}}};
  std::vector<double> robust_x, robust_y;  // the evaluated rounds' mean robustness
  std::set<std::string> kinds;
  std::string toc = "<nav class=\"toc\">Rounds:";
  for (size_t i = 0; i < rounds.size(); ++i) {
    const json& r = rounds[i];
    const int64_t number = Int(r, "round");
    const std::string kind = Str(r, "kind");
    kinds.insert(kind);
    const bool evaluated = Bool(r, "evaluated");
    const json& tm = timings[i];
    const double total = Num(tm, "llm_seconds") + Num(tm, "compile_seconds") +
                         Num(tm, "train_seconds") + Num(tm, "eval_seconds");
    std::vector<std::string> row = {fmt::format("<a href=\"#round-{}\">{}</a>{}", number, number,
                                                number == best ? Badge("best", "best") : ""),
                                    Escape(kind),
                                    Count(Num(r, "iteration")),
                                    Count(Num(r, "candidate")),
                                    Count(Num(r, "errors")),
                                    Count(Num(r, "warnings")),
                                    evaluated ? Escape(Percent(Num(r, "success_rate"))) : "–",
                                    evaluated ? Escape(Number(Num(r, "robustness"))) : "–",
                                    Count(Num(Get(r, "tokens"), "prompt")),
                                    Count(Num(Get(r, "tokens"), "completion")),
                                    Escape(Duration(total)),
                                    Escape(Str(r, "message"))};
    if (several) {
      // a round of one seed among seeded ones (an older resumed session): its one figure
      row.insert(row.begin() + 7, !evaluated ? "–"
                                  : TrainSeeds(r) > 1
                                      ? Escape(Percent(Num(r, "worst_success_rate")))
                                      : Escape(Percent(Num(r, "success_rate"))));
    }
    t.rows.push_back(std::move(row));
    const std::string label = std::to_string(number);
    success.categories.push_back(label);
    success.stacks[0].values.push_back(evaluated ? Num(r, "success_rate") : kNaN);
    success.colours.push_back(KindColour(kind));
    success.highlight.push_back(number == best);
    // every bar's rate while they fit, else the best one's only
    const std::string rate = rounds.size() <= 12 ? Percent(Num(r, "success_rate")) : "";
    success.notes.push_back(!evaluated       ? (Bool(r, "compiled") ? "?" : "×")
                            : number == best ? "best " + Percent(Num(r, "success_rate"))
                                             : rate);
    if (evaluated) {
      robust_x.push_back(static_cast<double>(number));
      robust_y.push_back(Num(r, "robustness"));
    }
    tokens.categories.push_back(label);
    tokens.stacks[0].values.push_back(Num(Get(r, "tokens"), "prompt"));
    tokens.stacks[1].values.push_back(Num(Get(r, "tokens"), "completion"));
    times.categories.push_back(label);
    times.stacks[0].values.push_back(Num(tm, "llm_seconds"));
    times.stacks[1].values.push_back(Num(tm, "compile_seconds"));
    times.stacks[2].values.push_back(Num(tm, "train_seconds"));
    times.stacks[3].values.push_back(Num(tm, "eval_seconds"));
    toc += fmt::format(" <a href=\"#round-{}\">{} {}</a>", number, number, Escape(kind));
  }
  toc += "</nav>\n";
  for (const char* kind : {"initial", "repair", "refine"}) {
    if (kinds.count(kind)) success.legend_extra.push_back({kind, KindColour(kind)});
  }
  success.lines.push_back({0.95, "good (95%)", false, Colour::kGrey});
  success.note =
      "× did not compile; the best round is outlined. Between equal success rates the mean "
      "robustness decides.";
  out += Heading(2, "Rounds", "rounds");
  out += toc;
  Plot robustness;
  robustness.title = "Mean goal robustness per round";
  robustness.x = {"round", 0.5, static_cast<double>(rounds.size()) + 0.5, false, true};
  robustness.y.label = "mean robustness of the goals";
  robustness.series.push_back(
      {"evaluated round", robust_x, robust_y, Colour::kBlue, Style::kPoints});
  robustness.lines.push_back({0.0, "0", false, Colour::kBlack});
  for (size_t i = 0; i < robust_x.size(); ++i) {
    if (static_cast<int64_t>(robust_x[i]) == best) {
      robustness.marks.push_back(
          {robust_x[i], robust_y[i], "best", Colour::kOrange, Mark::Shape::kStar});
    }
  }
  out +=
      Plots({RenderBars(success), RenderPlot(robustness), RenderBars(tokens), RenderBars(times)});
  out += t.Html();
  for (const json& r : rounds) out += RoundSection(dir, r, Int(r, "round") == best);
  return out;
}

}  // namespace rewardc::report
