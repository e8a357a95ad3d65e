// The HTML report: its structure for every kind of folder (golden outlines of
// the fixture folders in tests/report/data), determinism, self-containment,
// and that nothing from the files can become markup.
#include "report/report.h"
#include "base/files.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "report/data.h"
#include "report/html.h"
#include "report/plot.h"

namespace rewardc::report {
namespace {

namespace fs = std::filesystem;

fs::path DataDir() { return fs::path(REWARDC_SOURCE_DIR) / "tests/report/data"; }
fs::path GoldenDir() { return fs::path(REWARDC_SOURCE_DIR) / "tests/report/golden"; }

// A fresh folder of this test process.
fs::path Scratch(const std::string& name) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("report_tests_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A copy of a fixture folder, to change files in.
fs::path CopyFixture(const std::string& kind, const std::string& where) {
  const fs::path dir = Scratch(where) / kind;
  fs::copy(DataDir() / kind, dir, fs::copy_options::recursive);
  return dir;
}

std::string Render(const fs::path& dir) {
  const base::Expected<std::string> html = RenderReport(dir.string());
  EXPECT_TRUE(html) << dir << ": " << html.error();
  return html.value_or("");
}

std::string ReadAll(const fs::path& path) { return base::ReadFile(path.string()).value_or(""); }

void WriteAll(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string StripTags(const std::string& html) {
  static const std::regex kTag("<[^>]*>");
  return std::regex_replace(html, kTag, "");
}

// The page's outline: headings, figure titles, table headers and section ids.
std::string Outline(const std::string& html) {
  static const std::regex kItem(
      R"re(<(h[1-4])[^>]*>(.*?)</h[1-4]>|<figcaption>(.*?)</figcaption>|<thead><tr>(.*?)</tr></thead>|<section class="round" id="([^"]*)">)re");
  std::string out;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), kItem);
       it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    if (m[1].matched) {
      out += m[1].str() + " " + StripTags(m[2].str()) + "\n";
    } else if (m[3].matched) {
      out += "figure " + m[3].str() + "\n";
    } else if (m[4].matched) {
      static const std::regex kCell("<th[^>]*>(.*?)</th>");
      std::string cells;
      const std::string row = m[4].str();
      for (auto c = std::sregex_iterator(row.begin(), row.end(), kCell);
           c != std::sregex_iterator(); ++c) {
        cells += (cells.empty() ? "" : " | ") + StripTags((*c)[1].str());
      }
      out += "table " + cells + "\n";
    } else {
      out += "section " + m[5].str() + "\n";
    }
  }
  return out;
}

// REWARDC_UPDATE_GOLDEN=1 rewrites the golden file from the output.
void ExpectGolden(const std::string& name, const std::string& text) {
  const fs::path path = GoldenDir() / name;
  if (const char* update = std::getenv("REWARDC_UPDATE_GOLDEN"); update && *update == '1') {
    fs::create_directories(GoldenDir());
    WriteAll(path, text);
  }
  ASSERT_TRUE(fs::exists(path)) << path << " is missing (REWARDC_UPDATE_GOLDEN=1 writes it)";
  EXPECT_EQ(text, ReadAll(path)) << "differs from " << path;
}

// Every element closed in order (void and self-closed ones aside).
void ExpectWellFormed(const std::string& html) {
  static const std::regex kTag(R"(<(/?)([a-zA-Z][a-zA-Z0-9]*)\b[^>]*?(/?)>)");
  std::vector<std::string> open;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), kTag); it != std::sregex_iterator();
       ++it) {
    const std::smatch& m = *it;
    const std::string name = m[2].str();
    if (m[3].str() == "/" || name == "meta" || name == "br") continue;  // self-closed, void
    if (m[1].str().empty()) {
      open.push_back(name);
    } else {
      ASSERT_FALSE(open.empty()) << "</" << name << "> closes nothing";
      ASSERT_EQ(open.back(), name) << "</" << name << "> closes <" << open.back() << ">";
      open.pop_back();
    }
  }
  EXPECT_TRUE(open.empty()) << open.size() << " elements left open, the last <" << open.back()
                            << ">";
}

