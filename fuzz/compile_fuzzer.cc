// libFuzzer harness: raw bytes -> Compile (front end + lowering) against
// quadcopter/hovering; when the text compiles, the program is evaluated on a
// few fixed observation batches (one env, a handful of extreme values
// including NaN and infinities, and more envs than one chunk). Non-finite
// results are fine; crashes, sanitizer reports, hangs and leaks are not.
// Then the program is checked against the reference evaluator
// (tests/compiler/reference_eval.h) on edge-value observations: a reward
// that compiles must compute what its source says, and a disagreement aborts
// with the text and the values. Rewards with a construct the reference does
// not model (or on which Python itself would raise) are not compared. And
// the program's native C++ source must not depend on any text the program
// carries (names, spans): reward text never becomes code.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "fuzz/fuzz_util.h"
#include "runtime/program.h"
#include "tests/compiler/name_safety.h"
#include "tests/compiler/reference_eval.h"

using namespace rewardc;

namespace {

struct Batches {
  std::vector<runtime::ObsBatch> all;
};

const Batches& FixedBatches() {
  static const Batches* b = [] {
    auto* out = new Batches;
    const runtime::ObsLayout* layout = &fuzz::Layout();
    // 1 env of zeros (divisions by zero, norms of zero vectors, log(0)).
    out->all.emplace_back(layout, 1);
    // 7 envs of extreme and ordinary values.
    const double inf = std::numeric_limits<double>::infinity();
    const double special[] = {
        1.0, -1.0, 0.5, 1e308, -inf, std::numeric_limits<double>::quiet_NaN(), 1e-310};
    runtime::ObsBatch extreme(layout, 7);
    for (size_t i = 0; i < extreme.data().size(); ++i)
      extreme.data()[i] = special[(i * 3 + i / 7) % 7];
    out->all.push_back(std::move(extreme));
    // 300 envs (more than two Program::kChunk chunks) of ordinary values.
    runtime::ObsBatch many(layout, 300);
    uint64_t s = 0x9E3779B97F4A7C15ull;
    for (double& x : many.data()) {
      s = s * 6364136223846793005ull + 1442695040888963407ull;
      x = static_cast<double>(static_cast<int64_t>(s >> 33) % 4001 - 2000) / 500.0;  // [-4, 4]
    }
    out->all.push_back(std::move(many));
    return out;
  }();
  return *b;
}

}  // namespace

int rewardc::fuzz::CompileTarget(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  compiler::Compiled c = compiler::Compile("fuzz.py", std::move(text), fuzz::Task());
  if (!c.program) return 0;
  runtime::Program& program = *c.program;
  const size_t num_components = program.component_names().size();
  volatile double sink = 0;
  for (const runtime::NonFinitePolicy policy :
       {runtime::NonFinitePolicy::kReplaceWithZero, runtime::NonFinitePolicy::kFail}) {
    program.set_non_finite_policy(policy);
    for (const runtime::ObsBatch& obs : FixedBatches().all) {
      const size_t n = static_cast<size_t>(obs.size());
      std::vector<double> rewards(n), components(num_components * n);
      program.Evaluate(obs, rewards, components);
      program.Evaluate(obs, rewards, {});  // without components too
      sink = sink + rewards[0];
    }
  }
  // Parameters (one per numeric literal) change without recompiling.
  if (!program.params.empty()) {
    program.SetParam(0, 2.0);
    std::vector<double> rewards(1);
    program.Evaluate(FixedBatches().all[0], rewards, {});
    program.ResetParams();
  }
  (void)sink;

  // No text of the reward reaches the native tier's C++ (issue 14): the
  // source must not change when the program's names and spans are cleared.
  if (const std::string f = compiler::testing::CheckSourceIgnoresText(program); !f.empty())
    fuzz::Finding("compile_fuzzer: " + f + "\n--- program ---\n" +
                  std::string(reinterpret_cast<const char*>(data), size));

  // Differential: the reference on 12 envs of edge values (seeded by the input).
  uint64_t seed = 1469598103934665603ull;
  for (size_t i = 0; i < size; ++i) seed = (seed ^ data[i]) * 1099511628211ull;
  runtime::ObsBatch obs(&fuzz::Layout(), 12);
  compiler::testing::FillEdgeObs(fuzz::Task(), obs, seed);
  const compiler::testing::DiffSummary diff =
      compiler::testing::DiffWithReference(c.front_end, fuzz::Task(), program, obs);
  if (!diff.agree()) {
    fuzz::Finding(
        "compile_fuzzer: the compiled program disagrees with the reference\n--- program ---\n" +
        std::string(reinterpret_cast<const char*>(data), size) + "\n--- details ---\n" +
        diff.mismatches);
  }
  return 0;
}

#ifndef REWARDC_FUZZ_REPLAY
extern "C" int LLVMFuzzerInitialize(int*, char*** argv) {
  rewardc::fuzz::EnsureLargeMainStack(*argv);
  rewardc::fuzz::Layout();
  FixedBatches();
  return 0;
}
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return rewardc::fuzz::CompileTarget(data, size);
}
#endif
