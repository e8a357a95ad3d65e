// Tests for tasks/task_spec: the nine shipped task files, and one test per
// class of malformed input, each checking the reported line.
#include "tasks/task_spec.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace rewardc::tasks {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAreArray;
using ::testing::HasSubstr;

// --- shipped tasks -----------------------------------------------------------

const std::vector<std::string> kShippedIds = {
    "manipulator/ball_balancing", "manipulator/ball_catching",    "manipulator/ball_pushing",
    "quadcopter/hovering",        "quadcopter/velocity_tracking", "quadcopter/wind_field",
    "quadruped/running",          "quadruped/velocity_tracking",  "quadruped/walking_to_target",
};

// The observables each task declares, as the paper's prompts name them
// (corpus/paper/README.md), with their types in this project's spelling.
using ObsList = std::vector<std::pair<std::string, std::string>>;
const std::map<std::string, ObsList>& PaperObservables() {
  static const ObsList kQuadruped = {{"robot_pos", "vec3"},
                                     {"robot_rot", "quat"},
                                     {"robot_linvel", "vec3"},
                                     {"robot_angvel", "vec3"},
                                     {"actions", "vec12"}};
  static const auto kWith = [](ObsList list, std::pair<std::string, std::string> extra) {
    list.push_back(std::move(extra));
    return list;
  };
  static const ObsList kCopterTarget = {{"copter_pos", "vec3"}, {"copter_rot", "quat"},
                                        {"target_pos", "vec3"}, {"copter_angvels", "vec3"},
                                        {"actions", "vec4"},    {"copter_linvels", "vec3"}};
  static const std::map<std::string, ObsList> kTable = {
      {"manipulator/ball_catching",
       {{"ball_pos", "vec3"},
        {"ball_vel", "vec3"},
        {"container_pos", "vec3"},
        {"container_rot", "quat"}}},
      {"manipulator/ball_balancing",
       {{"ball_pos", "vec3"}, {"ball_vel", "vec3"}, {"tray_pos", "vec3"}, {"tray_rot", "quat"}}},
      // ball_start_pos is not in the paper's prompt: its printed manual reward
      // reads it (as ball_init_pos; docs/fidelity-arm.md)
      {"manipulator/ball_pushing",
       {{"gripper_pos", "vec3"},
        {"ball_pos", "vec3"},
        {"hole_pos", "vec3"},
        {"ball_start_pos", "vec3"},
        {"ball_vel", "vec3"}}},
      {"quadruped/velocity_tracking", kWith(kQuadruped, {"target_vel", "vec3"})},
      {"quadruped/running", kQuadruped},
      {"quadruped/walking_to_target", kWith(kQuadruped, {"target_pos", "vec3"})},
      {"quadcopter/hovering", kCopterTarget},
      {"quadcopter/wind_field", kCopterTarget},
      {"quadcopter/velocity_tracking",
       {{"copter_pos", "vec3"},
        {"copter_rot", "quat"},
        {"target_vel", "vec3"},
        {"copter_angvels", "vec3"},
        {"actions", "vec4"},
        {"copter_linvels", "vec3"}}},
  };
  return kTable;
}

std::string Render(const LoadResult& result) {
  std::string out;
  for (const TaskError& e : result.errors) out += ToString(e) + "\n";
  return out;
}

// Identifiers in an STL formula or metric expression.
std::set<std::string> Identifiers(const std::string& text) {
  std::set<std::string> out;
  for (size_t i = 0; i < text.size();) {
    if (std::isalpha(static_cast<unsigned char>(text[i])) || text[i] == '_') {
      size_t j = i;
      while (j < text.size() &&
             (std::isalnum(static_cast<unsigned char>(text[j])) || text[j] == '_')) {
        ++j;
      }
      out.insert(text.substr(i, j - i));
      i = j;
    } else {
      ++i;
    }
  }
  return out;
}

TEST(ShippedTasks, ListTaskIdsListsTheNineTasks) {
  EXPECT_THAT(ListTaskIds(), ElementsAreArray(kShippedIds));
}

TEST(ShippedTasks, EveryTaskLoadsWithoutErrors) {
  for (const std::string& id : kShippedIds) {
    SCOPED_TRACE(id);
    const LoadResult result = LoadTask(id);
    ASSERT_TRUE(result.errors.empty()) << Render(result);
    ASSERT_TRUE(result.spec.has_value());
    const TaskSpec& spec = *result.spec;
    EXPECT_EQ(spec.id, id);
    EXPECT_EQ(spec.robot, id.substr(0, id.find('/')));
    EXPECT_FALSE(spec.title.empty());
    EXPECT_TRUE(spec.path.is_absolute());
    EXPECT_EQ(spec.path.filename(), fs::path(id).filename().string() + ".toml");
    EXPECT_FALSE(spec.prompt.environment.empty());
    EXPECT_FALSE(spec.prompt.goals.empty());
    EXPECT_TRUE(spec.manual_reward.is_absolute());
    EXPECT_TRUE(fs::is_regular_file(spec.manual_reward)) << spec.manual_reward;
    EXPECT_GE(spec.goals.size(), 2u);
    EXPECT_GE(spec.metrics.size(), 5u);
    // every robot is simulated, so every task holds its tuned PPO settings
    // in [ppo] (rl/ppo_settings.h checks them)
    EXPECT_FALSE(spec.ppo.empty()) << id << ": no tuned [ppo] settings";
    EXPECT_TRUE(spec.env.count("control_hz")) << "sim/ needs the control rate";
    EXPECT_TRUE(spec.env.count("episode_seconds")) << "sim/ needs the episode length";
  }
}

