// Differential test against the reference evaluator (reference_eval.h): every
// reward that compiles is evaluated by the compiled program and by the AST
// interpreter on edge-value observations (zeros, negatives, huge, tiny, NaN,
// inf), and the totals and components must agree. Unlike differential_test.cc
// (against CPython + numpy) it needs no python and runs on every build; the
// fuzzers of fuzz/ run the same comparison on generated and mutated input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "compiler/builtins.h"
#include "compiler/compile.h"
#include "compiler/printer.h"
#include "runtime/program.h"
#include "tests/compiler/random_program.h"
#include "tests/compiler/reference_eval.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::reference_test {
namespace {

namespace fs = std::filesystem;
using testing::CompareOutputs;
using testing::ProgramOutputs;
using testing::RefResult;
using testing::SameValue;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kEnvs = 16;                    // per reward: 7 fixed edge rows, 9 mixed
constexpr int kRandomProgramsPerTask = 400;  // nine tasks
constexpr int kMaxReported = 10;

// The reference's value of a reward for one env whose observables all hold `x`.
RefResult Reference(const std::string& text, double x,
                    const std::string& task_id = "quadcopter/hovering") {
  const tasks::TaskSpec& task = testing::Task(task_id);
  const FrontEnd fe = RunFrontEnd("ref.py", text, task);
  EXPECT_TRUE(fe.ok()) << testing::Rendered(fe);
  std::vector<std::vector<double>> obs;
  for (const tasks::Observable& o : task.observables) obs.emplace_back(o.dim, x);
  return testing::ReferenceEvaluate(fe, task, obs);
}
double RefTotal(const std::string& body, double x) {
  const RefResult r = Reference("def reward_function(copter_pos):\n" + body, x);
  EXPECT_TRUE(r.ok()) << r.error;
  return r.total;
}

// --- the comparison itself must be able to fail ---

TEST(Reference, SameValueRule) {
  EXPECT_TRUE(SameValue(1.0, 1.0 + 1e-13));
  EXPECT_FALSE(SameValue(1.0, 1.0 + 1e-9));
  EXPECT_TRUE(SameValue(kNan, kNan));
  EXPECT_FALSE(SameValue(kNan, 0.0));
  EXPECT_FALSE(SameValue(0.0, kNan));
  EXPECT_TRUE(SameValue(kInf, kInf));
  EXPECT_FALSE(SameValue(kInf, -kInf));
  EXPECT_FALSE(SameValue(kInf, 1e308));
  EXPECT_TRUE(SameValue(0.0, -0.0));
  EXPECT_FALSE(SameValue(1e-300, 2e-300));  // no absolute floor: tiny values are compared too
}

TEST(Reference, CompareOutputsReportsEveryKindOfDisagreement) {
  RefResult want;
  want.total = 2.0;
  want.components = {{"a", 1.0, true}, {"b", 1.0, true}};
  ProgramOutputs got{2.0, {"a", "b"}, {1.0, 1.0}};
  EXPECT_EQ(CompareOutputs(want, got), "");

  ProgramOutputs wrong_total = got;
  wrong_total.total = 2.5;
  EXPECT_NE(CompareOutputs(want, wrong_total).find("total"), std::string::npos);

  ProgramOutputs wrong_component = got;
  wrong_component.components[1] = -1.0;
  EXPECT_NE(CompareOutputs(want, wrong_component).find("`b`"), std::string::npos);

  ProgramOutputs missing = got;
  missing.component_names.pop_back();
  missing.components.pop_back();
  EXPECT_NE(CompareOutputs(want, missing).find("not in the program"), std::string::npos);

  ProgramOutputs extra = got;
  extra.component_names.push_back("c");
  extra.components.push_back(0.0);
  EXPECT_NE(CompareOutputs(want, extra).find("not in the reference"), std::string::npos);

  ProgramOutputs nan_total = got;
  nan_total.total = kNan;
  EXPECT_NE(CompareOutputs(want, nan_total), "");
}

// With the reference's runs with tanh moved down and up, a value between
// theirs (or equal to one) agrees; one outside them, or NaN, still does not.
TEST(Reference, CompareOutputsAcceptsValuesWithinTheTanhBounds) {
  RefResult want, low, high;
  want.total = 1.0;
  want.components = {{"a", 1.0, true}};
  low = want;
  high = want;
  low.total = 0.0;  // e.g. `1.0 if np.tanh(x) > 0.5 else 0.0` next to the threshold
  high.total = 1.0;
  low.components[0].value = 0.25;
  high.components[0].value = 0.75;
  const ProgramOutputs between{0.0, {"a"}, {0.5}};
  EXPECT_NE(CompareOutputs(want, between), "");
  EXPECT_EQ(CompareOutputs(want, between, false, &low, &high), "");
  const ProgramOutputs outside{0.0, {"a"}, {0.8}};
  EXPECT_NE(CompareOutputs(want, outside, false, &low, &high).find("`a`"), std::string::npos);
  const ProgramOutputs nan_total{kNan, {"a"}, {0.5}};
  EXPECT_NE(CompareOutputs(want, nan_total, false, &low, &high).find("total"), std::string::npos);
}

// A program changed after compiling (one literal's parameter slot) disagrees
// with the reference, which reads the literal from the source.
TEST(Reference, DetectsAWrongProgram) {
  const tasks::TaskSpec& task = testing::Task("quadcopter/hovering");
  Compiled c = Compile("wrong.py",
                       "def reward_function(copter_pos, target_pos):\n"
                       "    d = np.linalg.norm(copter_pos - target_pos)\n"
                       "    near = 1.0 / (1.0 + d)\n"
                       "    height = -0.5 * abs(copter_pos[2] - 1.0)\n"
                       "    return near + height\n",
                       task);
  ASSERT_NE(c.program, nullptr) << testing::Rendered(c.front_end);
  runtime::ObsBatch obs(&c.layout, kEnvs);
  testing::FillEdgeObs(task, obs, 7);
  const testing::DiffSummary same = testing::DiffWithReference(c.front_end, task, *c.program, obs);
  EXPECT_TRUE(same.agree()) << same.mismatches;
  EXPECT_EQ(same.envs, kEnvs);
  EXPECT_EQ(same.values, kEnvs * 3);  // the total and two components
  int weight = -1;                    // the literal 0.5 of line 4
  for (size_t i = 0; i < c.program->params.size(); ++i) {
    if (c.program->params[i].line == 4 && c.program->params[i].value == 0.5)
      weight = static_cast<int>(i);
  }
  ASSERT_GE(weight, 0);
  c.program->SetParam(weight, 0.25);
  const testing::DiffSummary differ =
      testing::DiffWithReference(c.front_end, task, *c.program, obs);
  EXPECT_FALSE(differ.agree());
  EXPECT_NE(differ.mismatches.find("component `height`"), std::string::npos) << differ.mismatches;
}

// --- the reference's own semantics, by hand ---

TEST(Reference, NumpyArithmetic) {
  EXPECT_EQ(RefTotal("    return copter_pos[0] // 2.0\n", -7.0), -4.0);
  EXPECT_EQ(RefTotal("    return copter_pos[0] % 3.0\n", -7.0), 2.0);
  EXPECT_EQ(RefTotal("    return copter_pos[0] % -3.0\n", 7.0), -2.0);
  EXPECT_TRUE(std::isnan(RefTotal("    return copter_pos[0] % 0.0\n", 7.0)));
  EXPECT_EQ(RefTotal("    return copter_pos[0] // 0.0\n", 7.0), kInf);
  EXPECT_EQ(RefTotal("    return copter_pos[0] // np.inf\n", -1.0), -1.0);
  EXPECT_EQ(RefTotal("    return copter_pos[0] % np.inf\n", -1.0), kInf);
  EXPECT_EQ(RefTotal("    return copter_pos[0] / 0.0\n", -2.0), -kInf);
  EXPECT_TRUE(std::isnan(
      RefTotal("    return np.abs(copter_pos[0]) ** 0.5 * (copter_pos[0] ** 0.5)\n", -4.0)));
  EXPECT_EQ(RefTotal("    return np.sum(copter_pos)\n", 1.5), 4.5);
  EXPECT_EQ(RefTotal("    return np.mean(copter_pos) + np.prod(copter_pos)\n", 2.0), 2.0 + 8.0);
  EXPECT_EQ(RefTotal("    return np.linalg.norm(copter_pos, ord=1)\n", -1.0), 3.0);
  EXPECT_EQ(RefTotal("    return np.linalg.norm(copter_pos, np.inf)\n", -2.0), 2.0);
  EXPECT_EQ(RefTotal("    return np.dot(copter_pos, copter_pos)\n", 2.0), 12.0);
  EXPECT_EQ(RefTotal("    return np.cross(copter_pos, np.array([1.0, 0.0, 0.0]))[1]\n", 2.0), 2.0);
  EXPECT_EQ(RefTotal("    return np.round(copter_pos[0])\n", 2.5), 2.0);
  EXPECT_EQ(
      RefTotal("    return np.sign(copter_pos[0]) + np.clip(copter_pos[1], 0.0, 1.0)\n", -3.0),
      -1.0);
}

TEST(Reference, NanRulesOfMinMax) {
  // numpy's minimum / maximum / clip / min propagate NaN; Python's min / max keep the first
  EXPECT_TRUE(std::isnan(RefTotal("    return np.minimum(copter_pos[0], 1.0)\n", kNan)));
  EXPECT_TRUE(std::isnan(RefTotal("    return np.maximum(1.0, copter_pos[0])\n", kNan)));
  EXPECT_TRUE(std::isnan(RefTotal("    return np.clip(copter_pos[0], 0.0, 1.0)\n", kNan)));
  EXPECT_TRUE(std::isnan(RefTotal("    return np.max(np.array([1.0, copter_pos[0]]))\n", kNan)));
  EXPECT_EQ(RefTotal("    return min(1.0, copter_pos[0])\n", kNan), 1.0);
  EXPECT_TRUE(std::isnan(RefTotal("    return min(copter_pos[0], 1.0)\n", kNan)));
  EXPECT_EQ(RefTotal("    return max(2.0, copter_pos[0], 3.0)\n", kNan), 3.0);
  // NaN is true
  EXPECT_EQ(RefTotal("    return 1.0 if copter_pos[0] else 2.0\n", kNan), 1.0);
  EXPECT_EQ(RefTotal("    return 1.0 if copter_pos[0] > 0 else 2.0\n", kNan), 2.0);
}

TEST(Reference, PythonControlFlow) {
  const std::string body =
      "    total = 0.0\n"
      "    for i in range(3):\n"
      "        if copter_pos[i] > 1.0:\n"
      "            return -1.0\n"
      "        total += copter_pos[i] * (i + 1)\n"
      "    a, b, c = copter_pos\n"
      "    both = a and b\n"
      "    either = 0.0 or c\n"
      "    return total + both + either\n";
  EXPECT_EQ(RefTotal(body, 2.0), -1.0);
  EXPECT_EQ(RefTotal(body, 0.5), 0.5 * 6 + 0.5 + 0.5);
  EXPECT_EQ(RefTotal(body, 0.0), 0.0);
  EXPECT_EQ(
      RefTotal(
          "    s = 0.0\n    for v in copter_pos[1:]:\n        s = s * 10.0 + v\n    return s\n",
          1.0),
      11.0);
  EXPECT_EQ(
      RefTotal("    t = (copter_pos[0], 2.0)\n    return t[1] + t[-2] + len(copter_pos)\n", 1.0),
      6.0);
}

TEST(Reference, ComponentsFromDictAndTerms) {
  RefResult r = Reference(
      "def reward_function(copter_pos):\n"
      "    a = copter_pos[0] * 2.0\n"
      "    return a + 1.0, {\"a\": a, \"b\": copter_pos[1]}\n",
      3.0);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.total, 7.0);
  ASSERT_EQ(r.components.size(), 2u);
  EXPECT_EQ(r.components[0].name, "a");
  EXPECT_EQ(r.components[0].value, 6.0);
  EXPECT_EQ(r.components[1].value, 3.0);

