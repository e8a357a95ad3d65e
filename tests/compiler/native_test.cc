// The native tier (runtime/native.h) on whole compiled rewards: the tasks'
// manual rewards, the golden files that compile, the paper corpus when
// ../shared is present, and generated programs (random_program.h) must give
// the interpreter's totals, components and non-finite counts bit for bit,
// on observations with edge values (zeros, signed zeros, huge, tiny, inf, NaN).
// Each group is built into one library: one compiler run per test.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "compiler/compile.h"
#include "runtime/native.h"
#include "runtime/program.h"
#include "tests/compiler/random_program.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::native_test {
namespace {

namespace fs = std::filesystem;

constexpr int kEnvs = 300;
constexpr int kRandomProgramsPerTask = 12;

struct Item {
  std::string id;
  std::string task;
  std::unique_ptr<Compiled> compiled;
  std::unique_ptr<runtime::Program> native;  // a copy of compiled->program, native
};

void Fill(const tasks::TaskSpec& task, runtime::ObsBatch& obs, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 2.0);
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> special = {0.0,   -0.0,   1.0, -1.0, 0.5,          2.0, 1e-300, -1e-300,
                                       1e300, -1e300, inf, -inf, std::nan(""), 3.0, 0.1};
  for (size_t f = 0; f < task.observables.size(); ++f) {
    std::vector<double> v(task.observables[f].dim);
    for (int e = 0; e < obs.size(); ++e) {
      for (double& x : v) x = (rng() % 4 == 0) ? special[rng() % special.size()] : normal(rng);
      // the first rows: all zeros, then all ones, then a NaN-free huge row
      if (e == 0) std::fill(v.begin(), v.end(), 0.0);
      if (e == 1) std::fill(v.begin(), v.end(), 1.0);
      if (e == 2) std::fill(v.begin(), v.end(), 1e300);
      obs.SetEnv(static_cast<int>(f), e, v);
    }
  }
}

bool SameValue(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::memcmp(&a, &b, sizeof a) == 0;
}

fs::path CacheDir() {
  return fs::temp_directory_path() / fmt::format("rewardc-native-ctest-{}", ::getpid());
}

// Builds one program's kernel in a cache directory removed right after.
runtime::NativeResult AttachInFreshCache(runtime::Program& program) {
  runtime::NativeOptions options;
  options.cache_dir = CacheDir();
  const runtime::NativeResult built = runtime::AttachNative(program, options);
  std::error_code ec;
  fs::remove_all(options.cache_dir, ec);
  return built;
}

// Builds the group natively and compares each item on kEnvs envs.
void BuildAndCompare(std::vector<Item>& items, const std::string& group) {
  ASSERT_FALSE(items.empty());
  std::vector<runtime::Program*> programs;
  for (Item& it : items) {
    it.native = std::make_unique<runtime::Program>(*it.compiled->program);
    programs.push_back(it.native.get());
  }
  runtime::NativeOptions options;
  options.cache_dir = CacheDir();
  const runtime::NativeResult built = runtime::AttachNative(programs, options);
  std::error_code ec;
  fs::remove_all(options.cache_dir, ec);
  ASSERT_TRUE(built.ok) << group << ": " << built.error;
  std::printf("[native] %s: %zu programs built in %.0f ms\n", group.c_str(), items.size(),
              built.build_ms);
  int mismatches = 0;
  uint64_t seed = 7;
  for (Item& it : items) {
    const tasks::TaskSpec& task = testing::Task(it.task);
    runtime::ObsBatch obs(&it.compiled->layout, kEnvs);
    Fill(task, obs, seed++);
    runtime::Program& interp = *it.compiled->program;
    const size_t k = interp.components.size();
    std::vector<double> r1(kEnvs), r2(kEnvs), c1(k * kEnvs), c2(k * kEnvs);
    interp.Evaluate(obs, r1, c1);
    it.native->Evaluate(obs, r2, c2);
    bool same = interp.non_finite().total == it.native->non_finite().total &&
                interp.non_finite().components == it.native->non_finite().components;
    for (int e = 0; e < kEnvs; ++e) same = same && SameValue(r1[e], r2[e]);
    for (size_t i = 0; i < c1.size(); ++i) same = same && SameValue(c1[i], c2[i]);
    if (!same && ++mismatches <= 5) {
      ADD_FAILURE() << group << ": " << it.id << ": native and interpreted results differ\n"
                    << runtime::NativeSource(interp);
    }
  }
  EXPECT_EQ(mismatches, 0) << group;
}

std::unique_ptr<Compiled> CompileFor(const std::string& name, const std::string& text,
                                     const std::string& task) {
  return std::make_unique<Compiled>(Compile(name, text, testing::Task(task)));
}

