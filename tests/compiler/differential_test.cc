// Differential test: compiled rewards against CPython + numpy.
//
// Every reward that compiles (the paper corpus, the golden files, the tasks'
// manual rewards, and thousands of generated programs from random_program.h)
// is evaluated on seeded random observations, edge values included, and its
// totals and components must equal what Python computes from the same source
// (pyref/ref.py, which explains how each style of reward is run). All cases
// of one test travel to one python3 process in one JSON file.
//
// Components are compared for every reward: against the returned dict when
// the reward returns (total, dict), else against the named variables or term
// texts evaluated in the reward's locals at its return (a trace in ref.py).
// A case on which Python raises (ZeroDivisionError with pure Python floats,
// ValueError from math.sqrt, ...) is skipped and counted. Skips cleanly
// without a python3 that can import numpy (found by CMake).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "compiler/compile.h"
#include "runtime/program.h"
#include "tests/compiler/random_program.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::differential_test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Agreement: 1e-12 relative, with an absolute floor of 1e-12 for values that
// cancel to near zero; NaN matches only NaN and inf only the same inf.
constexpr double kRelTol = 1e-12;
constexpr double kAbsTol = 1e-12;
// Envs per case: the first five are the edge rows of FillObs, the rest random.
constexpr int kEnvsPerCase = 12;
// Generated programs per task (nine tasks).
constexpr int kRandomProgramsPerTask = 300;
constexpr int kRandomEnvsPerCase = 8;
// Mismatches printed in full (the rest are only counted).
constexpr int kMaxReported = 12;

bool Close(double want, double got) {
  if (std::isnan(want) || std::isnan(got)) return std::isnan(want) && std::isnan(got);
  if (std::isinf(want) || std::isinf(got)) return want == got;
  return std::fabs(want - got) <= kRelTol * std::max(std::fabs(want), std::fabs(got)) + kAbsTol;
}

// A value of a reward that calls tanh, against Python's runs with every tanh
// result moved down (lo) and up (hi) by the bound on how far rewardc's tanh
// may be from libm's: it matches either, or lies between them.
bool WithinTanhBounds(double lo, double hi, double got) {
  if (Close(lo, got) || Close(hi, got)) return true;
  if (std::isnan(lo) || std::isnan(hi) || std::isnan(got)) return false;
  return std::min(lo, hi) <= got && got <= std::max(lo, hi);
}

std::string Hex(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", x);
  return buf;
}
double FromHex(const std::string& s) { return std::strtod(s.c_str(), nullptr); }

// One reward evaluated on one batch of envs.
struct Case {
  std::string id;
  std::string source;
  const tasks::TaskSpec* task = nullptr;
  std::unique_ptr<Compiled> compiled;
  runtime::ObsBatch obs;
  std::vector<double> totals;      // (n)
  std::vector<double> components;  // (num_components x n)
};

