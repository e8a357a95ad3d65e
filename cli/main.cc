// rewardc: a compiler and optimiser for LLM-written robot reward functions.
#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/commands.h"
#include "cli/io.h"
#include "cli/version.h"
#include "design/work.h"
#include "dist/dist.h"
#include "sim/task_env.h"

int main(int argc, char** argv) {
  // under mpirun, every rank but 0 runs the work items rank 0 hands out
  // (dist/dist.h); rank 0 runs the command
  rewardc::dist::World world(&argc, &argv);
  if (!world.is_root()) {
    return world.Serve([](const nlohmann::json& item) {
      return rewardc::design::RunWorkItem(item, nullptr, rewardc::sim::MakeTaskEnv);
    });
  }
  CLI::App app{"rewardc: compile, check and optimise reward functions for robot RL"};
  app.require_subcommand(1);
  app.set_version_flag("--version", rewardc::cli::VersionText,
                       "the version, the build's options and the libraries");
  if (argc > 0) rewardc::cli::SetProgramName(argv[0]);
  rewardc::cli::Runner run;
  rewardc::cli::AddCheck(app, &run);
  rewardc::cli::AddFmt(app, &run);
  rewardc::cli::AddTasks(app, &run);
  rewardc::cli::AddBuiltins(app, &run);
  rewardc::cli::AddExplain(app, &run);
  rewardc::cli::AddCompile(app, &run);
  rewardc::cli::AddEval(app, &run);
  rewardc::cli::AddTrain(app, &run);
  rewardc::cli::AddDesign(app, &run);
  rewardc::cli::AddTune(app, &run);
  rewardc::cli::AddReport(app, &run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return rewardc::cli::kExitUsage;
  }
  return run ? run() : rewardc::cli::kExitUsage;
}
