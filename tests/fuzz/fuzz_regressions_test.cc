// Replays tests/fuzz_regressions/: each file is an input on which a harness
// of fuzz/ crashed, leaked, timed out, ran out of memory or reported a
// finding (a miscompilation), named <harness>-<kind>-<sha1> by scripts/fuzz.
// Here it runs through the same harness code without libFuzzer and without
// sanitizers: it must finish, quickly, and report nothing. (Memory errors
// reproduce only under ASan: `build-fuzz/fuzz/<harness> <file>`, which
// scripts/fuzz also does for every file before fuzzing.)
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "compiler/builtins.h"
#include "fuzz/fuzz_util.h"
#include "tests/compiler/test_util.h"

namespace rewardc::fuzz {
namespace {

namespace fs = std::filesystem;
using Target = int (*)(const uint8_t*, size_t);

const std::map<std::string, Target>& Targets() {
  static const std::map<std::string, Target> targets = {
      {"check_fuzzer", CheckTarget},     {"stl_fuzzer", StlTarget},
      {"compile_fuzzer", CompileTarget}, {"random_fuzzer", RandomTarget},
      {"task_fuzzer", TaskTarget},       {"names_fuzzer", NamesTarget},
  };
  return targets;
}

// tasks/<robot>/<name>.toml, every shipped task file.
std::vector<fs::path> ShippedTaskFiles() {
  std::vector<fs::path> files;
  for (const auto& robot : fs::directory_iterator(fs::path(REWARDC_SOURCE_DIR) / "tasks")) {
    if (!robot.is_directory()) continue;
    for (const auto& entry : fs::directory_iterator(robot.path())) {
      if (entry.path().extension() == ".toml") files.push_back(entry.path());
    }
  }
  return files;
}

// Runs one input; returns the findings the harness reported.
std::vector<std::string> RunInput(Target target, const std::string& input, double* seconds) {
  std::vector<std::string> findings;
  FindingAction() = [&](const std::string& message) { findings.push_back(message); };
  const auto start = std::chrono::steady_clock::now();
  target(reinterpret_cast<const uint8_t*>(input.data()), input.size());
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return findings;
}

// Uninstrumented, an input runs in milliseconds; libFuzzer's limit under
// ASan is 10 s, so 10 s here means a hang came back.
constexpr double kMaxSeconds = 10.0;

TEST(FuzzRegressions, EveryFindingStaysFixed) {
  const fs::path dir = fs::path(REWARDC_SOURCE_DIR) / "tests/fuzz_regressions";
  ASSERT_TRUE(fs::is_directory(dir));
  int replayed = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    // open/ holds findings still open (in code this suite does not own); README.md the list
    if (!entry.is_regular_file() || entry.path().extension() == ".md") continue;
    const std::string harness = name.substr(0, name.find('-'));
    auto it = Targets().find(harness);
    if (it == Targets().end()) {
      ADD_FAILURE() << name << ": no harness named " << harness;
      continue;
    }
    SCOPED_TRACE(name);
    double seconds = 0;
    const std::vector<std::string> findings =
        RunInput(it->second, compiler::testing::ReadFile(entry.path()), &seconds);
    for (const std::string& f : findings) ADD_FAILURE() << f;
    EXPECT_LT(seconds, kMaxSeconds);
    ++replayed;
  }
  std::printf("[fuzz] %d regression inputs replayed\n", replayed);
}

// The harnesses work without libFuzzer: each runs on inputs like its seeds
// and reports nothing.
TEST(FuzzRegressions, HarnessesRunOnTheirSeeds) {
  const fs::path golden = fs::path(REWARDC_SOURCE_DIR) / "tests/golden";
  int runs = 0;
  for (const auto& entry : fs::directory_iterator(golden)) {
    const std::string text = compiler::testing::ReadFile(entry.path());
    double seconds = 0;
    const Target target = entry.path().extension() == ".stl" ? StlTarget : CompileTarget;
    for (const std::string& f : RunInput(target, text, &seconds))
      ADD_FAILURE() << entry.path() << "\n" << f;
    if (target == CompileTarget) RunInput(CheckTarget, text, &seconds);
    ++runs;
  }
  // task_fuzzer's seeds: the shipped task files
  for (const fs::path& task : ShippedTaskFiles()) {
    double seconds = 0;
    for (const std::string& f : RunInput(TaskTarget, compiler::testing::ReadFile(task), &seconds))
      ADD_FAILURE() << task << "\n" << f;
    ++runs;
  }
  for (int i = 0; i < 20; ++i) {
    // the seed layout of random_fuzzer: 8 bytes of generator seed, then options
    std::string input = std::to_string(10000000 + i);
    input += std::string("\x08\x03\x01", 3);
    double seconds = 0;
    for (const std::string& f : RunInput(RandomTarget, input, &seconds)) ADD_FAILURE() << f;
    ++runs;
  }
  EXPECT_GT(runs, 50);
}

// A finding is reported through FindingAction (under libFuzzer: abort).
TEST(FuzzRegressions, FindingsReachTheAction) {
  std::vector<std::string> seen;
  FindingAction() = [&](const std::string& message) { seen.push_back(message); };
  Finding("a miscompilation");
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0], "a miscompilation");
}