// Observations: row 0 zeros, 1 negatives, 2 large (1e8), 3 huge (1e200),
// 4 tiny (1e-160); the rest mix normal values, thresholds the rewards use and
// edge values per component. Quaternions are unit (identity on row 0).
void FillObs(const tasks::TaskSpec& task, runtime::ObsBatch& obs, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const std::vector<double> special = {0.0, 0.5,  1.0,    -1.0, 0.8,  3.0, 0.4,
                                       2.0, -0.0, 1e-300, 1e10, 0.03, 0.1};
  auto pick_special = [&] {
    return special[static_cast<size_t>(unit(rng) * special.size()) % special.size()];
  };
  const int n = obs.size();
  for (size_t f = 0; f < task.observables.size(); ++f) {
    const tasks::Observable& o = task.observables[f];
    std::vector<double> v(o.dim);
    for (int e = 0; e < n; ++e) {
      for (int k = 0; k < o.dim; ++k) {
        const double sign = unit(rng) < 0.5 ? -1.0 : 1.0;
        switch (e) {
          case 0: v[k] = 0.0; break;
          case 1: v[k] = -1.0 - 2.0 * unit(rng); break;
          case 2: v[k] = sign * 1e8 * (1.0 + unit(rng)); break;
          case 3: v[k] = sign * 1e200 * (1.0 + unit(rng)); break;
          case 4: v[k] = sign * 1e-160 * (1.0 + unit(rng)); break;
          default: {
            const double r = unit(rng);
            v[k] = r < 0.7 ? normal(rng) : r < 0.85 ? pick_special() : 20.0 * unit(rng) - 10.0;
          }
        }
      }
      if (o.elem == tasks::ObsElem::kBool) {
        v[0] = unit(rng) < 0.5 ? 0.0 : 1.0;
      } else if (o.elem == tasks::ObsElem::kInt) {
        v[0] = std::floor(1000.0 * unit(rng));
      }
      if (o.kind == tasks::ObsKind::kQuaternion) {
        if (e == 0) {  // the identity rotation
          v = task.quaternion_order == tasks::QuatOrder::kXyzw ? std::vector<double>{0, 0, 0, 1.0}
                                                               : std::vector<double>{1.0, 0, 0, 0};
        } else {
          double norm = 0;
          for (double& x : v) {
            x = normal(rng);
            norm += x * x;
          }
          norm = std::sqrt(norm);
          for (double& x : v) x /= norm;
        }
      }
      obs.SetEnv(static_cast<int>(f), e, v);
    }
  }
}

// Compiles `source` for task; returns null when it does not compile.
std::unique_ptr<Case> MakeCase(std::string id, std::string source, const tasks::TaskSpec& task,
                               int n, uint64_t seed) {
  auto c = std::make_unique<Case>();
  c->id = std::move(id);
  c->source = source;
  c->task = &task;
  c->compiled = std::make_unique<Compiled>(Compile(c->id, std::move(source), task));
  if (c->compiled->program == nullptr) return c;
  c->obs = runtime::ObsBatch(&c->compiled->layout, n);
  FillObs(task, c->obs, seed);
  runtime::Program& p = *c->compiled->program;
  p.set_non_finite_policy(runtime::NonFinitePolicy::kFail);  // keep NaN and inf as they are
  c->totals.assign(n, 0.0);
  c->components.assign(p.components.size() * n, 0.0);
  p.Evaluate(c->obs, c->totals, c->components);
  return c;
}

// A task constant as ref.py reads it: a number, a truth value, a list, a
// list of rows or an object.
json ConstantJson(const tasks::Constant& c) {
  switch (c.kind) {
    case tasks::Constant::Kind::kBool: return c.values[0] != 0;
    case tasks::Constant::Kind::kNumber:
      return c.integer ? json(static_cast<long long>(c.values[0])) : json(c.values[0]);
    case tasks::Constant::Kind::kVector: {
      if (!c.integer) return c.values;
      json ints = json::array();  // an index list: whole numbers, as Python gets them
      for (double v : c.values) ints.push_back(static_cast<long long>(v));
      return ints;
    }
    case tasks::Constant::Kind::kMatrix: {
      json rows = json::array();
      for (int r = 0; r < c.rows; ++r) {
        rows.push_back(std::vector<double>(c.values.begin() + r * c.cols,
                                           c.values.begin() + (r + 1) * c.cols));
      }
      return rows;
    }
    case tasks::Constant::Kind::kDict: {
      json d = json::object();
      for (size_t i = 0; i < c.keys.size(); ++i) d[c.keys[i]] = c.values[i];
      return d;
    }
  }
  return nullptr;
}