  r = Reference(
      "def reward_function(copter_pos):\n"
      "    near = 1.0 / (1.0 + abs(copter_pos[0]))\n"
      "    return near - 0.5 * copter_pos[1] ** 2\n",
      1.0);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.components.size(), 2u);
  EXPECT_EQ(r.components[0].name, "near");
  EXPECT_EQ(r.components[0].value, 0.5);
  EXPECT_EQ(r.components[1].value, 0.5);
}

TEST(Reference, HelpersDefaultsAndModuleConstants) {
  const RefResult r = Reference(
      "import math\nfrom math import pi\nSCALE = 2.0\n\n"
      "def bonus(z, low=0.5, high=SCALE):\n"
      "    if low <= z <= high:\n"
      "        return 1.0\n"
      "    return 0.0\n\n"
      "def reward_function(copter_pos):\n"
      "    return bonus(copter_pos[2]) + bonus(copter_pos[0], high=0.7) * pi + math.e * 0.0\n",
      0.6);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_DOUBLE_EQ(r.total, 1.0 + 3.14159265358979323846);
}

// A default value naming another parameter: Python evaluates defaults where
// the function is defined, so the name is unbound there (the checker lets it
// through; the reference reports it instead of guessing).
TEST(Reference, PythonWouldRaise) {
  const RefResult r = Reference(
      "def reward_function(copter_pos, a=2.0, k=a):\n"
      "    return copter_pos[0] * k\n",
      -1.0);
  EXPECT_EQ(r.status, RefResult::kPythonRaises) << r.error;
}

