// report_bench: the size of a design session's HTML report and how long it
// takes to write and to render, for a session of 5 iterations (the initial
// design and 4 refinements) with 4 candidates each, some of them repaired.
//
//   build/bench/report_bench [--session DIR] [--steps N] [--runs R]
//
// The session is made once in DIR (default build/report_bench_session) by
// the real design loop with a scripted model whose answers are the hovering
// task's manual reward with other weights (every fifth with a typo, repaired
// in the next request), each trained for N steps (default 300000, enough for
// most policies to fly whole 7 s episodes, so the traces are full length)
// and evaluated on 100 trials; later runs reuse it. Then it times
// report::RenderReport (CPU seconds, best of R) and, when Chromium is
// installed, a headless screenshot of the report at 1200 x 900 against the
// same screenshot of an empty page (wall seconds, best of R: Chromium's start
// is in both, the difference is the report's loading, layout and painting).
// Prints a table and writes report_bench.json in the current folder.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "base/files.h"
#include "bench/bench_json.h"
#include "design/loop.h"
#include "llm/chat.h"
#include "report/report.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"

namespace {

namespace fs = std::filesystem;
using namespace rewardc;

// The manual reward with the weights of candidate n; every fifth answer
// misspells an observable, and the repair request gets it right.
std::string Answer(int n, bool typo) {
  const double distance = 2.0 + 1.0 * (n % 5);
  const double spin = 0.05 * (1 + n % 4);
  const double height = 0.5 + 0.25 * (n % 3);
  return fmt::format(
      "Candidate {}: closeness to the target, a height band bonus and a spin penalty.\n\n"
      "```python\n"
      "import numpy as np\n\n"
      "def reward_function(copter_pos, target_pos, copter_angvels, actions):\n"
      "    distance = np.linalg.norm(target_pos - copter_pos)\n"
      "    distance_reward = {} / (1.0 + distance)\n"
      "    height = copter_pos[2]\n"
      "    height_reward = {} * (1.0 if height >= 0.8 else 0.0) * (1.0 if height <= 3.0 else "
      "0.0)\n"
      "    angular_penalty = {} * np.sum(np.abs({}))\n"
      "    action_penalty = 0.1 * (1.0 - np.sum(np.abs(actions)) / 2.0)\n"
      "    total = distance_reward + height_reward - angular_penalty - action_penalty\n"
      "    return total, {{\"distance_reward\": distance_reward, \"height_reward\": "
      "height_reward,\n"
      "                   \"angular_penalty\": -angular_penalty, \"action_penalty\": "
      "-action_penalty}}\n"
      "```\n",
      n, distance, height, spin, typo ? "copter_angvel" : "copter_angvels");
}

class ScriptedChat : public llm::ChatClient {
 public:
  llm::ChatResult Complete(const llm::ChatRequest& request) override {
    const std::string& last = request.messages.back().content;
    const bool repair = last.find("error[") != std::string::npos;
    llm::ChatResponse r;
    r.content = repair ? Answer(candidate_ - 1, false) : Answer(candidate_, candidate_ % 5 == 1);
    if (!repair) ++candidate_;
    r.model = "scripted";
    r.finish_reason = "stop";
    r.usage.prompt_tokens = static_cast<int64_t>(request.messages.size() * 700 + last.size() / 4);
    r.usage.completion_tokens = static_cast<int64_t>(r.content.size() / 4);
    r.seconds = 0.01;
    return r;
  }
  std::string Describe() const override { return "scripted variants of the manual reward"; }