TEST(ShippedTasks, ObservablesMatchThePaperTable) {
  for (const auto& [id, expected] : PaperObservables()) {
    SCOPED_TRACE(id);
    const LoadResult result = LoadTask(id);
    ASSERT_TRUE(result.spec.has_value()) << Render(result);
    ObsList actual;
    for (const Observable& obs : result.spec->observables) {
      actual.emplace_back(obs.name, ObsTypeName(obs));
      EXPECT_FALSE(obs.meaning.empty()) << obs.name;
      if (obs.kind == ObsKind::kQuaternion) {
        EXPECT_THAT(obs.invariant, HasSubstr("w, x, y, z")) << obs.name;
      }
    }
    EXPECT_EQ(actual, expected);
  }
}

TEST(ShippedTasks, OnlyWalkingToTargetRequiresPositiveComponents) {
  for (const std::string& id : kShippedIds) {
    const LoadResult result = LoadTask(id);
    ASSERT_TRUE(result.spec.has_value()) << Render(result);
    const bool walking = id == "quadruped/walking_to_target";
    EXPECT_EQ(result.spec->rules.positive_components, walking) << id;
    if (walking) {
      ASSERT_EQ(result.spec->prompt.rules.size(), 1u);
      EXPECT_THAT(result.spec->prompt.rules[0], HasSubstr("positive"));
    }
  }
}

// Formulas and metrics may only name observables, `actions` (which the
// evaluator always records) and the words of the formula syntax.
TEST(ShippedTasks, FormulasAndMetricsNameOnlyKnownIdentifiers) {
  const std::set<std::string> keywords = {"always", "eventually", "and", "or",  "not", "norm",
                                          "abs",    "mean",       "sum", "min", "max", "actions"};
  for (const std::string& id : kShippedIds) {
    SCOPED_TRACE(id);
    const LoadResult result = LoadTask(id);
    ASSERT_TRUE(result.spec.has_value()) << Render(result);
    const TaskSpec& spec = *result.spec;
    std::vector<std::string> texts;
    for (const Goal& g : spec.goals) {
      texts.push_back(g.formula);
      EXPECT_GT(g.line, 0);
      EXPECT_TRUE(g.formula.rfind("always[", 0) == 0 || g.formula.rfind("eventually[", 0) == 0)
          << g.formula;
    }
    for (const Metric& m : spec.metrics) texts.push_back(m.expr);
    for (const std::string& text : texts) {
      for (const std::string& word : Identifiers(text)) {
        EXPECT_TRUE(keywords.count(word) || spec.FindObservable(word) != nullptr)
            << "`" << word << "` in `" << text << "`";
      }
    }
  }
}

TEST(ShippedTasks, EnvCarriesThePaperRanges) {
  const LoadResult wind = LoadTask("quadcopter/wind_field");
  ASSERT_TRUE(wind.spec.has_value()) << Render(wind);
  EXPECT_EQ(std::get<double>(wind.spec->env.at("wind_x_min")), 0.2);
  EXPECT_EQ(std::get<double>(wind.spec->env.at("wind_x_max")), 0.6);
  EXPECT_EQ(std::get<std::vector<double>>(wind.spec->env.at("target_x")),
            (std::vector<double>{1.0, 2.0}));
  const LoadResult walking = LoadTask("quadruped/walking_to_target");
  ASSERT_TRUE(walking.spec.has_value()) << Render(walking);
  EXPECT_EQ(std::get<std::vector<double>>(walking.spec->env.at("target_x")),
            (std::vector<double>{1.0, 3.0}));
  const LoadResult running = LoadTask("quadruped/running");
  ASSERT_TRUE(running.spec.has_value()) << Render(running);
  bool has_max = false;
  for (const Metric& m : running.spec->metrics) has_max |= m.aggregate == MetricAggregate::kMax;
  EXPECT_TRUE(has_max) << "running reports the maximum forward speed";
}

// --- task files for robots of users' own --------------------------------------

