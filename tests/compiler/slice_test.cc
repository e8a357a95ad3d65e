// Tests for compiler/slice.h against Python's own answers (written out here:
// range(n)[start:stop:step] in CPython 3.11).
#include "compiler/slice.h"

#include <gtest/gtest.h>

#include <optional>
#include <vector>

namespace rewardc::compiler::slice_test {
namespace {

using V = std::vector<long>;
constexpr std::nullopt_t kNone = std::nullopt;

TEST(Slice, MatchesPython) {
  EXPECT_EQ(SliceIndices(5, kNone, kNone, 1), (V{0, 1, 2, 3, 4}));   // x[:]
  EXPECT_EQ(SliceIndices(5, 1, 3, 1), (V{1, 2}));                    // x[1:3]
  EXPECT_EQ(SliceIndices(5, -2, kNone, 1), (V{3, 4}));               // x[-2:]
  EXPECT_EQ(SliceIndices(5, kNone, -1, 1), (V{0, 1, 2, 3}));         // x[:-1]
  EXPECT_EQ(SliceIndices(5, kNone, kNone, 2), (V{0, 2, 4}));         // x[::2]
  EXPECT_EQ(SliceIndices(5, kNone, kNone, -1), (V{4, 3, 2, 1, 0}));  // x[::-1]
  EXPECT_EQ(SliceIndices(5, 3, 0, -1), (V{3, 2, 1}));                // x[3:0:-1]
  EXPECT_EQ(SliceIndices(5, -1, -4, -2), (V{4, 2}));                 // x[-1:-4:-2]
  EXPECT_EQ(SliceIndices(5, 10, kNone, 1), V{});                     // x[10:]
  EXPECT_EQ(SliceIndices(5, -10, 2, 1), (V{0, 1}));                  // x[-10:2]
  EXPECT_EQ(SliceIndices(5, kNone, 100, 3), (V{0, 3}));              // x[:100:3]
  EXPECT_EQ(SliceIndices(5, 100, kNone, -2), (V{4, 2, 0}));          // x[100::-2]
  EXPECT_EQ(SliceIndices(5, 2, 2, 1), V{});                          // x[2:2]
  EXPECT_EQ(SliceIndices(0, kNone, kNone, -1), V{});                 // empty
  EXPECT_EQ(SliceIndices(3, kNone, -10, -1), (V{2, 1, 0}));          // x[:-10:-1]
}

}  // namespace
}  // namespace rewardc::compiler::slice_test