// --- compiled programs against the reference ---

struct Tally {
  int rewards = 0, envs = 0, values = 0, skipped_envs = 0, mismatched = 0, reported = 0;
  int within_tanh_bounds = 0;  // envs that agree only within the tanh bounds (kTanhUlps)
  std::map<std::string, int> skip_reasons;
};

void DiffOne(const std::string& id, const std::string& text, const tasks::TaskSpec& task,
             uint64_t seed, Tally& tally) {
  Compiled c = Compile(id, text, task);
  if (c.program == nullptr) return;
  runtime::ObsBatch obs(&c.layout, kEnvs);
  testing::FillEdgeObs(task, obs, seed);
  const testing::DiffSummary s = testing::DiffWithReference(c.front_end, task, *c.program, obs);
  ++tally.rewards;
  tally.envs += s.envs;
  tally.values += s.values;
  tally.skipped_envs += s.unsupported + s.python_raises;
  tally.within_tanh_bounds += s.within_tanh_bounds;
  if (!s.first_skip_reason.empty()) ++tally.skip_reasons[s.first_skip_reason];
  if (!s.agree()) {
    ++tally.mismatched;
    if (tally.reported++ < kMaxReported)
      ADD_FAILURE() << id << "\n" << text << "\n" << s.mismatches;
  }
}