// The Isaac Gym example and the task files of the external corpus
// (tests/wild/README.md) load without errors: they exercise long vectors,
// matrices, int and bool observables, groups, constants and the x, y, z, w
// quaternion order.
TEST(UserTasks, ExampleAndCorpusTaskFilesLoad) {
  const fs::path root(REWARDC_SOURCE_DIR);
  std::vector<fs::path> files = {root / "examples/isaacgym/quadcopter.toml"};
  for (const auto& entry : fs::recursive_directory_iterator(root / "tests/wild/tasks")) {
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  }
  ASSERT_GE(files.size(), 10u);
  for (const fs::path& file : files) {
    const LoadResult result = LoadTask(file.string());
    EXPECT_TRUE(result.spec.has_value()) << file << "\n" << Render(result);
  }
  const LoadResult anymal = LoadTask((root / "tests/wild/tasks/isaacgym/anymal.toml").string());
  ASSERT_TRUE(anymal.spec.has_value());
  EXPECT_EQ(anymal.spec->quaternion_order, QuatOrder::kXyzw);
  const Observable* forces = anymal.spec->FindObservable("contact_forces");
  ASSERT_NE(forces, nullptr);
  EXPECT_EQ(forces->kind, ObsKind::kMatrix);
  EXPECT_EQ(forces->rows, 17);
  EXPECT_EQ(forces->cols, 3);
  EXPECT_EQ(forces->dim, 51);
  ASSERT_NE(anymal.spec->FindConstant("rew_scales"), nullptr);
  EXPECT_EQ(anymal.spec->FindConstant("rew_scales")->kind, Constant::Kind::kDict);
  const LoadResult humanoid = LoadTask((root / "tests/wild/tasks/isaacgym/humanoid.toml").string());
  ASSERT_TRUE(humanoid.spec.has_value());
  EXPECT_EQ(humanoid.spec->FindObservable("obs_buf")->dim, 108);
  EXPECT_EQ(humanoid.spec->FindConstant("motor_efforts")->values.size(), 21u);
}

// --- the loader on small texts -----------------------------------------------

// A minimal valid task. Line numbers matter: tests below edit single lines.
constexpr const char* kMinimal = R"toml(id = "toy/reach"
robot = "toy"
title = "Toy reach"

[prompt]
environment = "a point moves in a plane"
goals = ["reach the target"]

[[observables]]
name = "pos"
type = "vec2"
meaning = "position"

[[observables]]
name = "rot"
type = "quat"
meaning = "orientation"

[env]
control_hz = 50
flag = true
start = [0, 1.5]
mode = "fast"

[[success.goals]]
name = "Goal 1"
text = "reach"
formula = "eventually[0, 5](norm(pos) <= 0.1)"

[[metrics]]
name = "distance"
text = "average distance"
expr = "norm(pos)"
)toml";

// kMinimal with line `line` (1-based) replaced by `text` (may hold newlines).
std::string WithLine(int line, const std::string& text) {
  std::string out;
  int current = 1;
  size_t start = 0;
  const std::string src = kMinimal;
  while (start < src.size()) {
    size_t end = src.find('\n', start);
    if (end == std::string::npos) end = src.size();
    out += current == line ? text : src.substr(start, end - start);
    out += "\n";
    start = end + 1;
    ++current;
  }
  return out;
}

// Loads `text` and expects exactly one error, on `line`, whose message holds `fragment`.
void ExpectOneError(const std::string& text, int line, const std::string& fragment) {
  const LoadResult result = LoadTaskFromString(text, "memory.toml");
  EXPECT_FALSE(result.spec.has_value());
  ASSERT_EQ(result.errors.size(), 1u) << Render(result);
  const TaskError& e = result.errors[0];
  EXPECT_EQ(e.file, "memory.toml");
  EXPECT_EQ(e.line, line) << e.message;
  EXPECT_GT(e.column, 0) << e.message;
  EXPECT_THAT(e.message, HasSubstr(fragment));
  EXPECT_FALSE(e.message.empty());
  EXPECT_NE(e.message.back(), '.');
  EXPECT_FALSE(std::isupper(static_cast<unsigned char>(e.message[0]))) << e.message;
}