TEST(Native, ShippedRewardsMatchTheInterpreter) {
  std::vector<Item> items;
  auto add = [&](const std::string& id, const std::string& text, const std::string& task) {
    auto c = CompileFor(id, text, task);
    if (c->program != nullptr) items.push_back(Item{id, task, std::move(c), nullptr});
  };
  for (const std::string& id : tasks::ListTaskIds()) {
    add("manual:" + id, testing::ReadFile(testing::Task(id).manual_reward), id);
  }
  const size_t manual = items.size();
  EXPECT_EQ(manual, tasks::ListTaskIds().size()) << "every manual reward compiles";
  for (const auto& entry : fs::directory_iterator(fs::path(REWARDC_SOURCE_DIR) / "tests/golden")) {
    if (entry.path().extension() != ".py") continue;
    const std::string text = testing::ReadFile(entry.path());
    add("golden:" + entry.path().filename().string(), text, testing::GoldenTask(text));
  }
  for (const testing::CorpusRow& row : testing::CorpusIndex()) {
    add("corpus:" + row.file, testing::ReadFile(testing::SharedDir() / "corpus/paper" / row.file),
        row.task);
  }
  EXPECT_GT(items.size(), manual) << "some golden files compile";
  BuildAndCompare(items, "shipped rewards");
}

TEST(Native, GeneratedProgramsMatchTheInterpreter) {
  std::vector<Item> items;
  for (const std::string& id : tasks::ListTaskIds()) {
    for (int i = 0; i < kRandomProgramsPerTask; ++i) {
      const uint64_t seed = std::hash<std::string>{}(id) ^ (0x51ed270b27a3c1f5ull * (i + 1));
      const std::string text = testing::RandomProgram(testing::Task(id), seed);
      auto c = CompileFor(fmt::format("random:{}#{}", id, i), text, id);
      ASSERT_NE(c->program, nullptr) << text << "\n" << testing::Rendered(c->front_end);
      items.push_back(Item{fmt::format("random:{}#{}", id, i), id, std::move(c), nullptr});
    }
  }
  BuildAndCompare(items, "generated programs");
}

TEST(Native, TunedParametersReachTheKernel) {
  // the hovering manual reward: every parameter scaled, natively and interpreted
  const std::string id = "quadcopter/hovering";
  auto c = CompileFor(id, testing::ReadFile(testing::Task(id).manual_reward), id);
  ASSERT_NE(c->program, nullptr);
  runtime::Program native = *c->program;
  const runtime::NativeResult built = AttachInFreshCache(native);
  ASSERT_TRUE(built.ok) << built.error;
  runtime::ObsBatch obs(&c->layout, 64);
  Fill(testing::Task(id), obs, 3);
  std::vector<double> before(64), r1(64), r2(64);
  native.Evaluate(obs, before, {});
  for (size_t i = 0; i < native.params.size(); ++i) {
    native.SetParam(static_cast<int>(i), native.params[i].value * 1.5 + 0.25);
    c->program->SetParam(static_cast<int>(i), c->program->params[i].value * 1.5 + 0.25);
  }
  native.Evaluate(obs, r2, {});
  c->program->Evaluate(obs, r1, {});
  bool changed = false;
  for (int e = 0; e < 64; ++e) {
    EXPECT_TRUE(SameValue(r1[e], r2[e])) << "env " << e;
    changed = changed || !SameValue(before[e], r2[e]);
  }
  EXPECT_TRUE(changed) << "new parameter values change the reward";
}

TEST(Native, SquaresAreCorrectlyRoundedOnEveryPath) {
  // (-99999997)^2 = 9999999400000009 lies halfway between two doubles: the
  // multiply rounds to even (...08), glibc's pow gives ...10. `** 2` is the
  // multiply everywhere: a literal (a parameter), a folded constant, an
  // exponent read from the observations, np.power; interpreted and native.
  const std::string id = "quadcopter/hovering";
  const std::vector<std::string> rewards = {
      "def reward_function(copter_pos):\n    return copter_pos[0] ** 2\n",
      "def reward_function(copter_pos):\n    return copter_pos[0] ** copter_pos[1]\n",
      "import numpy as np\ndef reward_function(copter_pos):\n    return np.power(copter_pos[0], "
      "2)\n",
      "def reward_function(copter_pos):\n    return copter_pos[0] * 0 + (-99999997.0) ** 2\n",
  };
  for (const std::string& text : rewards) {
    auto c = CompileFor("square", text, id);
    ASSERT_NE(c->program, nullptr) << text << testing::Rendered(c->front_end);
    runtime::Program native = *c->program;
    const runtime::NativeResult built = AttachInFreshCache(native);
    ASSERT_TRUE(built.ok) << built.error;
    runtime::ObsBatch obs(&c->layout, 3);
    for (int e = 0; e < 3; ++e) obs.SetEnv(0, e, std::vector<double>{-99999997.0, 2.0, 0.0});
    std::vector<double> r1(3), r2(3);
    c->program->Evaluate(obs, r1, {});
    native.Evaluate(obs, r2, {});
    for (int e = 0; e < 3; ++e) {
      EXPECT_EQ(r1[e], 9999999400000008.0) << text;
      EXPECT_EQ(r2[e], 9999999400000008.0) << text;
    }
  }
}

}  // namespace
}  // namespace rewardc::compiler::native_test