void Print(const char* what, const Tally& t) {
  std::printf(
      "[reference] %s: %d rewards, %d envs, %d values compared, %d mismatched, %d envs within "
      "the tanh bounds, %d envs skipped\n",
      what, t.rewards, t.envs, t.values, t.mismatched, t.within_tanh_bounds, t.skipped_envs);
  for (const auto& [why, n] : t.skip_reasons)
    std::printf("[reference]   skipped: %s x%d\n", why.c_str(), n);
}

TEST(Reference, ShippedRewardsAgree) {
  Tally t;
  uint64_t seed = 1;
  for (const std::string& id : tasks::ListTaskIds()) {
    DiffOne("manual:" + id, testing::ReadFile(testing::Task(id).manual_reward), testing::Task(id),
            seed++, t);
  }
  const int manual = t.rewards;
  EXPECT_EQ(manual, static_cast<int>(tasks::ListTaskIds().size()));
  for (const auto& entry : fs::directory_iterator(fs::path(REWARDC_SOURCE_DIR) / "tests/golden")) {
    if (entry.path().extension() != ".py") continue;
    const std::string text = testing::ReadFile(entry.path());
    DiffOne("golden:" + entry.path().filename().string(), text,
            testing::Task(testing::GoldenTask(text)), seed++, t);
  }
  const int golden = t.rewards - manual;
  EXPECT_GE(golden, 8);  // the clean_* and warning-only files
  int corpus = 0;
  for (const testing::CorpusRow& row : testing::CorpusIndex()) {
    const int before = t.rewards;
    DiffOne("corpus:" + row.file,
            testing::ReadFile(testing::SharedDir() / "corpus/paper" / row.file),
            testing::Task(row.task), seed++, t);
    corpus += t.rewards - before;
  }
  if (!testing::SharedDir().empty()) {
    EXPECT_GE(corpus, 20);
  }
  Print(testing::SharedDir().empty() ? "manual + golden (no ../shared)"
                                     : "manual + golden + paper corpus",
        t);
  EXPECT_EQ(t.mismatched, 0);
  // nearly every env is compared (a few rewards read NaN into a helper that Python would reject)
  EXPECT_GE(t.envs, t.rewards * kEnvs * 9 / 10);
}

