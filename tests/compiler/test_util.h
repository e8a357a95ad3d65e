// Helpers shared by the compiler tests.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "compiler/frontend.h"
#include "compiler/render.h"
#include "tasks/task_spec.h"

namespace rewardc::compiler::testing {

inline std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The shared material (paper corpus) sits beside the project: ../shared.
// REWARDC_SHARED_DIR overrides; an empty path means it is absent.
inline std::filesystem::path SharedDir() {
  if (const char* env = std::getenv("REWARDC_SHARED_DIR")) return env;
  const std::filesystem::path p =
      std::filesystem::path(REWARDC_SOURCE_DIR).parent_path() / "shared";
  return std::filesystem::exists(p / "corpus") ? p : std::filesystem::path();
}

// One row of ../shared/corpus/paper/INDEX.tsv: a reward file and its task.
struct CorpusRow {
  std::string file;  // relative to corpus/paper/
  std::string task;
};

// The corpus index; empty when ../shared is absent.
inline std::vector<CorpusRow> CorpusIndex() {
  std::vector<CorpusRow> rows;
  if (SharedDir().empty()) return rows;
  std::istringstream in(ReadFile(SharedDir() / "corpus/paper/INDEX.tsv"));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    CorpusRow r;
    std::getline(fields, r.file, '\t');
    std::getline(fields, r.task, '\t');
    if (!r.file.empty()) rows.push_back(r);
  }
  return rows;
}

// The task a golden file names in its `# task: ID` line; quadcopter/hovering
// when it names none.
inline std::string GoldenTask(const std::string& text) {
  const size_t at = text.find("# task: ");
  if (at == std::string::npos) return "quadcopter/hovering";
  const size_t end = text.find_first_of(" \t\r\n", at + 8);
  return text.substr(at + 8, end == std::string::npos ? std::string::npos : end - at - 8);
}

// A task id, or a task file: a relative path ending in .toml is relative to
// the source tree (tests/wild/tasks/isaacgym/anymal.toml).
inline std::string TaskArgument(const std::string& id) {
  const bool file = id.size() > 5 && id.compare(id.size() - 5, 5, ".toml") == 0;
  if (!file || std::filesystem::path(id).is_absolute()) return id;
  return (std::filesystem::path(REWARDC_SOURCE_DIR) / id).string();
}

inline const tasks::TaskSpec& Task(const std::string& id) {
  static std::map<std::string, tasks::TaskSpec> cache;
  auto it = cache.find(id);
  if (it == cache.end()) {
    tasks::LoadResult r = tasks::LoadTask(TaskArgument(id));
    if (!r.spec) {
      std::fprintf(stderr, "cannot load task %s\n", id.c_str());
      std::abort();
    }
    it = cache.emplace(id, std::move(*r.spec)).first;
  }
  return it->second;
}

inline std::string Rendered(const FrontEnd& fe) {
  return RenderText(*fe.source, fe.sink.diagnostics());
}

inline bool HasCode(const FrontEnd& fe, const char* id) {
  for (const Diagnostic& d : fe.sink.diagnostics()) {
    if (std::string(Info(d.code).id) == id) return true;
  }
  return false;
}

}  // namespace rewardc::compiler::testing