json CaseJson(const Case& c) {
  json fields = json::array();
  json obs = json::object();
  const int n = c.obs.size();
  for (size_t f = 0; f < c.compiled->layout.fields().size(); ++f) {
    const runtime::ObsField& field = c.compiled->layout.fields()[f];
    const tasks::Observable* o = c.task->FindObservable(field.name);
    fields.push_back({field.name, field.dim, o ? o->rows : 0, o ? o->cols : 0,
                      o ? o->group : std::string(),
                      o != nullptr && o->kind == tasks::ObsKind::kScalar});
    json values = json::array();
    for (double x : c.obs.Field(static_cast<int>(f))) values.push_back(Hex(x));
    obs[field.name] = std::move(values);
  }
  json comps = json::array();
  for (const runtime::Output& o : c.compiled->program->components) comps.push_back(o.name);
  json constants = json::object();
  for (const tasks::Constant& k : c.task->constants) constants[k.name] = ConstantJson(k);
  return {
      {"id", c.id},
      {"source", c.source},
      {"fields", fields},
      {"n", n},
      {"obs", obs},
      {"components", comps},
      {"constants", constants},
      {"quaternion_order", c.task->quaternion_order == tasks::QuatOrder::kXyzw ? "xyzw" : "wxyz"}};
}

// Runs ref.py on every case; returns its results by position (empty on failure).
std::vector<json> RunPython(const std::vector<const Case*>& cases) {
  json cases_json = json::array();
  for (const Case* c : cases) cases_json.push_back(CaseJson(*c));
  const fs::path dir = fs::temp_directory_path();
  const std::string stem = fmt::format("rewardc_diff_{}_{}", ::getpid(), cases.size());
  const fs::path in = dir / (stem + "_in.json"), out = dir / (stem + "_out.json");
  std::ofstream(in) << json{{"cases", cases_json}}.dump();
  const std::string script = std::string(REWARDC_SOURCE_DIR) + "/tests/compiler/pyref/ref.py";
  const std::string command =
      fmt::format("'{}' '{}' '{}' '{}'", REWARDC_NUMPY_PYTHON, script, in.string(), out.string());
  const int rc = std::system(command.c_str());
  std::vector<json> results;
  if (rc == 0) {
    json all = json::parse(testing::ReadFile(out));
    for (json& r : all["results"]) results.push_back(std::move(r));
  }
  fs::remove(in);
  fs::remove(out);
  return results;
}

std::string EnvText(const Case& c, int e) {
  std::string s;
  for (size_t f = 0; f < c.compiled->layout.fields().size(); ++f) {
    const runtime::ObsField& field = c.compiled->layout.fields()[f];
    std::vector<double> v(field.dim);
    c.obs.GetEnv(static_cast<int>(f), e, v);
    s += fmt::format("  {} = [{}]\n", field.name, fmt::join(v, ", "));
  }
  return s;
}

struct Summary {
  int cases = 0;       // compared with Python
  int skipped = 0;     // Python raised
  int values = 0;      // numbers compared
  int mismatched = 0;  // cases with at least one mismatch
  int from_dict = 0, traced = 0, torch_style = 0;
  int untraced = 0;  // traced components not compared: a name in them is rebound
  // values that differ from Python's but lie within its runs with tanh moved by
  // pyref's TANH_ULPS (rewardc's tanh is its own, not libm's)
  int within_tanh_bounds = 0;
  std::map<std::string, int> skip_reasons;
};

