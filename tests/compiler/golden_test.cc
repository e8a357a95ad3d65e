// Golden files: tests/golden/*.py, each stating the diagnostics it must
// produce (clox style).
//
// A file may name its task on a line `# task: <robot>/<task>` (default
// quadcopter/hovering; a path ending in .toml is a task file relative to the
// source tree) and states every diagnostic it expects on lines
// `# expect: <severity> <CODE> <line>:<col>` (1-based, columns in code
// points, the primary position; the line number is absolute, so the
// comment can sit anywhere). The produced set must equal the expected set.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "compiler/compile.h"
#include "compiler/diagnostics.h"
#include "compiler/frontend.h"
#include "compiler/render.h"
#include "compiler/spec.h"
#include "tasks/task_spec.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::golden_test {
namespace {

constexpr const char* kDefaultTask = "quadcopter/hovering";

// (severity, code, line, column)
using Expectation = std::tuple<std::string, std::string, int, int>;

struct GoldenFile {
  std::filesystem::path path;
  std::string text;
  std::string task = kDefaultTask;
  std::set<Expectation> expected;
};

std::filesystem::path GoldenDir() {
  return std::filesystem::path(REWARDC_SOURCE_DIR) / "tests/golden";
}

// Every golden file, sorted by name.
std::vector<std::filesystem::path> GoldenPaths() {
  std::vector<std::filesystem::path> paths;
  for (const auto& entry : std::filesystem::directory_iterator(GoldenDir())) {
    const auto ext = entry.path().extension();
    if (entry.is_regular_file() && (ext == ".py" || ext == ".stl")) paths.push_back(entry.path());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

GoldenFile ReadGolden(const std::filesystem::path& path) {
  GoldenFile g;
  g.path = path;
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  g.text = ss.str();
  static const std::regex kExpect(R"(#\s*expect:\s*(error|warning)\s+([EW]\d{4})\s+(\d+):(\d+))");
  static const std::regex kTask(R"(#\s*task:\s*(\S+))");
  std::istringstream lines(g.text);
  std::string line;
  std::smatch m;
  while (std::getline(lines, line)) {
    if (std::regex_search(line, m, kExpect)) {
      g.expected.emplace(m[1].str(), m[2].str(), std::stoi(m[3].str()), std::stoi(m[4].str()));
    } else if (std::regex_search(line, m, kTask)) {
      g.task = m[1].str();
    }
  }
  return g;
}

std::string Describe(const Expectation& e) {
  return std::get<0>(e) + " " + std::get<1>(e) + " " + std::to_string(std::get<2>(e)) + ":" +
         std::to_string(std::get<3>(e));
}

// Tasks are loaded once per test binary.
const tasks::TaskSpec& Task(const std::string& id) {
  static std::map<std::string, tasks::TaskSpec> cache;
  auto it = cache.find(id);
  if (it == cache.end()) {
    tasks::LoadResult r = tasks::LoadTask(testing::TaskArgument(id));
    if (!r.spec) ADD_FAILURE() << "cannot load task " << id;
    it = cache.emplace(id, r.spec ? std::move(*r.spec) : tasks::TaskSpec{}).first;
  }
  return it->second;
}

// A test name from a file name: gtest allows letters, digits and '_'.
std::string TestName(const std::filesystem::path& path) {
  std::string name = path.stem().string();
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

class GoldenTest : public ::testing::TestWithParam<std::filesystem::path> {};

TEST_P(GoldenTest, ProducesExactlyTheExpectedDiagnostics) {
  const GoldenFile g = ReadGolden(GetParam());
  // .py files are rewards; .stl files are success formulas of a task file
  FrontEnd fe;
  if (g.path.extension() == ".stl") {
    fe.source = std::make_unique<SourceFile>(g.path.filename().string(), g.text);
    const runtime::ObsLayout layout = MakeLayout(Task(g.task));
    CompiledGoal goal;
    CompileStl(*fe.source, Task(g.task), layout, fe.sink, &goal);
  } else {
    fe = RunFrontEnd(g.path.filename().string(), g.text, Task(g.task));
  }
  std::set<Expectation> actual;
  for (const Diagnostic& d : fe.sink.diagnostics()) {
    const LineCol at = fe.source->Position(d.span.begin);
    actual.emplace(SeverityName(d.severity), Info(d.code).id, at.line, at.column);
  }
  std::string report;
  for (const Expectation& e : g.expected) {
    if (!actual.count(e)) report += "  missing: # expect: " + Describe(e) + "\n";
  }
  for (const Expectation& e : actual) {
    if (!g.expected.count(e)) report += "  extra:   # expect: " + Describe(e) + "\n";
  }
  EXPECT_TRUE(report.empty()) << g.path.filename().string() << " (task " << g.task << ")\n"
                              << report << "produced:\n"
                              << RenderText(*fe.source, fe.sink.diagnostics());
}

INSTANTIATE_TEST_SUITE_P(Golden, GoldenTest, ::testing::ValuesIn(GoldenPaths()),
                         [](const ::testing::TestParamInfo<std::filesystem::path>& info) {
                           return TestName(info.param);
                         });

TEST(GoldenCoverageTest, EveryCodeIsExpectedByAGoldenFile) {
  std::set<std::string> covered;
  for (const auto& path : GoldenPaths()) {
    for (const Expectation& e : ReadGolden(path).expected) covered.insert(std::get<1>(e));
  }
  for (const CodeInfo& info : AllCodes()) {
    EXPECT_TRUE(covered.count(info.id))
        << "no golden file expects " << info.id << " (" << info.summary << ")";
  }
}

TEST(GoldenCoverageTest, ExpectationsNameRegisteredCodesWithTheirSeverity) {
  for (const auto& path : GoldenPaths()) {
    for (const Expectation& e : ReadGolden(path).expected) {
      const std::optional<Code> code = CodeFromId(std::get<1>(e));
      ASSERT_TRUE(code.has_value()) << path.filename() << ": unknown code " << std::get<1>(e);
      EXPECT_EQ(std::get<0>(e), SeverityName(Info(*code).severity))
          << path.filename() << ": " << Describe(e);
    }
  }
}

}  // namespace
}  // namespace rewardc::compiler::golden_test
