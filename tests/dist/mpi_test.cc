// The built `rewardc` under mpirun, against the same commands in one
// process: 3 ranks give the same files; a failing work item is that
// candidate's error and the round completes; a worker that dies ends the job
// with the session intact, and --resume finishes it as an uninterrupted run
// would, asking the model nothing again. Trainings are tiny (4096 steps).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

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

// tune.json and history.csv without their clock readings.
std::string TuneWithoutClock(const std::string& name, const std::string& text) {
  if (name == "tune.json") {
    nlohmann::json j = nlohmann::json::parse(text);
    j.erase("wall_seconds");
    for (nlohmann::json& h : j["history"]) h.erase("seconds");
    return j.dump(1);
  }
  // history.csv: ..., ok, seconds, steps, bracket, rung (, start)
  std::string csv;
  std::istringstream in(text);
  long seconds = -1;  // its column, from the header
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    if (seconds < 0) {
      seconds = std::find(cells.begin(), cells.end(), "seconds") - cells.begin();
    } else if (seconds < static_cast<long>(cells.size())) {
      cells.erase(cells.begin() + seconds);
    }
    for (const std::string& cell : cells) csv += cell + ",";
    csv += "\n";
  }
  return csv;
}

// Every file below dir whose content does not depend on timing: relative
// path -> contents. summary.json, usage.json, tune.json and history.csv are
// kept without their clock readings;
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
    if (name == "tune.json" || name == "history.csv") text = TuneWithoutClock(name, text);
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

// A recorded "session" of four answers, one hovering reward each, for
// `--llm replay:DIR`.
std::string Answers() {
  const std::string dir = Fresh("answers");
  const char* bodies[] = {
      "    return 1.0 / (1.0 + np.linalg.norm(target_pos - copter_pos))\n",
      "    return -np.linalg.norm(target_pos - copter_pos)\n",
      "    d = np.linalg.norm(target_pos - copter_pos)\n    return np.exp(-d)\n",
      "    d = np.linalg.norm(target_pos - copter_pos)\n    return np.exp(-2.0 * d)\n",
  };
  for (int i = 0; i < 4; ++i) {
    const fs::path round = fs::path(dir) / ("round-00" + std::to_string(i + 1) + "-initial");
    fs::create_directories(round);
    std::ofstream(round / "answer.txt") << "Here it is.\n\n```python\nimport numpy as np\n\n"
                                           "def reward_function(copter_pos, target_pos):\n"
                                        << bodies[i] << "```\n";
  }
  return dir;
}

