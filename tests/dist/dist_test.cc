// Tests for dist/dist.h in one process: without mpirun every item runs here,
// in order, and a failing item is that item's error only. (tests/dist/
// mpi_test.cc runs the same through mpirun.)
#include "dist/dist.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace rewardc::dist {
namespace {

std::vector<nlohmann::json> Items(int n) {
  std::vector<nlohmann::json> items;
  for (int i = 0; i < n; ++i) items.push_back({{"x", i}});
  return items;
}

base::Expected<nlohmann::json> Square(const nlohmann::json& item) {
  const int x = item.at("x").get<int>();
  if (x == 2) return base::Unexpected("two is refused");
  if (x == 3) throw std::runtime_error("three throws");
  return nlohmann::json{{"y", x * x}};
}

TEST(Dist, WithoutAWorldItemsRunInOrderHere) {
  ASSERT_EQ(CurrentWorld(), nullptr);
  std::vector<size_t> order;
  const auto results = Map(Items(5), Square, [&](size_t i, const base::Expected<nlohmann::json>&) {
    order.push_back(i);
  });
  EXPECT_EQ(order, (std::vector<size_t>{0, 1, 2, 3, 4}));
  ASSERT_EQ(results.size(), 5u);
  EXPECT_EQ((*results[0])["y"], 0);
  EXPECT_EQ((*results[1])["y"], 1);
  EXPECT_EQ((*results[4])["y"], 16);
  // a failing item and a throwing one: their own errors, the others unharmed
  ASSERT_FALSE(results[2].ok());
  EXPECT_EQ(results[2].error(), "two is refused");
  ASSERT_FALSE(results[3].ok());
  EXPECT_NE(results[3].error().find("three throws"), std::string::npos) << results[3].error();
}

TEST(Dist, AWorldOfOneRankWithoutMpirunRunsLocally) {
  int argc = 1;
  char name[] = "dist_tests";
  char* args[] = {name, nullptr};
  char** argv = args;
  World world(&argc, &argv);  // ctest does not start this under mpirun
  EXPECT_TRUE(world.is_root());
  EXPECT_EQ(world.size(), 1);
  EXPECT_EQ(CurrentWorld(), &world);
  const auto results = Map(Items(2), Square);
  EXPECT_EQ((*results[1])["y"], 1);
  EXPECT_NE(Description().find(Built() ? "MPI" : "not built"), std::string::npos) << Description();
}

TEST(Dist, NoItemsNoResults) { EXPECT_TRUE(Map({}, Square).empty()); }

}  // namespace
}  // namespace rewardc::dist
