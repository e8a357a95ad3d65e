// Compiled reward speed: for each task's manual reward at N = 1, 64 and 4096
// envs, ns per env of the compiled program, the same formula hand-written in
// C++ (bench/handwritten_rewards.h), CPython calling the reward once per env,
// and numpy vectorised over the batch (the last two from lower_bench.py).
// Also the warm compile time of each reward (parse + check + lower).
// Prints a table and writes JSON (default lower_bench.json).
//
//   lower_bench [--json PATH] [--python PYTHON3] [--no-python]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "bench/bench_json.h"
#include "bench/handwritten_rewards.h"
#include "compiler/compile.h"
#include "runtime/native.h"
#include "runtime/program.h"
#include "tasks/task_spec.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

namespace {

constexpr int kBatchSizes[] = {1, 64, 4096};
// Each timing is the best of kRepeats runs of about kRunNs of work.
constexpr int kRepeats = 7;
constexpr double kRunNs = 20e6;
constexpr int kCompileRepeats = 200;

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

double NsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::nano>(Clock::now() - t0).count();
}

// Random observations: normal values, unit quaternions.
void Fill(const rewardc::tasks::TaskSpec& task, rewardc::runtime::ObsBatch& obs, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (size_t f = 0; f < task.observables.size(); ++f) {
    const auto& o = task.observables[f];
    std::vector<double> v(o.dim);
    for (int e = 0; e < obs.size(); ++e) {
      double norm = 0;
      for (double& x : v) {
        x = normal(rng);
        norm += x * x;
      }
      if (o.kind == rewardc::tasks::ObsKind::kQuaternion) {
        for (double& x : v) x /= std::sqrt(norm);
      }
      obs.SetEnv(static_cast<int>(f), e, v);
    }
  }
}

// ns per env of reward.Evaluate on obs (components included), best of kRepeats.
double TimeReward(rewardc::runtime::RewardFunction& reward, const rewardc::runtime::ObsBatch& obs) {
  const int n = obs.size();
  std::vector<double> rewards(n), comps(reward.component_names().size() * n);
  // calibrate the number of calls for about kRunNs
  int calls = 1;
  for (;;) {
    const auto t0 = Clock::now();
    for (int i = 0; i < calls; ++i) reward.Evaluate(obs, rewards, comps);
    if (NsSince(t0) > kRunNs / 10 || calls > (1 << 26)) break;
    calls *= 2;
  }
  calls *= 10;
  double best = 1e300;
  for (int r = 0; r < kRepeats; ++r) {
    const auto t0 = Clock::now();
    for (int i = 0; i < calls; ++i) reward.Evaluate(obs, rewards, comps);
    best = std::min(best, NsSince(t0) / calls / n);
  }
  return best;
}

