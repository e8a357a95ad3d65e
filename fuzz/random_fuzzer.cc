// libFuzzer harness, structure-aware (a first step towards issue 8's
// differential harness): the fuzzer's bytes seed tests/compiler/random_program's
// typed generator, whose programs are valid by construction. Each program must
// compile without a diagnostic error (an error is a generator or compiler bug:
// the harness aborts) and evaluate without crashing on a fixed batch.
//
// Not yet differential: the results are not compared with an independent
// interpreter (tests/compiler/differential_test.cc does that against numpy).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "compiler/lower.h"
#include "compiler/render.h"
#include "fuzz/fuzz_util.h"
#include "tests/compiler/random_program.h"

using namespace rewardc;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  fuzz::Layout();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 8) return 0;
  uint64_t seed = 0;
  std::memcpy(&seed, data, 8);
  compiler::testing::RandomProgramOptions options;
  if (size > 8) options.statements = 1 + data[8] % 16;
  if (size > 9) options.max_depth = 1 + data[9] % 5;
  if (size > 10) options.allow_early_return = (data[10] & 1) != 0;
  const std::string text = compiler::testing::RandomProgram(fuzz::Task(), seed, options);
  compiler::Compiled c = compiler::Compile("random.py", text, fuzz::Task());
  if (!c.program) {
    std::fprintf(stderr, "random program (seed %llu) does not compile:\n%s\n%s\n",
                 static_cast<unsigned long long>(seed), text.c_str(),
                 compiler::RenderText(*c.front_end.source, c.front_end.sink.diagnostics()).c_str());
    std::abort();
  }
  runtime::ObsBatch obs(&fuzz::Layout(), 5);
  for (size_t i = 0; i < obs.data().size(); ++i) obs.data()[i] = static_cast<double>(static_cast<int>(i % 11) - 5) * 0.37;
  std::vector<double> rewards(5), components(c.program->component_names().size() * 5);
  c.program->Evaluate(obs, rewards, components);
  return 0;
}
