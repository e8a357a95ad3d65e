// File and terminal helpers shared by the commands.
#pragma once

#include <optional>
#include <string>

namespace rewardc::cli {

// Reads a file, or standard input for "-". On failure returns nullopt and
// sets *error to a message naming the file and the reason.
std::optional<std::string> ReadInput(const std::string& path, std::string* error);
// Writes a file atomically (design::WriteFileAtomic: a temporary file on
// disk, renamed; after a crash the old file, the new one or none).
bool WriteFileAtomic(const std::string& path, const std::string& data, std::string* error);
// Whether standard output is a terminal (for colours and progress bars).
bool StdoutIsTerminal();

// The executable as the user invoked it (argv[0], "rewardc" until set), for
// the commands rewardc suggests to run next.
void SetProgramName(std::string name);
const std::string& ProgramName();
// text quoted for a POSIX shell when it holds anything but [A-Za-z0-9_./:=+-].
std::string ShellQuote(const std::string& text);

// Exit statuses of every command.
inline constexpr int kExitOk = 0;      // success, no errors in the input
inline constexpr int kExitErrors = 1;  // the input has errors (diagnostics printed)
inline constexpr int kExitUsage = 2;   // bad options, unreadable files, I/O failures

}  // namespace rewardc::cli
