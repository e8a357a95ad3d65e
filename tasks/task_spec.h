// Task specifications: one TOML file per task (tasks/<robot>/<task>.toml).
//
// Consumes: a task id ("quadcopter/hovering") or a path to a .toml file.
// Produces: a TaskSpec, or a list of errors with file:line:col locations.
// This is a data layer: it knows nothing of parsing reward text, simulating
// or training. Sections that later stages interpret (env, success, metrics,
// ppo) are carried as typed values; their meaning lives in those stages.
// The file format is documented in docs/task-format.md.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace rewardc::tasks {

// Most components an observable or a constant may hold (rows times columns for
// a matrix), and the longest vector a reward builds. A humanoid's observation
// buffer has 108, a dexterous hand's full state about 200, a height scan a few
// hundred; lowering scalarises every component, so the limit keeps programs
// small and catches typos like "vec30000".
inline constexpr int kMaxComponents = 1024;

// The shape of an observable, as the reward language sees it.
enum class ObsKind {
  kScalar,      // float, int or bool
  kVector,      // vec<dim>
  kQuaternion,  // vec<4> with a unit-norm invariant, components in the task's quaternion order
  kMatrix,      // mat<rows>x<cols>: per env, `rows` vectors of `cols` components (row-major)
};

// What each component of an observable holds. Every component travels as a
// float64 in an observation batch; int and bool say which values can occur.
enum class ObsElem {
  kFloat,
  kInt,   // whole numbers, e.g. an episode step counter (`progress_buf`)
  kBool,  // 0 or 1, e.g. a termination flag (`reset_buf`)
};

struct Observable {
  std::string name;  // e.g. "copter_pos"; names match the paper's prompts
  ObsKind kind = ObsKind::kVector;
  ObsElem elem = ObsElem::kFloat;  // kInt and kBool only for scalars
  int dim = 3;            // number of components: 1 for scalars, 4 for quaternions, rows * cols
  int rows = 0;           // kMatrix only
  int cols = 0;           // kMatrix only
  std::string group;      // when set, a reward reads it as `group["name"]` (a dict of tensors)
  std::string meaning;    // one line for the prompt and the docs
  std::string unit;       // "m", "m/s", "rad/s", "" for dimensionless
  std::string invariant;  // free text, e.g. "unit quaternion, order w, x, y, z"
};

// The order of a quaternion's four components in the task's tensors.
enum class QuatOrder {
  kWxyz,  // w, x, y, z: Isaac Sim, MuJoCo, this project's shipped tasks (the default)
  kXyzw,  // x, y, z, w: Isaac Gym, PyBullet, ROS
};

// A task-level constant: one value shared by every environment, given in the
// task file's [constants] table (`dt`, `max_episode_length`, reward scales).
// A reward reads it as a parameter of the same name, like an observable.
struct Constant {
  enum class Kind {
    kNumber,  // dt = 0.0166
    kBool,    // ignore_z_rot = false
    kVector,  // motor_efforts = [67.5, 45.0], feet_indices = [4, 8, 12, 16]
    kMatrix,  // dof_pos_limits = [[-0.8, 0.8], [-1.0, 2.5]]
    kDict,    // rew_scales = { lin_vel_xy = 1.0, torque = -2.5e-5 }
  };
  std::string name;
  Kind kind = Kind::kNumber;
  bool integer = false;           // every number was written as a TOML integer
  std::vector<double> values;     // kNumber/kBool: 1; kVector: n; kMatrix: rows * cols, row-major;
                                  // kDict: one per key, in key order
  int rows = 0;                   // kMatrix only
  int cols = 0;                   // kMatrix only
  std::vector<std::string> keys;  // kDict only, in the order of `values`
  int line = 0;                   // where the value is written (for diagnostics)
  int column = 0;
  std::vector<std::pair<int, int>> entry_positions;  // kDict only: line, column of each value
};

// Whether lowering makes the constant's numbers parameters of the program,
// which the tuner may change like a reward's literals: a float number
// (`dt = 0.0166`) and every entry of a dict (`rew_scales`). Integers (indices,
// episode lengths), truth values, vectors and matrices stay compile-time values.
bool IsTunableConstant(const Constant& c);
// The name number `entry` of a tunable constant has as a program parameter
// and in a constants overlay: `dt`, `rew_scales.lin_vel` (a TOML dotted key;
// a key that is not a bare TOML key is quoted, `rew_scales."lin-vel"`).
std::string ConstantParamName(const Constant& c, size_t entry);

// Machine-checked task rules (besides the prose rules in the prompt).
struct TaskRules {
  bool positive_components = false;  // every reward component must be >= 0
};

// The four parts of the zero-shot prompt, in the task's own words.
struct PromptParts {
  std::string environment;         // what the robot and the scene are
  std::vector<std::string> goals;  // numbered task goals
  std::vector<std::string> rules;  // task-specific rules (common ones are added by llm/)
};

