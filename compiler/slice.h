// Python's slice semantics, shared by the checker (how many components a
// slice selects) and the lowering (which ones): x[start:stop:step] of a
// sequence of n elements.
#pragma once

#include <optional>
#include <vector>

namespace rewardc::compiler {

// The indices x[start:stop:step] selects, in order, with Python's rules:
// negative bounds count from the end, bounds outside the sequence are
// clamped to it, an absent bound is the start or end in the step's
// direction. step must not be 0.
std::vector<long> SliceIndices(long n, std::optional<long> start, std::optional<long> stop,
                               long step);

}  // namespace rewardc::compiler