// The dictionary scripts/fuzz hands libFuzzer holds every fixed token of the
// lexer grammar and every part of every builtin's name ("linalg", "norm"), so
// a token added to the grammar or a builtin added to the table without its
// dictionary entry fails here.
// The entries of a dictionary of fuzz/dict/, unescaped (\\ and \" only).
std::set<std::string> DictEntries(const std::string& name) {
  const std::string dict =
      compiler::testing::ReadFile(fs::path(REWARDC_SOURCE_DIR) / "fuzz/dict" / name);
  std::set<std::string> entries;
  std::istringstream lines(dict);
  for (std::string line; std::getline(lines, line);) {
    if (line.size() < 2 || line.front() != '"' || line.back() != '"') continue;
    std::string entry;
    for (size_t i = 1; i + 1 < line.size(); ++i) {
      if (line[i] == '\\' && i + 2 < line.size()) ++i;
      entry += line[i];
    }
    entries.insert(entry);
  }
  return entries;
}

TEST(FuzzDictionary, TaskDictionaryHasEveryKeyOfTheShippedTasks) {
  const std::set<std::string> entries = DictEntries("task.dict");
  const std::regex key(R"(^\s*(\[\[?[a-z_.]+\]\]?|[a-z_]+)\s*(=|$))");
  int keys = 0;
  for (const fs::path& task : ShippedTaskFiles()) {
    std::istringstream lines(compiler::testing::ReadFile(task));
    for (std::string line; std::getline(lines, line);) {
      std::smatch m;
      if (!std::regex_search(line, m, key)) continue;
      ++keys;
      EXPECT_TRUE(entries.count(m[1])) << "no dictionary entry for " << m[1] << " (" << task << ")";
    }
  }
  EXPECT_GT(keys, 100);
}

TEST(FuzzDictionary, HasEveryTokenAndBuiltinName) {
  const std::set<std::string> entries = DictEntries("reward.dict");
  ASSERT_GT(entries.size(), 100u);

  // TOKEN : 'literal' ;  (several may share a line)
  const std::string grammar =
      compiler::testing::ReadFile(fs::path(REWARDC_SOURCE_DIR) / "grammar/RewardLexer.g4");
  const std::regex rule(R"(([A-Z_]+)\s*:\s*'((?:[^'\\]|\\.)+)'\s*;)");
  int tokens = 0;
  for (auto it = std::sregex_iterator(grammar.begin(), grammar.end(), rule);
       it != std::sregex_iterator(); ++it) {
    ++tokens;
    const std::string literal = (*it)[2];
    EXPECT_TRUE(entries.count(literal))
        << "no dictionary entry for " << (*it)[1] << " '" << literal << "'";
  }
  EXPECT_GT(tokens, 40) << "the token rules of RewardLexer.g4 were not found";

  for (const compiler::Builtin& b : compiler::AllBuiltins()) {
    std::istringstream parts(b.name);
    for (std::string part; std::getline(parts, part, '.');) {
      EXPECT_TRUE(entries.count(part))
          << "no dictionary entry for " << part << " (of builtin " << b.name << ")";
    }
  }
}

}  // namespace
}  // namespace rewardc::fuzz
