#include "cli/io.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

#include "base/files.h"

namespace rewardc::cli {

base::Expected<std::string> ReadInput(const std::string& path) {
  if (path == "-") {
    std::ostringstream ss;
    ss << std::cin.rdbuf();
    return ss.str();
  }
  return base::ReadFile(path);
}

bool ApplyConstantsOrReport(const std::string& overlay, tasks::TaskSpec* task) {
  if (overlay.empty()) return true;
  const std::vector<tasks::TaskError> errors = tasks::LoadConstantOverlay(overlay, task);
  for (const tasks::TaskError& e : errors) std::cerr << tasks::ToString(e) << "\n";
  return errors.empty();
}

bool StdoutIsTerminal() { return ::isatty(STDOUT_FILENO) == 1; }

namespace {
std::string& ProgramNameStorage() {
  static std::string name = "rewardc";
  return name;
}
}  // namespace

void SetProgramName(std::string name) {
  if (!name.empty()) ProgramNameStorage() = std::move(name);
}

const std::string& ProgramName() { return ProgramNameStorage(); }

std::string ShellQuote(const std::string& text) {
  const bool plain = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("_./:=+-", c) != nullptr;
  });
  if (plain) return text;
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

}  // namespace rewardc::cli