TEST(LoadTaskFromString, MinimalTaskLoads) {
  const LoadResult result = LoadTaskFromString(kMinimal, "memory.toml");
  ASSERT_TRUE(result.errors.empty()) << Render(result);
  const TaskSpec& spec = *result.spec;
  EXPECT_EQ(spec.id, "toy/reach");
  EXPECT_EQ(spec.prompt.goals, std::vector<std::string>{"reach the target"});
  ASSERT_EQ(spec.observables.size(), 2u);
  EXPECT_EQ(spec.observables[0].kind, ObsKind::kVector);
  EXPECT_EQ(spec.observables[0].dim, 2);
  EXPECT_EQ(spec.observables[1].kind, ObsKind::kQuaternion);
  EXPECT_EQ(spec.observables[1].dim, 4);
  EXPECT_THAT(spec.observables[1].invariant, HasSubstr("w, x, y, z"));
  ASSERT_NE(spec.FindObservable("rot"), nullptr);
  EXPECT_EQ(spec.FindObservable("rot")->name, "rot");
  EXPECT_EQ(spec.FindObservable("nope"), nullptr);
  EXPECT_FALSE(spec.rules.positive_components);
  EXPECT_TRUE(spec.manual_reward.empty());
  EXPECT_EQ(std::get<double>(spec.env.at("control_hz")), 50.0);
  EXPECT_EQ(std::get<bool>(spec.env.at("flag")), true);
  EXPECT_EQ(std::get<std::vector<double>>(spec.env.at("start")), (std::vector<double>{0, 1.5}));
  EXPECT_EQ(std::get<std::string>(spec.env.at("mode")), "fast");
  ASSERT_EQ(spec.goals.size(), 1u);
  EXPECT_EQ(spec.goals[0].line, 28);
  EXPECT_EQ(spec.goals[0].formula, "eventually[0, 5](norm(pos) <= 0.1)");
  ASSERT_EQ(spec.metrics.size(), 1u);
  EXPECT_EQ(spec.metrics[0].line, 33);
  EXPECT_EQ(spec.metrics[0].aggregate, MetricAggregate::kMean);
  EXPECT_TRUE(spec.ppo.empty());
}

TEST(LoadTaskFromString, ObservableTypes) {
  struct Shape {
    ObsKind kind;
    ObsElem elem;
    int dim, rows, cols;
  };
  const std::map<std::string, Shape> good = {
      {"float", {ObsKind::kScalar, ObsElem::kFloat, 1, 0, 0}},
      {"int", {ObsKind::kScalar, ObsElem::kInt, 1, 0, 0}},
      {"bool", {ObsKind::kScalar, ObsElem::kBool, 1, 0, 0}},
      {"vec1", {ObsKind::kVector, ObsElem::kFloat, 1, 0, 0}},
      {"vec3", {ObsKind::kVector, ObsElem::kFloat, 3, 0, 0}},
      {"vec12", {ObsKind::kVector, ObsElem::kFloat, 12, 0, 0}},
      {"vec108", {ObsKind::kVector, ObsElem::kFloat, 108, 0, 0}},
      {"vec1024", {ObsKind::kVector, ObsElem::kFloat, 1024, 0, 0}},
      {"quat", {ObsKind::kQuaternion, ObsElem::kFloat, 4, 0, 0}},
      {"mat17x3", {ObsKind::kMatrix, ObsElem::kFloat, 51, 17, 3}},
      {"mat1x1", {ObsKind::kMatrix, ObsElem::kFloat, 1, 1, 1}},
      {"mat12x2", {ObsKind::kMatrix, ObsElem::kFloat, 24, 12, 2}},
  };
  for (const auto& [type, shape] : good) {
    const LoadResult result =
        LoadTaskFromString(WithLine(11, "type = \"" + type + "\""), "memory.toml");
    ASSERT_TRUE(result.spec.has_value()) << type << "\n" << Render(result);
    const Observable& o = result.spec->observables[0];
    EXPECT_EQ(o.kind, shape.kind) << type;
    EXPECT_EQ(o.elem, shape.elem) << type;
    EXPECT_EQ(o.dim, shape.dim) << type;
    EXPECT_EQ(o.rows, shape.rows) << type;
    EXPECT_EQ(o.cols, shape.cols) << type;
    EXPECT_EQ(ObsTypeName(o), type);
  }
  for (const std::string type : {"vec", "vec0", "vec03", "vector3", "vec3x", "double", "mat3",
                                 "mat0x3", "mat3x", "matx3", "mat3x3x3", "int3", "vec-1"}) {
    SCOPED_TRACE(type);
    ExpectOneError(WithLine(11, "type = \"" + type + "\""), 11, "unknown observable type");
  }
  ExpectOneError(WithLine(11, "type = \"vec1025\""), 11,
                 "observable type `vec1025` has 1025 components; at most 1024 are supported");
  ExpectOneError(WithLine(11, "type = \"mat100x100\""), 11, "has 10000 components");
}