// Nothing that a browser would fetch, run or follow out of the page: no
// element that loads or runs anything, no event attribute, no source or
// style reference, links only to ids of the page. With `no_urls`, also no
// URL anywhere, text included (the fixture folders hold none).
void ExpectSelfContained(const std::string& html, bool no_urls = true) {
  static const std::regex kTag(R"re(<([a-zA-Z][a-zA-Z0-9]*)\b([^>]*)>)re");
  static const std::regex kAttribute(R"re(([a-zA-Z][a-zA-Z0-9:_-]*)="([^"]*)")re");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), kTag); it != std::sregex_iterator();
       ++it) {
    const std::string name = (*it)[1].str();
    for (const char* bad : {"script", "link", "img", "image", "iframe", "object", "embed", "use",
                            "foreignObject", "base", "form", "audio", "video", "source"}) {
      EXPECT_NE(name, bad) << "a <" << name << "> element";
    }
    const std::string attrs = (*it)[2].str();
    for (auto a = std::sregex_iterator(attrs.begin(), attrs.end(), kAttribute);
         a != std::sregex_iterator(); ++a) {
      const std::string key = (*a)[1].str(), value = (*a)[2].str();
      EXPECT_FALSE(key.size() > 2 && key.rfind("on", 0) == 0) << "an event attribute " << key;
      EXPECT_NE(key, "src");
      EXPECT_NE(key, "style");
      EXPECT_EQ(key.find("href") != std::string::npos && key != "href", false) << key;
      if (key == "href") {
        ASSERT_FALSE(value.empty());
        EXPECT_EQ(value[0], '#') << value;
        EXPECT_NE(html.find("id=\"" + value.substr(1) + "\""), std::string::npos) << value;
      }
    }
    // nothing but key="value" pairs: anything else would be a sign of broken escaping
    const std::string rest = std::regex_replace(attrs, kAttribute, "");
    EXPECT_TRUE(std::regex_match(rest, std::regex(R"re(\s*/?)re"))) << "<" << name << attrs << ">";
  }
  const size_t style = html.find("<style>");
  if (style != std::string::npos) {
    const std::string css = html.substr(style, html.find("</style>") - style);
    EXPECT_EQ(css.find("url("), std::string::npos);
    EXPECT_EQ(css.find("@import"), std::string::npos);
  }
  if (no_urls) {
    for (const char* url : {"http:", "https:", "file:", "ftp:", "data:", "javascript:", "//"}) {
      EXPECT_EQ(html.find(url), std::string::npos) << "found `" << url << "`";
    }
  }
}

class FixtureTest : public ::testing::TestWithParam<const char*> {};

TEST_P(FixtureTest, OutlineMatchesItsGoldenFile) {
  const std::string html = Render(DataDir() / GetParam());
  ExpectGolden(std::string(GetParam()) + ".outline", Outline(html));
}

TEST_P(FixtureTest, SameFolderSameBytesWherever) {
  const std::string a = Render(DataDir() / GetParam());
  EXPECT_EQ(a, Render(DataDir() / GetParam()));
  // a copy elsewhere, under the same name
  EXPECT_EQ(a, Render(CopyFixture(GetParam(), std::string("copy_") + GetParam())));
}

TEST_P(FixtureTest, SelfContainedAndWellFormed) {
  const std::string html = Render(DataDir() / GetParam());
  ExpectSelfContained(html);
  ExpectWellFormed(html);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("<meta name=\"viewport\""), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Kinds, FixtureTest, ::testing::Values("design", "train", "tune", "eval"));

// The sections the issue asks for, by kind, whatever the golden files say.
TEST(ReportTest, EveryKindHasItsSections) {
  const auto has = [](const std::string& html, const std::vector<std::string>& parts) {
    for (const std::string& p : parts) EXPECT_NE(html.find(p), std::string::npos) << p;
  };
  has(Render(DataDir() / "design"),
      {"Success rate per round", "Tokens per round", "Time per round", "id=\"round-1\"",
       "id=\"round-3\"", "<h3>Reward</h3>", "<h3>Feedback given to the model</h3>",
       "<h3>Training</h3>", "<h3>Evaluation</h3>", "<h3>Tuning</h3>", "class=\"u-error\"",
       "class=\"u-warning\"", "<span class=\"badge best\">best</span>"});
  const std::vector<std::string> training = {
      "Learning curve: episode reward", "Success rate of the quick evaluations",
      "Reward components per episode", "Episode length", "Reward terms at the checkpoints"};
  const std::vector<std::string> evaluation = {"Success per goal",
                                               "Robustness of Goal 1 over the trials",
                                               "Robustness of Goal 2 over the trials",
                                               "Distance to the target over time",
                                               "Height over time",
                                               "x–y path and target of each trial",
                                               "Objective metrics"};
  const std::string train = Render(DataDir() / "train");
  has(train, training);
  has(train, evaluation);
  has(Render(DataDir() / "eval"), evaluation);
  has(Render(DataDir() / "tune"),
      {"Objective per evaluation", "Parameter weight@13:23 over the evaluations",
       "Held-out success: untuned vs tuned", "The tuned reward (tuned.py)"});
}

TEST(ReportTest, DiagnosticsAreUnderlinedWhereTheyPoint) {
  const std::string html = Render(DataDir() / "design");
  // round 1's error: the unknown name `copter_linvel` at answer line 18, column 43
  EXPECT_NE(html.find("<span class=\"ln\">18</span>    speed_penalty = 0.05 * np.linalg.norm("
                      "<span class=\"u-error\" title=\"E0101: unknown name `copter_linvel`\">"
                      "copter_linvel</span><sup class=\"dn\">4</sup>)"),
            std::string::npos);
}

TEST(ReportTest, NamesAndTextsFromTheFilesStayText) {
  const std::vector<std::string> hostile = {
      "</svg><script>alert(1)</script>", "\"><img src=x onerror=alert(1)>",
      "x' onmouseover='alert(1)", "<!-- ]]> </pre></code></td>"};
  // a training whose components are named so, with a matching curve
  const fs::path train = CopyFixture("train", "hostile");
  nlohmann::json summary = ReadJson((train / "summary.json").string());
  const size_t n = summary["component_names"].size();
  ASSERT_EQ(n, 4u);
  nlohmann::json means = nlohmann::json::object();
  for (size_t i = 0; i < n; ++i) {
    summary["component_names"][i] = hostile[i];
    means[hostile[i]] = 1.0;
  }
  summary["component_means"] = means;
  summary["reward_notes"] = {"`" + hostile[0] + "` dominates"};
  summary["message"] = hostile[1];
  WriteAll(train / "summary.json", summary.dump());
  Csv curve = *ReadCsv((train / "curve.csv").string());
  std::string csv;
  for (size_t i = 0; i < curve.header.size(); ++i) {
    std::string name = curve.header[i];
    for (size_t k = 0; k < n; ++k) {
      const std::string old_name =
          ReadJson((DataDir() / "train/summary.json").string())["component_names"][k]
              .get<std::string>();
      if (name == old_name) name = hostile[k];
      if (name == "per_episode:" + old_name) name = "per_episode:" + hostile[k];
    }
    std::string quoted = "\"";
    for (char c : name) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
    csv += (i ? "," : "") + quoted + "\"";
  }
  csv += "\n";
  for (const auto& row : curve.rows) {
    for (size_t i = 0; i < row.size(); ++i) csv += (i ? "," : "") + row[i];
    csv += "\n";
  }
  WriteAll(train / "curve.csv", csv);
  WriteAll(train / "reward.py", "def f():\n    return 1  # " + hostile[0] + hostile[3] + "\n");
  nlohmann::json eval = ReadJson((train / "eval.json").string());
  eval["goals"][0]["name"] = hostile[0];
  eval["metric_details"][0]["name"] = hostile[1];
  WriteAll(train / "eval.json", eval.dump());
  nlohmann::json trials = ReadJson((train / "trials.json").string());
  trials["goals"][1]["signals"][0]["quantity"] = hostile[2];
  trials["goals"][1]["signals"][0]["unit"] = hostile[0];
  WriteAll(train / "trials.json", trials.dump());
  WriteAll(train / "feedback.txt", hostile[3] + hostile[0]);

  const std::string html = Render(train);
  ExpectSelfContained(html, false);
  ExpectWellFormed(html);
  // each name is on the page, as text
  EXPECT_NE(html.find("&lt;/svg&gt;&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(html.find("&quot;&gt;&lt;img src=x onerror=alert(1)&gt;"), std::string::npos);
  EXPECT_NE(html.find("x&#39; onmouseover=&#39;alert(1)"), std::string::npos);
  EXPECT_NE(html.find("&lt;!-- ]]&gt; &lt;/pre&gt;"), std::string::npos);
  EXPECT_EQ(html.find("<!--"), std::string::npos);
  // the components' columns were found under their hostile names
  EXPECT_NE(StripTags(html).find("&lt;/svg&gt;&lt;script&gt;alert(1)&lt;/script&gt;"),
            std::string::npos);
}

TEST(ReportTest, HostileAnswerAndDiagnosticsInADesignSession) {
  const fs::path dir = CopyFixture("design", "hostile_design");
  const fs::path round = dir / "round-001-initial";
  WriteAll(round / "reward.py", "x = '</pre><script>alert(1)</script>'\n\xff\xfe bad bytes \x01\n");
  WriteAll(round / "answer.txt", "<script>alert(2)</script>\n```python\nx\n```\n");
  nlohmann::json diags = ReadJson((round / "diagnostics.json").string());
  diags["diagnostics"][0]["message"] = "<b onclick=alert(3)>";
  diags["diagnostics"][0]["notes"] = {"</li></ol><script>"};
  diags["diagnostics"][0]["line"] = 1;
  diags["diagnostics"][0]["column"] = 5;
  diags["diagnostics"][0]["end_line"] = 1;
  diags["diagnostics"][0]["end_column"] = 200;  // past the end of the line
  WriteAll(round / "diagnostics.json", diags.dump());
  nlohmann::json r = ReadJson((round / "round.json").string());
  r["reward_first_line"] = 1;
  WriteAll(round / "round.json", r.dump());
  nlohmann::json result = ReadJson((dir / "result.json").string());
  result["rounds"][0]["message"] = "<svg onload=alert(4)>";
  result["rounds"][0]["kind"] = "</td></tr></table>";
  WriteAll(dir / "result.json", result.dump());
  const std::string html = Render(dir);
  ExpectSelfContained(html, false);
  ExpectWellFormed(html);
  EXPECT_NE(html.find("&lt;/pre&gt;&lt;script&gt;"), std::string::npos);
  EXPECT_NE(html.find("&lt;b onclick=alert(3)&gt;"), std::string::npos);
  EXPECT_NE(html.find("\xEF\xBF\xBD\xEF\xBF\xBD bad bytes \xEF\xBF\xBD"), std::string::npos);
}

// design --train-seeds S: the rounds table, the overview and each round say
// the mean and the worst success over seeds, and seeds.json is a table; a
// one-seed session has none of it.
TEST(ReportTest, TrainingSeedsShowMeanAndWorstSuccess) {
  const std::string plain = StripTags(Render(DataDir() / "design"));
  EXPECT_EQ(plain.find("worst seed"), std::string::npos);
  EXPECT_EQ(plain.find("mean success"), std::string::npos);
  EXPECT_EQ(plain.find("Training seeds"), std::string::npos);

  const fs::path dir = CopyFixture("design", "train_seeds");
  nlohmann::json result = ReadJson((dir / "result.json").string());
  for (int i : {1, 2}) {
    nlohmann::json& r = result["rounds"][i];
    r["train_seeds"] = 3;
    r["success_rate"] = i == 1 ? 0.5 : 0.8;
    r["worst_success_rate"] = i == 1 ? 0.2 : 0.6;
    r["seed_success_rates"] =
        i == 1 ? nlohmann::json{0.2, 0.5, 0.8} : nlohmann::json{0.6, 0.9, 0.9};
  }
  result["best_round"] = 3;
  result["best_success_rate"] = 0.8;
  result["best_worst_success_rate"] = 0.6;
  result["ranked_by"] = "mean success rate over 3 training seeds, then mean robustness";
  WriteAll(dir / "result.json", result.dump());
  const nlohmann::json seeds = {
      {"ranked_by", "mean_success_rate"},
      {"seeds",
       {{{"seed", 1}, {"success_rate", 0.6}, {"robustness", 0.1}, {"verdict", "bad"}},
        {{"seed", 2},
         {"folder", "seed-2"},
         {"success_rate", 0.9},
         {"robustness", 0.2},
         {"verdict", "bad"}},
        {{"seed", 3},
         {"folder", "seed-3"},
         {"success_rate", 0.0},
         {"error", "training diverged: <non-finite> loss"}}}},
      {"mean_success_rate", 0.5},
      {"worst_success_rate", 0.0},
      {"mean_robustness", 0.15},
      {"all_good", false}};
  WriteAll(dir / "round-003-refine" / "seeds.json", seeds.dump());
  const std::string html = Render(dir);
  ExpectSelfContained(html, false);
  ExpectWellFormed(html);
  const std::string outline = Outline(html);
  EXPECT_NE(outline.find("mean success | worst seed"), std::string::npos) << outline;
  EXPECT_NE(outline.find("figure Mean success rate over 3 training seeds per round"),
            std::string::npos)
      << outline;
  EXPECT_NE(outline.find("h3 Training seeds"), std::string::npos) << outline;
  EXPECT_NE(outline.find("table seed | folder | success | robustness | verdict"), std::string::npos)
      << outline;
  const std::string text = StripTags(html);
  EXPECT_NE(text.find("success 80% mean, 60% worst of 3 seeds"), std::string::npos) << text;
  EXPECT_NE(text.find("success 50% mean, 20% worst of 3 seeds"), std::string::npos);
  EXPECT_NE(text.find("round 3, success 80% mean, 60% worst of 3 training seeds"),
            std::string::npos);
  EXPECT_NE(text.find("mean success rate over 3 training seeds, then mean robustness"),
            std::string::npos);
  // the failed seed's error, as text
  EXPECT_NE(html.find("training diverged: &lt;non-finite&gt; loss"), std::string::npos);
  // the table's worst column: 20% (round 2) and 60% (round 3) in their rows
  static const std::regex kRow(R"re(<tr><td[^>]*>(?:(?!</tr>).)*</tr>)re");
  int rows_with_worst = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), kRow); it != std::sregex_iterator();
       ++it) {
    const std::string row = StripTags(it->str());
    if (row.find("50%") != std::string::npos && row.find("20%") != std::string::npos)
      ++rows_with_worst;
    if (row.find("80%") != std::string::npos && row.find("60%") != std::string::npos)
      ++rows_with_worst;
  }
  EXPECT_EQ(rows_with_worst, 2);
}

