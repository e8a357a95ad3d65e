#include "compiler/slice.h"

#include <algorithm>
#include <cassert>

namespace rewardc::compiler {

std::vector<long> SliceIndices(long n, std::optional<long> start, std::optional<long> stop,
                               long step) {
  assert(step != 0 && "a slice step of 0 is rejected before any slicing");
  auto clamp = [&](std::optional<long> v, long absent) {
    if (!v) return absent;
    long x = *v;
    if (x < 0) x += n;
    return std::clamp(x, step > 0 ? 0L : -1L, step > 0 ? n : n - 1);
  };
  const long lo = clamp(start, step > 0 ? 0 : n - 1);
  const long hi = clamp(stop, step > 0 ? n : -1);
  std::vector<long> out;
  for (long k = lo; step > 0 ? k < hi : k > hi; k += step) out.push_back(k);
  return out;
}

}  // namespace rewardc::compiler
