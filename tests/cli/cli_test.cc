// The rewardc executable as a user runs it: exit statuses, output formats,
// standard input.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace {

struct Result {
  int status;
  std::string out;
};

// A folder of this test process: ctest runs test cases as parallel processes.
std::string ProcessDir() {
  static const std::string dir = [] {
    const std::string d = ::testing::TempDir() + "/rewardc_cli_" + std::to_string(::getpid());
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// Runs `rewardc ARGS` (through sh), feeding `input` on stdin; env: VAR=value
// assignments for rewardc's environment.
Result Rewardc(const std::string& args, const std::string& input = "",
               const std::string& env = "") {
  const std::string in_path = ProcessDir() + "/stdin.txt";
  {
    std::ofstream f(in_path, std::ios::binary);
    f << input;
  }
  const std::string cmd =
      env + " " + std::string(REWARDC_BINARY_DIR) + "/rewardc " + args + " < " + in_path + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int raw = pclose(p);
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, out};
}

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = ProcessDir() + "/" + name;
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
  EXPECT_NE(r.out.find(path + ":3:25: error[E0101]: unknown name `distnce`"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("    ^^^^^^^"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1 error"), std::string::npos) << r.out;
}

TEST(Cli, JsonOutput) {
  const Result r =
      Rewardc("check " + Write("broken.py", kBroken) + " --task quadcopter/hovering --format json");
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
  const std::string answer =
      std::string("Here is a reward:\n\n```python\n") + kClean + "```\n\nIt rewards closeness.\n";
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

TEST(Cli, SeveralFilesGetOneSummaryAndTheWorstStatus) {
  const std::string clean = Write("multi_clean.py", kClean);
  const std::string broken = Write("multi_broken.py", kBroken);
  const Result both =
      Rewardc("check " + clean + " " + broken + " --task quadcopter/hovering --color never");
  EXPECT_EQ(both.status, 1) << both.out;
  EXPECT_NE(both.out.find(broken + ":3:25: error[E0101]"), std::string::npos) << both.out;
  // the last line sums up every file
  EXPECT_NE(both.out.find("2 files checked: 1 with errors, 1 clean (1 error, 1 warning)\n"),
            std::string::npos)
      << both.out;
  const Result clean_only = Rewardc("check " + clean + " " + clean + " --task quadcopter/hovering");
  EXPECT_EQ(clean_only.status, 0) << clean_only.out;
  EXPECT_EQ(clean_only.out, "2 files checked: 2 clean\n");
  // an unreadable file is worse than a file with errors
  const Result missing =
      Rewardc("check " + broken + " /nonexistent/r.py --task quadcopter/hovering");
  EXPECT_EQ(missing.status, 2) << missing.out;
  EXPECT_NE(missing.out.find("1 unreadable"), std::string::npos) << missing.out;
}

TEST(Cli, AFolderIsEveryPyFileBelowIt) {
  const std::string dir = ProcessDir() + "/rewards_folder";
  std::filesystem::create_directories(dir + "/nested");
  Write("rewards_folder/b.py", kBroken);
  Write("rewards_folder/nested/a.py", kClean);
  Write("rewards_folder/notes.txt", "not a reward");
  const Result r = Rewardc("check " + dir + " --task quadcopter/hovering --format json");
  EXPECT_EQ(r.status, 1) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["files"].size(), 2u);
  EXPECT_EQ(j["files"][0]["file"], dir + "/b.py");  // sorted by path
  EXPECT_EQ(j["files"][1]["file"], dir + "/nested/a.py");
  EXPECT_EQ(j["errors"], 1);
  EXPECT_EQ(j["files_with_errors"], 1);
  std::filesystem::create_directories(ProcessDir() + "/empty_folder");
  EXPECT_EQ(Rewardc("check " + ProcessDir() + "/empty_folder --task quadcopter/hovering").status,
            2);
}

TEST(Cli, SarifOutput) {
  const std::string clean = Write("sarif_clean.py", kClean);
  const std::string broken = Write("sarif broken.py", kBroken);
  const Result r =
      Rewardc("check " + clean + " '" + broken + "' --task quadcopter/hovering --format sarif");
  EXPECT_EQ(r.status, 1) << r.out;
  const nlohmann::json log = nlohmann::json::parse(r.out);
  EXPECT_EQ(log["version"], "2.1.0");
  ASSERT_EQ(log["runs"].size(), 1u);
  const nlohmann::json& run = log["runs"][0];
  EXPECT_EQ(run["tool"]["driver"]["name"], "rewardc");
  EXPECT_EQ(run["columnKind"], "unicodeCodePoints");
  EXPECT_EQ(run["artifacts"].size(), 2u);
  // every code is a rule; results point at them by id and index
  const nlohmann::json& rules = run["tool"]["driver"]["rules"];
  EXPECT_GT(rules.size(), 50u);
  ASSERT_EQ(run["results"].size(), 2u);
  bool found = false;
  for (const nlohmann::json& res : run["results"]) {
    EXPECT_EQ(rules[res["ruleIndex"].get<int>()]["id"], res["ruleId"]);
    if (res["ruleId"] != "E0101") continue;
    found = true;
    EXPECT_EQ(res["level"], "error");
    const nlohmann::json& loc = res["locations"][0]["physicalLocation"];
    // an absolute path becomes a file URI, the space percent-encoded
    EXPECT_EQ(loc["artifactLocation"]["uri"].get<std::string>().rfind("file://", 0), 0u);
    EXPECT_NE(loc["artifactLocation"]["uri"].get<std::string>().find("sarif%20broken.py"),
              std::string::npos);
    EXPECT_EQ(loc["region"]["startLine"], 3);
    EXPECT_EQ(loc["region"]["startColumn"], 25);
    EXPECT_EQ(loc["region"]["endColumn"], 32);
    EXPECT_NE(res["message"]["text"].get<std::string>().find("did you mean `distance`?"),
              std::string::npos);
  }
  EXPECT_TRUE(found) << r.out;
}

TEST(Cli, TasksTableStaysAlignedForLongNames) {
  std::filesystem::create_directories(ProcessDir() + "/toy");
  const std::string path = Write("toy/long_names.toml", R"toml(id = "toy/long_names"
robot = "toy"
title = "Long observable names"
quaternion_order = "x, y, z, w"

[prompt]
environment = "a robot"
goals = ["move"]

[[observables]]
name = "pos"
type = "vec3"
unit = "m"
meaning = "position"

[[observables]]
name = "a_very_long_observable_name"
type = "mat17x3"
unit = "N"
meaning = "contact forces"

[constants]
dt = 0.02
rew_scales = { lin_vel = 1.5 }
feet_indices = [4, 8]
)toml");
  const Result r = Rewardc("tasks " + path);
  EXPECT_EQ(r.status, 0) << r.out;
  const size_t a = r.out.find("  pos ");
  const size_t b = r.out.find("  a_very_long_observable_name ");
  ASSERT_NE(a, std::string::npos) << r.out;
  ASSERT_NE(b, std::string::npos) << r.out;
  // the meanings start in the same column
  const size_t line_a = r.out.rfind('\n', a) + 1;
  const size_t line_b = r.out.rfind('\n', b) + 1;
  EXPECT_EQ(r.out.find("position", a) - line_a, r.out.find("contact forces", b) - line_b) << r.out;
  EXPECT_NE(r.out.find("mat17x3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rew_scales    { lin_vel = 1.5 }"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("feet_indices  [4, 8]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("quaternion order: x, y, z, w"), std::string::npos) << r.out;
  const Result j = Rewardc("tasks " + path + " --format json");
  const nlohmann::json spec = nlohmann::json::parse(j.out);
  EXPECT_EQ(spec["observables"][1]["shape"], nlohmann::json::array({17, 3}));
  EXPECT_EQ(spec["constants"]["rew_scales"]["lin_vel"], 1.5);
  EXPECT_EQ(spec["quaternion_order"], "x, y, z, w");
}

TEST(Cli, ExplainTasksBuiltins) {
  const Result e = Rewardc("explain E0101");
  EXPECT_EQ(e.status, 0);
  EXPECT_NE(e.out.find("unknown name"), std::string::npos);
  const Result t = Rewardc("tasks");
  EXPECT_EQ(t.status, 0);
  for (const char* id :
       {"quadcopter/hovering", "quadcopter/wind_field", "quadcopter/velocity_tracking",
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
  for (const auto& entry : nlohmann::json::parse(b.out))
    norm = norm || entry["name"] == "np.linalg.norm";
  EXPECT_TRUE(norm);
}

TEST(Cli, VersionNamesTheBuildAndItsLibraries) {
  const Result r = Rewardc("--version");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(r.out.rfind("rewardc 0.", 0), 0u) << r.out;
  for (const char* part : {"\nbuild: ", "\nnative tier: ", "\nMPI: ", "\nPython module: ",
                           "ANTLR runtime 4.", "ODE 0.", "NLopt 2.", "libcurl ", "Eigen 3."}) {
    EXPECT_NE(r.out.find(part), std::string::npos) << part << " in\n" << r.out;
  }
  // a compiler that cannot be found turns the native tier off, and says so
  const Result off = Rewardc("--version", "", "REWARDC_CXX=/no/such/c++");
  EXPECT_NE(off.out.find("native tier: off, no compiler found (compiler /no/such/c++"),
            std::string::npos)
      << off.out;
}

TEST(Cli, FmtPrintsCanonicalSource) {
  const Result r =
      Rewardc("fmt -", "def reward_function(copter_pos):\n  return (copter_pos[2]+1.0)*2  # c\n");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(r.out, "def reward_function(copter_pos):\n    return (copter_pos[2] + 1.0) * 2\n");
}

}  // namespace

namespace {

TEST(CliEval, ScriptedControllersOnHovering) {
  const Result hover =
      Rewardc("eval --task quadcopter/hovering --policy scripted:hover --format json");
  ASSERT_EQ(hover.status, 0) << hover.out;
  const nlohmann::json h = nlohmann::json::parse(hover.out);
  for (const char* key : {"task", "trials", "success_rate", "verdict", "goals", "metrics"}) {
    EXPECT_TRUE(h.contains(key)) << key;
  }
  EXPECT_EQ(h["trials"], 100);
  EXPECT_GE(h["success_rate"].get<double>(), 0.95);
  EXPECT_EQ(h["verdict"], "good");
  for (const auto& g : h["goals"]) {
    for (const char* key : {"name", "success_rate", "robustness_mean", "robustness_min"})
      EXPECT_TRUE(g.contains(key));
  }
  const Result zero =
      Rewardc("eval --task quadcopter/hovering --policy scripted:zero --format json");
  ASSERT_EQ(zero.status, 0) << zero.out;
  const nlohmann::json z = nlohmann::json::parse(zero.out);
  EXPECT_EQ(z["success_rate"].get<double>(), 0.0);
  EXPECT_EQ(z["verdict"], "bad");
}

TEST(CliEval, SameSeedSameReportWhateverTheThreads) {
  const Result one = Rewardc(
      "eval --task quadcopter/wind_field --policy scripted:hover --seed 7 --threads 1 --format "
      "json");
  const Result two = Rewardc(
      "eval --task quadcopter/wind_field --policy scripted:hover --seed 7 --threads 2 --format "
      "json");
  ASSERT_EQ(one.status, 0) << one.out;
  EXPECT_EQ(one.out, two.out);
  const Result other =
      Rewardc("eval --task quadcopter/wind_field --policy scripted:hover --seed 8 --format json");
  EXPECT_NE(one.out, other.out);
}

TEST(CliEval, FeedbackIsCompleteForEveryQuadcopterTask) {
  for (const char* task :
       {"quadcopter/hovering", "quadcopter/wind_field", "quadcopter/velocity_tracking"}) {
    const Result r =
        Rewardc(std::string("eval --task ") + task + " --policy scripted:zero --trials 20");
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_EQ(r.out.rfind("Overall assessment: bad", 0), 0u) << r.out;
    for (const char* part : {"Objective metrics", "Success rate of each goal over 20 trials",
                             "Goal 1", "Goal 2", "robustness", "redesign the reward"}) {
      EXPECT_NE(r.out.find(part), std::string::npos) << task << ": " << part << "\n" << r.out;
    }
  }
}

// The quadruped: the standing controller meets the no-fall goal on every
// task and, not walking, none of the motion goals; the limp one falls.
TEST(CliEval, QuadrupedScriptedPolicies) {
  for (const char* task :
       {"quadruped/velocity_tracking", "quadruped/running", "quadruped/walking_to_target"}) {
    const Result stand = Rewardc(std::string("eval --task ") + task +
                                 " --policy scripted:stand --trials 4 --format json");
    ASSERT_EQ(stand.status, 0) << stand.out;
    const nlohmann::json j = nlohmann::json::parse(stand.out);
    EXPECT_EQ(j["success_rate"], 0.0) << task;
    const nlohmann::json& goals = j["goals"];
    ASSERT_FALSE(goals.empty());
    EXPECT_EQ(goals.back()["success_rate"], 1.0) << task << ": the last goal is not falling";
    const Result zero = Rewardc(std::string("eval --task ") + task +
                                " --policy scripted:zero --trials 4 --format json");
    ASSERT_EQ(zero.status, 0) << zero.out;
    EXPECT_EQ(nlohmann::json::parse(zero.out)["goals"].back()["success_rate"], 0.0) << task;
  }
}

TEST(CliEval, BadInputs) {
  EXPECT_EQ(Rewardc("eval --task quadcopter/hovering --policy /nonexistent/policy.bin").status, 2);
  EXPECT_EQ(Rewardc("eval --task quadcopter/hovering --policy scripted:nope").status, 2);
  const std::string garbage = Write("garbage.bin", "not a policy at all");
  const Result g = Rewardc("eval --task quadcopter/hovering --policy " + garbage);
  EXPECT_EQ(g.status, 2);
  EXPECT_NE(g.out.find("policy"), std::string::npos) << g.out;
}

TEST(CliCompile, DumpParamsAndReward) {
  const std::string path = Write("clean.py", kClean);
  const Result dump = Rewardc("compile " + path + " --task quadcopter/hovering --dump");
  ASSERT_EQ(dump.status, 0) << dump.out;
  EXPECT_NE(dump.out.find("sqrt"), std::string::npos) << dump.out;
  EXPECT_NE(dump.out.find("; 4:"), std::string::npos) << dump.out;  // source positions
  const Result params = Rewardc("params " + path + " --task quadcopter/hovering --format json");
  ASSERT_EQ(params.status, 0);
  EXPECT_EQ(nlohmann::json::parse(params.out)["params"].size(), 2u);  // 1.0 and 1.0
  const std::string obs = Write(
      "obs.json", R"([{"copter_pos":[0,0,1],"copter_rot":[1,0,0,0],"target_pos":[0,0,2],)"
                  R"("copter_angvels":[0,0,0],"actions":[0,0,0,0],"copter_linvels":[0,0,0]}])");
  const Result reward = Rewardc("reward " + path + " --task quadcopter/hovering --obs " + obs);
  ASSERT_EQ(reward.status, 0) << reward.out;
  const nlohmann::json j = nlohmann::json::parse(reward.out);
  EXPECT_DOUBLE_EQ(j["rewards"][0].get<double>(), 0.5);  // 1 / (1 + 1)
  EXPECT_EQ(j["non_finite"], 0);
  const std::string bad = Write("bad_obs.json", R"([{"copter_pos":[0,0]}])");
  EXPECT_EQ(Rewardc("reward " + path + " --task quadcopter/hovering --obs " + bad).status, 2);
  // only what the reward reads is needed; "nan" and "inf" are numbers too
  const Result few = Rewardc(
      "reward " + path + " --task quadcopter/hovering --obs -",
      R"([{"copter_pos":[0,0,1],"target_pos":[0,0,2]},{"copter_pos":[0,0,"nan"],"target_pos":[0,0,2]}])");
  ASSERT_EQ(few.status, 0) << few.out;
  const nlohmann::json k = nlohmann::json::parse(few.out);
  EXPECT_DOUBLE_EQ(k["rewards"][0].get<double>(), 0.5);
  EXPECT_EQ(k["rewards"][1], "nan") << "shown as computed, and counted";
  EXPECT_EQ(k["non_finite"], 1);
  const Result missing = Rewardc("reward " + path + " --task quadcopter/hovering --obs -",
                                 R"({"copter_pos":[0,0,1]})");
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.out.find("`target_pos` is missing (the reward reads it)"), std::string::npos)
      << missing.out;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(CliCompile, NativeKernelSourceBuildAndFailure) {
  const std::string path = Write("native.py", kClean);
  const Result src = Rewardc("compile " + path + " --task quadcopter/hovering --emit-cpp");
  ASSERT_EQ(src.status, 0) << src.out;
  EXPECT_NE(src.out.find("extern \"C\" void rewardc_kernel_0"), std::string::npos) << src.out;
  const std::string env = "REWARDC_CACHE_DIR=" + ProcessDir() + "/native-cache";
  const std::string cmd = "compile " + path + " --task quadcopter/hovering --native";
  const Result first = Rewardc(cmd, "", env);
  ASSERT_EQ(first.status, 0) << first.out;
  EXPECT_NE(first.out.find("native kernel built"), std::string::npos) << first.out;
  const Result second = Rewardc(cmd, "", env);
  EXPECT_NE(second.out.find("native kernel found"), std::string::npos) << second.out;
  const Result broken = Rewardc(cmd, "", "REWARDC_CXX=/nonexistent/c++ " + env);
  EXPECT_EQ(broken.status, 1) << broken.out;
  EXPECT_NE(broken.out.find("cannot run the C++ compiler"), std::string::npos) << broken.out;
  EXPECT_EQ(Rewardc(cmd + " --dump", "", env).status, 2);
}

TEST(CliTrain, NativeKernelTrainsTheSamePolicy) {
  // the native kernel's rewards are the interpreter's bits, so training with
  // it gives the very same policy; a broken compiler only costs a warning
  const std::string env = "REWARDC_CACHE_DIR=" + ProcessDir() + "/train-native-cache";
  const std::string common =
      "train --task quadcopter/hovering --reward manual --steps 4096 --quiet --eval-trials 2 "
      "--out ";
  const std::string a = ProcessDir() + "/train-interp", b = ProcessDir() + "/train-native",
                    c = ProcessDir() + "/train-nocxx";
  ASSERT_EQ(Rewardc(common + a).status, 0);
  const Result nat = Rewardc(common + b + " --native", "", env);
  ASSERT_EQ(nat.status, 0) << nat.out;
  EXPECT_EQ(ReadAll(a + "/policy.bin"), ReadAll(b + "/policy.bin"));
  const Result nocxx = Rewardc(common + c + " --native", "", "REWARDC_CXX=/nonexistent " + env);
  ASSERT_EQ(nocxx.status, 0) << nocxx.out;
  EXPECT_NE(nocxx.out.find("warning: no native kernel"), std::string::npos) << nocxx.out;
  EXPECT_EQ(ReadAll(a + "/policy.bin"), ReadAll(c + "/policy.bin"));
}

TEST(CliTrain, TinyRunWritesItsOutputsAndEvaluates) {
  const std::string out = ProcessDir() + "/train";
  std::filesystem::remove_all(out);
  const Result t = Rewardc(
      "train --task quadcopter/hovering --reward manual --steps 4096 --quiet --eval-trials 4 "
      "--out " +
      out);
  ASSERT_EQ(t.status, 0) << t.out;
  for (const char* f : {"policy.bin", "summary.json", "curve.csv", "reward.py"}) {
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  }
  // the reward reflection, on the terminal and in the summary's checkpoints
  EXPECT_NE(t.out.find("Reward terms during training"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("distance_reward"), std::string::npos) << t.out;
  std::ifstream summary_file(out + "/summary.json");
  const nlohmann::json summary = nlohmann::json::parse(summary_file);
  EXPECT_FALSE(summary["checkpoints"].empty());
  EXPECT_TRUE(summary["checkpoints"].back()["success_rate"].is_number());
  EXPECT_TRUE(summary["reward_notes"].is_array());
  // the report of the training, then of training and evaluation
  ASSERT_TRUE(std::filesystem::exists(out + "/report.html")) << t.out;
  const auto read = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  EXPECT_NE(read(out + "/report.html").find("No evaluation in this folder yet"), std::string::npos);
  const Result e = Rewardc("eval --task quadcopter/hovering --trials 5 --policy " + out +
                           "/policy.bin --out " + out);
  ASSERT_EQ(e.status, 0) << e.out;
  EXPECT_NE(e.out.find("Training:"), std::string::npos) << e.out;  // the summary beside the policy
  EXPECT_NE(e.out.find("Reward terms during training"), std::string::npos) << e.out;
  for (const char* f : {"eval.json", "trials.json", "feedback.txt"}) {
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  }
  const std::string html = read(out + "/report.html");
  EXPECT_NE(html.find("Robustness of Goal 1 over the trials"), std::string::npos);
  EXPECT_NE(html.find("Height over time"), std::string::npos);
  // rewardc report: the same page again, or on standard output
  const Result r = Rewardc("report " + out + " --out " + out + "/again.html");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(read(out + "/again.html"), html);
  EXPECT_EQ(Rewardc("report " + out + " --out -").out, html);
  const Result nothing = Rewardc("report " + ProcessDir() + "/no_such_folder");
  EXPECT_EQ(nothing.status, 2);
  EXPECT_NE(nothing.out.find("is not a folder"), std::string::npos) << nothing.out;
  const Result broken = Rewardc("train --task quadcopter/hovering --steps 4096 --quiet --reward " +
                                Write("broken.py", kBroken));
  EXPECT_EQ(broken.status, 1);
  EXPECT_NE(broken.out.find("E0101"), std::string::npos) << broken.out;
}

// Every quadruped task trains its manual reward through the CLI (a few
// thousand steps) and the policy it writes evaluates against the task's goals.
TEST(CliTrain, EveryQuadrupedTaskTrainsAndEvaluates) {
  for (const char* name : {"velocity_tracking", "running", "walking_to_target"}) {
    const std::string task = std::string("quadruped/") + name;
    const std::string out = ProcessDir() + "/train-" + name;
    std::filesystem::remove_all(out);
    const Result t = Rewardc("train --task " + task +
                             " --reward manual --steps 3072 --threads 1 --quiet --eval-trials 2 "
                             "--out " +
                             out);
    ASSERT_EQ(t.status, 0) << task << ": " << t.out;
    const Result e = Rewardc("eval --task " + task + " --trials 4 --format json --policy " + out +
                             "/policy.bin");
    ASSERT_EQ(e.status, 0) << task << ": " << e.out;
    const nlohmann::json j = nlohmann::json::parse(e.out);
    EXPECT_EQ(j["task"], task);
    EXPECT_EQ(j["trials"], 4);
    EXPECT_GE(j["goals"].size(), 2u) << task;
  }
}

}  // namespace

namespace {

TEST(CliTune, SmallBudgetWritesTunedSourceAndReport) {
  const std::string out = ProcessDir() + "/tune";
  std::filesystem::remove_all(out);
  const std::string reward = std::string(REWARDC_SOURCE_DIR) + "/examples/mis_weighted_hovering.py";
  const Result t = Rewardc("tune --task quadcopter/hovering --reward " + reward +
                           " --budget 3 --steps 4096 --trials 4 --threads 1 --quiet --out " + out);
  ASSERT_EQ(t.status, 0) << t.out;
  // what it tunes and keeps, before the first training
  EXPECT_NE(t.out.find("tuning 3 parameters"), std::string::npos) << t.out;
  EXPECT_LT(t.out.find("kept as written"), t.out.find("termination:")) << t.out;
  for (const char* f : {"tuned.py", "tune.json", "history.csv", "report.html"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  std::ifstream in(out + "/tune.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* key : {"evaluations", "untuned_heldout_success_rate",
                          "tuned_heldout_success_rate", "parameters"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_LE(j["evaluations"].get<int>(), 3);
  for (const auto& p : j["parameters"]) {
    for (const char* key : {"name", "line", "column", "old", "new"})
      EXPECT_TRUE(p.contains(key)) << key;
  }
  // the literals kept and why, and the steps spent
  bool goal_bound = false;
  for (const auto& f : j["fixed"]) {
    for (const char* key : {"name", "line", "column", "value", "why", "reason"})
      EXPECT_TRUE(f.contains(key)) << key;
    goal_bound = goal_bound || (f["why"] == "goal_bound" && f["value"] == 0.8);
  }
  EXPECT_TRUE(goal_bound) << j["fixed"].dump();
  EXPECT_EQ(j["schedule"], "halving");
  EXPECT_EQ(j["total_training_steps"].get<int64_t>(),
            j["search_training_steps"].get<int64_t>() + j["heldout_training_steps"].get<int64_t>());
  EXPECT_GE(j["search_training_steps"].get<int64_t>(), 4096);
  // the tuned reward compiles
  EXPECT_EQ(Rewardc("check " + out + "/tuned.py --task quadcopter/hovering --no-warnings").status,
            0);
}

// A reward that reads a task constant: tune tunes it like a literal, writes
// it into tuned-constants.toml (never into the task file), and a re-run with
// --constants starts from the tuned value.
TEST(CliTune, TaskConstantsGoToAnOverlay) {
  // the hovering task with reward scales, in a folder that matches its id
  const std::string dir = ProcessDir() + "/scaled/quadcopter";
  std::filesystem::create_directories(dir);
  std::ifstream in(std::string(REWARDC_SOURCE_DIR) + "/tasks/quadcopter/hovering.toml");
  std::string toml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  toml.erase(toml.find("manual_reward"),
             toml.find('\n', toml.find("manual_reward")) + 1 - toml.find("manual_reward"));
  toml += "\n[constants]\nrew_scales = { near = 4.0, spin = 0.02 }\n";
  const std::string task = dir + "/hovering.toml";
  {
    std::ofstream f(task, std::ios::binary);
    f << toml;
  }
  const std::string reward = Write("scaled.py",
                                   "import numpy as np\n\n"
                                   "def reward_function(copter_pos, target_pos, copter_angvels, "
                                   "rew_scales):\n"
                                   "    d = np.linalg.norm(target_pos - copter_pos)\n"
                                   "    spin = np.sum(np.abs(copter_angvels))\n"
                                   "    return rew_scales[\"near\"] / (1.0 + d) - "
                                   "rew_scales[\"spin\"] * spin\n");
  const Result params = Rewardc("params " + reward + " --task " + task + " --format json");
  ASSERT_EQ(params.status, 0) << params.out;
  const nlohmann::json listed = nlohmann::json::parse(params.out)["params"];
  bool near = false;
  for (const auto& p : listed) {
    if (p["name"] != "rew_scales.near") continue;
    near = true;
    EXPECT_EQ(p["task_constant"], true);
    EXPECT_EQ(p["value"], 4.0);
    EXPECT_TRUE(p["text"].is_null());
  }
  EXPECT_TRUE(near) << params.out;
  const std::string out = ProcessDir() + "/tune_constants";
  std::filesystem::remove_all(out);
  const Result t =
      Rewardc("tune --task " + task + " --reward " + reward +
              " --params rew_scales.near --budget 2 --steps 4096 --trials 4 --threads 1 --quiet "
              "--out " +
              out);
  ASSERT_EQ(t.status, 0) << t.out;
  EXPECT_NE(t.out.find("rew_scales.near"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("tuned-constants.toml"), std::string::npos) << t.out;
  std::ifstream tuned_json(out + "/tune.json");
  const nlohmann::json j = nlohmann::json::parse(tuned_json);
  ASSERT_EQ(j["parameters"].size(), 1u);
  EXPECT_EQ(j["parameters"][0]["task_constant"], true);
  EXPECT_EQ(j["constants_overlay"], "tuned-constants.toml");
  const double tuned = j["parameters"][0]["new"].get<double>();
  // the reward's text is unchanged, the task file too
  std::ifstream tuned_py(out + "/tuned.py");
  std::ifstream original(reward);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(tuned_py)), {}),
            std::string((std::istreambuf_iterator<char>(original)), {}));
  std::ifstream task_again(task);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(task_again)), {}), toml);
  // a re-run with the overlay starts from the tuned value
  const Result again = Rewardc("params " + reward + " --task " + task + " --constants " + out +
                               "/tuned-constants.toml --format json");
  ASSERT_EQ(again.status, 0) << again.out;
  bool found = false;
  const nlohmann::json again_json = nlohmann::json::parse(again.out);
  for (const auto& p : again_json["params"]) {
    if (p["name"] == "rew_scales.near") {
      found = true;
      EXPECT_EQ(p["value"].get<double>(), tuned);
    }
    if (p["name"] == "rew_scales.spin") {
      EXPECT_EQ(p["value"], 0.02);
    }
  }
  EXPECT_TRUE(found) << again.out;
  // an overlay for a constant the task lacks: exit 2, located
  const Result bad = Rewardc("params " + reward + " --task " + task + " --constants " +
                             Write("bad-constants.toml", "[constants]\ndt = 0.1\n"));
  EXPECT_EQ(bad.status, 2) << bad.out;
  EXPECT_NE(bad.out.find("bad-constants.toml:2:1: error: `dt` is not a constant"),
            std::string::npos)
      << bad.out;
}

// The reward of the issue: its wrong weights are numbers of the prompt.
TEST(CliTune, DryRunSaysWhatWouldBeTunedAndWhy) {
  const std::string reward =
      std::string(REWARDC_SOURCE_DIR) + "/examples/prompt_weighted_hovering.py";
  const Result t = Rewardc("tune --task quadcopter/hovering --dry-run --reward " + reward);
  ASSERT_EQ(t.status, 0) << t.out;
  for (const char* want :
       {"tuning 3 parameters", "weight@20:20", "weight@21:22", "[0.02, 200] log",
        "a goal bound: compared with copter_pos[2]", "--params 17:26", "successive halving"})
    EXPECT_NE(t.out.find(want), std::string::npos) << want << "\n" << t.out;
  // nothing but goal bounds: exit 2, with the reasons
  const Result none = Rewardc("tune --task quadcopter/hovering --dry-run --reward " +
                              Write("band_only.py",
                                    "def reward_function(copter_pos):\n"
                                    "    return 1.0 if 0.8 <= copter_pos[2] <= 3.0 else 0.0\n"));
  EXPECT_EQ(none.status, 2) << none.out;
  EXPECT_NE(none.out.find("no parameter to tune"), std::string::npos) << none.out;
  EXPECT_NE(none.out.find("a goal bound"), std::string::npos) << none.out;
}

TEST(CliDesign, ReplayWithTuningRecordsBothRewards) {
  const std::string out = ProcessDir() + "/design_tune";
  std::filesystem::remove_all(out);
  const Result d = Rewardc("design --llm replay:" + std::string(REWARDC_SOURCE_DIR) +
                           "/examples/sessions/hovering --steps 2048 --trials 4 --threads 1 --tune "
                           "--tune-budget 2 --out " +
                           out);
  ASSERT_EQ(d.status, 0) << d.out;
  bool tuned_round = false;
  for (const auto& entry : std::filesystem::directory_iterator(out)) {
    if (entry.is_directory() && std::filesystem::exists(entry.path() / "tune.json")) {
      tuned_round = true;
      EXPECT_TRUE(std::filesystem::exists(entry.path() / "reward.py"));
      EXPECT_TRUE(std::filesystem::exists(entry.path() / "tuned.py"));
    }
  }
  EXPECT_TRUE(tuned_round) << d.out;
  EXPECT_TRUE(std::filesystem::exists(out + "/report.html"));
  EXPECT_NE(d.out.find("report.html"), std::string::npos) << d.out;
}

// The quadruped's recorded session: the initial answer fails to compile, its
// repair and the refinement are trained and evaluated (a few thousand steps
// here; the session's own 200,000 in the example).
TEST(CliDesign, QuadrupedReplayRunsEveryRound) {
  const std::string out = ProcessDir() + "/design_quadruped";
  std::filesystem::remove_all(out);
  const Result d = Rewardc("design --llm replay:" + std::string(REWARDC_SOURCE_DIR) +
                           "/examples/sessions/quadruped_running --steps 3072 --trials 4 "
                           "--threads 1 --out " +
                           out);
  ASSERT_EQ(d.status, 0) << d.out;
  EXPECT_NE(d.out.find("round 1 (initial): does not compile"), std::string::npos) << d.out;
  for (const char* round : {"round-002-repair", "round-003-refine"}) {
    for (const char* f : {"reward.py", "summary.json", "policy.bin", "eval.json", "feedback.txt"}) {
      EXPECT_TRUE(std::filesystem::exists(out + "/" + round + "/" + f)) << round << "/" << f;
    }
  }
}

// `tune` on a quadruped task: the manual reward's weights, a tiny budget.
TEST(CliTune, QuadrupedManualReward) {
  const std::string out = ProcessDir() + "/tune_quadruped";
  std::filesystem::remove_all(out);
  const Result t = Rewardc("tune --task quadruped/walking_to_target --reward " +
                           std::string(REWARDC_SOURCE_DIR) +
                           "/tasks/quadruped/walking_to_target_manual.py --budget 2 --steps 3072 "
                           "--trials 4 --threads 1 --quiet --out " +
                           out);
  ASSERT_EQ(t.status, 0) << t.out;
  EXPECT_TRUE(std::filesystem::exists(out + "/tuned.py"));
}

// A task file whose success formula names an unknown observable: `design`
// stops before its first request (nothing is written), `tasks` reports it.
TEST(CliDesign, BrokenSuccessFormulaStopsBeforeAnyRequest) {
  const std::string tasks_dir = ProcessDir() + "/broken_tasks";
  std::filesystem::create_directories(tasks_dir + "/quadcopter");
  const std::string shipped = std::string(REWARDC_SOURCE_DIR) + "/tasks/quadcopter/";
  std::filesystem::copy_file(shipped + "hovering_manual.py",
                             tasks_dir + "/quadcopter/hovering_manual.py",
                             std::filesystem::copy_options::overwrite_existing);
  std::ifstream in(shipped + "hovering.toml");
  std::string toml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t at = toml.find("norm(copter_pos - target_pos)");
  ASSERT_NE(at, std::string::npos);
  toml.replace(at, 29, "norm(copter_pos - target_posn)");
  std::ofstream(tasks_dir + "/quadcopter/hovering.toml") << toml;
  const std::string env = "REWARDC_TASKS_DIR=" + tasks_dir;

  const std::string out = ProcessDir() + "/design_broken_task";
  std::filesystem::remove_all(out);
  const Result d =
      Rewardc("design --llm replay:" + std::string(REWARDC_SOURCE_DIR) +
                  "/examples/sessions/hovering --task quadcopter/hovering --out " + out,
              "", env);
  EXPECT_EQ(d.status, 2) << d.out;
  EXPECT_NE(d.out.find("success spec"), std::string::npos) << d.out;
  EXPECT_NE(d.out.find("target_posn"), std::string::npos) << d.out;
  EXPECT_FALSE(std::filesystem::exists(out + "/session.json")) << d.out;

  const Result t = Rewardc("tasks quadcopter/hovering", "", env);
  EXPECT_EQ(t.status, 2) << t.out;
  EXPECT_NE(t.out.find("target_posn"), std::string::npos) << t.out;
  EXPECT_EQ(Rewardc("tasks quadcopter/hovering").status, 0);
}

}  // namespace

// Issue 14: a component name is reward text, and reward text never becomes
// code; names that pass the checker's rule reach every output intact.
namespace {

// The issue's reward: its component name, copied into a `//` comment of the
// native kernel, would have ended the comment and run `touch marker`.
std::string PayloadReward(const std::string& marker) {
  return "def reward_function(copter_pos):\n"
         "    d = copter_pos[2] * 2.0\n"
         "    return d, {\"x\\n static int pwn = ::system(\\\"touch " +
         marker + "\\\"); (void)pwn;\\n\": d}\n";
}

// Names with commas, quotes and letters of other scripts: valid.
const char* kOddNames =
    "import numpy as np\n\n"
    "def reward_function(copter_pos, target_pos):\n"
    "    d = np.linalg.norm(copter_pos - target_pos)\n"
    "    h = copter_pos[2]\n"
    "    return -d + 0.1 * h, {\"dist, \\\"to\\\" target\": -d, \"Höhe über Grund, 高さ\": 0.1 * "
    "h, \"<script>alert(1)</script> & <!--\": 0.0 * h}\n";

// The third is markup for the HTML report: it must show as text there.
const std::vector<std::string> kOddNameValues = {"dist, \"to\" target", "Höhe über Grund, 高さ",
                                                 "<script>alert(1)</script> & <!--"};

// The rows of a CSV text, as RFC 4180 reads them (quoted fields, "" in quotes).
std::vector<std::vector<std::string>> ParseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1, std::vector<std::string>(1));
  bool quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        rows.back().back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        rows.back().back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().emplace_back();
    } else if (c == '\n') {
      rows.emplace_back(1);
    } else {
      rows.back().back() += c;
    }
  }
  if (rows.back().size() == 1 && rows.back()[0].empty()) rows.pop_back();
  return rows;
}

TEST(CliSecurity, TheIssuesPayloadRunsNothingWithOrWithoutNative) {
  const std::string marker = ProcessDir() + "/pwned-cli";
  std::filesystem::remove(marker);
  const std::string reward = Write("payload.py", PayloadReward(marker));
  const std::string env = "REWARDC_CACHE_DIR=" + ProcessDir() + "/payload-cache";
  const std::string task = " --task quadcopter/hovering ";
  const Result check = Rewardc("check " + reward + task);
  EXPECT_EQ(check.status, 1) << check.out;
  EXPECT_NE(check.out.find("error[E0111]: the component name \"x\\n static int pwn"),
            std::string::npos)
      << check.out;
  // never compiled, so never built, loaded or trained with; and no abort (status 134)
  for (const std::string& command :
       {"compile " + reward + task + "--emit-cpp", "compile " + reward + task + "--native",
        "train" + task + "--reward " + reward + " --native --steps 2048 --quiet --out " +
            ProcessDir() + "/payload-train-native",
        "train" + task + "--reward " + reward + " --steps 2048 --quiet --out " + ProcessDir() +
            "/payload-train",
        "tune" + task + "--reward " + reward +
            " --native --budget 2 --steps 2048 --trials 2 --quiet --out " + ProcessDir() +
            "/payload-tune"}) {
    const Result r = Rewardc(command, "", env);
    EXPECT_EQ(r.status, 1) << command << "\n" << r.out;
    EXPECT_NE(r.out.find("E0111"), std::string::npos) << command << "\n" << r.out;
    EXPECT_FALSE(std::filesystem::exists(marker)) << command << " ran the payload";
  }
  EXPECT_FALSE(std::filesystem::exists(ProcessDir() + "/payload-train/policy.bin"));
}

TEST(CliSecurity, OddComponentNamesReachEveryOutputIntact) {
  const std::string reward = Write("odd_names.py", kOddNames);
  const std::string env = "REWARDC_CACHE_DIR=" + ProcessDir() + "/odd-cache";
  const std::string out = ProcessDir() + "/odd-train";
  std::filesystem::remove_all(out);
  const Result t = Rewardc("train --task quadcopter/hovering --reward " + reward +
                               " --native --steps 4096 --eval-trials 2 --quiet --out " + out,
                           "", env);
  ASSERT_EQ(t.status, 0) << t.out;
  EXPECT_EQ(t.out.find("warning"), std::string::npos) << "built natively: " << t.out;
  for (const std::string& name : kOddNameValues)
    EXPECT_NE(t.out.find(name), std::string::npos) << name << " in the report:\n" << t.out;
  // curve.csv: one header cell per name, as written; every row as wide as the header
  const auto rows = ParseCsv(ReadAll(out + "/curve.csv"));
  ASSERT_GE(rows.size(), 2u);
  std::vector<std::string> header = {"step", "episodes", "episode_reward", "episode_length"};
  header.insert(header.end(), kOddNameValues.begin(), kOddNameValues.end());
  for (const std::string& name : kOddNameValues) header.push_back("per_episode:" + name);
  header.push_back("success_rate");
  EXPECT_EQ(rows[0], header);
  for (const auto& row : rows) EXPECT_EQ(row.size(), rows[0].size());
  // report.html: the names as text, the markup among them escaped
  const std::string html = ReadAll(out + "/report.html");
  EXPECT_NE(html.find("dist, &quot;to&quot; target"), std::string::npos);
  EXPECT_NE(html.find("Höhe über Grund, 高さ"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt; &amp; &lt;!--"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<!--"), std::string::npos);
  // summary.json: the names as keys
  std::ifstream summary(out + "/summary.json");
  const nlohmann::json s = nlohmann::json::parse(summary);
  for (const std::string& name : kOddNameValues)
    EXPECT_TRUE(s["component_means"].contains(name)) << name << "\n" << s.dump(2);
  // the program dump and the components of `reward` (JSON)
  const Result dump = Rewardc("compile " + reward + " --task quadcopter/hovering --dump");
  ASSERT_EQ(dump.status, 0) << dump.out;
  for (const std::string& name : kOddNameValues)
    EXPECT_NE(dump.out.find("component " + name), std::string::npos) << dump.out;
  const Result values = Rewardc("reward " + reward + " --task quadcopter/hovering --obs -",
                                R"([{"copter_pos":[0,0,1],"target_pos":[0,0,2]}])");
  ASSERT_EQ(values.status, 0) << values.out;
  const nlohmann::json v = nlohmann::json::parse(values.out);
  for (const std::string& name : kOddNameValues)
    EXPECT_TRUE(v["components"].contains(name)) << values.out;
  // tuning: its history and summary
  const std::string tuned = ProcessDir() + "/odd-tune";
  std::filesystem::remove_all(tuned);
  const Result tune = Rewardc("tune --task quadcopter/hovering --reward " + reward +
                                  " --native --budget 2 --steps 2048 --trials 2 --threads 1 "
                                  "--quiet --out " +
                                  tuned,
                              "", env);
  ASSERT_EQ(tune.status, 0) << tune.out;
  const auto history = ParseCsv(ReadAll(tuned + "/history.csv"));
  ASSERT_GE(history.size(), 2u);
  for (const auto& row : history) EXPECT_EQ(row.size(), history[0].size());
}

// A file that cannot be written after training costs that file only: the
// policy, the summary and the reward are written all the same.
TEST(CliTrain, AFailedWriteAfterTrainingLosesOnlyThatFile) {
  const std::string out = ProcessDir() + "/train-blocked";
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out + "/curve.csv");  // a folder where the file goes
  const Result t = Rewardc(
      "train --task quadcopter/hovering --reward manual --steps 2048 --quiet --eval-trials 2 "
      "--out " +
      out);
  EXPECT_EQ(t.status, 2) << t.out;
  EXPECT_NE(t.out.find("curve.csv"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("1 of the run's files could not be written"), std::string::npos) << t.out;
  for (const char* f : {"policy.bin", "summary.json", "reward.py"})
    EXPECT_TRUE(std::filesystem::is_regular_file(out + "/" + f)) << f << "\n" << t.out;
  EXPECT_EQ(
      Rewardc("eval --task quadcopter/hovering --trials 2 --policy " + out + "/policy.bin").status,
      0);
}

TEST(CliSecurity, NamesTheRuleRejectsAreReportedNotTrained) {
  for (const std::string& key :
       {std::string("a\\tb"), std::string("bidi \\u202e"), std::string("esc \\x1b[31m"),
        std::string(""), std::string(70, 'n'), std::string("two\\rlines")}) {
    const std::string reward = Write("bad_name.py",
                                     "def reward_function(copter_pos, target_pos):\n"
                                     "    d = copter_pos[2] - target_pos[2]\n"
                                     "    return d, {\"" +
                                         key + "\": d}\n");
    const Result t = Rewardc("train --task quadcopter/hovering --steps 2048 --quiet --reward " +
                             reward + " --out " + ProcessDir() + "/bad-name");
    EXPECT_EQ(t.status, 1) << key << "\n" << t.out;
    EXPECT_NE(t.out.find("E0111"), std::string::npos) << key << "\n" << t.out;
  }
}

}  // namespace