TEST(LoadTaskFromString, QuaternionOrder) {
  const LoadResult fallback = LoadTaskFromString(kMinimal, "memory.toml");
  ASSERT_TRUE(fallback.spec.has_value()) << Render(fallback);
  EXPECT_EQ(fallback.spec->quaternion_order, QuatOrder::kWxyz);
  for (const std::string spelling : {"x, y, z, w", "xyzw", "XYZW", "x,y,z,w"}) {
    const LoadResult result = LoadTaskFromString(
        WithLine(3, "title = \"t\"\nquaternion_order = \"" + spelling + "\""), "memory.toml");
    ASSERT_TRUE(result.spec.has_value()) << spelling << "\n" << Render(result);
    EXPECT_EQ(result.spec->quaternion_order, QuatOrder::kXyzw);
    // the default invariant of a quaternion observable says the task's order
    EXPECT_THAT(result.spec->observables[1].invariant, HasSubstr("x, y, z, w"));
  }
  EXPECT_EQ(QuatOrderName(QuatOrder::kWxyz), "w, x, y, z");
  ExpectOneError(WithLine(3, "title = \"t\"\nquaternion_order = \"zyxw\""), 4,
                 "unknown quaternion order `zyxw`; expected `w, x, y, z` (the default) or "
                 "`x, y, z, w` (Isaac Gym)");
  ExpectOneError(WithLine(3, "title = \"t\"\nquaternion_order = 4"), 4,
                 "`quaternion_order` must be a string");
}

TEST(LoadTaskFromString, Constants) {
  const LoadResult result = LoadTaskFromString(std::string(kMinimal) + R"toml(
[constants]
dt = 0.0166
max_episode_length = 500
ignore_z_rot = false
feet_indices = [4, 8, 12, 16]
motor_efforts = [67.5, 45, 22.5]
dof_pos_limits = [[-0.8, 0.8], [-1.0, 2.5], [-2.7, -0.9]]
rew_scales = { lin_vel_xy = 1.0, ang_vel_z = 0.5, torque = -2.5e-5 }
)toml",
                                               "memory.toml");
  ASSERT_TRUE(result.spec.has_value()) << Render(result);
  const TaskSpec& spec = *result.spec;
  ASSERT_EQ(spec.constants.size(), 7u);
  EXPECT_EQ(spec.FindConstant("nope"), nullptr);

  const Constant* dt = spec.FindConstant("dt");
  ASSERT_NE(dt, nullptr);
  EXPECT_EQ(dt->kind, Constant::Kind::kNumber);
  EXPECT_FALSE(dt->integer);
  EXPECT_EQ(dt->values, std::vector<double>{0.0166});
  EXPECT_EQ(dt->line, 36);
  EXPECT_EQ(dt->column, 6);

  const Constant* length = spec.FindConstant("max_episode_length");
  ASSERT_NE(length, nullptr);
  EXPECT_TRUE(length->integer);
  EXPECT_EQ(length->values, std::vector<double>{500});

  const Constant* flag = spec.FindConstant("ignore_z_rot");
  ASSERT_NE(flag, nullptr);
  EXPECT_EQ(flag->kind, Constant::Kind::kBool);
  EXPECT_EQ(flag->values, std::vector<double>{0});

  const Constant* feet = spec.FindConstant("feet_indices");
  ASSERT_NE(feet, nullptr);
  EXPECT_EQ(feet->kind, Constant::Kind::kVector);
  EXPECT_TRUE(feet->integer);
  EXPECT_EQ(feet->values, (std::vector<double>{4, 8, 12, 16}));

  const Constant* efforts = spec.FindConstant("motor_efforts");
  ASSERT_NE(efforts, nullptr);
  EXPECT_FALSE(efforts->integer) << "one float makes the vector a float vector";
  EXPECT_EQ(efforts->values, (std::vector<double>{67.5, 45, 22.5}));

  const Constant* limits = spec.FindConstant("dof_pos_limits");
  ASSERT_NE(limits, nullptr);
  EXPECT_EQ(limits->kind, Constant::Kind::kMatrix);
  EXPECT_EQ(limits->rows, 3);
  EXPECT_EQ(limits->cols, 2);
  EXPECT_EQ(limits->values, (std::vector<double>{-0.8, 0.8, -1.0, 2.5, -2.7, -0.9}));

  const Constant* scales = spec.FindConstant("rew_scales");
  ASSERT_NE(scales, nullptr);
  EXPECT_EQ(scales->kind, Constant::Kind::kDict);
  ASSERT_EQ(scales->keys.size(), 3u);
  for (size_t i = 0; i < scales->keys.size(); ++i) {
    const double expected = scales->keys[i] == "lin_vel_xy"  ? 1.0
                            : scales->keys[i] == "ang_vel_z" ? 0.5
                                                             : -2.5e-5;
    EXPECT_EQ(scales->values[i], expected) << scales->keys[i];
  }
}

