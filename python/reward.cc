// rewardc.compile(), rewardc.Reward and rewardc.Param.
#include "python/reward.h"

#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>

#include <fmt/format.h>

#include "compiler/diagnostics.h"
#include "compiler/render.h"
#include "compiler/rewrite.h"
#include "python/bindings.h"
#include "runtime/native.h"
#include "tuner/params.h"

namespace rewardc::python {
namespace {

// One array of the obs mapping, checked, with the field it fills.
struct Input {
  int field = 0;
  py::object array;  // keeps the data alive while the GIL is released (an object:
                     // a default py::array would allocate an empty array)
  ArrayView view;
};

// The observable name a key of the mapping holds, as UTF-8 (valid while
// the key lives), or a TypeError for a key that is not a str.
std::string_view KeyName(py::handle key) {
  Py_ssize_t size = 0;
  const char* text =
      PyUnicode_Check(key.ptr()) ? PyUnicode_AsUTF8AndSize(key.ptr(), &size) : nullptr;
  if (text != nullptr) return {text, static_cast<size_t>(size)};
  if (PyErr_Occurred() != nullptr) throw py::error_already_set();  // a str with lone surrogates
  throw py::type_error(
      fmt::format("obs keys must be observable names (str), not {}",
                  py::str(py::type::handle_of(key).attr("__name__")).cast<std::string>()));
}

std::string ObservableList(const runtime::ObsLayout& layout) {
  std::string names;
  for (const runtime::ObsField& f : layout.fields()) {
    names += (names.empty() ? "`" : ", `") + f.name + "`";
  }
  return names;
}

// Why `name` is not an observable, with the closest names.
std::string UnknownName(const std::string& name, const tasks::TaskSpec& task,
                        const runtime::ObsLayout& layout) {
  std::vector<std::string> names;
  for (const runtime::ObsField& f : layout.fields()) names.push_back(f.name);
  const std::vector<std::string> close = compiler::Suggest(name, names);
  std::string text = fmt::format("`{}` is not an observable of task {}", name, task.id);
  if (!close.empty()) text += fmt::format(" (did you mean `{}`?)", close[0]);
  return text + "; its observables are " + ObservableList(layout);
}

// Checks one value of the mapping against its field and stores it in *in.
// The usual case (a float64 or float32 ndarray) formats no text and calls
// no Python code: the dtype and shape are read from numpy's structs.
void AddInput(py::handle value, int field, const runtime::ObsField& f, ptrdiff_t* n, int* n_field,
              const runtime::ObsLayout& layout, Input* in) {
  const auto what = [&] { return fmt::format("observable `{}`", f.name); };
  py::array array = py::isinstance<py::array>(value) ? py::reinterpret_borrow<py::array>(value)
                                                     : AsArray(value, what());
  const auto* a = py::detail::array_proxy(array.ptr());
  const auto* d = py::detail::array_descriptor_proxy(a->descr);
  if (d->kind != 'f' || (d->elsize != 8 && d->elsize != 4)) RequireFloat(array, what());
  const bool shape_ok = f.dim == 1 ? (a->nd == 1 || (a->nd == 2 && a->dimensions[1] == 1))
                                   : (a->nd == 2 && a->dimensions[1] == f.dim);
  if (!shape_ok) {
    throw py::value_error(fmt::format("{} must have shape {}{}, got {}", what(),
                                      BatchedShape(f.dim), f.dim == 1 ? " or (N, 1)" : "",
                                      ShapeText(array)));
  }
  const ptrdiff_t rows = a->dimensions[0];
  if (*n < 0) {
    *n = rows;
    *n_field = field;
  } else if (rows != *n) {
    throw py::value_error(
        fmt::format("{} has {} rows but `{}` has {}: every array needs one row per env", what(),
                    rows, layout.fields()[*n_field].name, *n));
  }
  in->field = field;
  in->view = ViewOf(&array);
  in->array = std::move(array);
}

// The parameter a key of set_params names, by tuner/params.h's rules (a
// name, "line:col" or "role@line:col"), or a ValueError saying why not.
int ParamIndex(const runtime::Program& program, const tasks::TaskSpec& task,
               const std::string& key) {
  tuner::SelectOptions options;
  options.explicit_params = {key};
  std::vector<tuner::TunableParam> chosen;
  const base::Status selected = tuner::SelectParams(program.params, task, options, &chosen);
  if (!selected) throw py::value_error(selected.message());
  return chosen[0].index;
}

std::string CompileErrorText(const compiler::FrontEnd& fe) {
  const std::string summary = compiler::Summary(fe.sink.error_count(), fe.sink.warning_count());
  return fmt::format("the reward does not compile ({} in {}):\n{}", summary, fe.source->name(),
                     compiler::RenderText(*fe.source, fe.sink.diagnostics()));
}

// compile(): the program, or CompileError.
std::unique_ptr<PyReward> CompileReward(py::handle source, py::handle task, bool native,
                                        std::optional<std::string> filename) {
  const TaskPtr spec = TaskArg(task);
  std::string name = filename.value_or("");
  std::string text = SourceArg(source, &name);
  if (name.empty()) name = "<string>";
  auto compiled = std::make_unique<compiler::Compiled>();
  runtime::NativeResult built;
  {
    py::gil_scoped_release release;
    *compiled = compiler::Compile(std::move(name), std::move(text), *spec);
    if (compiled->program && native) built = runtime::AttachNative(*compiled->program);
  }
  if (!compiled->program) {
    const compiler::FrontEnd& fe = compiled->front_end;
    RaiseWith(ModuleExceptions().compile_error, CompileErrorText(fe), "diagnostics",
              py::cast(ToPyDiagnostics(*fe.source, fe.sink.diagnostics())));
  }
  auto reward = std::make_unique<PyReward>(spec, std::move(compiled));
  reward->native_requested = native;
  if (native && !built.ok) {
    reward->native_error = built.error;
    PyErr_WarnEx(
        PyExc_RuntimeWarning,
        fmt::format("rewardc: no native kernel, the reward stays interpreted: {}", built.error)
            .c_str(),
        1);
  }
  return reward;
}

}  // namespace

PyReward::PyReward(TaskPtr task, std::unique_ptr<compiler::Compiled> compiled)
    : task_(std::move(task)), compiled_(std::move(compiled)) {
  reads_ = compiler::FieldsRead(*compiled_->program, compiled_->layout);
  for (const runtime::Output& c : compiled_->program->components)
    component_keys_.push_back(py::str(c.name));
  columns_.assign(compiled_->layout.total_dim(), nullptr);
  strides_.assign(compiled_->layout.total_dim(), 1);
}

int PyReward::FieldOf(py::handle key) {
  // the same str object as in an earlier call: its field, without comparing text
  for (const auto& [cached, field] : key_fields_) {
    if (cached.ptr() == key.ptr()) return field;
  }
  const runtime::ObsLayout& lay = layout();
  const std::string_view name = KeyName(key);
  const std::optional<int> field = lay.Find(name);
  if (!field) throw py::value_error(UnknownName(std::string(name), *task_, lay));
  // a reference is kept, so the address cannot be reused by another object
  if (key_fields_.size() < kMaxCachedKeys)
    key_fields_.emplace_back(py::reinterpret_borrow<py::object>(key), *field);
  return *field;
}

py::tuple PyReward::Call(py::handle obs) {
  const runtime::ObsLayout& lay = layout();
  const bool is_dict = PyDict_Check(obs.ptr()) != 0;
  if (!is_dict && (!py::hasattr(obs, "keys") || !py::hasattr(obs, "__getitem__"))) {
    throw py::type_error(
        fmt::format("obs must be a mapping from observable name to array (a dict), not {}",
                    py::str(py::type::handle_of(obs).attr("__name__")).cast<std::string>()));
  }
  // one slot per field of the layout (an empty array: not given); on the
  // stack for the tasks' sizes, so a call allocates nothing of its own
  const size_t num_fields = lay.fields().size();
  std::array<Input, kInlineFields> inline_inputs;
  std::vector<Input> more_inputs(num_fields > kInlineFields ? num_fields : 0);
  Input* inputs = more_inputs.empty() ? inline_inputs.data() : more_inputs.data();
  ptrdiff_t n = -1;
  int n_field = -1;
  auto take = [&](py::handle key, py::handle value) {
    const int field = FieldOf(key);
    AddInput(value, field, lay.fields()[field], &n, &n_field, lay, &inputs[field]);
  };
  if (is_dict) {
    // borrowed references, valid while the dict is untouched (nothing here runs Python code
    // except numpy.asarray on a value that is not an array, which gets a reference of its own)
    Py_ssize_t pos = 0;
    PyObject *key = nullptr, *value = nullptr;
    while (PyDict_Next(obs.ptr(), &pos, &key, &value)) {
      const py::object k = py::reinterpret_borrow<py::object>(key);
      const py::object v = py::reinterpret_borrow<py::object>(value);
      take(k, v);
    }
  } else {
    for (py::handle key : obs.attr("keys")()) take(key, obs[key]);
  }
  std::string missing;
  for (size_t f = 0; f < num_fields; ++f) {
    if (reads_[f] && !inputs[f].array) {
      const runtime::ObsField& field = lay.fields()[f];
      missing += fmt::format("{}`{}` {}", missing.empty() ? "" : ", ", field.name,
                             BatchedShape(field.dim));
    }
  }
  if (!missing.empty()) {
    throw py::value_error(fmt::format("obs is missing observables the reward reads: {}", missing));
  }
  if (n < 0) {
    throw py::value_error(
        "obs holds no array, so the number of envs is unknown (the reward reads no observable: "
        "pass any one of the task's)");
  }
  // the batch indexes its (total_dim x N) doubles with int
  const ptrdiff_t max_n = std::numeric_limits<int>::max() / std::max(1, lay.total_dim());
  if (n > max_n) {
    throw py::value_error(
        fmt::format("too many envs for one call: {} (at most {} for this task)", n, max_n));
  }
  const runtime::Program& prog = program();
  const ptrdiff_t num_components = static_cast<ptrdiff_t>(prog.components.size());
  py::array_t<double> rewards = NewArray<double>({n});
  py::array_t<double> components = NewArray<double>({num_components, n});
  double* rewards_data = rewards.mutable_data();
  double* components_data = components.mutable_data();
  {
    // The GIL is released for a call with enough work to be worth it (and
    // whenever another thread is evaluating this reward: a waiting thread
    // never blocks the interpreter). Releasing and taking it back costs
    // about 0.1 us, a tenth of what a call on a few envs costs in all.
    const ptrdiff_t work = n * static_cast<ptrdiff_t>(prog.varying_code.size() + 1);
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    std::optional<py::gil_scoped_release> released;
    if (work >= kReleaseGilWork || !lock.owns_lock()) {
      released.emplace();
      if (!lock.owns_lock()) lock.lock();
    }
    // float64 arrays are read where they are (any strides); float32 ones are
    // converted into the batch, component-major
    for (size_t field = 0; field < num_fields; ++field) {
      const Input& in = inputs[field];
      if (!reads_[field] || !in.array) continue;
      const runtime::ObsField& f = lay.fields()[field];
      const ArrayView& v = in.view;
      if (v.f32) {
        if (batch_.size() != n || batch_.data().empty()) {
          batch_ = runtime::ObsBatch(&lay, static_cast<int>(n));
        }
        double* block = batch_.Field(in.field).data();
        CopyComponentMajor(v, block);
        for (int j = 0; j < f.dim; ++j) {
          columns_[f.offset + j] = block + static_cast<ptrdiff_t>(j) * n;
          strides_[f.offset + j] = 1;
        }
      } else {
        const double* data = static_cast<const double*>(v.data);
        for (int j = 0; j < f.dim; ++j) {
          columns_[f.offset + j] = data + j * v.stride1;
          strides_[f.offset + j] = v.stride0;
        }
      }
    }
    runtime::Program& p = program();
    // the program's own numbers: non-finite values are kept (and counted)
    p.set_non_finite_policy(runtime::NonFinitePolicy::kFail);
    p.Evaluate(runtime::ObsColumns{static_cast<int>(n), columns_, strides_},
               {rewards_data, static_cast<size_t>(n)},
               {components_data, static_cast<size_t>(num_components * n)});
    last_non_finite_ = p.non_finite().total;
    lock.unlock();  // before the GIL is taken back
  }
  py::dict parts = RowsAsDict(components, component_keys_);
  py::tuple result(2);
  PyTuple_SET_ITEM(result.ptr(), 0, rewards.release().ptr());
  PyTuple_SET_ITEM(result.ptr(), 1, parts.release().ptr());
  return result;
}

void PyReward::SetParams(py::handle values) {
  if (!py::hasattr(values, "keys") || !py::hasattr(values, "__getitem__")) {
    throw py::type_error("set_params takes a mapping {name: value}");
  }
  std::vector<std::pair<int, double>> changes;
  for (py::handle name : values.attr("keys")()) {
    if (!py::isinstance<py::str>(name)) throw py::type_error("parameter names must be str");
    const std::string key = name.cast<std::string>();
    const py::object given = values[name];
    double value = 0;
    // float() would also read a number written as text: that is not a number here
    bool number = !py::isinstance<py::str>(given) && !py::isinstance<py::bytes>(given);
    if (number) {
      try {
        value = py::float_(given).cast<double>();
      } catch (py::error_already_set&) {
        number = false;
      }
    }
    if (!number) {
      throw py::type_error(
          fmt::format("the value for `{}` must be a number, not {}", key,
                      py::str(py::type::handle_of(given).attr("__name__")).cast<std::string>()));
    }
    if (!std::isfinite(value)) {
      throw py::value_error(fmt::format("the value for `{}` must be finite, got {}", key, value));
    }
    changes.emplace_back(ParamIndex(program(), *task_, key), value);
  }
  py::gil_scoped_release release;
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [index, value] : changes) program().SetParam(index, value);
}

