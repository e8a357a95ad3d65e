// Front-end speed: parse + check of each corpus reward, cold (first check in
// a fresh process, ANTLR's caches empty) and warm (median of repeats, as wall
// time and as the process's CPU time, which a loaded machine disturbs less),
// the whole corpus in one process, and the whole corpus through the CLI.
// Prints a table and writes JSON (default check_bench.json).
//
//   check_bench [--json PATH] [--repeats N] [--corpus DIR]
//
// DIR holds INDEX.tsv (file, task) and the files; a task ending in .toml is
// a task file relative to DIR (tests/wild), anything else a task id.
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench/bench_json.h"
#include "compiler/frontend.h"
#include "tasks/task_spec.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct Entry {
  std::string file;
  std::string task;
  std::string text;
  size_t lines = 0;
};

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<Entry> LoadCorpus(const fs::path& dir) {
  std::vector<Entry> out;
  std::istringstream index(Read(dir / "INDEX.tsv"));
  std::string line;
  std::getline(index, line);
  while (std::getline(index, line)) {
    std::istringstream f(line);
    Entry e;
    std::getline(f, e.file, '\t');
    std::getline(f, e.task, '\t');
    if (e.file.empty()) continue;
    e.text = Read(dir / e.file);
    e.lines = static_cast<size_t>(std::count(e.text.begin(), e.text.end(), '\n'));
    out.push_back(std::move(e));
  }
  return out;
}

// The shipped manual rewards, when the paper corpus is absent.
std::vector<Entry> LoadManuals() {
  std::vector<Entry> out;
  for (const std::string& id : rewardc::tasks::ListTaskIds()) {
    const fs::path p = rewardc::tasks::TasksDir() / (id + "_manual.py");
    if (!fs::exists(p)) continue;
    Entry e{p.filename().string(), id, Read(p), 0};
    e.lines = static_cast<size_t>(std::count(e.text.begin(), e.text.end(), '\n'));
    out.push_back(std::move(e));
  }
  return out;
}

double Micros(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

// CPU time of this process (every thread), in microseconds: the front end
// runs on a thread of its own, so the caller's thread clock would miss it.
double ProcessCpuMicros() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) / 1e3;
}

