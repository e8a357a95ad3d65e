// base::LockStep: rounds of questions answered together, tasks run one at a
// time in index order, exceptions carried to Run.
#include "base/lock_step.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace rewardc::base {
namespace {

// Task k asks k + 1 questions (k * 10 + i) and sums the answers (twice the
// question); serve sees each round's questions in index order.
TEST(LockStep, RoundsOfQuestionsInIndexOrder) {
  constexpr size_t kTasks = 4;
  LockStep<int, int> ls(kTasks);
  std::vector<int> sums(kTasks, 0);
  std::vector<std::string> trace;  // who ran, in order: shared without a lock
  std::vector<std::vector<size_t>> rounds;
  ls.Run(
      [&](size_t k) {
        for (int i = 0; i <= static_cast<int>(k); ++i) {
          trace.push_back(std::to_string(k));
          sums[k] += ls.Ask(k, static_cast<int>(k) * 10 + i);
        }
      },
      [&](const std::vector<size_t>& tasks, std::vector<int>& questions) {
        rounds.push_back(tasks);
        std::vector<int> answers;
        for (size_t i = 0; i < tasks.size(); ++i) {
          EXPECT_EQ(questions[i] / 10, static_cast<int>(tasks[i]));
          answers.push_back(2 * questions[i]);
        }
        return answers;
      });
  // task k answered 2 * (10k + 0 + ... + 10k + k)
  for (size_t k = 0; k < kTasks; ++k) {
    const int n = static_cast<int>(k) + 1;
    EXPECT_EQ(sums[k], 2 * (10 * static_cast<int>(k) * n + n * (n - 1) / 2)) << k;
  }
  ASSERT_EQ(rounds.size(), kTasks);
  EXPECT_EQ(rounds[0], (std::vector<size_t>{0, 1, 2, 3}));
  EXPECT_EQ(rounds[1], (std::vector<size_t>{1, 2, 3}));
  EXPECT_EQ(rounds[3], (std::vector<size_t>{3}));
  EXPECT_EQ(trace, (std::vector<std::string>{"0", "1", "2", "3", "1", "2", "3", "2", "3", "3"}));
}

TEST(LockStep, ATaskThatThrowsEndsAloneAndRunRethrows) {
  LockStep<int, int> ls(3);
  std::vector<int> asked(3, 0);
  EXPECT_THROW(ls.Run(
                   [&](size_t k) {
                     for (int i = 0; i < 3; ++i) {
                       if (k == 1 && i == 1) throw std::runtime_error("task 1 failed");
                       ls.Ask(k, i);
                       ++asked[k];
                     }
                   },
                   [](const std::vector<size_t>& tasks, std::vector<int>&) {
                     return std::vector<int>(tasks.size(), 0);
                   }),
               std::runtime_error);
  EXPECT_EQ(asked, (std::vector<int>{3, 1, 3}));
}

TEST(LockStep, AServeThatThrowsLetsTheTasksEnd) {
  LockStep<int, int> ls(2);
  int ends = 0;
  EXPECT_THROW(ls.Run(
                   [&](size_t k) {
                     // an empty answer (0) ends the loop
                     while (ls.Ask(k, 1) != 0) {
                     }
                     ++ends;
                   },
                   [](const std::vector<size_t>&, std::vector<int>&) -> std::vector<int> {
                     throw std::runtime_error("serve failed");
                   }),
               std::runtime_error);
  EXPECT_EQ(ends, 2);
}

}  // namespace
}  // namespace rewardc::base
