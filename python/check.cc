// rewardc.check(), rewardc.explain() and rewardc.Diagnostic.
#include "python/check.h"

#include <pybind11/stl.h>

#include <optional>

#include <fmt/format.h>

#include "compiler/frontend.h"
#include "compiler/render.h"
#include "python/bindings.h"
#include "python/convert.h"

namespace rewardc::python {
namespace {

py::object JsonToPython(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list list;
      for (const nlohmann::json& x : j) list.append(JsonToPython(x));
      return list;
    }
    case nlohmann::json::value_t::object: {
      py::dict dict;
      for (const auto& [key, value] : j.items()) dict[py::str(key)] = JsonToPython(value);
      return dict;
    }
    default: return py::none();
  }
}

PyDiagnostic FromJson(const std::string& file, const nlohmann::json& j, std::string text) {
  PyDiagnostic d;
  d.file = file;
  d.severity = j.at("severity").get<std::string>();
  d.code = j.at("code").get<std::string>();
  d.message = j.at("message").get<std::string>();
  d.line = j.at("line").get<int>();
  d.column = j.at("column").get<int>();
  d.end_line = j.at("end_line").get<int>();
  d.end_column = j.at("end_column").get<int>();
  for (const nlohmann::json& l : j.at("labels")) {
    d.labels.push_back(PyLabel{l.at("message").get<std::string>(), l.at("line").get<int>(),
                               l.at("column").get<int>(), l.at("end_line").get<int>(),
                               l.at("end_column").get<int>()});
  }
  d.notes = j.at("notes").get<std::vector<std::string>>();
  d.text = std::move(text);
  d.json = j;
  return d;
}

}  // namespace

std::vector<PyDiagnostic> ToPyDiagnostics(const compiler::SourceFile& source,
                                          const std::vector<compiler::Diagnostic>& diags) {
  const nlohmann::json all = compiler::RenderJson(source, diags);
  const nlohmann::json& list = all.at("diagnostics");
  std::vector<PyDiagnostic> out;
  for (size_t i = 0; i < diags.size(); ++i) {
    std::string text = compiler::RenderText(source, {diags[i]});
    while (!text.empty() && text.back() == '\n') text.pop_back();
    out.push_back(FromJson(source.name(), list[i], std::move(text)));
  }
  return out;
}

void RegisterCheck(py::module_& m) {
  py::class_<PyLabel>(m, "Label", "A secondary location of a diagnostic, with its own message.")
      .def_readonly("message", &PyLabel::message)
      .def_readonly("line", &PyLabel::line)
      .def_readonly("column", &PyLabel::column)
      .def_readonly("end_line", &PyLabel::end_line)
      .def_readonly("end_column", &PyLabel::end_column)
      .def("__repr__", [](const PyLabel& l) {
        return fmt::format("<Label {}:{}: {}>", l.line, l.column, l.message);
      });

  py::class_<PyDiagnostic>(m, "Diagnostic", R"doc(One message of the compiler about a reward.

Lines and columns are 1-based, columns count code points; (line, column) is
where the problem starts and `end` = (end_line, end_column) where it stops
(exclusive). str(d) is the compiler-style text `rewardc check` prints;
d.to_dict() the object `rewardc check --format json` prints for it.)doc")
      .def_readonly("file", &PyDiagnostic::file)
      .def_readonly("severity", &PyDiagnostic::severity, "'error' or 'warning'")
      .def_readonly("code", &PyDiagnostic::code, "e.g. 'E0101' (rewardc.explain(code) says more)")
      .def_readonly("message", &PyDiagnostic::message)
      .def_readonly("line", &PyDiagnostic::line)
      .def_readonly("column", &PyDiagnostic::column)
      .def_readonly("end_line", &PyDiagnostic::end_line)
      .def_readonly("end_column", &PyDiagnostic::end_column)
      .def_property_readonly(
          "end", [](const PyDiagnostic& d) { return py::make_tuple(d.end_line, d.end_column); },
          "(end_line, end_column)")
      .def_readonly("labels", &PyDiagnostic::labels)
      .def_readonly("notes", &PyDiagnostic::notes, "'help: ...' suggestions first, then notes")
      .def_property_readonly("is_error",
                             [](const PyDiagnostic& d) { return d.severity == "error"; })
      .def("to_dict", [](const PyDiagnostic& d) { return JsonToPython(d.json); })
      .def("__str__", [](const PyDiagnostic& d) { return d.text; })
      .def("__repr__",
           [](const PyDiagnostic& d) {
             return fmt::format("<Diagnostic {}[{}] at {}:{}: {}>", d.severity, d.code, d.line,
                                d.column, d.message);
           })
      .def("__eq__",
           [](const PyDiagnostic& a, py::handle b) {
             if (!py::isinstance<PyDiagnostic>(b)) return false;
             const PyDiagnostic& o = b.cast<const PyDiagnostic&>();
             return a.file == o.file && a.json == o.json;
           })
      .def("__hash__",
           [](const PyDiagnostic& d) { return py::hash(py::str(d.file + d.json.dump())); })
      .def(py::pickle(
          [](const PyDiagnostic& d) { return py::make_tuple(d.file, d.json.dump(), d.text); },
          [](const py::tuple& state) {
            return FromJson(state[0].cast<std::string>(),
                            nlohmann::json::parse(state[1].cast<std::string>()),
                            state[2].cast<std::string>());
          }));

  m.def(
      "check",
      [](py::handle source, py::handle task, std::optional<std::string> filename, bool warnings) {
        const TaskPtr spec = TaskArg(task);
        std::string name = filename.value_or("");
        std::string text = SourceArg(source, &name);
        if (name.empty()) name = "<string>";
        py::gil_scoped_release release;
        compiler::CheckOptions options;
        options.warnings = warnings;
        const compiler::FrontEnd fe =
            compiler::RunFrontEnd(std::move(name), std::move(text), *spec, options);
        return ToPyDiagnostics(*fe.source, fe.sink.diagnostics());
      },
      py::arg("source"), py::arg("task"), py::kw_only(), py::arg("filename") = py::none(),
      py::arg("warnings") = true,
      R"doc(Checks a reward against a task: the diagnostics `rewardc check` reports.

source: the reward as str, as bytes (taken as UTF-8, invalid bytes reported
as E0001), or a path (os.PathLike) to read; plain Python or a whole LLM
answer in markdown (the ```python block is used, positions still point into
the answer). task: a rewardc.Task, a task id or a task file path.
filename: the name diagnostics print (default: the path, or '<string>').
warnings: False reports errors only (`--no-warnings`).
Returns the diagnostics sorted by position; the reward compiles when none is
an error.)doc");

  m.def(
      "explain",
      [](const std::string& code) {
        const std::optional<compiler::Code> c = compiler::CodeFromId(code);
        if (!c) {
          throw py::value_error(
              fmt::format("unknown diagnostic code `{}` (`rewardc explain` lists them)", code));
        }
        const compiler::CodeInfo& info = compiler::Info(*c);
        return fmt::format("{} ({}): {}\n\n{}", info.id, compiler::SeverityName(info.severity),
                           info.summary, info.explanation);
      },
      py::arg("code"), "What a diagnostic code means, as `rewardc explain CODE` prints it.");
}

}  // namespace rewardc::python
