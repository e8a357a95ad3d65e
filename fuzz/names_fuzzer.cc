// libFuzzer harness: fuzzed strings in every name of a fixed reward (three
// dict keys, two variables, a helper, its parameter, a constant parameter;
// layout in tests/compiler/name_safety.h, SlotsFromBytes). A key is accepted
// exactly when it follows the component-name rule and arrives intact; an
// identifier that compiles changes nothing in the native C++ source; no text
// of the program reaches that source; and every distinct source builds and
// loads (once per process: the source does not depend on the names, so that
// is a handful of compiler runs). Issue 14.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "fuzz/fuzz_util.h"
#include "tests/compiler/name_safety.h"

using namespace rewardc;

namespace {

// Builds go to a cache folder of this process, removed when it exits: in
// the temp dir when replayed by the test suite; in the working folder under
// libFuzzer, which ends without running destructors (scripts/fuzz runs each
// harness in its output folder and empties that before the next run).
struct Setup {
  compiler::testing::NameSafetyOptions options;
  Setup() {
    options.build = true;
    std::error_code ec;
#ifdef REWARDC_FUZZ_REPLAY
    const std::filesystem::path base = std::filesystem::temp_directory_path(ec);
#else
    const std::filesystem::path base = std::filesystem::current_path(ec);
#endif
    options.native.cache_dir = base / ("rewardc-names-fuzzer-" + std::to_string(::getpid()));
  }
  ~Setup() {
    std::error_code ec;
    std::filesystem::remove_all(options.native.cache_dir, ec);
  }
};

const compiler::testing::NameSafetyOptions& Options() {
  static Setup setup;
  return setup.options;
}

}  // namespace

int rewardc::fuzz::NamesTarget(const uint8_t* data, size_t size) {
  const compiler::testing::NameSlots slots = compiler::testing::SlotsFromBytes(data, size);
  const compiler::testing::NameSafetyResult r = compiler::testing::CheckNames(slots, Options());
  for (const std::string& f : r.findings) fuzz::Finding("names_fuzzer: " + f);
  return 0;
}

#ifndef REWARDC_FUZZ_REPLAY
extern "C" int LLVMFuzzerInitialize(int*, char*** argv) {
  rewardc::fuzz::EnsureLargeMainStack(*argv);
  rewardc::fuzz::Task();
  return 0;
}
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return rewardc::fuzz::NamesTarget(data, size);
}
#endif