// One success goal: an STL formula over the observables.
struct Goal {
  std::string name;     // "Goal 1"
  std::string text;     // what it means in words
  std::string formula;  // STL text, e.g. "eventually[0, 7](norm(copter_pos - target_pos) <= 0.2)"
  int line = 0;         // where the formula starts in the task file (for diagnostics)
};

// How a metric's per-step values are reduced to one number.
enum class MetricAggregate {
  kMean,  // mean over every step of every trial (the default)
  kMax,   // maximum over the steps of each trial, then mean over trials
  kMin,   // minimum over the steps of each trial, then mean over trials
};

// One objective metric for the feedback: an expression averaged over all steps.
struct Metric {
  std::string name;  // "distance_to_target"
  std::string text;  // the feedback line's label
  std::string expr;  // expression over the observables, in the STL predicate syntax
  int line = 0;
  MetricAggregate aggregate = MetricAggregate::kMean;  // `aggregate = "max"` in the file
};

// A value in a free-form section ([env], [ppo]).
using Value = std::variant<bool, double, std::string, std::vector<double>>;
using ValueMap = std::map<std::string, Value>;

struct TaskSpec {
  std::string id;                       // "<robot>/<task>"
  std::string robot;                    // "quadcopter" | "quadruped" | "manipulator"
  std::string title;                    // "Quadcopter hovering"
  std::filesystem::path path;           // the .toml file it was read from
  std::filesystem::path manual_reward;  // absolute path of the manual reward, if any
  PromptParts prompt;
  std::vector<Observable> observables;
  // [[eval_signals]]: quantities the simulator records for the success goals
  // and metrics only (e.g. the arm's actions). Declared like observables, but
  // not shown in the prompt and not readable by a reward.
  std::vector<Observable> eval_signals;
  std::vector<Constant> constants;  // [constants], in name order
  QuatOrder quaternion_order = QuatOrder::kWxyz;
  TaskRules rules;
  ValueMap env;                 // [env]: simulation settings, read by sim/
  std::vector<Goal> goals;      // [[success.goals]]
  std::vector<Metric> metrics;  // [[metrics]]
  ValueMap ppo;                 // [ppo]: training hyperparameters, read by rl/

  const Observable* FindObservable(std::string_view name) const;
  const Observable* FindEvalSignal(std::string_view name) const;
  const Constant* FindConstant(std::string_view name) const;
  // Whether some observable has `group = name`.
  bool IsObservableGroup(std::string_view name) const;
};

// The task as its success goals and metrics see it: the observables followed
// by the evaluation-only signals, as one list of observables. Rewards are
// checked against the task itself, formulas and metrics against this view.
TaskSpec EvalView(const TaskSpec& task);

// A problem found while reading a task file.
struct TaskError {
  std::string file;
  int line = 0;  // 1-based; 0 when unknown
  int column = 0;
  std::string message;  // lowercase, no trailing period
};

struct LoadResult {
  std::optional<TaskSpec> spec;  // set when errors is empty
  std::vector<TaskError> errors;
};

// The folder holding the shipped task files. Resolution order: the
// REWARDC_TASKS_DIR environment variable, then the source tree's tasks/
// folder compiled in at build time.
std::filesystem::path TasksDir();

// Loads a task by id ("quadcopter/hovering") or by a path to a .toml file.
LoadResult LoadTask(std::string_view id_or_path);
// Loads a task from TOML text (file is used for locations only).
LoadResult LoadTaskFromString(std::string_view text, std::string file);

// A constants overlay: a TOML file of new values for some of a task's
// tunable constants (what `rewardc tune` writes as tuned-constants.toml), so
// that tuned values are used without rewriting the user's task file:
//
//   task = "isaacgym/anymal"          # optional; must be the task's id
//   [constants]
//   dt = 0.02
//   rew_scales.lin_vel_xy = 0.031     # one entry of a dict; the others stay
//
// Every key must name a tunable constant (or an entry of a dict) of the task
// and hold a number. Applies every value or, on any error, none; errors are
// located in the overlay file.
std::vector<TaskError> ApplyConstantOverlay(std::string_view text, const std::string& file,
                                            TaskSpec* task);
// The same, reading the file at path.
std::vector<TaskError> LoadConstantOverlay(const std::string& path, TaskSpec* task);
// The overlay text for values by ConstantParamName (what ApplyConstantOverlay
// reads back to the same doubles), after a comment of one or more lines.
std::string FormatConstantOverlay(const TaskSpec& task,
                                  const std::vector<std::pair<std::string, double>>& values,
                                  std::string_view comment);

// Ids of every shipped task, sorted.
std::vector<std::string> ListTaskIds();

// The observable's type as the task file spells it: "float", "int", "vec3", "quat", "mat17x3".
std::string ObsTypeName(const Observable& obs);

// "w, x, y, z" or "x, y, z, w".
std::string QuatOrderName(QuatOrder order);

// "file:line:col: error: message" (line and column left out when unknown).
std::string ToString(const TaskError& error);

}  // namespace rewardc::tasks