TEST(Reference, RandomProgramsAgree) {
  Tally t;
  int not_compiled = 0;
  for (const std::string& id : tasks::ListTaskIds()) {
    const tasks::TaskSpec& task = testing::Task(id);
    for (int i = 0; i < kRandomProgramsPerTask; ++i) {
      const uint64_t seed = std::hash<std::string>{}(id) ^ (0x2545F4914F6CDD1Dull * (i + 1));
      testing::RandomProgramOptions options;
      options.statements = 4 + i % 10;
      options.max_depth = 2 + i % 3;
      const std::string text = testing::RandomProgram(task, seed, options);
      const int before = t.rewards;
      DiffOne(fmt::format("random:{}#{}", id, i), text, task, seed, t);
      if (t.rewards == before && ++not_compiled <= kMaxReported) {
        ADD_FAILURE() << "generated program does not compile:\n" << text;
      }
    }
  }
  Print("random programs", t);
  EXPECT_EQ(not_compiled, 0);
  EXPECT_EQ(t.mismatched, 0);
  EXPECT_EQ(t.rewards, kRandomProgramsPerTask * static_cast<int>(tasks::ListTaskIds().size()));
  EXPECT_EQ(t.skipped_envs, 0);
}

// The generator's wider language (random_program.h): matrices and index
// lists, batched torch code, and both, each on every task.
TEST(Reference, RandomMatrixAndTorchProgramsAgree) {
  constexpr int kPerMode = 60;
  Tally t;
  int not_compiled = 0, torch_style = 0;
  for (const std::string& id : tasks::ListTaskIds()) {
    const tasks::TaskSpec& task = testing::Task(id);
    for (int mode = 1; mode <= 3; ++mode) {
      for (int i = 0; i < kPerMode; ++i) {
        const uint64_t seed =
            std::hash<std::string>{}(id) ^ (0x9E3779B97F4A7C15ull * (mode * 1000 + i + 1));
        testing::RandomProgramOptions options;
        options.statements = 4 + i % 10;
        options.max_depth = 2 + i % 3;
        options.matrices = (mode & 1) != 0;
        options.torch = (mode & 2) != 0;
        const std::string text = testing::RandomProgram(task, seed, options);
        const FrontEnd fe = RunFrontEnd("random.py", text, task);
        torch_style += fe.check.torch_style ? 1 : 0;
        const int before = t.rewards;
        DiffOne(fmt::format("random:{}#{}/{}", id, mode, i), text, task, seed, t);
        if (t.rewards == before && ++not_compiled <= kMaxReported) {
          ADD_FAILURE() << "generated program does not compile:\n"
                        << text << "\n"
                        << testing::Rendered(fe);
        }
      }
    }
  }
  Print("random programs with matrices / in torch style", t);
  const int n = 3 * kPerMode * static_cast<int>(tasks::ListTaskIds().size());
  EXPECT_EQ(not_compiled, 0);
  EXPECT_EQ(t.mismatched, 0);
  EXPECT_EQ(t.rewards, n);
  EXPECT_EQ(t.skipped_envs, 0);
  EXPECT_EQ(torch_style, 2 * n / 3);  // the checker reads modes 2 and 3 as torch code
}

