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

#include "design/files.h"

namespace rewardc::cli {

std::optional<std::string> ReadInput(const std::string& path, std::string* error) {
  if (path == "-") {
    std::ostringstream ss;
    ss << std::cin.rdbuf();
    return ss.str();
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    *error = "cannot read `" + path + "`: it is a directory";
    return std::nullopt;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = "cannot read `" + path + "`: " + std::strerror(errno);
    return std::nullopt;
  }
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

bool WriteFileAtomic(const std::string& path, const std::string& data, std::string* error) {
  // the design loop's writer: flushed to disk and renamed, the folder synced
  *error = design::WriteFileAtomic(path, data);
  return error->empty();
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