 private:
  int candidate_ = 0;
};

double Load() {
  double load[1] = {0.0};
  return getloadavg(load, 1) == 1 ? load[0] : -1.0;
}

// Wall seconds of one headless screenshot of url, or a negative number.
double Screenshot(const std::string& url, const std::string& png) {
  const std::string profile =
      fs::temp_directory_path() / fmt::format("report_bench_{}", ::getpid());
  fs::remove_all(profile);
  const std::string cmd = fmt::format(
      "chromium --headless --no-sandbox --disable-gpu --disable-background-networking "
      "--disable-component-update --disable-sync --no-first-run --hide-scrollbars "
      "--user-data-dir={} --host-resolver-rules='MAP * ~NOTFOUND' --screenshot={} "
      "--window-size=1200,900 '{}' > /dev/null 2>&1",
      profile, png, url);
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system(cmd.c_str());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fs::remove_all(profile);
  return status == 0 && fs::exists(png) ? seconds : -1.0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string session = std::string(REWARDC_BINARY_DIR) + "/report_bench_session";
  int64_t steps = 300'000;
  int runs = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--session") session = argv[i + 1];
    if (key == "--steps") steps = std::stoll(argv[i + 1]);
    if (key == "--runs") runs = std::max(1, std::atoi(argv[i + 1]));
  }
  const double load_before = Load();
  tasks::LoadResult task = tasks::LoadTask("quadcopter/hovering");
  if (!task.spec) {
    std::cerr << "report_bench: cannot load quadcopter/hovering\n";
    return 2;
  }
  double session_seconds = 0.0;
  if (!base::FileExists(session + "/result.json")) {
    fs::remove_all(session);
    fs::create_directories(session);
    design::DesignConfig config;
    config.task = task.spec->id;
    config.llm = "scripted";
    config.iterations = 4;
    config.samples = 4;
    config.repairs = 2;
    config.assess.steps = steps;
    config.assess.eval_trials = 100;
    config.assess.threads = 2;
    ScriptedChat chat;
    std::cerr << fmt::format("making the session in {} (20 trainings of {} steps) ...\n", session,
                             steps);
    const auto start = std::chrono::steady_clock::now();
    const design::DesignResult result =
        design::RunDesign(*task.spec, chat, config, sim::MakeTaskEnv, session,
                          [](const std::string& line) { std::cerr << "  " << line << "\n"; });
    session_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!result.ok()) {
      std::cerr << "report_bench: " << result.error << "\n";
      return 1;
    }
  }
  const nlohmann::json result = design::ReadJson(session + "/result.json");
  const size_t rounds = result["rounds"].size();

  // writing the report: CPU seconds, best of the runs
  std::string html;
  double render_cpu = 1e9;
  for (int r = 0; r < runs; ++r) {
    const std::clock_t start = std::clock();
    const base::Expected<std::string> rendered = report::RenderReport(session);
    render_cpu = std::min(render_cpu, static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC);
    if (!rendered) {
      std::cerr << "report_bench: " << rendered.error() << "\n";
      return 1;
    }
    html = *rendered;
  }
  const std::string report_path = session + "/report.html";
  if (const base::Status written = base::WriteFileAtomic(report_path, html); !written.ok()) {
    std::cerr << "report_bench: " << written.message() << "\n";
    return 1;
  }

  // rendering it: Chromium, against an empty page
  double page = -1.0, empty = -1.0;
  if (std::system("command -v chromium > /dev/null 2>&1") == 0) {
    const std::string blank = session + "/empty.html";
    std::ofstream(blank) << "<!DOCTYPE html><html><body></body></html>\n";
    const std::string png = session + "/report_bench.png";
    for (int r = 0; r < runs; ++r) {
      const double a = Screenshot("file://" + fs::absolute(report_path).string(), png);
      const double b = Screenshot("file://" + fs::absolute(blank).string(), session + "/e.png");
      if (a >= 0) page = page < 0 ? a : std::min(page, a);
      if (b >= 0) empty = empty < 0 ? b : std::min(empty, b);
    }
  }
  const double load_after = Load();

  std::cout << fmt::format("{:<44} {:>12}\n", "design session report", "value");
  std::cout << fmt::format("{:<44} {:>12}\n", "rounds (5 iterations x 4 candidates + repairs)",
                           rounds);
  std::cout << fmt::format("{:<44} {:>12.0f}\n", "report.html size (KB)", html.size() / 1024.0);
  std::cout << fmt::format("{:<44} {:>12.3f}\n", "RenderReport, CPU s (best of runs)", render_cpu);
  if (page >= 0 && empty >= 0) {
    std::cout << fmt::format("{:<44} {:>12.2f}\n", "Chromium screenshot of the report, wall s",
                             page);
    std::cout << fmt::format("{:<44} {:>12.2f}\n", "Chromium screenshot of an empty page, wall s",
                             empty);
    std::cout << fmt::format("{:<44} {:>12.2f}\n", "difference: the report's render, wall s",
                             page - empty);
  } else {
    std::cout << "Chromium: not installed, not measured\n";
  }
  std::cout << fmt::format("load average (1 min) before / after: {:.2f} / {:.2f}\n", load_before,
                           load_after);
  if (session_seconds > 0) std::cout << fmt::format("session made in {:.0f} s\n", session_seconds);

  nlohmann::json j = {
      {"session", session},
      {"rounds", rounds},
      {"html_bytes", html.size()},
      {"render_cpu_seconds", render_cpu},
      {"chromium_report_seconds", page},
      {"chromium_empty_seconds", empty},
      {"chromium_difference_seconds", page >= 0 && empty >= 0 ? page - empty : -1.0},
      {"load_before", load_before},
      {"load_after", load_after},
      {"steps_per_training", steps}};
  return rewardc::bench::WriteJson("report_bench", "report_bench.json", j) ? 0 : 1;
}
