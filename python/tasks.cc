// rewardc.tasks() and rewardc.Task: the task specifications (tasks/), read-only.
#include <pybind11/stl.h>

#include <fmt/format.h>

#include "python/bindings.h"
#include "python/convert.h"
#include "sim/task_env.h"

namespace rewardc::python {
namespace {

const char* KindName(tasks::ObsKind kind) {
  switch (kind) {
    case tasks::ObsKind::kScalar: return "scalar";
    case tasks::ObsKind::kVector: return "vector";
    case tasks::ObsKind::kQuaternion: return "quaternion";
    case tasks::ObsKind::kMatrix: return "matrix";
  }
  return "?";
}

const char* AggregateName(tasks::MetricAggregate a) {
  switch (a) {
    case tasks::MetricAggregate::kMean: return "mean";
    case tasks::MetricAggregate::kMax: return "max";
    case tasks::MetricAggregate::kMin: return "min";
  }
  return "?";
}

py::object ValueToPython(const tasks::Value& v) {
  if (const bool* b = std::get_if<bool>(&v)) return py::bool_(*b);
  if (const double* d = std::get_if<double>(&v)) return py::float_(*d);
  if (const std::string* s = std::get_if<std::string>(&v)) return py::str(*s);
  return py::cast(std::get<std::vector<double>>(v));
}

py::dict ValueMapToPython(const tasks::ValueMap& values) {
  py::dict d;
  for (const auto& [key, value] : values) d[py::str(key)] = ValueToPython(value);
  return d;
}

// The shape of one env's value: () for a scalar, (rows, cols) for a matrix, (dim,) otherwise.
py::tuple PerEnvShape(const tasks::Observable& o) {
  if (o.kind == tasks::ObsKind::kMatrix) return py::make_tuple(o.rows, o.cols);
  return o.kind == tasks::ObsKind::kScalar ? py::tuple() : py::make_tuple(o.dim);
}

}  // namespace

void RegisterTasks(py::module_& m) {
  py::class_<tasks::Observable>(m, "Observable",
                                "One of a task's named observables: what a reward reads.")
      .def_readonly("name", &tasks::Observable::name)
      .def_property_readonly(
          "kind", [](const tasks::Observable& o) { return KindName(o.kind); },
          "'scalar', 'vector', 'quaternion' or 'matrix'")
      .def_property_readonly(
          "type", [](const tasks::Observable& o) { return tasks::ObsTypeName(o); },
          "as the task file spells it: 'float', 'vec3', 'quat'")
      .def_readonly("dim", &tasks::Observable::dim, "number of components (1 for a scalar)")
      .def_property_readonly("shape", &PerEnvShape,
                             "one env's shape: () for a scalar, (dim,) otherwise; a batch of N "
                             "envs is (N,) or (N, dim)")
      .def_readonly("unit", &tasks::Observable::unit, "'m', 'm/s', ...; '' when dimensionless")
      .def_readonly("meaning", &tasks::Observable::meaning)
      .def_readonly("invariant", &tasks::Observable::invariant)
      .def("__repr__", [](const tasks::Observable& o) {
        return fmt::format("<Observable {}: {}{}>", o.name, tasks::ObsTypeName(o),
                           o.unit.empty() ? "" : " [" + o.unit + "]");
      });

  py::class_<tasks::Goal>(m, "SuccessGoal", "A success goal of a task: an STL formula.")
      .def_readonly("name", &tasks::Goal::name)
      .def_readonly("text", &tasks::Goal::text, "what the goal means, in words")
      .def_readonly("formula", &tasks::Goal::formula, "the STL formula over the observables")
      .def("__repr__", [](const tasks::Goal& g) {
        return fmt::format("<SuccessGoal {}: {}>", g.name, g.formula);
      });

  py::class_<tasks::Metric>(m, "Metric", "An objective metric of a task's feedback.")
      .def_readonly("name", &tasks::Metric::name)
      .def_readonly("text", &tasks::Metric::text)
      .def_readonly("expr", &tasks::Metric::expr, "the expression over the observables")
      .def_property_readonly(
          "aggregate", [](const tasks::Metric& mt) { return AggregateName(mt.aggregate); },
          "'mean', 'max' or 'min'")
      .def("__repr__", [](const tasks::Metric& mt) {
        return fmt::format("<Metric {}: {}>", mt.name, mt.expr);
      });

  py::class_<PyTask>(m, "Task", R"doc(A task: its robot, observables, goals and success formulas.

Task(id_or_path) loads a shipped task ('quadcopter/hovering'; rewardc.tasks()
lists them) or a task file (str or os.PathLike). Raises rewardc.TaskError,
with every problem in .errors, when the task cannot be loaded.)doc")
      .def(py::init([](py::object id_or_path) { return PyTask{TaskArg(id_or_path)}; }),
           py::arg("id_or_path"))
      .def_property_readonly("id", [](const PyTask& t) { return t.spec->id; })
      .def_property_readonly("title", [](const PyTask& t) { return t.spec->title; })
      .def_property_readonly("robot", [](const PyTask& t) { return t.spec->robot; })
      .def_property_readonly(
          "path", [](const PyTask& t) { return t.spec->path.string(); },
          "the task file it was read from")
      .def_property_readonly(
          "manual_reward",
          [](const PyTask& t) -> py::object {
            if (t.spec->manual_reward.empty()) return py::none();
            return py::str(t.spec->manual_reward.string());
          },
          "path of the task's manual reward (a Python file), or None")
      .def_property_readonly(
          "observables", [](const PyTask& t) { return t.spec->observables; },
          "the observables, in declaration order (the order of every batch)")
      .def(
          "observable",
          [](const PyTask& t, const std::string& name) {
            const tasks::Observable* o = t.spec->FindObservable(name);
            if (o == nullptr) {
              throw py::key_error(fmt::format("task {} has no observable `{}`", t.spec->id, name));
            }
            return *o;
          },
          py::arg("name"), "the observable of that name (KeyError when there is none)")
      .def_property_readonly(
          "goals", [](const PyTask& t) { return t.spec->prompt.goals; },
          "the task's goals in words, as the prompt states them")
      .def_property_readonly(
          "environment", [](const PyTask& t) { return t.spec->prompt.environment; },
          "the prompt's description of the robot and the scene")
      .def_property_readonly(
          "rules", [](const PyTask& t) { return t.spec->prompt.rules; },
          "the task's own rules for a reward")
      .def_property_readonly(
          "success", [](const PyTask& t) { return t.spec->goals; },
          "the success goals: STL formulas over the observables")
      .def_property_readonly("metrics", [](const PyTask& t) { return t.spec->metrics; })
      .def_property_readonly(
          "env", [](const PyTask& t) { return ValueMapToPython(t.spec->env); },
          "the task file's [env] section (simulation settings)")
      .def_property_readonly(
          "ppo", [](const PyTask& t) { return ValueMapToPython(t.spec->ppo); },
          "the task file's [ppo] section (rewardc's training settings)")
      .def_property_readonly(
          "simulated",
          [](const PyTask& t) {
            py::gil_scoped_release release;
            return sim::MakeTaskEnv(*t.spec, 1, 1).ok();
          },
          "whether rewardc has a simulator for this task (rewardc.VecEnv)")
      .def("__repr__",
           [](const PyTask& t) { return fmt::format("<Task {}: {}>", t.spec->id, t.spec->title); })
      .def("__eq__",
           [](const PyTask& a, py::handle b) {
             return py::isinstance<PyTask>(b) && a.spec->path == b.cast<const PyTask&>().spec->path;
           })
      .def("__hash__", [](const PyTask& t) { return py::hash(py::str(t.spec->path.string())); })
      .def(py::pickle([](const PyTask& t) { return py::make_tuple(t.spec->path.string()); },
                      [](const py::tuple& state) {
                        return PyTask{LoadTaskOrRaise(state[0].cast<std::string>())};
                      }));

  m.def(
      "tasks", [] { return tasks::ListTaskIds(); },
      "The ids of the shipped tasks, sorted ('manipulator/ball_balancing', ...).");
}

}  // namespace rewardc::python