// Wall microseconds of one check; *cpu_us (if given) gets its CPU microseconds.
double CheckOnce(const Entry& e, const rewardc::tasks::TaskSpec& task, double* cpu_us = nullptr) {
  const double c0 = ProcessCpuMicros();
  const auto t0 = Clock::now();
  rewardc::compiler::FrontEnd fe = rewardc::compiler::RunFrontEnd(e.file, e.text, task);
  const auto t1 = Clock::now();
  if (cpu_us != nullptr) *cpu_us = ProcessCpuMicros() - c0;
  if (fe.source == nullptr) std::abort();
  return Micros(t1 - t0);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Runs a command, returns wall seconds (-1 on failure to start).
double TimeCommand(const std::string& cmd) {
  const auto t0 = Clock::now();
  const int rc = std::system(cmd.c_str());
  const auto t1 = Clock::now();
  if (rc == -1) return -1;
  return std::chrono::duration<double>(t1 - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::string json_path = "check_bench.json";
  int repeats = 50;
  fs::path corpus = fs::path(REWARDC_SOURCE_DIR).parent_path() / "shared/corpus/paper";
  std::string one;  // child mode: time the first check of one file
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json" && i + 1 < argc)
      json_path = argv[++i];
    else if (a == "--repeats" && i + 1 < argc)
      repeats = std::max(1, std::atoi(argv[++i]));
    else if (a == "--corpus" && i + 1 < argc)
      corpus = argv[++i];
    else if (a == "--one" && i + 1 < argc)
      one = argv[++i];
    else if (a == "--all")
      one = "*";
    else {
      std::cerr << "usage: check_bench [--json PATH] [--repeats N] [--corpus DIR]\n";
      return 2;
    }
  }
  const bool have_corpus = fs::exists(corpus / "INDEX.tsv");
  std::vector<Entry> entries = have_corpus ? LoadCorpus(corpus) : LoadManuals();
  std::map<std::string, rewardc::tasks::TaskSpec> tasks;
  for (const Entry& e : entries) {
    if (tasks.count(e.task)) continue;
    const bool task_file = e.task.size() > 5 && e.task.substr(e.task.size() - 5) == ".toml";
    rewardc::tasks::LoadResult r =
        rewardc::tasks::LoadTask(task_file ? (corpus / e.task).string() : e.task);
    if (!r.spec) {
      std::cerr << "cannot load task " << e.task << "\n";
      return 2;
    }
    tasks.emplace(e.task, std::move(*r.spec));
  }

  if (one == "*") {  // child: the whole corpus once, from a cold start
    const auto t0 = Clock::now();
    for (const Entry& e : entries) CheckOnce(e, tasks.at(e.task));
    std::printf("%.3f\n", Micros(Clock::now() - t0) / 1000);
    return 0;
  }
  if (!one.empty()) {  // child: report the cold time of one file
    for (const Entry& e : entries) {
      if (e.file == one) {
        std::printf("%.3f\n", CheckOnce(e, tasks.at(e.task)));
        return 0;
      }
    }
    return 2;
  }

  // cold: a fresh process per file
  std::vector<double> cold(entries.size(), 0);
  for (size_t i = 0; i < entries.size(); ++i) {
    const std::string cmd =
        fmt::format("'{}' --one '{}' --corpus '{}'", argv[0], entries[i].file, corpus.string());
    FILE* p = popen(cmd.c_str(), "r");
    if (p && std::fscanf(p, "%lf", &cold[i]) != 1) cold[i] = -1;
    if (p) pclose(p);
  }
  // warm: median of repeats in this process, wall and CPU
  std::vector<double> warm(entries.size());
  std::vector<double> warm_cpu(entries.size());
  for (size_t i = 0; i < entries.size(); ++i) {
    std::vector<double> t, c;
    for (int r = 0; r < repeats; ++r) {
      double cpu = 0;
      t.push_back(CheckOnce(entries[i], tasks.at(entries[i].task), &cpu));
      c.push_back(cpu);
    }
    warm[i] = Median(t);
    warm_cpu[i] = Median(c);
  }
  // the whole corpus in one process: from a cold start (a child), and warm (here)
  double corpus_cold_ms = -1;
  if (FILE* p =
          popen(fmt::format("'{}' --all --corpus '{}'", argv[0], corpus.string()).c_str(), "r")) {
    if (std::fscanf(p, "%lf", &corpus_cold_ms) != 1) corpus_cold_ms = -1;
    pclose(p);
  }
  const auto t0 = Clock::now();
  for (const Entry& e : entries) CheckOnce(e, tasks.at(e.task));
  const double corpus_warm_ms = Micros(Clock::now() - t0) / 1000;
  // the whole corpus through the CLI: one `rewardc check` process per file
  const std::string rewardc = fs::path(REWARDC_BINARY_DIR) / "rewardc";
  std::string cli_cmd = "true";
  for (const Entry& e : entries) {
    const fs::path path =
        have_corpus ? corpus / e.file : rewardc::tasks::TasksDir() / (e.task + "_manual.py");
    const bool task_file = e.task.size() > 5 && e.task.substr(e.task.size() - 5) == ".toml";
    const std::string task = task_file ? (corpus / e.task).string() : e.task;
    cli_cmd += fmt::format(" ; '{}' check '{}' --task '{}' > /dev/null 2>&1", rewardc,
                           path.string(), task);
  }
  const double cli_s = fs::exists(rewardc) ? TimeCommand(cli_cmd) : -1;

  std::cout << fmt::format("{:<44} {:>6} {:>10} {:>10} {:>12}\n", "file", "lines", "cold us",
                           "warm us", "warm cpu us");
  nlohmann::json files = nlohmann::json::array();
  double warm_sum = 0, cpu_sum = 0;
  for (size_t i = 0; i < entries.size(); ++i) {
    std::cout << fmt::format("{:<44} {:>6} {:>10.1f} {:>10.1f} {:>12.1f}\n", entries[i].file,
                             entries[i].lines, cold[i], warm[i], warm_cpu[i]);
    files.push_back({{"file", entries[i].file},
                     {"task", entries[i].task},
                     {"lines", entries[i].lines},
                     {"cold_us", cold[i]},
                     {"warm_us", warm[i]},
                     {"warm_cpu_us", warm_cpu[i]}});
    warm_sum += warm[i];
    cpu_sum += warm_cpu[i];
  }
  const double median = Median(warm);
  const double cpu_median = Median(warm_cpu);
  const std::string corpus_name =
      !have_corpus ? "shipped manual rewards" : corpus.filename().string();
  std::cout << fmt::format(
      "\n{} files ({}); warm median {:.1f} us, warm mean {:.1f} us; CPU median {:.1f} us, CPU mean "
      "{:.1f} us\n",
      entries.size(), corpus_name, median, warm_sum / std::max<size_t>(1, entries.size()),
      cpu_median, cpu_sum / std::max<size_t>(1, entries.size()));
  std::cout << fmt::format(
      "whole corpus in one process: {:.2f} ms from a cold start, {:.2f} ms warm\n", corpus_cold_ms,
      corpus_warm_ms);
  std::cout << fmt::format("whole corpus through the CLI ({} processes): {:.1f} ms\n",
                           entries.size(), cli_s * 1000);
  nlohmann::json out = {{"corpus", have_corpus ? corpus.filename().string() : "manual"},
                        {"files", files},
                        {"warm_median_us", median},
                        {"warm_cpu_median_us", cpu_median},
                        {"corpus_one_process_cold_ms", corpus_cold_ms},
                        {"corpus_one_process_warm_ms", corpus_warm_ms},
                        {"corpus_cli_ms", cli_s * 1000},
                        {"repeats", repeats}};
  if (!rewardc::bench::WriteJson("check_bench", json_path, out)) return 1;
  std::cout << "wrote " << json_path << "\n";
  return 0;
}
