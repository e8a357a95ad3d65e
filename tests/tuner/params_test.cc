#include "tuner/params.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "compiler/compile.h"
#include "compiler/rewrite.h"
#include "compiler/spec.h"
#include "tasks/task_spec.h"

namespace rewardc::tuner {
namespace {

// The example reward's layout is what the tests below refer to by position.
constexpr char kReward[] = R"(import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels, actions):
    # distance term
    distance = np.linalg.norm(target_pos - copter_pos)
    distance_reward = 5.0 / (1.0 + distance)
    height = copter_pos[2]
    height_reward = (1.0 if height >= 0.8 else 0.0) * (1.0 if height <= 3.0 else 0.0)
    angular_penalty = 6.0 * np.sum(np.abs(copter_angvels))   # heavy
    zero_term = 0.0 * np.sum(np.abs(actions))
    total = distance_reward + height_reward - angular_penalty + zero_term
    return total, {"d": distance_reward, "h": height_reward, "a": -angular_penalty, "z": zero_term}
)";

tasks::TaskSpec Hovering() {
  tasks::LoadResult r = tasks::LoadTask("quadcopter/hovering");
  EXPECT_TRUE(r.spec.has_value());
  return *r.spec;
}

// The success formulas' predicates of a task, compiled as design/ does it
// for the tuner. The programs live in *spec.
std::vector<GoalBound> FormulaBoundsOf(const tasks::TaskSpec& task, compiler::CompiledSpec* spec) {
  *spec = compiler::CompileSpec(task, compiler::MakeLayout(task));
  std::vector<GoalPredicate> predicates;
  for (const compiler::CompiledGoal& g : spec->goals) {
    for (const auto& signal : g.signals)
      predicates.push_back({signal.get(), "the formula of " + g.name});
  }
  return FormulaBounds(predicates);
}

const runtime::Param* Find(const runtime::Program& p, int line, int column) {
  for (const runtime::Param& q : p.params)
    if (q.line == line && q.column == column) return &q;
  return nullptr;
}

TEST(MakeBounds, LogScaleKeepsTheSign) {
  SelectOptions o;
  o.factor = 10;
  TunableParam p = MakeBounds(0.5, o);
  EXPECT_EQ(p.scale, Scale::kLog);
  EXPECT_DOUBLE_EQ(p.lower, 0.05);
  EXPECT_DOUBLE_EQ(p.upper, 5.0);
  EXPECT_DOUBLE_EQ(SearchLower(p), -1.0);
  EXPECT_DOUBLE_EQ(SearchUpper(p), 1.0);
  EXPECT_DOUBLE_EQ(ToSearch(p, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(ToValue(p, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(ToValue(p, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(ToValue(p, -1.0), 0.05);

  TunableParam n = MakeBounds(-2.0, o);
  EXPECT_DOUBLE_EQ(n.lower, -20.0);
  EXPECT_DOUBLE_EQ(n.upper, -0.2);
  EXPECT_LT(SearchLower(n), SearchUpper(n));
  for (double t : {-1.0, -0.3, 0.0, 0.7, 1.0}) EXPECT_LT(ToValue(n, t), 0.0) << t;
  EXPECT_DOUBLE_EQ(ToValue(n, 1.0), -20.0);
}

TEST(MakeBounds, TheDefaultRangeSpansTwoDecadesEachWay) {
  TunableParam p = MakeBounds(6.0, SelectOptions{});
  EXPECT_DOUBLE_EQ(p.lower, 0.06);
  EXPECT_DOUBLE_EQ(p.upper, 600.0);
  EXPECT_DOUBLE_EQ(SearchLower(p), -2.0);
  EXPECT_DOUBLE_EQ(SearchUpper(p), 2.0);
}

TEST(MakeBounds, ZeroGetsALinearAbsoluteRange) {
  SelectOptions o;
  o.zero_range = 2.0;
  TunableParam z = MakeBounds(0.0, o);
  EXPECT_EQ(z.scale, Scale::kLinear);
  EXPECT_DOUBLE_EQ(z.lower, -2.0);
  EXPECT_DOUBLE_EQ(z.upper, 2.0);
  EXPECT_DOUBLE_EQ(ToValue(z, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(ToValue(z, -1.5), -1.5);
  EXPECT_DOUBLE_EQ(ToValue(z, 5.0), 2.0);  // clamped into the box
}

TEST(MakeBounds, ValuesAreRoundedToFourDigits) {
  SelectOptions o;
  o.factor = 10;
  TunableParam p = MakeBounds(0.3, o);
  const double v = ToValue(p, 0.123456);
  EXPECT_EQ(v, RoundSignificant(v, 4));
  EXPECT_EQ(RoundSignificant(1.23456, 4), 1.235);
  EXPECT_EQ(RoundSignificant(-0.000123456, 2), -0.00012);
}

TEST(PromptNumbers, ReadsTheTaskText) {
  const std::vector<double> n = PromptNumbers(Hovering().prompt);
  auto has = [&](double v) {
    for (double x : n)
      if (std::fabs(x - v) < 1e-12) return true;
    return false;
  };
  EXPECT_TRUE(has(0.8));
  EXPECT_TRUE(has(3.0));
  EXPECT_TRUE(has(2.0));
  EXPECT_TRUE(has(28));
  EXPECT_FALSE(has(6.0));
}

TEST(SelectParams, WeightsByDefaultGoalBoundsStay) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py", kReward, task);
  ASSERT_TRUE(c.program);
  std::vector<TunableParam> sel;
  std::vector<FixedLiteral> fixed;
  ASSERT_TRUE(SelectParams(c.program->params, task, SelectOptions{}, &sel, &fixed).ok());
  // 5.0 and 6.0 are weights, and so is the zero weight (a linear range):
  // tuned whatever their values, 0 included (the prompt says "(0, 0, 1)")
  std::vector<double> values;
  for (const TunableParam& p : sel) {
    EXPECT_EQ(p.role, "weight");
    values.push_back(p.original);
  }
  EXPECT_EQ(values, (std::vector<double>{5.0, 6.0, 0.0}));
  EXPECT_EQ(sel[2].scale, Scale::kLinear);
  // every other literal is listed with its reason, in source order
  EXPECT_EQ(fixed.size() + sel.size(), c.program->params.size());
  for (size_t i = 1; i < fixed.size(); ++i)
    EXPECT_LT(std::tie(fixed[i - 1].line, fixed[i - 1].column),
              std::tie(fixed[i].line, fixed[i].column));
  // 0.8 and 3.0 are compared with the height as the prompt's goal says
  const FixedLiteral* low = nullptr;
  for (const FixedLiteral& f : fixed) {
    EXPECT_FALSE(f.reason.empty());
    if (f.value == 0.8 || f.value == 3.0) {
      EXPECT_EQ(f.why, FixedReason::kGoalBound) << f.value;
      EXPECT_NE(f.reason.find("copter_pos[2]"), std::string::npos) << f.reason;
      EXPECT_NE(f.reason.find("prompt's goal"), std::string::npos) << f.reason;
      if (f.value == 0.8) low = &f;
    } else {
      EXPECT_EQ(f.why, FixedReason::kRole) << f.value << " " << f.role;
      EXPECT_NE(f.reason.find("not a weight"), std::string::npos) << f.reason;
    }
  }
  ASSERT_NE(low, nullptr);
  EXPECT_EQ(low->line, 9);
  EXPECT_EQ(low->column, 39);
  EXPECT_NE(low->reason.find("--params 9:39"), std::string::npos) << low->reason;
}

// The reward of the issue: its wrong weights, 2.0 and 3.0, are numbers of
// the hovering prompt (the target height 2, the height limit 3.0).
constexpr char kPromptNumbers[] = R"(import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels, actions):
    distance = np.linalg.norm(target_pos - copter_pos)
    distance_reward = 1.0 / (1.0 + distance)
    band = 1.0 if 0.8 <= copter_pos[2] <= 3.0 else 0.0
    spin = 2.0 * np.sum(np.abs(copter_angvels))
    effort = 3.0 * np.sum(np.abs(actions)) / 4.0
    return distance_reward + band - spin - effort
)";

TEST(SelectParams, WeightsThatEqualPromptNumbersAreTuned) {
  const tasks::TaskSpec task = Hovering();
  const std::vector<double> prompt = PromptNumbers(task.prompt);
  for (double v : {1.0, 2.0, 3.0, 0.8})
    EXPECT_NE(std::find(prompt.begin(), prompt.end(), v), prompt.end()) << v;
  compiler::Compiled c = compiler::Compile("r.py", kPromptNumbers, task);
  ASSERT_TRUE(c.program);
  std::vector<TunableParam> sel;
  std::vector<FixedLiteral> fixed;
  ASSERT_TRUE(SelectParams(c.program->params, task, SelectOptions{}, &sel, &fixed).ok());
  std::vector<double> values;
  for (const TunableParam& p : sel) values.push_back(p.original);
  EXPECT_EQ(values, (std::vector<double>{1.0, 2.0, 3.0}));
  // 4.0 divides the effort term that 3.0 already scales; 0.8 and 3.0 bound the height
  int same = 0, bounds = 0;
  for (const FixedLiteral& f : fixed) {
    if (f.why == FixedReason::kSameProduct) {
      ++same;
      EXPECT_EQ(f.value, 4.0);
      EXPECT_NE(f.reason.find("9:14"), std::string::npos) << f.reason;  // the 3.0
    }
    if (f.why == FixedReason::kGoalBound) {
      ++bounds;
      EXPECT_TRUE(f.value == 0.8 || f.value == 3.0) << f.value;
      EXPECT_EQ(f.line, 7);
    }
  }
  EXPECT_EQ(same, 1);
  EXPECT_EQ(bounds, 2);
  // the default range reaches a weight 100 times too heavy
  const TunableParam& spin = sel[1];
  EXPECT_LE(spin.lower, 2.0 / 100);
  EXPECT_GE(spin.upper, 2.0 * 100);
  EXPECT_EQ(spin.scale, Scale::kLog);
  // both can be tuned anyway: one factor per term only by default
  SelectOptions all;
  all.one_per_product = false;
  ASSERT_TRUE(SelectParams(c.program->params, task, all, &sel).ok());
  EXPECT_EQ(sel.size(), 4u);
}

TEST(SelectParams, SuccessFormulaBoundsNeedTheSameObservables) {
  // 0.2 against the distance is Goal 1's bound, 0.5 against the height
  // Goal 2's; 0.5 against x is a threshold of the reward's own
  constexpr char reward[] = R"(import numpy as np


def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(target_pos - copter_pos)
    close = 1.0 if d <= 0.2 else 0.0
    safe = 1.0 if copter_pos[2] > 0.5 else 0.0
    east = 1.0 if copter_pos[0] > 0.5 else 0.0
    return close + safe + east - d
)";
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py", reward, task);
  ASSERT_TRUE(c.program);
  SelectOptions o;
  o.roles = {"threshold"};
  compiler::CompiledSpec spec;
  o.formula_bounds = FormulaBoundsOf(task, &spec);
  // Goal 1's 0.2 over both positions; Goal 2's 0.5 and 5.0 over the height
  ASSERT_EQ(o.formula_bounds.size(), 3u);
  EXPECT_EQ(o.formula_bounds[0].value, 0.2);
  EXPECT_EQ(o.formula_bounds[0].observables.size(), 6u);
  EXPECT_EQ(o.formula_bounds[1].observables, std::vector<std::string>{"copter_pos[2]"});
  std::vector<TunableParam> sel;
  std::vector<FixedLiteral> fixed;
  ASSERT_TRUE(SelectParams(c.program->params, task, o, &sel, &fixed).ok());
  ASSERT_EQ(sel.size(), 1u);
  EXPECT_EQ(sel[0].original, 0.5);
  EXPECT_EQ(sel[0].line, 8);
  int bounds = 0;
  for (const FixedLiteral& f : fixed) {
    if (f.why != FixedReason::kGoalBound) continue;
    ++bounds;
    EXPECT_NE(f.reason.find("the formula of Goal " + std::string(f.line == 6 ? "1" : "2")),
              std::string::npos)
        << f.reason;
  }
  EXPECT_EQ(bounds, 2);
  // the prompt's numbers alone do not fix them: the prompt mentions neither
  std::vector<FixedLiteral> prompt_only;
  SelectOptions p = o;
  p.formula_bounds.clear();
  ASSERT_TRUE(SelectParams(c.program->params, task, p, &sel, &prompt_only).ok());
  EXPECT_EQ(sel.size(), 3u);
  // without the rule, every threshold is tuned
  o.fix_goal_bounds = false;
  ASSERT_TRUE(SelectParams(c.program->params, task, o, &sel).ok());
  EXPECT_EQ(sel.size(), 3u);
}

TEST(SelectParams, ThresholdsKeepTheGoalsHeightBand) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py", kReward, task);
  ASSERT_TRUE(c.program);
  SelectOptions o;
  o.roles = {"threshold"};
  std::vector<TunableParam> sel;
  std::vector<FixedLiteral> fixed;
  const std::string error = SelectParams(c.program->params, task, o, &sel, &fixed).message();
  EXPECT_NE(error.find("no parameter to tune"), std::string::npos);  // 0.8 and 3.0 are all there is
  EXPECT_TRUE(sel.empty());
  EXPECT_FALSE(fixed.empty());  // and the reasons come back with the error
  EXPECT_NE(SelectionReport(sel, fixed).find("goal bound"), std::string::npos);
  o.fix_goal_bounds = false;
  ASSERT_TRUE(SelectParams(c.program->params, task, o, &sel).ok());
  EXPECT_EQ(sel.size(), 2u);
}

TEST(SelectionReport, ListsWhatIsTunedAndWhy) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py", kPromptNumbers, task);
  ASSERT_TRUE(c.program);
  std::vector<TunableParam> sel;
  std::vector<FixedLiteral> fixed;
  ASSERT_TRUE(SelectParams(c.program->params, task, SelectOptions{}, &sel, &fixed).ok());
  const std::string text = SelectionReport(sel, fixed);
  EXPECT_NE(text.find("tuning 3 parameters"), std::string::npos) << text;
  EXPECT_NE(text.find("[0.02, 200] log"), std::string::npos) << text;  // 2.0 and its range
  EXPECT_NE(text.find("8:12"), std::string::npos) << text;
  EXPECT_NE(text.find("kept as written (" + std::to_string(fixed.size()) + ")"), std::string::npos)
      << text;
  for (const FixedLiteral& f : fixed) EXPECT_NE(text.find(f.reason), std::string::npos) << text;
}

TEST(SelectParams, ExplicitByPositionAndName) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py", kReward, task);
  ASSERT_TRUE(c.program);
  const runtime::Param* band = Find(*c.program, 9, 39);  // 0.8, a goal bound
  ASSERT_NE(band, nullptr) << compiler::DumpProgram(*c.program, *c.front_end.source);
  const runtime::Param* spin = Find(*c.program, 10, 23);  // 6.0
  ASSERT_NE(spin, nullptr);
  SelectOptions o;
  o.explicit_params = {"9:39", spin->name};
  std::vector<TunableParam> sel;
  ASSERT_TRUE(SelectParams(c.program->params, task, o, &sel).ok());
  ASSERT_EQ(sel.size(), 2u);
  EXPECT_EQ(sel[0].original, 0.8);  // listed explicitly, so tuned though a goal bound
  EXPECT_EQ(sel[1].original, 6.0);
  EXPECT_EQ(sel[1].line, 10);
  o.explicit_params = {"nonexistent"};
  EXPECT_NE(SelectParams(c.program->params, task, o, &sel).message().find("no parameter"),
            std::string::npos);
  // the zero weight by position: a linear range
  o.explicit_params = {"11:17"};
  ASSERT_TRUE(SelectParams(c.program->params, task, o, &sel).ok());
  ASSERT_EQ(sel.size(), 1u);
  EXPECT_EQ(sel[0].scale, Scale::kLinear);
}

TEST(SelectParams, RewrittenSourceChangesOnlyTheTunedLiterals) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py", kReward, task);
  ASSERT_TRUE(c.program);
  std::vector<TunableParam> sel;
  ASSERT_TRUE(SelectParams(c.program->params, task, SelectOptions{}, &sel).ok());
  std::vector<runtime::Param> params = c.program->params;
  for (const TunableParam& p : sel) {
    if (p.original != 0) params[p.index].value = ToValue(p, p.original == 6.0 ? -0.75 : 0.5);
  }
  const std::string text = compiler::RewriteParams(*c.front_end.source, params);
  // 6.0 -> 6 * 10^-0.75 = 1.067 (4 digits); 5.0 -> 5 * 10^0.5 = 15.81
  std::string expected = kReward;
  expected.replace(expected.find("6.0 *"), 3, "1.067");
  expected.replace(expected.find("5.0 /"), 3, "15.81");
  EXPECT_EQ(text, expected);
  // and it compiles, with the new values as its literals
  compiler::Compiled again = compiler::Compile("tuned.py", text, task);
  ASSERT_TRUE(again.program);
  ASSERT_EQ(again.program->params.size(), c.program->params.size());
  for (size_t i = 0; i < params.size(); ++i)
    EXPECT_EQ(again.program->params[i].original, params[i].value) << i;
}

// A task constant the reward reads is selected like a literal of the same
// role, named by its name (its position is the task file's, not the reward's).
TEST(SelectParams, TaskConstantsLikeLiterals) {
  tasks::LoadResult r = tasks::LoadTaskFromString(R"toml(id = "toy/scales"
robot = "toy"
title = "Scales"

[prompt]
environment = "a point"
goals = ["reach the target"]

[[observables]]
name = "pos"
type = "vec3"
unit = "m"
meaning = "position"

[constants]
rew_scales = { near = 2.5, far = 0.5 }
margin = 0.1
)toml",
                                                  "<toy>");
  ASSERT_TRUE(r.spec.has_value()) << tasks::ToString(r.errors.at(0));
  const tasks::TaskSpec& task = *r.spec;
  compiler::Compiled c =
      compiler::Compile("r.py",
                        "import numpy as np\n"
                        "\n"
                        "def compute_reward(pos, rew_scales, margin):\n"
                        "    d = np.linalg.norm(pos)\n"
                        "    return rew_scales[\"near\"] / (margin + d) - 0.3 * d\n",
                        task);
  ASSERT_TRUE(c.program) << compiler::DumpProgram(*c.program, *c.front_end.source);
  std::vector<TunableParam> sel;
  std::vector<FixedLiteral> fixed;
  ASSERT_TRUE(SelectParams(c.program->params, task, SelectOptions{}, &sel, &fixed).ok());
  std::vector<std::string> names;
  for (const TunableParam& p : sel) names.push_back(p.name);
  EXPECT_NE(std::find(names.begin(), names.end(), "rew_scales.near"), names.end());
  for (const TunableParam& p : sel) {
    if (p.name != "rew_scales.near") continue;
    EXPECT_TRUE(p.task_constant);
    EXPECT_EQ(p.line, 16);
    EXPECT_EQ(p.original, 2.5);
  }
  // margin is an offset: kept, with the way to tune it by name
  auto m = std::find_if(fixed.begin(), fixed.end(),
                        [](const FixedLiteral& f) { return f.name == "margin"; });
  ASSERT_NE(m, fixed.end());
  EXPECT_TRUE(m->task_constant);
  EXPECT_NE(m->reason.find("--params margin"), std::string::npos) << m->reason;
  const std::string report = SelectionReport(sel, fixed);
  EXPECT_NE(report.find("task 16:"), std::string::npos) << report;
  // by name; the task file's position names no literal of the reward
  SelectOptions o;
  o.explicit_params = {"margin"};
  ASSERT_TRUE(SelectParams(c.program->params, task, o, &sel).ok());
  ASSERT_EQ(sel.size(), 1u);
  EXPECT_EQ(sel[0].original, 0.1);
  o.explicit_params = {"17:10"};
  EXPECT_FALSE(SelectParams(c.program->params, task, o, &sel).ok());
}

}  // namespace
}  // namespace rewardc::tuner