// Compares every case with its Python result; adds a failure per mismatching case.
Summary Compare(const std::vector<const Case*>& cases, const std::vector<json>& results) {
  Summary s;
  int reported = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    const Case& c = *cases[i];
    const json& r = results[i];
    if (r.contains("error") && !r["error"].is_null()) {
      ++s.skipped;
      const std::string what = r["error"].get<std::string>();
      ++s.skip_reasons[what.substr(0, what.find(':'))];
      continue;
    }
    ++s.cases;
    if (r["style"] == "torch") ++s.torch_style;
    const runtime::Program& p = *c.compiled->program;
    if (!p.components.empty()) ++(r["from_dict"].get<bool>() ? s.from_dict : s.traced);
    const int n = c.obs.size();
    std::string diff;
    // want: the plain run's values; low / high: the runs with tanh moved down and up
    // (null when the source calls no tanh; see ref.py)
    auto check = [&](const std::string& what, const json& want, const json* low, const json* high,
                     const double* got) {
      for (int e = 0; e < n; ++e) {
        ++s.values;
        const double w = FromHex(want[e].get<std::string>());
        if (Close(w, got[e])) continue;
        if (low != nullptr && high != nullptr) {
          const double lo = FromHex((*low)[e].get<std::string>());
          const double hi = FromHex((*high)[e].get<std::string>());
          if (WithinTanhBounds(lo, hi, got[e])) {
            ++s.within_tanh_bounds;
            continue;
          }
        }
        if (diff.size() < 4000) {
          diff += fmt::format("{} env {}: python {:.17g}, compiled {:.17g}\n{}", what, e, w, got[e],
                              EnvText(c, e));
        }
      }
    };
    const auto bound = [&](const char* side, const std::string& component) -> const json* {
      if (!r.contains(side)) return nullptr;
      const json& b = r[side];
      const json& values = component.empty() ? b["totals"] : b["components"][component];
      return values.is_null() ? nullptr : &values;
    };
    check("total", r["totals"], bound("low", ""), bound("high", ""), c.totals.data());
    for (size_t k = 0; k < p.components.size(); ++k) {
      const std::string& name = p.components[k].name;
      if (r["components"][name].is_null()) {
        ++s.untraced;
        continue;
      }
      check("component " + name, r["components"][name], bound("low", name), bound("high", name),
            c.components.data() + k * n);
    }
    if (!diff.empty()) {
      ++s.mismatched;
      if (reported++ < kMaxReported) ADD_FAILURE() << c.id << "\n" << c.source << "\n" << diff;
    }
  }
  return s;
}

void Print(const char* what, const Summary& s, int not_compiled) {
  std::printf(
      "[differential] %s: %d cases compared (%d values; %d torch-style; components from dict %d, "
      "traced %d; %d traced components not comparable), %d mismatched, %d within the tanh "
      "bounds, %d skipped (python raised), %d did not compile\n",
      what, s.cases, s.values, s.torch_style, s.from_dict, s.traced, s.untraced, s.mismatched,
      s.within_tanh_bounds, s.skipped, not_compiled);
  for (const auto& [reason, count] : s.skip_reasons)
    std::printf("[differential]   skipped: %s x%d\n", reason.c_str(), count);
}

bool HavePython() { return std::string(REWARDC_NUMPY_PYTHON).size() > 0; }

// Found by this test: an index over a loop variable read the checker's
// annotation (the last iteration's value) instead of the iteration being
// unrolled, so `x[i]` was x[2] in every iteration of `for i in range(3)`.
TEST(Differential, LoopIndexReadsTheIteration) {
  const tasks::TaskSpec& task = testing::Task("quadcopter/hovering");
  Compiled c = Compile("loop.py",
                       "def reward_function(copter_angvels):\n"
                       "    spin = 0.0\n"
                       "    for i in range(3):\n"
                       "        spin += copter_angvels[i] ** 2 + copter_angvels[2 - i] * 10.0 + "
                       "copter_angvels[0:i+1][i]\n"
                       "    return spin\n",
                       task);
  ASSERT_NE(c.program, nullptr) << testing::Rendered(c.front_end);
  runtime::ObsBatch obs(&c.layout, 1);
  const std::vector<double> w = {1.0, 2.0, 3.0};
  obs.SetEnv(*c.layout.Find("copter_angvels"), 0, w);
  std::vector<double> total(1);
  c.program->Evaluate(obs, total, {});
  EXPECT_EQ(total[0], (1.0 + 4.0 + 9.0) + 60.0 + 6.0);  // 14 + 10 * 6 + (1 + 2 + 3)
}

