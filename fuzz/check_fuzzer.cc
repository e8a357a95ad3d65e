// libFuzzer harness: raw bytes -> RunFrontEnd (extract, parse, check) against
// quadcopter/hovering. The front end must never crash, hang or leak, whatever
// the bytes (invalid UTF-8, NULs, deep nesting, huge lines ...).
#include <cstddef>
#include <cstdint>
#include <string>

#include "compiler/frontend.h"
#include "fuzz/fuzz_util.h"

int rewardc::fuzz::CheckTarget(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  rewardc::compiler::FrontEnd fe =
      rewardc::compiler::RunFrontEnd("fuzz.py", std::move(text), rewardc::fuzz::Task());
  // Touch the results so nothing is optimised away.
  volatile bool ok = fe.ok();
  (void)ok;
  return 0;
}

#ifndef REWARDC_FUZZ_REPLAY
extern "C" int LLVMFuzzerInitialize(int*, char*** argv) {
  rewardc::fuzz::EnsureLargeMainStack(*argv);
  rewardc::fuzz::Task();
  return 0;
}
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return rewardc::fuzz::CheckTarget(data, size);
}
#endif
