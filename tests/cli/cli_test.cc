// The rewardc executable as a user runs it: exit statuses, output formats,
// standard input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace {

struct Result {
  int status;
  std::string out;
};

// Runs `rewardc ARGS` (through sh), feeding `input` on stdin.
Result Rewardc(const std::string& args, const std::string& input = "") {
  const std::string dir = ::testing::TempDir();
  const std::string in_path = dir + "/rewardc_cli_stdin.txt";
  {
    std::ofstream f(in_path, std::ios::binary);
    f << input;
  }
  const std::string cmd = std::string(REWARDC_BINARY_DIR) + "/rewardc " + args + " < " + in_path + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int raw = pclose(p);
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, out};
}

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream f(path, std::ios::binary);
  f << text;
  return path;
}

const char* kClean =
    "import numpy as np\n\n"
    "def reward_function(copter_pos, target_pos):\n"
    "    d = np.linalg.norm(copter_pos - target_pos)\n"
    "    return 1.0 / (1.0 + d)\n";
const char* kBroken =
    "def reward_function(copter_pos, target_pos):\n"
    "    distance = np.linalg.norm(copter_pos - target_pos)\n"
    "    return 1.0 / (1.0 + distnce)\n";

TEST(Cli, CleanFileExitsZero) {
  const Result r = Rewardc("check " + Write("clean.py", kClean) + " --task quadcopter/hovering");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(r.out, "");
}

TEST(Cli, ErrorsExitOneWithCompilerStyleText) {
  const std::string path = Write("broken.py", kBroken);
  const Result r = Rewardc("check " + path + " --task quadcopter/hovering --color never");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find(path + ":3:25: error[E0101]: unknown name `distnce`"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("    ^^^^^^^"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1 error"), std::string::npos) << r.out;
}

TEST(Cli, JsonOutput) {
  const Result r = Rewardc("check " + Write("broken.py", kBroken) + " --task quadcopter/hovering --format json");
  EXPECT_EQ(r.status, 1);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["errors"], 1);
  EXPECT_EQ(j["warnings"], 1);  // `distance` is never used: the typo hides it
  ASSERT_EQ(j["diagnostics"].size(), 2u);
  const auto& d = j["diagnostics"][1];
  EXPECT_EQ(d["severity"], "error");
  EXPECT_EQ(d["code"], "E0101");
  EXPECT_EQ(d["message"], "unknown name `distnce`");
  EXPECT_EQ(d["line"], 3);
  EXPECT_EQ(d["column"], 25);
  EXPECT_EQ(d["end_line"], 3);
  EXPECT_EQ(d["end_column"], 32);
  EXPECT_EQ(d["notes"][0], "help: did you mean `distance`?");
  EXPECT_EQ(j["diagnostics"][0]["code"], "W0102");
  EXPECT_TRUE(d["notes"].is_array());
}

TEST(Cli, StandardInput) {
  const Result r = Rewardc("check - --task quadcopter/hovering", kBroken);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("<stdin>:3:25"), std::string::npos) << r.out;
}

TEST(Cli, MarkdownAnswer) {
  const std::string answer = std::string("Here is a reward:\n\n```python\n") + kClean + "```\n\nIt rewards closeness.\n";
  const Result r = Rewardc("check - --task quadcopter/hovering", answer);
  EXPECT_EQ(r.status, 0) << r.out;
  const Result none = Rewardc("check - --task quadcopter/hovering", "I cannot help with that.\n");
  EXPECT_EQ(none.status, 1) << none.out;
  EXPECT_NE(none.out.find("E0016"), std::string::npos) << none.out;
}

TEST(Cli, UsageAndIoProblemsExitTwo) {
  EXPECT_EQ(Rewardc("check /nonexistent/reward.py --task quadcopter/hovering").status, 2);
  EXPECT_EQ(Rewardc("check " + Write("clean.py", kClean) + " --task no/such_task").status, 2);
  EXPECT_EQ(Rewardc("check " + Write("clean.py", kClean)).status, 2);  // --task missing
  EXPECT_EQ(Rewardc("frobnicate").status, 2);
  EXPECT_EQ(Rewardc("explain X9999").status, 2);
}

TEST(Cli, ExplainTasksBuiltins) {
  const Result e = Rewardc("explain E0101");
  EXPECT_EQ(e.status, 0);
  EXPECT_NE(e.out.find("unknown name"), std::string::npos);
  const Result t = Rewardc("tasks");
  EXPECT_EQ(t.status, 0);
  for (const char* id : {"quadcopter/hovering", "quadcopter/wind_field", "quadcopter/velocity_tracking",
                         "quadruped/velocity_tracking", "quadruped/running", "quadruped/walking_to_target",
                         "manipulator/ball_catching", "manipulator/ball_balancing", "manipulator/ball_pushing"}) {
    EXPECT_NE(t.out.find(id), std::string::npos) << id;
  }
  const Result one = Rewardc("tasks quadcopter/hovering --format json");
  EXPECT_EQ(one.status, 0);
  EXPECT_EQ(nlohmann::json::parse(one.out)["observables"].size(), 6u);
  const Result b = Rewardc("builtins --format json");
  EXPECT_EQ(b.status, 0);
  bool norm = false;
  for (const auto& entry : nlohmann::json::parse(b.out)) norm = norm || entry["name"] == "np.linalg.norm";
  EXPECT_TRUE(norm);
}

TEST(Cli, FmtPrintsCanonicalSource) {
  const Result r = Rewardc("fmt -", "def reward_function(copter_pos):\n  return (copter_pos[2]+1.0)*2  # c\n");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(r.out, "def reward_function(copter_pos):\n    return (copter_pos[2] + 1.0) * 2\n");
}

}  // namespace
