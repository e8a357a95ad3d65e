#include "base/status.h"

#include <memory>
#include <string>

#include <gtest/gtest.h>

namespace rewardc::base {
namespace {

Status FailIf(bool fail) { return fail ? Status::Error("it failed") : Status::Ok(); }

Expected<int> Parse(const std::string& text) {
  if (text.empty()) return Unexpected("empty text");
  return static_cast<int>(text.size());
}

TEST(Status, SuccessHasNoMessageAndAnErrorKeepsItsMessage) {
  const Status ok = FailIf(false);
  EXPECT_TRUE(ok.ok());
  EXPECT_TRUE(static_cast<bool>(ok));
  EXPECT_EQ(ok.message(), "");
  const Status bad = FailIf(true);
  EXPECT_FALSE(bad.ok());
  EXPECT_EQ(bad.message(), "it failed");
  // an empty message is still an error
  EXPECT_FALSE(Status::Error("").ok());
}

TEST(Expected, HoldsAValueOrAnError) {
  const Expected<int> three = Parse("abc");
  ASSERT_TRUE(three.ok());
  EXPECT_EQ(*three, 3);
  EXPECT_TRUE(three.status().ok());
  const Expected<int> none = Parse("");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error(), "empty text");
  EXPECT_EQ(none.status().message(), "empty text");
}

TEST(Expected, AStringValueAndAStringErrorStayApart) {
  const Expected<std::string> value = std::string("text");
  const Expected<std::string> error = Unexpected("text");
  EXPECT_TRUE(value.ok());
  EXPECT_FALSE(error.ok());
  EXPECT_EQ(*value, error.error());
}

TEST(Expected, MovesItsValueOut) {
  Expected<std::unique_ptr<int>> p = std::make_unique<int>(7);
  ASSERT_TRUE(p.ok());
  std::unique_ptr<int> taken = std::move(p).value();
  EXPECT_EQ(*taken, 7);
}

struct Kinded {
  int kind;
  std::string message;
};

TEST(Expected, CarriesAnErrorTypeOfItsOwn) {
  const Expected<int, Kinded> e = Unexpected(Kinded{2, "busy"});
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().kind, 2);
}

}  // namespace
}  // namespace rewardc::base
