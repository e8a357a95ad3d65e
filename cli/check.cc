// `rewardc check FILE... --task TASK`: lint rewards against a task. Files,
// folders (every *.py below them, sorted) or - for stdin; one report per
// file, then one summary line when more than one file was checked; the exit
// status is that of the worst file. Formats: text, json, sarif.
// `rewardc fmt FILE`: print it back in canonical form.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include <fmt/format.h>

#include "cli/commands.h"
#include "cli/io.h"
#include "cli/version.h"
#include "compiler/frontend.h"
#include "compiler/printer.h"
#include "compiler/render.h"
#include "tasks/task_spec.h"

namespace rewardc::cli {
namespace {

namespace fs = std::filesystem;

struct CheckArgs {
  std::vector<std::string> inputs;
  std::string task;
  std::string format = "text";
  std::string color = "auto";
  bool no_warnings = false;
};

// Loads a task or prints why not; nullopt means exit with kExitUsage.
std::optional<tasks::TaskSpec> LoadTaskOrReport(const std::string& id) {
  tasks::LoadResult r = tasks::LoadTask(id);
  if (r.spec) return std::move(*r.spec);
  for (const tasks::TaskError& e : r.errors) std::cerr << tasks::ToString(e) << "\n";
  if (r.errors.empty()) std::cerr << "rewardc: cannot load task `" << id << "`\n";
  return std::nullopt;
}

// The files to check: each argument as given, a folder as every regular
// *.py file below it in sorted order. Reports folders that hold none.
bool ExpandInputs(const std::vector<std::string>& inputs, std::vector<std::string>* files) {
  bool ok = true;
  for (const std::string& in : inputs) {
    std::error_code ec;
    if (in == "-" || !fs::is_directory(in, ec)) {
      files->push_back(in);
      continue;
    }
    std::vector<std::string> found;
    for (auto it = fs::recursive_directory_iterator(in, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      std::error_code inner;
      if (it->path().extension() == ".py" && it->is_regular_file(inner)) {
        found.push_back(it->path().string());
      }
    }
    if (ec) {
      std::cerr << "rewardc: cannot read folder " << in << ": " << ec.message() << "\n";
      ok = false;
      continue;
    }
    if (found.empty()) {
      std::cerr << "rewardc: folder " << in << " holds no .py file\n";
      ok = false;
      continue;
    }
    std::sort(found.begin(), found.end());
    files->insert(files->end(), found.begin(), found.end());
  }
  return ok;
}

// "34 files checked: 15 with errors, 10 with warnings only, 9 clean (40 errors, 25 warnings)"
std::string MultiSummary(int files, int with_errors, int with_warnings, int unreadable, int errors,
                         int warnings) {
  std::vector<std::string> parts;
  if (unreadable > 0) parts.push_back(fmt::format("{} unreadable", unreadable));
  if (with_errors > 0) parts.push_back(fmt::format("{} with errors", with_errors));
  if (with_warnings > 0) parts.push_back(fmt::format("{} with warnings only", with_warnings));
  const int clean = files - unreadable - with_errors - with_warnings;
  if (clean > 0) parts.push_back(fmt::format("{} clean", clean));
  std::string list;
  for (size_t i = 0; i < parts.size(); ++i) list += (i ? ", " : "") + parts[i];
  std::string line = fmt::format("{} file{} checked: {}", files, files == 1 ? "" : "s", list);
  const std::string counts = compiler::Summary(errors, warnings);
  if (!counts.empty()) line += " (" + counts + ")";
  return line;
}

int RunCheck(const CheckArgs& a) {
  std::optional<tasks::TaskSpec> task = LoadTaskOrReport(a.task);
  if (!task) return kExitUsage;
  std::vector<std::string> files;
  const bool inputs_ok = ExpandInputs(a.inputs, &files);
  if (std::count(files.begin(), files.end(), "-") > 1) {
    std::cerr << "rewardc: standard input (-) can be checked once\n";
    return kExitUsage;
  }
  // One file named on the command line keeps the single-file output (no
  // summary line, one JSON object); several files or a folder get the summary.
  std::error_code ec;
  const bool several =
      a.inputs.size() > 1 || (a.inputs[0] != "-" && fs::is_directory(a.inputs[0], ec));
  compiler::CheckOptions options;
  options.warnings = !a.no_warnings;
  compiler::RenderOptions ro;
  ro.color = a.color == "always" || (a.color == "auto" && StdoutIsTerminal());

  std::vector<std::unique_ptr<compiler::FrontEnd>> checked;
  nlohmann::json json_files = nlohmann::json::array();
  int with_errors = 0, with_warnings = 0, unreadable = 0, errors = 0, warnings = 0;
  for (const std::string& file : files) {
    base::Expected<std::string> text = ReadInput(file);
    if (!text) {
      std::cerr << "rewardc: " << text.error() << "\n";
      ++unreadable;
      continue;
    }
    auto fe = std::make_unique<compiler::FrontEnd>(
        compiler::RunFrontEnd(file == "-" ? "<stdin>" : file, std::move(*text), *task, options));
    const auto& diags = fe->sink.diagnostics();
    const int e = fe->sink.error_count();
    const int w = fe->sink.warning_count();
    errors += e;
    warnings += w;
    with_errors += e > 0;
    with_warnings += e == 0 && w > 0;
    if (a.format == "json") {
      json_files.push_back(compiler::RenderJson(*fe->source, diags));
    } else if (a.format == "text") {
      std::cout << compiler::RenderText(*fe->source, diags, ro);
      const std::string summary = compiler::Summary(e, w);
      if (!summary.empty()) std::cout << summary << " in " << fe->source->name() << "\n";
    }
    if (a.format == "sarif") checked.push_back(std::move(fe));  // SARIF is written at the end
  }
  if (a.format == "sarif") {
    std::vector<compiler::SarifFile> sarif;
    for (const auto& fe : checked) sarif.push_back({fe->source.get(), &fe->sink.diagnostics()});
    std::cout << compiler::RenderSarif(sarif, VersionNumber()).dump(2) << "\n";
  } else if (a.format == "json") {
    if (several) {
      std::cout << nlohmann::json{{"files", json_files},
                                  {"errors", errors},
                                  {"warnings", warnings},
                                  {"files_with_errors", with_errors},
                                  {"unreadable", unreadable}}
                       .dump(2)
                << "\n";
    } else if (!json_files.empty()) {
      std::cout << json_files[0].dump(2) << "\n";
    }
  } else if (several) {
    std::cout << MultiSummary(static_cast<int>(files.size()), with_errors, with_warnings,
                              unreadable, errors, warnings)
              << "\n";
  }
  if (!inputs_ok || unreadable > 0) return kExitUsage;
  return with_errors > 0 ? kExitErrors : kExitOk;
}

}  // namespace

void AddCheck(CLI::App& app, Runner* run) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* cmd =
      app.add_subcommand("check", "check reward functions against a task's observables");
  cmd->add_option(
         "files", args->inputs,
         "reward sources (.py, or LLM answers in markdown), folders of .py files; - for stdin")
      ->required();
  cmd->add_option("--task,-t", args->task,
                  "task id (e.g. quadcopter/hovering) or path to a task .toml")
      ->required();
  cmd->add_option("--format,-f", args->format, "output format")
      ->check(CLI::IsMember({"text", "json", "sarif"}));
  cmd->add_option("--color", args->color, "colour the text output")
      ->check(CLI::IsMember({"auto", "always", "never"}));
  cmd->add_flag("--no-warnings", args->no_warnings, "report errors only");
  cmd->callback([args, run] { *run = [args] { return RunCheck(*args); }; });
}

void AddFmt(CLI::App& app, Runner* run) {
  auto file = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "fmt", "print a reward's AST back as canonical source (comments are dropped)");
  cmd->add_option("file", *file, "reward source; - for stdin")->required();
  cmd->callback([file, run] {
    *run = [file] {
      base::Expected<std::string> text = ReadInput(*file);
      if (!text) {
        std::cerr << "rewardc: " << text.error() << "\n";
        return kExitUsage;
      }
      compiler::FrontEnd fe =
          compiler::ParseOnly(*file == "-" ? "<stdin>" : *file, std::move(*text));
      if (fe.sink.has_errors()) {
        std::cerr << compiler::RenderText(*fe.source, fe.sink.diagnostics());
        return kExitErrors;
      }
      std::cout << compiler::PrintModule(fe.module);
      return kExitOk;
    };
  });
}

}  // namespace rewardc::cli
