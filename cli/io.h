// File and terminal helpers shared by the commands.
#pragma once

#include <string>

#include "base/status.h"
#include "tasks/task_spec.h"

namespace rewardc::cli {

// Reads a file (base::ReadFile), or standard input for "-". Files are
// written with base::WriteFileAtomic.
base::Expected<std::string> ReadInput(const std::string& path);
// Whether standard output is a terminal (for colours and progress bars).
bool StdoutIsTerminal();

// The executable as the user invoked it (argv[0], "rewardc" until set), for
// the commands rewardc suggests to run next.
void SetProgramName(std::string name);
const std::string& ProgramName();
// text quoted for a POSIX shell when it holds anything but [A-Za-z0-9_./:=+-].
std::string ShellQuote(const std::string& text);

// --constants FILE: applies a constants overlay (tasks::LoadConstantOverlay)
// to the task; prints the errors and returns false when it cannot. An empty
// path changes nothing.
bool ApplyConstantsOrReport(const std::string& overlay, tasks::TaskSpec* task);
// The help text of --constants, the same for every command that has it.
inline constexpr const char* kConstantsHelp =
    "a constants overlay (TOML, e.g. tune's tuned-constants.toml): new values for the task's "
    "float constants, the task file unchanged";

// Exit statuses of every command.
inline constexpr int kExitOk = 0;      // success, no errors in the input
inline constexpr int kExitErrors = 1;  // the input has errors (diagnostics printed)
inline constexpr int kExitUsage = 2;   // bad options, unreadable files, I/O failures

}  // namespace rewardc::cli