std::string DesignArgs(const std::string& answers, const std::string& out) {
  return "design --task quadcopter/hovering --llm replay:" + answers + " --samples 4 " +
         "--iterations 0 --steps 4096 --trials 4 --threads 1 --quiet --out " + out;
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

TEST(Mpi, DesignOnThreeRanksWritesTheSessionOneProcessWrites) {
  const std::string answers = Answers();
  const std::string one = Fresh("design-1"), three = Fresh("design-3");
  const Result a = Rewardc(DesignArgs(answers, one));
  ASSERT_EQ(a.status, 0) << a.out;
  const Result b = Rewardc(DesignArgs(answers, three), 3);
  ASSERT_EQ(b.status, 0) << b.out;
  const nlohmann::json result = nlohmann::json::parse(Read(fs::path(three) / "result.json"));
  ASSERT_EQ(result["rounds"].size(), 4u) << result.dump(2);
  for (const nlohmann::json& r : result["rounds"]) EXPECT_TRUE(r["evaluated"]) << r.dump();
  ExpectSameTree(one, three);
}

TEST(Mpi, AFailingItemIsThatCandidatesErrorAndTheRoundCompletes) {
  const std::string answers = Answers();
  const std::string out = Fresh("design-fail");
  const Result r = Rewardc(DesignArgs(answers, out), 3, "REWARDC_DIST_TEST_FAIL_ITEM=1");
  EXPECT_EQ(r.status, 0) << r.out;
  const nlohmann::json result = nlohmann::json::parse(Read(fs::path(out) / "result.json"));
  ASSERT_EQ(result["rounds"].size(), 4u) << result.dump(2);
  EXPECT_EQ(result["stop_reason"], "max_iterations");
  for (int i = 0; i < 4; ++i) {
    const nlohmann::json& round = result["rounds"][i];
    EXPECT_EQ(round["evaluated"], i != 1) << round.dump();
  }
  const std::string message = result["rounds"][1]["message"];
  EXPECT_NE(message.find("training failed"), std::string::npos) << message;
  EXPECT_NE(message.find("REWARDC_DIST_TEST_FAIL_ITEM"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(fs::path(out) / "round-002-initial" / "policy.bin"));
}

TEST(Mpi, AWorkerThatDiesEndsTheJobAndResumeFinishesTheSession) {
  const std::string answers = Answers();
  const std::string whole = Fresh("design-whole"), killed = Fresh("design-killed");
  ASSERT_EQ(Rewardc(DesignArgs(answers, whole)).status, 0);
  // both workers die holding their first item, so at most two items finish
  const Result dead = Rewardc(DesignArgs(answers, killed), 3, "REWARDC_DIST_TEST_DIE_AFTER=0");
  EXPECT_NE(dead.status, 0) << dead.out;
  ASSERT_TRUE(fs::exists(fs::path(killed) / "session.json")) << dead.out;
  // every answer was recorded before the trainings began
  for (int i = 1; i <= 4; ++i) {
    EXPECT_TRUE(fs::exists(fs::path(killed) / ("round-00" + std::to_string(i) + "-initial") /
                           "answer.txt"));
  }
  // the job may end while rank 0 writes a result: a training without its
  // evaluation is then evaluated on resuming, not trained again
  int evaluated = 0, trained = 0;
  for (int i = 1; i <= 4; ++i) {
    const fs::path round = fs::path(killed) / ("round-00" + std::to_string(i) + "-initial");
    evaluated += fs::exists(round / "feedback.txt");
    trained += fs::exists(round / "summary.json");
  }
  EXPECT_LE(evaluated, 2) << "the job ended only after every item was done";
  const Result resumed = Rewardc("design --resume " + killed + " --quiet");
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  const nlohmann::json result = nlohmann::json::parse(Read(fs::path(killed) / "result.json"));
  EXPECT_EQ(result["llm_calls_this_run"], 0) << result.dump(2);
  EXPECT_EQ(result["trainings_this_run"], 4 - trained) << result.dump(2);
  // result.json counts this run's trainings; everything else is the same
  std::map<std::string, std::string> a = Tree(whole), b = Tree(killed);
  a.erase("result.json");
  b.erase("result.json");
  EXPECT_EQ(a.size(), b.size());
  for (const auto& [path, text] : a) EXPECT_TRUE(b[path] == text) << path << " differs";
  nlohmann::json ra = nlohmann::json::parse(Read(fs::path(whole) / "result.json"));
  nlohmann::json rb = result;
  for (nlohmann::json* j : {&ra, &rb}) {
    j->erase("trainings_this_run");
    j->erase("llm_calls_this_run");
  }
  EXPECT_EQ(ra, rb);
}

// --train-seeds 2 on 3 ranks: the session of one process (each candidate's
// two trainings are items); a job whose workers die holding their first
// item resumes, without mpirun, to the same session, asking nothing again.
TEST(Mpi, DesignTrainSeedsOnThreeRanksAndResumedWritesTheSessionOfOneProcess) {
  const std::string answers = Answers();
  // two of the four recorded answers, each trained with seeds 1 and 2
  const auto args = [&](const std::string& out) {
    std::string a = DesignArgs(answers, out);
    return a.replace(a.find("--samples 4"), 11, "--samples 2 --train-seeds 2");
  };
  const std::string one = Fresh("seeds-1"), three = Fresh("seeds-3"), killed = Fresh("seeds-k");
  const Result a = Rewardc(args(one));
  ASSERT_EQ(a.status, 0) << a.out;
  const Result b = Rewardc(args(three), 3);
  ASSERT_EQ(b.status, 0) << b.out;
  ExpectSameTree(one, three);
  const nlohmann::json result = nlohmann::json::parse(Read(fs::path(three) / "result.json"));
  ASSERT_EQ(result["rounds"].size(), 2u) << result.dump(2);
  for (const nlohmann::json& r : result["rounds"]) {
    EXPECT_TRUE(r["evaluated"]) << r.dump();
    EXPECT_EQ(r["train_seeds"], 2) << r.dump();
    EXPECT_TRUE(
        fs::exists(fs::path(three) / r["folder"].get<std::string>() / "seed-2" / "policy.bin"));
  }
  // which items finish before the job ends depends on timing; the resumed
  // session does not
  const Result dead = Rewardc(args(killed), 3, "REWARDC_DIST_TEST_DIE_AFTER=0");
  EXPECT_NE(dead.status, 0) << dead.out;
  const Result resumed = Rewardc("design --resume " + killed + " --quiet");
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  nlohmann::json ra = nlohmann::json::parse(Read(fs::path(one) / "result.json"));
  nlohmann::json rb = nlohmann::json::parse(Read(fs::path(killed) / "result.json"));
  EXPECT_EQ(rb["llm_calls_this_run"], 0) << rb.dump(2);
  for (nlohmann::json* j : {&ra, &rb}) {
    j->erase("trainings_this_run");
    j->erase("llm_calls_this_run");
  }
  EXPECT_EQ(ra, rb);
  std::map<std::string, std::string> ta = Tree(one), tb = Tree(killed);
  ta.erase("result.json");
  tb.erase("result.json");
  EXPECT_EQ(ta.size(), tb.size());
  for (const auto& [path, text] : ta) EXPECT_TRUE(tb[path] == text) << path << " differs";
}

// A reward with two weights, for `rewardc tune`.
std::string TunedReward() {
  const std::string path = ProcessDir() + "/weighted.py";
  std::ofstream(path) << "import numpy as np\n\n"
                         "def reward_function(copter_pos, target_pos):\n"
                         "    d = np.linalg.norm(target_pos - copter_pos)\n"
                         "    return 2.0 * np.exp(-d) - 0.1 * d\n";
  return path;
}

// A command run in one process and then on 3 ranks, each into a fresh folder
// (`<name>-1`, `<name>-3`); the 3-rank run writes its work-item statistics
// (REWARDC_DIST_STATS) to `stats`. ok: both runs exited 0.
struct OneAndThree {
  std::string one, three, stats;
  bool ok = false;
};
OneAndThree RunOnOneAndThreeRanks(const std::function<std::string(const std::string&)>& args,
                                  const std::string& name) {
  OneAndThree r{Fresh(name + "-1"), Fresh(name + "-3"), ProcessDir() + "/" + name + "-stats.jsonl"};
  const Result a = Rewardc(args(r.one));
  if (a.status != 0) {
    ADD_FAILURE() << "one process: " << a.out;
    return r;
  }
  fs::remove(r.stats);
  const Result b = Rewardc(args(r.three), 3, "REWARDC_DIST_STATS=" + r.stats);
  if (b.status != 0) {
    ADD_FAILURE() << "3 ranks: " << b.out;
    return r;
  }
  r.ok = true;
  return r;
}

// `rewardc tune` on 3 ranks (a halving rung's points and each point's two
// training seeds as items) gives the tuning of one process; so does
// `design --tune` (the same tuner, its evaluations items too).
TEST(Mpi, TuneOnThreeRanksGivesTheTuningOfOneProcess) {
  const std::string reward = TunedReward();
  const std::string args = "tune --task quadcopter/hovering --reward " + reward +
                           " --steps 12288 --trials 2 --budget 6 --train-seeds 2 --threads 1 "
                           "--quiet --out ";
  const OneAndThree r =
      RunOnOneAndThreeRanks([&](const std::string& out) { return args + out; }, "tune");
  ASSERT_TRUE(r.ok);
  const std::string &one = r.one, &three = r.three, &stats = r.stats;
  // both workers ran evaluations (a rung's 3 points x 2 seeds are one batch)
  std::set<int> workers;
  std::istringstream lines(Read(stats));
  for (std::string line; std::getline(lines, line);)
    workers.insert(nlohmann::json::parse(line)["rank"].get<int>());
  EXPECT_EQ(workers, (std::set<int>{1, 2}));
  const nlohmann::json j = nlohmann::json::parse(Read(fs::path(three) / "tune.json"));
  EXPECT_EQ(j["train_seeds"], 2);
  EXPECT_GE(j["evaluations"].get<int>(), 3) << j.dump(2);
  // two seeds per point: every evaluation trained twice its length
  for (const nlohmann::json& h : j["history"]) {
    EXPECT_TRUE(h["ok"]) << h.dump();
    EXPECT_EQ(h["steps"].get<int64_t>() % 2, 0) << h.dump();
  }
  ExpectSameTree(one, three);  // tune.json, tuned.py, history.csv: clock readings aside
}

// The most items of one dist::Map call in a REWARDC_DIST_STATS file.
int LargestBatch(const std::string& stats) {
  int largest = 0;
  std::istringstream lines(Read(stats));
  for (std::string line; std::getline(lines, line);)
    largest = std::max(largest, nlohmann::json::parse(line)["batch_items"].get<int>());
  return largest;
}

// `tune --schedule full --starts 3`: three NLopt searches in lock-step, a
// round's points as one batch, give on 3 ranks the tuning of one process.
TEST(Mpi, TuneMultiStartOnThreeRanksGivesTheTuningOfOneProcess) {
  const std::string reward = TunedReward();
  const std::string args = "tune --task quadcopter/hovering --reward " + reward +
                           " --steps 8192 --trials 2 --schedule full --starts 3 --budget 7 "
                           "--threads 1 --quiet --out ";
  const OneAndThree r =
      RunOnOneAndThreeRanks([&](const std::string& out) { return args + out; }, "tune-starts");
  ASSERT_TRUE(r.ok);
  const std::string &one = r.one, &three = r.three, &stats = r.stats;
  const nlohmann::json j = nlohmann::json::parse(Read(fs::path(three) / "tune.json"));
  EXPECT_EQ(j["starts"], 3) << j.dump(2);
  EXPECT_EQ(j["start_results"].size(), 3u);
  std::set<int> starts;
  for (const nlohmann::json& h : j["history"]) starts.insert(h["start"].get<int>());
  EXPECT_GE(starts.size(), 2u) << j.dump(2);
  // a round's points went out together (one process would run them in turn)
  EXPECT_GE(LargestBatch(stats), 3);
  ExpectSameTree(one, three);
}

// Three answers with weights to tune, for design --tune.
std::string WeightedAnswers() {
  const std::string dir = Fresh("weighted-answers");
  const char* bodies[] = {
      "    d = np.linalg.norm(target_pos - copter_pos)\n    return 2.0 * np.exp(-d) - 0.1 * d\n",
      "    d = np.linalg.norm(target_pos - copter_pos)\n    return 1.5 / (1.0 + d) - 0.2 * d\n",
      "    d = np.linalg.norm(target_pos - copter_pos)\n    return 3.0 * np.exp(-2.0 * d) - "
      "0.05 * d\n",
  };
  for (int i = 0; i < 3; ++i) {
    const fs::path round = fs::path(dir) / ("round-00" + std::to_string(i + 1) + "-initial");
    fs::create_directories(round);
    std::ofstream(round / "answer.txt") << "Here it is.\n\n```python\nimport numpy as np\n\n"
                                           "def reward_function(copter_pos, target_pos):\n"
                                        << bodies[i] << "```\n";
  }
  return dir;
}

// design --tune with 3 candidates: their tunings' work items go out in the
// same batches (more items at once than any one tuning has), and 3 ranks
// write the session one process writes.
TEST(Mpi, DesignTuneTunesARoundsCandidatesTogether) {
  const std::string answers = WeightedAnswers();
  const auto args = [&](const std::string& out) {
    std::string a = DesignArgs(answers, out);
    return a.replace(a.find("--samples 4"), 11, "--samples 3 --tune --tune-budget 3");
  };
  const OneAndThree r = RunOnOneAndThreeRanks(args, "design-tune-all");
  ASSERT_TRUE(r.ok);
  const std::string &one = r.one, &three = r.three, &stats = r.stats;
  int most = 0;  // the most evaluations (and held-out trainings) of one tuning
  for (int i = 1; i <= 3; ++i) {
    const fs::path path =
        fs::path(three) / ("round-00" + std::to_string(i) + "-initial") / "tune.json";
    ASSERT_TRUE(fs::exists(path)) << path;
    const nlohmann::json j = nlohmann::json::parse(Read(path));
    EXPECT_GE(j["evaluations"].get<int>(), 2) << j.dump(2);
    most = std::max(most, j["evaluations"].get<int>());
  }
  // the trainings of the round come first (3 items); then the tunings'
  EXPECT_GT(LargestBatch(stats), std::max(most, 3));
  ExpectSameTree(one, three);
}

TEST(Mpi, DesignTuneOnThreeRanksWritesTheSessionOneProcessWrites) {
  const std::string answers = Answers();
  const auto args = [&](const std::string& out) {
    std::string a = DesignArgs(answers, out);
    return a.replace(a.find("--samples 4"), 11, "--samples 2 --tune --tune-budget 3");
  };
  const std::string one = Fresh("design-tune-1"), three = Fresh("design-tune-3");
  const Result a = Rewardc(args(one));
  ASSERT_EQ(a.status, 0) << a.out;
  const Result b = Rewardc(args(three), 3);
  ASSERT_EQ(b.status, 0) << b.out;
  // the first answer has constants to tune; the second (-distance) has none
  const nlohmann::json j =
      nlohmann::json::parse(Read(fs::path(three) / "round-001-initial" / "tune.json"));
  EXPECT_GE(j["evaluations"].get<int>(), 2) << j.dump(2);
  EXPECT_FALSE(fs::exists(fs::path(three) / "round-002-initial" / "tune.json"));
  ExpectSameTree(one, three);
}

}  // namespace