TEST(ReportTest, BrokenFilesAreNamedNotFatal) {
  const fs::path dir = Scratch("broken") / "train";
  fs::create_directories(dir);
  WriteAll(dir / "summary.json", "{]");
  WriteAll(dir / "curve.csv", "step,episode_reward\n\"unclosed,1\n2,x\n,,,,,\n");
  WriteAll(dir / "eval.json",
           R"({"goals": "none", "success_rate": "high", "metric_details": [1, {"name": 2}]})");
  WriteAll(dir / "trials.json",
           R"({"traces": [1, {"signals": "no"}, {"signals": [[1, "a"]], "observables": 3}],
               "goals": [{"signals": [{"kind": "upper", "bound": "x"}]}], "outcomes": {"a": 1}})");
  const std::string html = Render(dir);
  EXPECT_NE(html.find("summary.json is missing or unreadable"), std::string::npos);
  ExpectWellFormed(html);
  // a design session with no rounds yet, and an unreadable result.json
  const fs::path session = Scratch("early") / "session";
  fs::create_directories(session);
  WriteAll(session / "session.json", R"({"task": "quadcopter/hovering"})");
  WriteAll(session / "result.json", "[1, 2");
  EXPECT_NE(Render(session).find("No round has finished yet"), std::string::npos);
}