// Every entry of the builtin table, in every library that has it, as an
// attribute call, a method, or a name imported with `from ... import`, on
// scalar, vector and truth-value arguments: the compiled program agrees with
// the reference.
std::vector<std::string> BuiltinCalls(const Builtin& b, const std::string& f) {
  const bool method = b.library == Library::kMethod;
  auto call = [&](const std::string& receiver, const std::string& args) {
    if (method) return receiver + "." + b.name + "(" + args + ")";
    return f + "(" + receiver + (args.empty() ? "" : ", " + args) + ")";
  };
  switch (b.rule) {
    case ShapeRule::kConstant: return {f + " * x"};
    case ShapeRule::kElementwise1:
      if (b.op == BuiltinOp::kFloat && !method)
        return {call("x", ""), call("v", ""), f + "(\"-inf\") * x"};
      return {call("x", ""), call("v", ""), call("(v > w)", "")};
    case ShapeRule::kElementwise2:
      if (method) return {call("x", "y"), call("v", "2.0"), call("v", "w")};
      if (b.op == BuiltinOp::kFullLike) return {call("x", "y"), call("v", "y"), call("v", "w")};
      return {call("x", "y"), call("v", "w"), call("v", "y"), call("x", "w"),
              call("(v > w)", "(x > 0.5)")};
    case ShapeRule::kElementwise3:
      if (b.op == BuiltinOp::kWhere) {
        return {call("(x > y)", "x, y"), call("(v > w)", "v, w"), call("(x > 0.0)", "v, 0.5"),
                call("v", "w, x")};
      }
      if (b.keywords.empty())
        return {call("v", "-1.0, 1.0"), call("x", "y, 2.0"), call("v", "w, 3.0")};
      return {call("v", "min=-0.5"), call("v", "max=0.5"), call("x", "min=y, max=2.0"),
              method ? call("v", "-1.0, 1.0") : call("v", "-1.0, w")};
    case ShapeRule::kReduce: {
      std::vector<std::string> out = {call("v", ""), call("q", ""), call("(v > w)", "")};
      const std::string axis = b.library == Library::kTorch ? "dim=-1"
                               : method                     ? "dim=-1"
                                                            : "axis=-1";
      if (b.library == Library::kTorch && (b.op == BuiltinOp::kMax || b.op == BuiltinOp::kMin)) {
        out.push_back("sum(" + call("v", axis) + ")");  // (values, indices)
        out.push_back("sum(" + call("(v > w)", axis) + ")");
      } else if (b.op != BuiltinOp::kNorm) {
        out.push_back(call("v", axis));
      }
      if (b.op == BuiltinOp::kNorm) {
        const bool p = std::find(b.keywords.begin(), b.keywords.end(), "p") != b.keywords.end();
        const std::string ord = p ? "p" : "ord";
        for (const char* o : {"1", "2", "np.inf", "-np.inf"})
          out.push_back(call("v", ord + "=" + o));
        if (!method) out.push_back(call("v", "np.inf"));
      }
      if (b.library == Library::kTorch && (b.op == BuiltinOp::kMax || b.op == BuiltinOp::kMin)) {
        out.push_back(call("v", "w"));  // elementwise
      }
      if (!method) out.push_back(call("x", ""));
      return out;
    }
    case ShapeRule::kDot: return {call("v", "w"), call("q", "q")};
    case ShapeRule::kCross: return {call("v", "w")};
    case ShapeRule::kArray: return {f + "([x, y, 1.0])", f + "(v)"};
    case ShapeRule::kFill: return {f + "(3) + v", f + "((4,)) * q"};
    case ShapeRule::kLike: return {f + "(v) + v", f + "(x) + x"};
    case ShapeRule::kVariadicMinMax: return {f + "(x, y)", f + "(x, y, 1.0)", f + "(v)", f + "(q)"};
    case ShapeRule::kPySum: return {f + "(v)", f + "([x, y, 1.0])", f + "(q)"};
    case ShapeRule::kLen: return {f + "(v) * x"};
    case ShapeRule::kStack: {
      const std::string dim = b.library == Library::kTorch ? "dim=-1" : "axis=-1";
      if (b.op == BuiltinOp::kStack)
        return {f + "([x, y, x * y], " + dim + ") + v", "np.sum(" + f + "([x, (x > y)], -1))"};
      return {"np.sum(" + f + "([v, w, q], " + dim + "))",
              f + "((v, w)" + (b.library == Library::kTorch ? ", 1" : "") + ")" +
                  (b.library == Library::kTorch ? "[:, 3]" : "[3]")};
    }
    case ShapeRule::kAxis:
      if (b.op == BuiltinOp::kUnsqueeze) {
        return {"np.sum(" + call("x", "-1") + " * v)", "np.sum(" + call("x", "1") + " + w)",
                call("(x > y)", "dim=-1") + " * 2.0", call("np.array([1.5])", "0") + " + v"};
      }
      return {call("np.array([x])", "") + " * v", call("np.array([y])", "-1"), call("v", "-1"),
              call("x", "")};
    case ShapeRule::kIsaacGym: {
      const std::string other = "np.array([x, y, 1.0, 0.5])";
      switch (b.op) {
        case BuiltinOp::kQuatMul:
        case BuiltinOp::kQuatDiffRad: return {f + "(q, q)", f + "(q, " + other + ")"};
        case BuiltinOp::kQuatConjugate:
        case BuiltinOp::kQuatUnit: return {f + "(q)", f + "(" + other + ")"};
        case BuiltinOp::kQuatAxis: return {f + "(q)", f + "(q, 1)", f + "(q, axis=2)"};
        case BuiltinOp::kNormalize: return {f + "(v)", f + "(q)", f + "(v, eps=0.5)", f + "(v, x)"};
        case BuiltinOp::kTfApply: return {f + "(q, v, w)"};
        case BuiltinOp::kTensorClamp:
        case BuiltinOp::kScale:
        case BuiltinOp::kUnscale:
          return {f + "(v, w, 2.0)", f + "(x, y, 1.0)", f + "(v, -1.0, w)", f + "(x, v, w)"};
        case BuiltinOp::kNormalizeAngle: return {f + "(x)", f + "(v)"};
        case BuiltinOp::kGetEulerXyz: return {"sum(" + f + "(q))", f + "(" + other + ")[1]"};
        case BuiltinOp::kQuatFromEulerXyz: return {f + "(x, y, 1.0)"};
        case BuiltinOp::kQuatFromAngleAxis: return {f + "(x, v)"};
        default: return {f + "(q, v)"};  // quat_apply, quat_rotate, quat_rotate_inverse
      }
    }
  }
  return {};
}

