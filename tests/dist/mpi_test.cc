// The built `rewardc` under mpirun, against the same commands in one
// process: 3 ranks give the same files. Trainings are tiny (4096 steps).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct Result {
  int status;
  std::string out;
};

std::string ProcessDir() {
  static const std::string dir = [] {
    const std::string d = ::testing::TempDir() + "/rewardc_mpi_" + std::to_string(::getpid());
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

std::string Fresh(const std::string& name) {
  const std::string d = ProcessDir() + "/" + name;
  fs::remove_all(d);
  return d;
}

// Runs `rewardc ARGS` in one process (ranks == 0) or under mpirun with that
// many ranks; env: VAR=value assignments passed to every rank.
Result Rewardc(const std::string& args, int ranks = 0, const std::string& env = "") {
  std::string launcher;
  if (ranks > 0) {
    launcher = std::string(REWARDC_MPIEXEC) + " -n " + std::to_string(ranks) + " --oversubscribe ";
  }
  const std::string cmd = "cd " + ProcessDir() +
                          " && OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " + env +
                          " " + launcher + REWARDC_BINARY_DIR "/rewardc " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int raw = pclose(p);
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, out};
}

std::string Read(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// Every file below dir whose content does not depend on timing: relative
// path -> contents. summary.json and usage.json are kept without their clock readings;
// timings.json and report.html (which shows them) are left out.
std::map<std::string, std::string> Tree(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    if (name == "timings.json" || name == "report.html") continue;
    std::string text = Read(e.path());
    if (name == "summary.json" || name == "usage.json") {
      nlohmann::json j = nlohmann::json::parse(text);
      for (const char* key : {"wall_time_seconds", "steps_per_second", "timings_seconds",
                              "design_train_seconds", "seconds"})
        j.erase(key);
      text = j.dump();
    }
    files[fs::relative(e.path(), dir).string()] = text;
  }
  return files;
}

void ExpectSameTree(const std::string& a, const std::string& b) {
  const auto ta = Tree(a), tb = Tree(b);
  ASSERT_FALSE(ta.empty());
  for (const auto& [path, text] : ta) {
    auto it = tb.find(path);
    ASSERT_NE(it, tb.end()) << path << " is missing from " << b;
    EXPECT_TRUE(it->second == text) << path << " differs between " << a << " and " << b;
  }
  EXPECT_EQ(ta.size(), tb.size());
}

const std::string kTrain =
    "train --task quadcopter/hovering --reward manual --steps 4096 --eval-trials 2 --threads 1 "
    "--quiet --seeds 3 --out ";

TEST(Mpi, VersionSaysHowManyRanks) {
  const Result r = Rewardc("--version", 2);
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("MPI: Open MPI"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 ranks"), std::string::npos) << r.out;
}

TEST(Mpi, TrainSeedsOnThreeRanksWritesWhatOneProcessWrites) {
  const std::string one = Fresh("train-1"), three = Fresh("train-3");
  const Result a = Rewardc(kTrain + one);
  ASSERT_EQ(a.status, 0) << a.out;
  const Result b = Rewardc(kTrain + three, 3);
  ASSERT_EQ(b.status, 0) << b.out;
  for (const char* seed : {"seed-1", "seed-2", "seed-3"}) {
    EXPECT_TRUE(fs::exists(fs::path(three) / seed / "policy.bin")) << seed;
  }
  const nlohmann::json seeds = nlohmann::json::parse(Read(fs::path(three) / "seeds.json"));
  EXPECT_EQ(seeds["trained"], 3);
  EXPECT_EQ(seeds["seeds"].size(), 3u);
  EXPECT_TRUE(seeds.contains("mean_success_rate") && seeds.contains("worst_success_rate"));
  ExpectSameTree(one, three);
  // seeds 1..3 differ: the seed reaches the training
  EXPECT_NE(Read(fs::path(three) / "seed-1/policy.bin"),
            Read(fs::path(three) / "seed-2/policy.bin"));
}

}  // namespace
