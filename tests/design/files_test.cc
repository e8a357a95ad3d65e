#include "design/files.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

#include "tests/design/fake_chat.h"

namespace rewardc::design {
namespace {

namespace fs = std::filesystem;

TEST(FilesTest, WritesAndReplacesWithoutLeftovers) {
  const std::string dir = testing::FreshDir("files_basic");
  const std::string path = dir + "/a.txt";
  ASSERT_EQ(WriteFileAtomic(path, "first"), "");
  ASSERT_EQ(WriteFileAtomic(path, "second"), "");
  EXPECT_EQ(ReadFile(path).value_or(""), "second");
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_FALSE(IsTemporaryName(e.path().filename().string()));
}

TEST(FilesTest, ReportsUnwritableFolder) {
  EXPECT_NE(WriteFileAtomic("/nonexistent-folder/x/y.txt", "data"), "");
  std::string error;
  EXPECT_FALSE(ReadFile("/nonexistent-folder/y.txt", &error).has_value());
  EXPECT_NE(error.find("cannot read"), std::string::npos);
}

// A writer killed with SIGKILL at a random moment leaves the file absent or
// whole (one of the versions it wrote), never cut short.
TEST(FilesTest, KillDuringWritesLeavesNoPartialFile) {
  const std::string dir = testing::FreshDir("files_kill");
  const std::string path = dir + "/big.txt";
  constexpr size_t kSize = 4 << 20;
  for (int round = 0; round < 3; ++round) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      for (int i = 0;; ++i)
        WriteFileAtomic(path, std::string(kSize, static_cast<char>('a' + i % 2)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(30 + 20 * round));
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    if (std::optional<std::string> text = ReadFile(path)) {
      ASSERT_EQ(text->size(), kSize);
      EXPECT_TRUE(text->find_first_not_of(text->front()) == std::string::npos);
    }
  }
}

}  // namespace
}  // namespace rewardc::design
