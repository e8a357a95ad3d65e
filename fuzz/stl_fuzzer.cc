// libFuzzer harness: raw bytes -> CompileStl (an STL success formula, as in a
// task file's [[success.goals]]) against quadcopter/hovering. When the formula
// compiles, its predicate signals are evaluated once on a small batch.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "compiler/diagnostics.h"
#include "compiler/source.h"
#include "compiler/spec.h"
#include "fuzz/fuzz_util.h"

using namespace rewardc;

int rewardc::fuzz::StlTarget(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  // SourceFile requires valid UTF-8 (compiler/source.h): callers sanitise first.
  compiler::SanitizeUtf8(text);
  const compiler::SourceFile source("fuzz.stl", std::move(text));
  compiler::DiagnosticSink sink;
  compiler::CompiledGoal goal;
  if (!compiler::CompileStl(source, fuzz::Task(), fuzz::Layout(), sink, &goal)) return 0;

  runtime::ObsBatch obs(&fuzz::Layout(), 3);
  for (size_t i = 0; i < obs.data().size(); ++i) obs.data()[i] = static_cast<double>(i % 7) - 2.5;
  std::vector<double> v(3);
  for (const auto& signal : goal.signals) {
    if (signal) signal->Evaluate(obs, v, {});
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
  return rewardc::fuzz::StlTarget(data, size);
}
#endif