TEST(ReportTest, FoldersRewardcDidNotWriteAreErrors) {
  EXPECT_FALSE(RenderReport((Scratch("empty") / "nothing").string()));
  const fs::path empty = Scratch("empty2");
  const auto nothing = RenderReport(empty.string());
  ASSERT_FALSE(nothing);
  EXPECT_NE(nothing.error().find("holds nothing rewardc wrote"), std::string::npos);
  EXPECT_EQ(DetectFolder((DataDir() / "design").string()), FolderKind::kDesign);
  EXPECT_EQ(DetectFolder((DataDir() / "train").string()), FolderKind::kTrain);
  EXPECT_EQ(DetectFolder((DataDir() / "tune").string()), FolderKind::kTune);
  EXPECT_EQ(DetectFolder((DataDir() / "eval").string()), FolderKind::kEval);
  EXPECT_EQ(DefaultReportPath("runs/x"), "runs/x/report.html");
}

// ----- the parts -------------------------------------------------------------

TEST(HtmlTest, EscapeLeavesOnlyText) {
  EXPECT_EQ(Escape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
  EXPECT_EQ(Escape("é ≤ 5"), "é ≤ 5");  // valid UTF-8 stays
  EXPECT_EQ(Escape("\xff"), "\xEF\xBF\xBD");
  EXPECT_EQ(Escape("\xC0\xAF"), "\xEF\xBF\xBD\xEF\xBF\xBD");                  // an overlong '/'
  EXPECT_EQ(Escape("\xED\xA0\x80"), "\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD");  // a surrogate
  EXPECT_EQ(Escape(std::string("a\0b\x1b", 4)),
            "a\xEF\xBF\xBD"
            "b\xEF\xBF\xBD");
  EXPECT_EQ(Escape("line\r\nnext\ttab"), "line\nnext\ttab");
}

TEST(HtmlTest, NumbersForTables) {
  EXPECT_EQ(Number(0.123456), "0.1235");
  EXPECT_EQ(Number(-2.5), "−2.5");
  EXPECT_EQ(Number(std::nan("")), "–");
  EXPECT_EQ(Percent(0.955), "95.5%");
  EXPECT_EQ(Count(2048000), "2\u2009048\u2009000");
  EXPECT_EQ(Duration(3.21), "3.2 s");
  EXPECT_EQ(Duration(185), "3 min 5 s");
}

TEST(PlotTest, TicksAreRoundNumbersInsideTheRange) {
  EXPECT_EQ(Ticks(0, 1, 5), (std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1}));
  const std::vector<double> t = Ticks(-3.7, 12.2, 5);
  ASSERT_FALSE(t.empty());
  EXPECT_GE(t.front(), -3.7);
  EXPECT_LE(t.back(), 12.2);
  EXPECT_TRUE(Ticks(1, 1, 5).empty());
}