TEST(Reference, EveryBuiltinAgrees) {
  const tasks::TaskSpec& task = testing::Task("quadcopter/hovering");
  Tally t;
  int calls = 0;
  std::vector<std::string> not_compiled;
  for (const Builtin& b : AllBuiltins()) {
    // the spellings: np.f / torch.f / math.f / f / x.f, and imported by name
    std::vector<std::pair<std::string, std::string>> spellings;  // (import line, callee)
    const std::string prefix = LibraryPrefix(b.library);
    if (b.library == Library::kMethod) {
      spellings.push_back({"", ""});
    } else {
      spellings.push_back({"", prefix + b.name});
      if (b.library != Library::kBuiltins && b.library != Library::kIsaacGym) {
        const std::string name = b.name;
        const size_t dot = name.rfind('.');
        const std::string module = std::string(ModuleName(b.library)) +
                                   (dot == std::string::npos ? "" : "." + name.substr(0, dot));
        spellings.push_back(
            {"from " + module + " import " + name.substr(dot + 1) + " as imported_f\n",
             "imported_f"});
      }
    }
    for (const auto& [import, callee] : spellings) {
      for (const std::string& expr : BuiltinCalls(b, callee)) {
        // torch code reads a component as `x[:, k]` (`x[k]` would be env k: E0309)
        const bool torch = b.library == Library::kTorch || b.library == Library::kMethod ||
                           b.library == Library::kIsaacGym ||
                           (expr + import).find("torch") != std::string::npos;
        const std::string text = std::string("import math\nimport numpy as np\n") +
                                 (torch ? "import torch\n" : "") + import +
                                 "\ndef reward_function(copter_pos, target_pos, actions):\n" +
                                 (torch ? "    x = copter_pos[:, 0]\n    y = target_pos[:, 1]\n"
                                        : "    x = copter_pos[0]\n    y = target_pos[1]\n") +
                                 "    v = copter_pos\n"
                                 "    w = target_pos\n    q = actions\n"
                                 "    r = " +
                                 expr +
                                 "\n"
                                 "    return np.sum(r) + 0.5 * x\n";
        ++calls;
        Compiled c = Compile("builtin.py", text, task);
        if (c.program == nullptr) {
          not_compiled.push_back(expr);
          continue;
        }
        // a tuple result (torch.max(x, dim)): sum its two parts instead
        runtime::ObsBatch obs(&c.layout, kEnvs);
        testing::FillEdgeObs(task, obs, 1000 + calls);
        const testing::DiffSummary s =
            testing::DiffWithReference(c.front_end, task, *c.program, obs);
        ++t.rewards;
        t.envs += s.envs;
        t.values += s.values;
        t.skipped_envs += s.unsupported + s.python_raises;
        if (!s.first_skip_reason.empty()) ++t.skip_reasons[s.first_skip_reason];
        if (!s.agree()) {
          ++t.mismatched;
          if (t.reported++ < kMaxReported) ADD_FAILURE() << text << "\n" << s.mismatches;
        }
      }
    }
  }
  Print("builtin table", t);
  std::printf("[reference]   %d calls, %zu rejected by the checker:", calls, not_compiled.size());
  for (const std::string& e : not_compiled) std::printf(" %s;", e.c_str());
  std::printf("\n");
  EXPECT_EQ(t.mismatched, 0);
  EXPECT_GT(t.rewards, 500);
}

