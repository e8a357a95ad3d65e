// The external corpus (tests/wild): each file's outcome as tests/wild/README.md
// expects it, pinned in tests/wild/EXPECTED.tsv together with whether rewardc
// meets that expectation today.
//
// EXPECTED.tsv columns: file (relative to tests/wild), the expected outcome
// (`clean`: no error, and the program compiles; `error` or `outside`: at least
// one error, and every listed name is named by some error message), the names
// (comma-separated, `-` for none) and `met` or `unmet: why`. A met row must
// hold; an unmet row must still fail, so that a change that meets it also
// updates the file (and the counts in the README) rather than passing unseen.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::wild_corpus_test {
namespace {

namespace fs = std::filesystem;

struct Row {
  std::string file;
  std::string task;  // relative to tests/wild (from INDEX.tsv)
  std::string outcome;
  std::vector<std::string> names;
  bool met = false;
  std::string why;
};

fs::path WildDir() { return fs::path(REWARDC_SOURCE_DIR) / "tests/wild"; }

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string part;
  while (std::getline(in, part, sep)) out.push_back(part);
  return out;
}

std::vector<Row> Rows() {
  std::vector<std::pair<std::string, std::string>> index;
  for (const std::string& line : Split(testing::ReadFile(WildDir() / "INDEX.tsv"), '\n')) {
    const std::vector<std::string> f = Split(line, '\t');
    if (f.size() >= 2 && f[0] != "file") index.emplace_back(f[0], f[1]);
  }
  std::vector<Row> rows;
  for (const std::string& line : Split(testing::ReadFile(WildDir() / "EXPECTED.tsv"), '\n')) {
    const std::vector<std::string> f = Split(line, '\t');
    if (f.size() < 4 || f[0] == "file" || f[0].empty() || f[0][0] == '#') continue;
    Row r;
    r.file = f[0];
    r.outcome = f[1];
    if (f[2] != "-") r.names = Split(f[2], ',');
    r.met = f[3] == "met";
    r.why = f[3];
    for (const auto& [file, task] : index) {
      if (file == r.file) r.task = task;
    }
    rows.push_back(r);
  }
  return rows;
}

// Whether the file meets its row's expectation; `detail` says how it does not.
bool Meets(const Row& r, const Compiled& c, std::string& detail) {
  const FrontEnd& fe = c.front_end;
  if (r.outcome == "clean") {
    if (!fe.ok()) {
      detail = "has errors:\n" + testing::Rendered(fe);
      return false;
    }
    if (c.program == nullptr) {
      detail = "checks clean but does not compile";
      return false;
    }
    return true;
  }
  if (fe.ok()) {
    detail = "checks clean";
    return false;
  }
  for (const std::string& name : r.names) {
    bool named = false;
    for (const Diagnostic& d : fe.sink.diagnostics()) {
      named = named ||
              (d.severity == Severity::kError && d.message.find("`" + name) != std::string::npos);
    }
    if (!named) {
      detail = fmt::format("no error names `{}`:\n{}", name, testing::Rendered(fe));
      return false;
    }
  }
  return true;
}

TEST(WildCorpus, EveryFileHasItsPinnedOutcome) {
  const std::vector<Row> rows = Rows();
  ASSERT_EQ(rows.size(), 34u) << "tests/wild/EXPECTED.tsv lists every file of INDEX.tsv";
  int met = 0;
  int clean = 0;
  int failing_clearly = 0;
  for (const Row& r : rows) {
    ASSERT_FALSE(r.task.empty()) << r.file << " is not in INDEX.tsv";
    ASSERT_TRUE(r.outcome == "clean" || r.outcome == "error" || r.outcome == "outside") << r.file;
    const tasks::TaskSpec& task = testing::Task((WildDir() / r.task).lexically_normal().string());
    const Compiled c = Compile(r.file, testing::ReadFile(WildDir() / r.file), task);
    std::string detail;
    const bool meets = Meets(r, c, detail);
    if (r.met) {
      EXPECT_TRUE(meets) << r.file << " (expected " << r.outcome << ") " << detail;
    } else {
      EXPECT_FALSE(meets) << r.file << " now meets its expectation (" << r.outcome
                          << "): mark it `met` in tests/wild/EXPECTED.tsv";
    }
    if (meets) {
      ++met;
      (r.outcome == "clean" ? clean : failing_clearly)++;
    }
  }
  std::printf("tests/wild: %d of %zu files as expected (%d clean, %d with the expected errors)\n",
              met, rows.size(), clean, failing_clearly);
}

}  // namespace
}  // namespace rewardc::compiler::wild_corpus_test