// Largest difference between two rewards' totals on obs (a check that the
// hand-written version is the same formula).
double MaxDifference(rewardc::runtime::RewardFunction& a, rewardc::runtime::RewardFunction& b,
                     const rewardc::runtime::ObsBatch& obs) {
  const int n = obs.size();
  std::vector<double> ra(n), rb(n), ca(a.component_names().size() * n),
      cb(b.component_names().size() * n);
  a.Evaluate(obs, ra, ca);
  b.Evaluate(obs, rb, cb);
  double d = 0;
  for (int e = 0; e < n; ++e) d = std::max(d, std::fabs(ra[e] - rb[e]));
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_path = "lower_bench.json";
  std::string python = REWARDC_NUMPY_PYTHON[0] != '\0' ? REWARDC_NUMPY_PYTHON : "/usr/bin/python3";
  bool run_python = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json" && i + 1 < argc)
      out_path = argv[++i];
    else if (a == "--python" && i + 1 < argc)
      python = argv[++i];
    else if (a == "--no-python")
      run_python = false;
    else {
      std::fprintf(stderr, "usage: lower_bench [--json PATH] [--python PYTHON3] [--no-python]\n");
      return 2;
    }
  }

  struct Row {
    std::string task;
    int n;
    double compiled_ns, handwritten_ns, native_ns = NAN, cpython_ns = NAN, numpy_ns = NAN;
  };
  std::vector<Row> rows;
  json compile_rows = json::array();
  json py_request = {{"tasks", json::array()}, {"ns", kBatchSizes}};

  for (const std::string& id : rewardc::tasks::ListTaskIds()) {
    auto loaded = rewardc::tasks::LoadTask(id);
    if (!loaded.spec) continue;
    const rewardc::tasks::TaskSpec& task = *loaded.spec;
    const std::string text = Read(task.manual_reward);

    // compile time, warm: median of repeats after one untimed compile
    rewardc::compiler::Compiled compiled = rewardc::compiler::Compile(id, text, task);
    if (compiled.program == nullptr) {
      std::fprintf(stderr, "%s: manual reward does not compile\n", id.c_str());
      return 1;
    }
    std::vector<double> compile_ns;
    for (int r = 0; r < kCompileRepeats; ++r) {
      const auto t0 = Clock::now();
      rewardc::compiler::Compiled c = rewardc::compiler::Compile(id, text, task);
      compile_ns.push_back(NsSince(t0));
    }
    std::sort(compile_ns.begin(), compile_ns.end());
    compile_rows.push_back({{"task", id},
                            {"compile_us_median", compile_ns[compile_ns.size() / 2] / 1e3},
                            {"compile_us_min", compile_ns.front() / 1e3},
                            {"varying_ops", compiled.program->varying_code.size()},
                            {"registers", compiled.program->num_registers}});

    auto made = rewardc::bench::MakeHandwrittenReward(id, compiled.layout);
    if (!made) {
      std::fprintf(stderr, "%s: %s\n", id.c_str(), made.error().c_str());
      return 1;
    }
    std::unique_ptr<rewardc::runtime::RewardFunction> handwritten = std::move(made).value();
    // the native tier: the same program built by the system compiler (first
    // build time recorded; later runs find it in the cache)
    rewardc::runtime::Program native = *compiled.program;
    const rewardc::runtime::NativeResult built = rewardc::runtime::AttachNative(native);
    if (!built.ok)
      std::fprintf(stderr, "warning: %s: no native tier: %s\n", id.c_str(), built.error.c_str());
    compile_rows.back()["native_build_ms"] = built.build_ms;
    compile_rows.back()["native_cached"] = built.cached;
    for (int n : kBatchSizes) {
      rewardc::runtime::ObsBatch obs(&compiled.layout, n);
      Fill(task, obs, 11 + n);
      const double diff = MaxDifference(*compiled.program, *handwritten, obs);
      if (diff > 1e-9)
        std::fprintf(stderr, "warning: %s: compiled and hand-written differ by %g\n", id.c_str(),
                     diff);
      Row row{id, n, TimeReward(*compiled.program, obs), TimeReward(*handwritten, obs)};
      if (built.ok) {
        if (MaxDifference(*compiled.program, native, obs) != 0)
          std::fprintf(stderr, "warning: %s: native and interpreted results differ\n", id.c_str());
        row.native_ns = TimeReward(native, obs);
      }
      rows.push_back(row);
    }
    json fields = json::array();
    for (const auto& o : task.observables) {
      fields.push_back(
          {o.name, o.dim, o.kind == rewardc::tasks::ObsKind::kQuaternion ? "quat" : "vec"});
    }
    py_request["tasks"].push_back(
        {{"id", id}, {"manual", task.manual_reward.string()}, {"fields", fields}});
  }

  // the Python baselines, in one process
  if (run_python) {
    const fs::path dir = fs::temp_directory_path();
    const fs::path in = dir / fmt::format("lower_bench_{}_in.json", ::getpid());
    const fs::path out = dir / fmt::format("lower_bench_{}_out.json", ::getpid());
    std::ofstream(in) << py_request.dump();
    const std::string script = std::string(REWARDC_SOURCE_DIR) + "/bench/lower_bench.py";
    const std::string cmd =
        fmt::format("'{}' '{}' '{}' '{}'", python, script, in.string(), out.string());
    if (std::system(cmd.c_str()) == 0) {
      const json py = json::parse(Read(out));
      for (Row& r : rows) {
        const json& t = py.at(r.task).at(std::to_string(r.n));
        r.cpython_ns = t.at("cpython_ns").get<double>();
        r.numpy_ns = t.at("numpy_ns").get<double>();
      }
    } else {
      std::fprintf(stderr, "warning: %s failed; Python columns left empty\n", cmd.c_str());
    }
    fs::remove(in);
    fs::remove(out);
  }

  // the table: ns per env, and the ratios the goals are stated in
  // "interp" is the interpreted program, "native" the same program built by
  // the system compiler; the goals' ratios are given for the faster of the two.
  std::printf("%-30s %5s %9s %9s %9s %7s %7s %11s %8s %9s %7s\n", "task", "N", "interp", "native",
              "handwrit", "i/hw", "best/hw", "cpython", "cpy/best", "numpy", "np/best");
  json json_rows = json::array();
  for (const Row& r : rows) {
    const double best =
        std::isnan(r.native_ns) ? r.compiled_ns : std::min(r.compiled_ns, r.native_ns);
    std::printf("%-30s %5d %9.2f %9.2f %9.2f %7.2f %7.2f %11.1f %8.0f %9.2f %7.2f\n",
                r.task.c_str(), r.n, r.compiled_ns, r.native_ns, r.handwritten_ns,
                r.compiled_ns / r.handwritten_ns, best / r.handwritten_ns, r.cpython_ns,
                r.cpython_ns / best, r.numpy_ns, r.numpy_ns / best);
    json_rows.push_back(
        {{"task", r.task},
         {"n", r.n},
         {"compiled_ns_per_env", r.compiled_ns},
         {"native_ns_per_env", std::isnan(r.native_ns) ? json() : json(r.native_ns)},
         {"handwritten_ns_per_env", r.handwritten_ns},
         {"cpython_ns_per_env", std::isnan(r.cpython_ns) ? json() : json(r.cpython_ns)},
         {"numpy_ns_per_env", std::isnan(r.numpy_ns) ? json() : json(r.numpy_ns)}});
  }
  std::printf("\n%-30s %12s %12s %8s %6s %14s\n", "task", "compile us", "(min)", "ops", "regs",
              "native ms");
  for (const json& c : compile_rows) {
    std::printf("%-30s %12.1f %12.1f %8d %6d %9.1f %s\n", c["task"].get<std::string>().c_str(),
                c["compile_us_median"].get<double>(), c["compile_us_min"].get<double>(),
                c["varying_ops"].get<int>(), c["registers"].get<int>(),
                c["native_build_ms"].get<double>(),
                c["native_cached"].get<bool>() ? "(cached)" : "(built)");
  }
  const json doc = {{"benchmark", "lower_bench"},
                    {"goals",
                     {{"compiled_over_handwritten_at_4096", "<= 1.5"},
                      {"cpython_over_compiled", ">= 100"},
                      {"numpy_over_compiled", "> 1 at every N"},
                      {"compile_us", "< 1000"}}},
                    {"rows", json_rows},
                    {"compile", compile_rows}};
  if (!rewardc::bench::WriteJson("lower_bench", out_path, doc)) return 1;
  std::printf("\nwrote %s\n", out_path.c_str());
  return 0;
}
