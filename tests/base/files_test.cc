#include "base/files.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

namespace rewardc::base {
namespace {

namespace fs = std::filesystem;

std::string FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / "base_tests" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

TEST(FilesTest, WritesAndReplacesWithoutLeftovers) {
  const std::string dir = FreshDir("files_basic");
  const std::string path = dir + "/a.txt";
  ASSERT_TRUE(WriteFileAtomic(path, "first").ok());
  ASSERT_TRUE(WriteFileAtomic(path, "second").ok());
  Expected<std::string> text = ReadFile(path);
  ASSERT_TRUE(text.ok()) << text.error();
  EXPECT_EQ(*text, "second");
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_FALSE(IsTemporaryName(e.path().filename().string()));
}

TEST(FilesTest, ReportsUnwritableFolder) {
  const Status written = WriteFileAtomic("/nonexistent-folder/x/y.txt", "data");
  ASSERT_FALSE(written.ok());
  EXPECT_NE(written.message().find("/nonexistent-folder/x/y.txt"), std::string::npos)
      << written.message();
  const Expected<std::string> text = ReadFile("/nonexistent-folder/y.txt");
  ASSERT_FALSE(text.ok());
  EXPECT_EQ(text.error(), "cannot read `/nonexistent-folder/y.txt`: no such file");
}

TEST(FilesTest, AFolderIsNotAFile) {
  const std::string dir = FreshDir("files_folder");
  const Expected<std::string> text = ReadFile(dir);
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.error().find("it is a folder"), std::string::npos) << text.error();
}

// A writer killed with SIGKILL at a random moment leaves the file absent or
// whole (one of the versions it wrote), never cut short.
TEST(FilesTest, KillDuringWritesLeavesNoPartialFile) {
  const std::string dir = FreshDir("files_kill");
  const std::string path = dir + "/big.txt";
  constexpr size_t kSize = 4 << 20;
  for (int round = 0; round < 3; ++round) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      for (int i = 0;; ++i)
        (void)WriteFileAtomic(path, std::string(kSize, static_cast<char>('a' + i % 2)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(30 + 20 * round));
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    if (Expected<std::string> text = ReadFile(path)) {
      ASSERT_EQ(text->size(), kSize);
      EXPECT_TRUE(text->find_first_not_of(text->front()) == std::string::npos);
    }
  }
}

}  // namespace
}  // namespace rewardc::base
