// `rewardc check FILE --task TASK`: lint a reward against a task.
// `rewardc fmt FILE`: print it back in canonical form.
#include <iostream>
#include <string>

#include "cli/commands.h"
#include "cli/io.h"
#include "compiler/frontend.h"
#include "compiler/printer.h"
#include "compiler/render.h"
#include "tasks/task_spec.h"

namespace rewardc::cli {
namespace {

struct CheckArgs {
  std::string file;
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

int RunCheck(const CheckArgs& a) {
  std::optional<tasks::TaskSpec> task = LoadTaskOrReport(a.task);
  if (!task) return kExitUsage;
  base::Expected<std::string> text = ReadInput(a.file);
  if (!text) {
    std::cerr << "rewardc: " << text.error() << "\n";
    return kExitUsage;
  }
  compiler::CheckOptions options;
  options.warnings = !a.no_warnings;
  compiler::FrontEnd fe =
      compiler::RunFrontEnd(a.file == "-" ? "<stdin>" : a.file, std::move(*text), *task, options);
  const auto& diags = fe.sink.diagnostics();
  if (a.format == "json") {
    std::cout << compiler::RenderJson(*fe.source, diags).dump(2) << "\n";
  } else {
    compiler::RenderOptions ro;
    ro.color = a.color == "always" || (a.color == "auto" && StdoutIsTerminal());
    std::cout << compiler::RenderText(*fe.source, diags, ro);
    const std::string summary = compiler::Summary(fe.sink.error_count(), fe.sink.warning_count());
    if (!summary.empty()) std::cout << summary << " in " << fe.source->name() << "\n";
  }
  return fe.sink.has_errors() ? kExitErrors : kExitOk;
}

}  // namespace

void AddCheck(CLI::App& app, Runner* run) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* cmd = app.add_subcommand("check", "check a reward function against a task's observables");
  cmd->add_option("file", args->file, "reward source (.py, or an LLM answer in markdown); - for stdin")->required();
  cmd->add_option("--task,-t", args->task, "task id (e.g. quadcopter/hovering) or path to a task .toml")->required();
  cmd->add_option("--format,-f", args->format, "output format")->check(CLI::IsMember({"text", "json"}));
  cmd->add_option("--color", args->color, "colour the text output")->check(CLI::IsMember({"auto", "always", "never"}));
  cmd->add_flag("--no-warnings", args->no_warnings, "report errors only");
  cmd->callback([args, run] { *run = [args] { return RunCheck(*args); }; });
}

void AddFmt(CLI::App& app, Runner* run) {
  auto file = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("fmt", "print a reward's AST back as canonical source (comments are dropped)");
  cmd->add_option("file", *file, "reward source; - for stdin")->required();
  cmd->callback([file, run] {
    *run = [file] {
      base::Expected<std::string> text = ReadInput(*file);
      if (!text) {
        std::cerr << "rewardc: " << text.error() << "\n";
        return kExitUsage;
      }
      compiler::FrontEnd fe = compiler::ParseOnly(*file == "-" ? "<stdin>" : *file, std::move(*text));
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