void PyReward::ResetParams() {
  py::gil_scoped_release release;
  std::lock_guard<std::mutex> lock(mutex_);
  program().ResetParams();
}

std::string PyReward::SourceWithParams() {
  py::gil_scoped_release release;
  std::lock_guard<std::mutex> lock(mutex_);
  return compiler::RewriteParams(*compiled_->front_end.source, program().params);
}

std::string PyReward::ConstantsOverlay() {
  py::gil_scoped_release release;
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::pair<std::string, double>> values;
  for (const runtime::Param& p : program().params) {
    if (p.task_constant) values.emplace_back(p.name, p.value);
  }
  if (values.empty()) return "";
  return tasks::FormatConstantOverlay(
      *task_, values,
      fmt::format("Task constants of {} set from Python (Reward.constants_overlay); the task "
                  "file is unchanged.",
                  task_->id));
}

void RegisterReward(py::module_& m) {
  py::class_<runtime::Param>(m, "Param", R"doc(A tunable constant of a reward: one numeric literal,
or one float constant of the task file that the reward reads (task_constant).

name is the variable the literal is assigned to, or '<role>@line:col' (a
task constant's is its name in the task file: 'dt', 'rew_scales.lin_vel');
role is what the value does (weight, threshold, exponent, offset, epsilon,
bound, constant); value the current value, original the one written.)doc")
      .def_readonly("name", &runtime::Param::name)
      .def_readonly("role", &runtime::Param::role)
      .def_readonly("value", &runtime::Param::value)
      .def_readonly("original", &runtime::Param::original)
      .def_readonly("line", &runtime::Param::line)
      .def_readonly("column", &runtime::Param::column)
      .def_readonly("is_int", &runtime::Param::is_int, "written as an integer literal")
      .def_readonly("task_constant", &runtime::Param::task_constant,
                    "a [constants] value of the task file (line and column are the task "
                    "file's); Reward.constants_overlay() writes it, never the source")
      .def_readonly("compared_with", &runtime::Param::compared_with,
                    "the observable components ('copter_pos[2]') a threshold or bound is "
                    "compared with; empty for a literal compared with none")
      .def_property_readonly(
          "at", [](const runtime::Param& p) { return fmt::format("{}:{}", p.line, p.column); },
          "'line:col', another way to name it in set_params")
      .def("__repr__", [](const runtime::Param& p) {
        return fmt::format("<Param {} ({}) = {} at {}{}:{}>", p.name, p.role, p.value,
                           p.task_constant ? "task " : "", p.line, p.column);
      });

  py::class_<PyReward>(m, "Reward", R"doc(A compiled reward (rewardc.compile makes one).

reward(obs) evaluates it on a batch of N envs: obs maps each observable the
reward reads to an array of shape (N, dim), or (N,) for a scalar, float64
or float32, of any strides (anything numpy.asarray converts, a CPU torch
tensor included). Returns (rewards, components): an (N,) float64 array of
totals and a dict of (N,) arrays, one per component. Values are the
program's own: NaN and inf are kept (reward.non_finite counts them), as
`rewardc reward` reports them. Wrong names, shapes or dtypes raise
ValueError. Calls release the GIL; one reward serves one call at a time.)doc")
      .def("__call__", &PyReward::Call, py::arg("obs"))
      .def_property_readonly(
          "task", [](const PyReward& r) { return PyTask{r.task()}; },
          "the task it was compiled for")
      .def_property_readonly(
          "source", [](const PyReward& r) { return r.compiled().front_end.source->text(); },
          "the text it was compiled from")
      .def_property_readonly(
          "filename", [](const PyReward& r) { return r.compiled().front_end.source->name(); })
      .def_property_readonly(
          "components", [](const PyReward& r) { return r.program().component_names(); },
          "the component names, in the order of the returned dict")
      .def_property_readonly(
          "component_signs",
          [](const PyReward& r) {
            py::dict signs;
            for (const runtime::Output& o : r.program().components)
              signs[py::str(o.name)] = o.negated ? -1 : 1;
            return signs;
          },
          "{component: +1 or -1}: -1 where the component's value is subtracted from the total "
          "(a term written `- penalty`); a dict of components returns its values as they are, "
          "all +1")
      .def_property_readonly(
          "observables",
          [](const PyReward& r) {
            std::vector<std::string> names;
            for (size_t f = 0; f < r.layout().fields().size(); ++f) {
              if (r.reads(static_cast<int>(f))) names.push_back(r.layout().fields()[f].name);
            }
            return names;
          },
          "the observables the reward reads (every call needs them), in task order")
      .def_property_readonly(
          "params",
          [](PyReward& r) {
            py::gil_scoped_release release;
            std::lock_guard<std::mutex> lock(r.mutex());
            return r.program().params;
          },
          "the tunable constants (rewardc.Param), in source order")
      .def("set_params", &PyReward::SetParams, py::arg("values"),
           R"doc(Changes constants without recompiling: {key: value}, where a key is a
parameter's name, 'line:col' or 'role@line:col' (as `rewardc tune --params`
takes them). Values must be finite numbers. All are applied or, when one key
is unknown or ambiguous (ValueError), none.)doc")
      .def("reset_params", &PyReward::ResetParams, "Back to the values written in the source.")
      .def("source_with_params", &PyReward::SourceWithParams,
           "The source with the changed literals rewritten (everything else byte for byte), as "
           "`rewardc tune` writes tuned.py.")
      .def("constants_overlay", &PyReward::ConstantsOverlay,
           "The task constants' current values as a constants overlay (TOML), as `rewardc tune` "
           "writes tuned-constants.toml; '' when the reward reads no tunable task constant.")
      .def_property_readonly(
          "native", [](const PyReward& r) { return r.program().native(); },
          "whether calls run the native kernel (compile(..., native=True))")
      .def_property_readonly(
          "native_error", [](const PyReward& r) { return r.native_error; },
          "why the native kernel was not built, when it was asked for")
      .def_property_readonly("non_finite", &PyReward::last_non_finite,
                             "how many totals of the last call were NaN or infinite")
      .def_property_readonly(
          "warnings",
          [](const PyReward& r) {
            const compiler::FrontEnd& fe = r.compiled().front_end;
            std::vector<PyDiagnostic> all = ToPyDiagnostics(*fe.source, fe.sink.diagnostics());
            std::vector<PyDiagnostic> out;
            for (PyDiagnostic& d : all)
              if (d.severity != "error") out.push_back(std::move(d));
            return out;
          },
          "the compiler's warnings about it (rewardc.Diagnostic)")
      .def(
          "dump",
          [](const PyReward& r) {
            return compiler::DumpProgram(r.program(), *r.compiled().front_end.source);
          },
          "The batched program, one op per line with its source position (`rewardc compile "
          "--dump`).")
      .def("__repr__",
           [](const PyReward& r) {
             return fmt::format("<Reward {} for {}: {} components, {} params, {}>",
                                r.compiled().front_end.source->name(), r.task()->id,
                                r.program().components.size(), r.program().params.size(),
                                r.program().native() ? "native" : "interpreted");
           })
      .def(py::pickle(
          [](PyReward& r) {
            std::vector<double> values;
            {
              py::gil_scoped_release release;
              std::lock_guard<std::mutex> lock(r.mutex());
              for (const runtime::Param& p : r.program().params) values.push_back(p.value);
            }
            return py::make_tuple(py::bytes(r.compiled().front_end.source->text()),
                                  r.compiled().front_end.source->name(), PyTask{r.task()},
                                  r.native_requested, values);
          },
          [](const py::tuple& state) {
            const py::object task = state[2];
            std::unique_ptr<PyReward> r =
                CompileReward(state[0], task, state[3].cast<bool>(), state[1].cast<std::string>());
            const auto values = state[4].cast<std::vector<double>>();
            for (size_t i = 0; i < values.size() && i < r->program().params.size(); ++i)
              r->program().SetParam(static_cast<int>(i), values[i]);
            return r;
          }));

  m.def("compile", &CompileReward, py::arg("source"), py::arg("task"), py::kw_only(),
        py::arg("native") = false, py::arg("filename") = py::none(),
        R"doc(Compiles a reward for a task into a rewardc.Reward.

source and task as for rewardc.check. native=True also builds the native
kernel (the system C++ compiler, about 0.3 s the first time, cached after;
the same results bit for bit); when it cannot be built, a RuntimeWarning
says why and the reward stays interpreted. A reward with errors raises
rewardc.CompileError, whose .diagnostics lists them (and the warnings).
The GIL is released while compiling.)doc");
}

}  // namespace rewardc::python