TEST(PlotTest, ThinningKeepsEndsAndExtremes) {
  std::vector<double> y(10'000, 0.0);
  y[1234] = 50.0;   // a spike
  y[8765] = -20.0;  // a dip
  const std::vector<size_t> kept = Thin(y, 240);
  EXPECT_LE(kept.size(), 240u);
  EXPECT_EQ(kept.front(), 0u);
  EXPECT_EQ(kept.back(), 9999u);
  EXPECT_NE(std::find(kept.begin(), kept.end(), 1234u), kept.end());
  EXPECT_NE(std::find(kept.begin(), kept.end(), 8765u), kept.end());
  EXPECT_EQ(Thin({1, 2, 3}, 240).size(), 3u);
}

TEST(PlotTest, LabelsAreEscapedAndTheFigureIsComplete) {
  Plot p;
  p.title = "<t>";
  p.x.label = "x&";
  p.y.label = "y\"";
  p.series.push_back({"</svg>", {0, 1, 2}, {1, std::nan(""), 3}, Colour::kBlue, Style::kLine});
  p.lines.push_back({0.5, "<b>"});
  p.bands.push_back({0, 1, "<band>"});
  p.marks.push_back({1, 1, "<m>"});
  const std::string svg = RenderPlot(p);
  ExpectWellFormed(svg);
  for (const char* raw : {"<t>", "<b>", "<band>", "<m>", "x&<"}) {
    EXPECT_EQ(svg.find(raw), std::string::npos) << raw << " in " << svg;
  }
  EXPECT_NE(svg.find("&lt;/svg&gt;"), std::string::npos);
  // the NaN breaks the line in two
  EXPECT_EQ(std::count(svg.begin(), svg.end(), 'M') >= 2, true);
  BarChart b;
  b.title = "bars";
  b.categories = {"<a>", "b"};
  b.stacks.push_back({"s", Colour::kGreen, {0.5, std::nan("")}});
  const std::string bars = RenderBars(b);
  ExpectWellFormed(bars);
  EXPECT_NE(bars.find("&lt;a&gt;"), std::string::npos);
}

TEST(DataTest, CsvReadsQuotedFields) {
  const Csv csv = ParseCsv("a,\"b,c\",\"d\"\"e\"\r\n1,,3\n\n4,5,6");
  ASSERT_EQ(csv.header, (std::vector<std::string>{"a", "b,c", "d\"e"}));
  ASSERT_EQ(csv.rows.size(), 2u);
  EXPECT_EQ(csv.Column("b,c"), 1);
  const std::vector<double> b = csv.Numbers(1);
  EXPECT_TRUE(std::isnan(b[0]));
  EXPECT_EQ(b[1], 5.0);
  EXPECT_TRUE(std::isnan(CellNumber("1.5x")));
  EXPECT_EQ(CellNumber("-2e3"), -2000.0);
}

TEST(DataTest, JsonGettersNeverThrow) {
  const nlohmann::json j = nlohmann::json::parse(R"({"a": "x", "b": 2, "c": [1, "y", null]})");
  EXPECT_TRUE(std::isnan(Num(j, "a")));
  EXPECT_EQ(Num(j, "b"), 2.0);
  EXPECT_EQ(Str(j, "b"), "");
  EXPECT_EQ(Int(j, "a", -1), -1);
  EXPECT_EQ(Int(j, "b"), 2);
  EXPECT_FALSE(Bool(j, "b"));
  EXPECT_TRUE(Get(nlohmann::json(3), "a").is_null());
  const std::vector<double> c = NumArray(j["c"]);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_TRUE(std::isnan(c[1]));
  EXPECT_TRUE(ReadJson("/nonexistent/file.json").is_discarded());
}

}  // namespace
}  // namespace rewardc::report