// The printer keeps a program's meaning: printed and recompiled, it still
// agrees with the reference run on the original tree.
TEST(Reference, PrintedRandomProgramsAgree) {
  Tally t;
  const tasks::TaskSpec& task = testing::Task("quadcopter/hovering");
  for (int i = 0; i < 300; ++i) {
    const uint64_t seed = 0xC0FFEEull + 7919ull * i;
    const std::string text = testing::RandomProgram(task, seed);
    const FrontEnd original = RunFrontEnd("random.py", text, task);
    ASSERT_TRUE(original.ok()) << text;
    const std::string printed = PrintModule(original.module);
    Compiled c = Compile("printed.py", printed, task);
    ASSERT_NE(c.program, nullptr) << printed << "\n" << testing::Rendered(c.front_end);
    runtime::ObsBatch obs(&c.layout, kEnvs);
    testing::FillEdgeObs(task, obs, seed);
    const testing::DiffSummary s = testing::DiffWithReference(original, task, *c.program, obs,
                                                              /*components_by_position=*/true);
    ++t.rewards;
    t.envs += s.envs;
    if (!s.agree() && t.reported++ < kMaxReported) {
      ADD_FAILURE() << "original:\n" << text << "\nprinted:\n" << printed << "\n" << s.mismatches;
    }
  }
  EXPECT_EQ(t.envs, 300 * kEnvs);
}

}  // namespace
}  // namespace rewardc::compiler::reference_test