TEST(LoadTaskFromString, ConstantErrors) {
  const auto with = [](const std::string& line) {
    return std::string(kMinimal) + "\n[constants]\n" + line + "\n";
  };
  // the appended [constants] header is on line 35, the entry on line 36
  ExpectOneError(with("mode = \"fast\""), 36,
                 "`mode` in [constants] must be a number, a boolean, an array of numbers");
  ExpectOneError(with("when = 1979-05-27"), 36, "not a date");
  ExpectOneError(with("empty = []"), 36, "`empty` in [constants] is an empty array");
  ExpectOneError(with("mixed = [1, \"two\"]"), 36,
                 "elements of `mixed` in [constants] must be numbers, not a string");
  ExpectOneError(with("ragged = [[1, 2], [3]]"), 36,
                 "row 2 of `ragged` in [constants] has 1 number, row 1 has 2");
  ExpectOneError(with("rows = [[1, 2], 3]"), 36, "rows of `rows` in [constants] must be arrays");
  ExpectOneError(with("scales = { a = 1, b = \"x\" }"), 36,
                 "`b` in `scales` in [constants] must be a number, not a string");
  ExpectOneError(with("scales = {}"), 36, "`scales` in [constants] is an empty table");
  ExpectOneError(with("nested = { a = { b = 1 } }"), 36, "must be a number, not a table");
  ExpectOneError(with("\"not a name\" = 1"), 36, "constant name `not a name` is not an identifier");
  ExpectOneError(with("pos = 1.0"), 36, "constant `pos` has the name of an observable (line 10)");
}

TEST(LoadTaskFromString, ObservableGroups) {
  const LoadResult result =
      LoadTaskFromString(WithLine(12, "meaning = \"position\"\ngroup = \"states\""), "memory.toml");
  ASSERT_TRUE(result.spec.has_value()) << Render(result);
  EXPECT_EQ(result.spec->observables[0].group, "states");
  EXPECT_TRUE(result.spec->IsObservableGroup("states"));
  EXPECT_FALSE(result.spec->IsObservableGroup("pos"));
  EXPECT_FALSE(result.spec->IsObservableGroup(""));
  ExpectOneError(WithLine(12, "meaning = \"position\"\ngroup = \"rot\""), 13,
                 "group `rot` has the name of an observable (line 16)");
  ExpectOneError(WithLine(12, "meaning = \"position\"\ngroup = \"my states\""), 13,
                 "group name `my states` is not an identifier");
  ExpectOneError(
      WithLine(12, "meaning = \"position\"\ngroup = \"states\"") + "\n[constants]\nstates = 1\n",
      37, "constant `states` has the name of a group (line 13)");
}

TEST(LoadTaskFromString, TomlSyntaxError) {
  ExpectOneError(WithLine(3, "title = Toy reach"), 3, "invalid toml");
  ExpectOneError(WithLine(7, "goals = [\"a\",, ]"), 7, "invalid toml");
}

TEST(LoadTaskFromString, DuplicateTomlKeyIsASyntaxError) {
  ExpectOneError(WithLine(3, "title = \"a\"\ntitle = \"b\""), 4, "invalid toml");
}

TEST(LoadTaskFromString, MissingRequiredKeys) {
  ExpectOneError(WithLine(1, ""), 1, "missing required key `id`");
  ExpectOneError(WithLine(2, ""), 1, "missing required key `robot`");
  ExpectOneError(WithLine(3, ""), 1, "missing required key `title`");
  ExpectOneError(WithLine(6, ""), 5, "missing required key `environment` in [prompt]");
  ExpectOneError(WithLine(7, ""), 5, "missing required key `goals` in [prompt]");
  ExpectOneError(WithLine(10, ""), 9, "missing required key `name` in observable 1");
  ExpectOneError(WithLine(11, ""), 9, "missing required key `type` in observable 1");
  ExpectOneError(WithLine(28, ""), 25, "missing required key `formula` in success goal 1");
  ExpectOneError(WithLine(33, ""), 30, "missing required key `expr` in metric 1");
}

TEST(LoadTaskFromString, MissingSections) {
  // Without the [prompt] header its keys land at the top level (unknown keys too).
  const LoadResult result = LoadTaskFromString(WithLine(5, ""), "memory.toml");
  EXPECT_FALSE(result.spec.has_value());
  EXPECT_THAT(Render(result), HasSubstr("missing required key `prompt`"));

  std::string text = kMinimal;
  const size_t first = text.find("[[observables]]");
  const size_t env = text.find("[env]");
  text.erase(first, env - first);
  const LoadResult no_obs = LoadTaskFromString(text, "memory.toml");
  ASSERT_EQ(no_obs.errors.size(), 1u) << Render(no_obs);
  EXPECT_EQ(no_obs.errors[0].line, 1);
  EXPECT_THAT(no_obs.errors[0].message, HasSubstr("missing required key `observables`"));
}

TEST(LoadTaskFromString, WrongValueTypes) {
  ExpectOneError(WithLine(3, "title = 3"), 3, "`title` must be a string, not an integer");
  ExpectOneError(WithLine(6, "environment = [\"a\"]"), 6,
                 "`environment` in [prompt] must be a string, not an array");
  ExpectOneError(WithLine(7, "goals = [\"a\", 2]"), 7, "must be strings, not an integer");
  ExpectOneError(WithLine(7, "goals = \"a\""), 7, "must be an array of strings");
  ExpectOneError(WithLine(11, "type = 3"), 11, "`type` in observable 1 must be a string");
  ExpectOneError(std::string(kMinimal) + "[rules]\npositive_components = \"yes\"\n", 35,
                 "`positive_components` in [rules] must be a boolean, not a string");
}