// The same mistake for loop bounds: `range(i)` in a nested loop ran over the
// last outer iteration's bound in every iteration.
TEST(Differential, NestedLoopBoundsReadTheIteration) {
  const tasks::TaskSpec& task = testing::Task("quadcopter/hovering");
  Compiled c = Compile("nested.py",
                       "def reward_function(copter_pos, target_pos):\n"
                       "    s = 0.0\n"
                       "    for i in range(3):\n"
                       "        for j in range(i):\n"
                       "            s = s + copter_pos[i] * target_pos[j]\n"
                       "        for k in range(i, 3 - i):\n"
                       "            s = s + 100.0 * copter_pos[k]\n"
                       "    return s\n",
                       task);
  ASSERT_NE(c.program, nullptr) << testing::Rendered(c.front_end);
  runtime::ObsBatch obs(&c.layout, 1);
  const std::vector<double> p = {1.0, 2.0, 3.0}, t = {5.0, 7.0, 11.0};
  obs.SetEnv(*c.layout.Find("copter_pos"), 0, p);
  obs.SetEnv(*c.layout.Find("target_pos"), 0, t);
  std::vector<double> total(1);
  c.program->Evaluate(obs, total, {});
  // i = 0: k in 0..2 -> 100 * (1 + 2 + 3); i = 1: j = 0 -> 2 * 5, k = 1 -> 100 * 2; i = 2: j = 0, 1
  // -> 3 * 5 + 3 * 7
  EXPECT_EQ(total[0], 600.0 + 10.0 + 200.0 + 15.0 + 21.0);
}

TEST(Differential, ShippedRewardsMatchPython) {
  if (!HavePython()) GTEST_SKIP() << "no python3 that can import numpy";
  std::vector<std::unique_ptr<Case>> owned;
  int not_compiled = 0;
  std::map<std::string, int> not_compiled_by_kind;  // manual | golden | corpus
  int batch_reductions = 0;
  int batch_broadcasts = 0;
  auto add = [&](std::string id, const fs::path& path, const std::string& task) {
    const std::string kind = id.substr(0, id.find(':'));
    // Each case's states follow from its own id, so they do not depend on
    // which other cases exist (the paper corpus is there or not).
    uint64_t seed = 14695981039346656037ull;  // FNV-1a of the id
    for (unsigned char ch : id) seed = (seed ^ ch) * 1099511628211ull;
    owned.push_back(
        MakeCase(std::move(id), testing::ReadFile(path), testing::Task(task), kEnvsPerCase, seed));
    if (owned.back()->compiled->program == nullptr) {
      ++not_compiled;
      ++not_compiled_by_kind[kind];
      owned.pop_back();
      return;
    }
    // W0206: a torch reduction without `dim`, whose batched meaning (over the
    // environments) differs from the per-env one by design; the compiled
    // reward keeps the per-env meaning, Python the batch's, so the two agree
    // only when the other environments happen to add nothing. W0207: a
    // per-env scalar times a per-env vector, which torch does not broadcast
    // per environment (Python raises, or with as many envs as components
    // combines along the other axis).
    for (const compiler::Diagnostic& d : owned.back()->compiled->front_end.sink.diagnostics()) {
      if (d.code == compiler::Code::W0206 || d.code == compiler::Code::W0207) {
        ++(d.code == compiler::Code::W0206 ? batch_reductions : batch_broadcasts);
        owned.pop_back();
        return;
      }
    }
  };
  // the tasks' manual rewards
  for (const std::string& id : tasks::ListTaskIds())
    add("manual:" + id, testing::Task(id).manual_reward, id);
  // golden files (the ones without errors compile)
  for (const auto& entry : fs::directory_iterator(fs::path(REWARDC_SOURCE_DIR) / "tests/golden")) {
    if (entry.path().extension() != ".py") continue;
    add("golden:" + entry.path().filename().string(), entry.path(),
        testing::GoldenTask(testing::ReadFile(entry.path())));
  }
  // the paper corpus
  for (const testing::CorpusRow& row : testing::CorpusIndex()) {
    add("corpus:" + row.file, testing::SharedDir() / "corpus/paper" / row.file, row.task);
  }
  // the external corpus (tests/wild): its correct rewards compile
  {
    const fs::path wild = fs::path(REWARDC_SOURCE_DIR) / "tests/wild";
    std::istringstream index(testing::ReadFile(wild / "INDEX.tsv"));
    std::string line;
    std::getline(index, line);
    while (std::getline(index, line)) {
      std::istringstream fields(line);
      std::string file, task;
      std::getline(fields, file, '\t');
      std::getline(fields, task, '\t');
      add("wild:" + file, wild / file, (wild / task).lexically_normal().string());
    }
  }
  std::vector<const Case*> cases;
  for (const auto& c : owned) cases.push_back(c.get());
  const std::vector<json> results = RunPython(cases);
  ASSERT_EQ(results.size(), cases.size()) << "ref.py failed";
  const Summary s = Compare(cases, results);
  Print("shipped rewards", s, not_compiled);
  for (const auto& [kind, count] : not_compiled_by_kind) {
    std::printf("[differential]   did not compile (errors expected): %s x%d\n", kind.c_str(),
                count);
  }
  std::printf("[differential]   not compared (W0206, a torch reduction over the batch): %d\n",
              batch_reductions);
  std::printf(
      "[differential]   not compared (W0207, a per-env scalar times a vector in torch): %d\n",
      batch_broadcasts);
  // every manual reward compiles and is compared
  EXPECT_EQ(not_compiled_by_kind.count("manual"), 0u);
  // the external corpus: the 19 files that check clean compile and are compared; the other
  // 15 have the errors tests/wild/README.md expects
  EXPECT_EQ(not_compiled_by_kind["wild"], 15);
  // the 9 manual rewards and the clean golden files; with the paper corpus, 25 more
  EXPECT_GE(s.cases, testing::SharedDir().empty() ? 20 : 45);
}

