// The rewardc subcommands. Each registers its options on the CLI11 app and
// returns the process exit status (cli/io.h) when run.
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace rewardc::cli {

using Runner = std::function<int()>;

// Each Add* registers one subcommand and stores how to run it in *run.
void AddCheck(CLI::App& app, Runner* run);
void AddFmt(CLI::App& app, Runner* run);
void AddTasks(CLI::App& app, Runner* run);
void AddBuiltins(CLI::App& app, Runner* run);
void AddExplain(CLI::App& app, Runner* run);
void AddCompile(CLI::App& app, Runner* run);  // also params and reward
void AddEval(CLI::App& app, Runner* run);
void AddTrain(CLI::App& app, Runner* run);
void AddDesign(CLI::App& app, Runner* run);
void AddTune(CLI::App& app, Runner* run);
void AddReport(CLI::App& app, Runner* run);

}  // namespace rewardc::cli