TEST(LoadTaskFromString, EnvValuesMustBeSimple) {
  ExpectOneError(WithLine(22, "start = [0, \"one\"]"), 22,
                 "elements of `start` in [env] must be numbers");
  ExpectOneError(WithLine(22, "start = { x = 1 }"), 22, "`start` in [env] must be");
  ExpectOneError(WithLine(22, "start = 1979-05-27"), 22, "not a date");
}

TEST(LoadTaskFromString, DuplicateObservableNames) {
  ExpectOneError(WithLine(15, "name = \"pos\""), 15,
                 "duplicate observable name `pos` (first declared on line 10)");
}

TEST(LoadTaskFromString, ObservableNameMustBeAnIdentifier) {
  ExpectOneError(WithLine(10, "name = \"my pos\""), 10, "not an identifier");
}

TEST(LoadTaskFromString, UnknownKeys) {
  const LoadResult result =
      LoadTaskFromString(WithLine(3, "title = \"x\"\nextra = 1"), "memory.toml");
  ASSERT_EQ(result.errors.size(), 1u) << Render(result);
  EXPECT_EQ(result.errors[0].line, 4);
  EXPECT_THAT(result.errors[0].message, HasSubstr("unknown key `extra`"));
  ExpectOneError(WithLine(12, "meaning = \"p\"\nunits = \"m\""), 13,
                 "unknown key `units` in observable 1; did you mean `unit`?");
  ExpectOneError(WithLine(7, "goals = [\"g\"]\nrule = []"), 8, "unknown key `rule` in [prompt]");
}

TEST(LoadTaskFromString, UnknownKeyWithMissingKeyGivesBothErrors) {
  const LoadResult result = LoadTaskFromString(WithLine(3, "titel = \"Toy reach\""), "memory.toml");
  ASSERT_EQ(result.errors.size(), 2u) << Render(result);
  EXPECT_EQ(result.errors[0].line, 1);
  EXPECT_THAT(result.errors[0].message, HasSubstr("missing required key `title`"));
  EXPECT_EQ(result.errors[1].line, 3);
  EXPECT_EQ(result.errors[1].column, 1);
  EXPECT_THAT(result.errors[1].message, HasSubstr("unknown key `titel`; did you mean `title`?"));
}

TEST(LoadTaskFromString, IdMustMatchTheFileLocation) {
  const LoadResult ok = LoadTaskFromString(kMinimal, "some/where/toy/reach.toml");
  EXPECT_TRUE(ok.errors.empty()) << Render(ok);
  const LoadResult bad = LoadTaskFromString(kMinimal, "some/where/toy/reaching.toml");
  ASSERT_EQ(bad.errors.size(), 1u) << Render(bad);
  EXPECT_EQ(bad.errors[0].line, 1);
  EXPECT_THAT(bad.errors[0].message, HasSubstr("does not match the file's location"));
  EXPECT_THAT(bad.errors[0].message, HasSubstr("`toy/reaching`"));
  ExpectOneError(WithLine(1, "id = \"reach\""), 1, "must have the form `<robot>/<task>`");
  ExpectOneError(WithLine(2, "robot = \"other\""), 2, "robot `other` does not match");
}

TEST(LoadTaskFromString, ManualRewardMustExist) {
  ExpectOneError(WithLine(3, "title = \"t\"\nmanual_reward = \"missing_manual.py\""), 4,
                 "manual reward file");
}

TEST(LoadTaskFromString, GoalsAndMetrics) {
  ExpectOneError(std::string(kMinimal) +
                     "\n[[success.goals]]\nname = \"Goal 1\"\ntext = \"t\"\nformula = \"f\"\n",
                 36, "duplicate goal name `Goal 1` (first declared on line 26)");
  ExpectOneError(WithLine(33, "expr = \"norm(pos)\"\naggregate = \"median\""), 34,
                 "unknown aggregate `median`");
  const LoadResult max =
      LoadTaskFromString(WithLine(33, "expr = \"pos[0]\"\naggregate = \"max\""), "memory.toml");
  ASSERT_TRUE(max.spec.has_value()) << Render(max);
  EXPECT_EQ(max.spec->metrics[0].aggregate, MetricAggregate::kMax);
  ExpectOneError(WithLine(28, "formula = \"f\"\nformla = \"g\""), 29,
                 "unknown key `formla` in success goal 1; did you mean `formula`?");
}