// Generated programs of every task, `per_task` each with the options `make`
// gives the i-th, run by the compiled program and by CPython; every program
// must compile.
void RandomProgramsMatch(const char* what, int per_task,
                         const std::function<testing::RandomProgramOptions(int)>& make,
                         uint64_t salt) {
  std::vector<std::unique_ptr<Case>> owned;
  int not_compiled = 0;
  for (const std::string& id : tasks::ListTaskIds()) {
    const tasks::TaskSpec& task = testing::Task(id);
    for (int i = 0; i < per_task; ++i) {
      const uint64_t seed = std::hash<std::string>{}(id) ^ (salt * (i + 1));
      const std::string text = testing::RandomProgram(task, seed, make(i));
      owned.push_back(
          MakeCase(fmt::format("random:{}#{}", id, i), text, task, kRandomEnvsPerCase, seed));
      if (owned.back()->compiled->program == nullptr) {
        ++not_compiled;
        if (not_compiled <= kMaxReported) {
          ADD_FAILURE() << "generated program does not compile (" << owned.back()->id << "):\n"
                        << text << "\n"
                        << testing::Rendered(owned.back()->compiled->front_end);
        }
        owned.pop_back();
      }
    }
  }
  std::vector<const Case*> cases;
  for (const auto& c : owned) cases.push_back(c.get());
  const std::vector<json> results = RunPython(cases);
  ASSERT_EQ(results.size(), cases.size()) << "ref.py failed";
  const Summary s = Compare(cases, results);
  Print(what, s, not_compiled);
  EXPECT_EQ(not_compiled, 0);
}

TEST(Differential, RandomProgramsMatchPython) {
  if (!HavePython()) GTEST_SKIP() << "no python3 that can import numpy";
  RandomProgramsMatch(
      "random programs", kRandomProgramsPerTask,
      [](int) { return testing::RandomProgramOptions{}; }, 0x9e3779b97f4a7c15ull);
}

// The generator's wider language: matrices and index lists in numpy code, and
// batched torch code (run with pyref/torch.py's numpy-backed tensors) with and
// without matrices.
TEST(Differential, RandomMatrixAndTorchProgramsMatchPython) {
  if (!HavePython()) GTEST_SKIP() << "no python3 that can import numpy";
  RandomProgramsMatch(
      "random programs with matrices / in torch style", 3 * 30,
      [](int i) {
        testing::RandomProgramOptions options;
        options.matrices = i % 3 != 1;
        options.torch = i % 3 != 0;
        return options;
      },
      0xd1b54a32d192ed03ull);
}

}  // namespace
}  // namespace rewardc::compiler::differential_test
