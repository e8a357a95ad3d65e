// stl_bench: speed of the STL monitor on long traces.
//
// Consumes: nothing (synthetic random-walk traces, fixed seed). Produces: a
// table on stdout and JSON (default stl_bench.json, or the first argument):
// for each trace length and window, the time per monitored trace and per
// sample and formula node. Windowed min / max are O(T) per operator, so the
// per-sample cost should stay flat as the window grows.
#include <chrono>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "bench/bench_json.h"
#include "runtime/stl.h"

namespace {

using rewardc::runtime::StlFormula;

// always[0, w](eventually[0, w / 10](s0 >= 0) or (s1 >= 0)) and ((s0 >= 0) until[0, w] (s1 >= 0))
StlFormula BenchFormula(double window) {
  StlFormula f;
  using namespace rewardc::runtime;
  const int p0 = AddPredicate(&f, 0), p1 = AddPredicate(&f, 1);
  const int ev = AddEventually(&f, 0.0, window / 10.0, p0);
  const int al = AddAlways(&f, 0.0, window, AddOr(&f, ev, p1));
  const int un = AddUntil(&f, p0, 0.0, window, p1);
  AddAnd(&f, al, un);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string out_path = argc > 1 ? argv[1] : "stl_bench.json";
  constexpr double kDt = 0.01;
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  nlohmann::json rows = nlohmann::json::array();
  fmt::print("{:>10} {:>10} {:>8} {:>14} {:>16}\n", "samples", "window_s", "nodes", "ms_per_trace",
             "ns_per_sample_node");
  for (const int length : {1'000, 10'000, 100'000, 1'000'000}) {
    std::vector<double> values(2 * static_cast<size_t>(length));
    double x = 0.0;
    for (double& v : values) v = x += 0.05 * noise(rng);
    for (const double window : {1.0, 10.0, 100.0}) {
      const StlFormula f = BenchFormula(window);
      rewardc::runtime::StlWorkspace ws;
      const rewardc::runtime::StlTrace trace{
          .values = values, .num_signals = 2, .length = length, .dt = kDt};
      // repeat until about 0.2 s has been measured
      int reps = 0;
      double seconds = 0.0;
      double sink = 0.0;
      const auto start = std::chrono::steady_clock::now();
      while (seconds < 0.2 || reps < 3) {
        sink += rewardc::runtime::MonitorStl(f, trace, &ws).robustness;
        ++reps;
        seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }
      const double per_trace = seconds / reps;
      const double per_sample_node = per_trace / (static_cast<double>(length) * f.nodes.size());
      fmt::print("{:>10} {:>10} {:>8} {:>14.3f} {:>16.2f}\n", length, window, f.nodes.size(),
                 per_trace * 1e3, per_sample_node * 1e9);
      rows.push_back({{"samples", length},
                      {"window_s", window},
                      {"nodes", f.nodes.size()},
                      {"ms_per_trace", per_trace * 1e3},
                      {"ns_per_sample_node", per_sample_node * 1e9},
                      {"checksum", sink}});
    }
  }
  if (!rewardc::bench::WriteJson("stl_bench", out_path,
                                 nlohmann::json{{"bench", "stl"}, {"rows", rows}}))
    return 1;
  fmt::print("wrote {}\n", out_path);
  return 0;
}