TEST(LoadTaskFromString, EvalSignalsAreDeclaredApartFromTheObservables) {
  const std::string text = std::string(kMinimal) +
                           "\n[[eval_signals]]\nname = \"actions\"\ntype = \"vec7\"\n"
                           "meaning = \"the last actions\"\n";
  const LoadResult loaded = LoadTaskFromString(text, "memory.toml");
  ASSERT_TRUE(loaded.spec.has_value()) << Render(loaded);
  EXPECT_EQ(loaded.spec->FindObservable("actions"), nullptr) << "not an observable";
  ASSERT_NE(loaded.spec->FindEvalSignal("actions"), nullptr);
  EXPECT_EQ(loaded.spec->FindEvalSignal("actions")->dim, 7);
  const TaskSpec view = EvalView(*loaded.spec);
  ASSERT_EQ(view.observables.size(), loaded.spec->observables.size() + 1);
  EXPECT_EQ(view.observables.back().name, "actions");
  // an eval signal may not reuse an observable's name
  const LoadResult clash = LoadTaskFromString(
      std::string(kMinimal) +
          "\n[[eval_signals]]\nname = \"pos\"\ntype = \"vec2\"\nmeaning = \"m\"\n",
      "memory.toml");
  ASSERT_FALSE(clash.spec.has_value());
  EXPECT_NE(Render(clash).find("duplicate observable name `pos`"), std::string::npos)
      << Render(clash);
}

TEST(LoadTaskFromString, NeverThrowsOnOddInput) {
  for (const std::string& text : {std::string(), std::string("\0\xff\xfe", 3), std::string("[[["),
                                  std::string("id = \"\xc3\x28\"")}) {
    LoadResult result;
    EXPECT_NO_THROW(result = LoadTaskFromString(text, "odd.toml"));
    EXPECT_FALSE(result.spec.has_value());
    EXPECT_FALSE(result.errors.empty());
  }
}

// --- files on disk -------------------------------------------------------------

class TempTasksDir : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ =
        fs::temp_directory_path() /
        ("rewardc_tasks_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_ / "toy");
  }
  void TearDown() override {
    unsetenv("REWARDC_TASKS_DIR");
    fs::remove_all(root_);
  }
  void Write(const fs::path& path, const std::string& text) { std::ofstream(root_ / path) << text; }
  fs::path root_;
};

TEST_F(TempTasksDir, ManualRewardResolvesRelativeToTheTaskFile) {
  Write("toy/reach_manual.py", "import numpy as np\n");
  Write("toy/reach.toml", WithLine(3, "title = \"t\"\nmanual_reward = \"reach_manual.py\""));
  const LoadResult result = LoadTask((root_ / "toy/reach.toml").string());
  ASSERT_TRUE(result.spec.has_value()) << Render(result);
  EXPECT_TRUE(result.spec->manual_reward.is_absolute());
  EXPECT_EQ(result.spec->manual_reward,
            fs::absolute(root_ / "toy/reach_manual.py").lexically_normal());
  EXPECT_EQ(result.spec->path, fs::absolute(root_ / "toy/reach.toml").lexically_normal());
}

TEST_F(TempTasksDir, EnvironmentVariableChoosesTheTasksDir) {
  Write("toy/reach.toml", kMinimal);
  Write("toy/notes.txt", "not a task");
  setenv("REWARDC_TASKS_DIR", root_.c_str(), 1);
  EXPECT_EQ(TasksDir(), root_);
  EXPECT_THAT(ListTaskIds(), ElementsAreArray({"toy/reach"}));
  const LoadResult by_id = LoadTask("toy/reach");
  ASSERT_TRUE(by_id.spec.has_value()) << Render(by_id);
  EXPECT_EQ(by_id.spec->id, "toy/reach");
}

TEST_F(TempTasksDir, UnknownIdAndMissingFileAreErrors) {
  setenv("REWARDC_TASKS_DIR", root_.c_str(), 1);
  const LoadResult unknown = LoadTask("toy/nothing");
  ASSERT_EQ(unknown.errors.size(), 1u);
  EXPECT_THAT(unknown.errors[0].message, HasSubstr("unknown task `toy/nothing`"));
  const LoadResult missing = LoadTask((root_ / "toy/nothing.toml").string());
  ASSERT_EQ(missing.errors.size(), 1u);
  EXPECT_THAT(missing.errors[0].message, HasSubstr("cannot open task file"));
}

TEST_F(TempTasksDir, ErrorsInAFileNameTheFile) {
  Write("toy/reach.toml", WithLine(11, "type = \"vec\""));
  const fs::path path = root_ / "toy/reach.toml";
  const LoadResult result = LoadTask(path.string());
  ASSERT_EQ(result.errors.size(), 1u) << Render(result);
  EXPECT_EQ(result.errors[0].file, fs::absolute(path).lexically_normal().string());
  EXPECT_EQ(ToString(result.errors[0]),
            result.errors[0].file + ":11:8: error: " + result.errors[0].message);
}

}  // namespace
}  // namespace rewardc::tasks
