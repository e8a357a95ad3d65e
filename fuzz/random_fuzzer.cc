// libFuzzer harness, structure-aware and differential: the fuzzer's bytes
// seed tests/compiler/random_program's typed generator, whose programs are
// valid by construction, and pick the observations. Each program must
// compile without a diagnostic error, and the compiled program's totals and
// components must equal what the reference evaluator (an interpreter over
// the checked AST, tests/compiler/reference_eval.h) computes for every env,
// NaN and infinite inputs included. The printed program (PrintModule of the
// AST, recompiled) must agree with the reference too. Any disagreement
// aborts with the program and the differing values.
//
// Input bytes: [0, 8) generator seed, [8] statements, [9] expression depth,
// [10] early returns allowed, [11, 19) observation seed, [19] NaN/inf in the
// observations, [20] the generator's wider language: bit 0 matrices and index
// lists, bit 1 batched torch code (random_program.h). Missing bytes take
// defaults (numpy code without matrices, as before byte 20 existed).
//
// The issue asked for a random typed AST printed to text; the generator of
// tests/compiler/random_program.cc writes the text directly instead, and it
// is kept: its programs reach the compiler through the real lexer, layout
// and parser (so generated text also fuzzes the grammar, with the spacing,
// parentheses and chains an LLM writes), the generator stays shared with the
// differential test against numpy (tests/compiler/differential_test.cc), and
// the printer is still covered, by printing each parsed program back and
// checking that the recompiled program means the same.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "compiler/compile.h"
#include "compiler/printer.h"
#include "compiler/render.h"
#include "fuzz/fuzz_util.h"
#include "tests/compiler/random_program.h"
#include "tests/compiler/reference_eval.h"

using namespace rewardc;

namespace {

constexpr int kEnvs = 12;

// Reports a finding (fuzz_util.h: aborts under libFuzzer).
void Fail(const char* what, uint64_t seed, const std::string& text, const std::string& detail) {
  fuzz::Finding(
      fmt::format("random_fuzzer: {} (generator seed {})\n--- program ---\n{}\n--- details ---\n{}",
                  what, seed, text, detail));
}

uint64_t Read64(const uint8_t* data, size_t size, size_t at, uint64_t dflt) {
  if (size < at + 8) return dflt;
  uint64_t v = 0;
  std::memcpy(&v, data + at, 8);
  return v;
}

}  // namespace

int rewardc::fuzz::RandomTarget(const uint8_t* data, size_t size) {
  if (size < 8) return 0;
  const uint64_t seed = Read64(data, size, 0, 0);
  compiler::testing::RandomProgramOptions options;
  if (size > 8) options.statements = 1 + data[8] % 16;
  if (size > 9) options.max_depth = 1 + data[9] % 5;
  if (size > 10) options.allow_early_return = (data[10] & 1) != 0;
  const uint64_t obs_seed = Read64(data, size, 11, seed ^ 0x9E3779B97F4A7C15ull);
  const bool nan_and_inf = size <= 19 || (data[19] & 3) != 0;
  if (size > 20) {
    options.matrices = (data[20] & 1) != 0;
    options.torch = (data[20] & 2) != 0;
  }

  const tasks::TaskSpec& task = fuzz::Task();
  const std::string text = compiler::testing::RandomProgram(task, seed, options);
  compiler::Compiled c = compiler::Compile("random.py", text, task);
  if (!c.program) {
    Fail("a generated program does not compile", seed, text,
         compiler::RenderText(*c.front_end.source, c.front_end.sink.diagnostics()));
    return 0;
  }
  runtime::ObsBatch obs(&fuzz::Layout(), kEnvs);
  compiler::testing::FillEdgeObs(task, obs, obs_seed, nan_and_inf);
  const compiler::testing::DiffSummary diff =
      compiler::testing::DiffWithReference(c.front_end, task, *c.program, obs);
  if (!diff.agree()) {
    Fail("the compiled program disagrees with the reference", seed, text, diff.mismatches);
    return 0;
  }
  if (diff.envs != kEnvs) {
    Fail("the reference could not evaluate a generated program", seed, text,
         diff.first_skip_reason);
    return 0;
  }

  // The printer: the canonical text of the same tree compiles to the same values.
  const std::string printed = compiler::PrintModule(c.front_end.module);
  compiler::Compiled p = compiler::Compile("printed.py", printed, task);
  if (!p.program) {
    Fail(
        "the printed program does not compile", seed, text,
        printed + "\n" + compiler::RenderText(*p.front_end.source, p.front_end.sink.diagnostics()));
    return 0;
  }
  const compiler::testing::DiffSummary round_trip = compiler::testing::DiffWithReference(
      c.front_end, task, *p.program, obs, /*components_by_position=*/true);
  if (!round_trip.agree()) {
    Fail("the printed program disagrees with the reference", seed, text,
         "printed:\n" + printed + "\n" + round_trip.mismatches);
  }
  return 0;
}

#ifndef REWARDC_FUZZ_REPLAY
extern "C" int LLVMFuzzerInitialize(int*, char*** argv) {
  rewardc::fuzz::EnsureLargeMainStack(*argv);
  rewardc::fuzz::Layout();
  return 0;
}
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return rewardc::fuzz::RandomTarget(data, size);
}
#endif
