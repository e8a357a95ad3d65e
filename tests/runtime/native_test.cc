// The native tier against the interpreter, op by op: every OpCode, with
// varying and uniform operands, on edge values, must give the same bits
// (NaN matching NaN); plus parameters after attaching, the non-finite
// counts and policies, batch sizes, observables read in place with strides
// (both tiers), the cache and the failure paths.
#include "runtime/native.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "runtime/program.h"
#include "runtime/scalar_ops.h"

namespace rewardc::runtime {
namespace {

namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// A cache directory of this test binary's own (removed at the end).
class NativeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("rewardc-native-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static NativeOptions Options() {
    NativeOptions o;
    o.cache_dir = dir_;
    return o;
  }
  static fs::path dir_;
};
fs::path NativeTest::dir_;

bool SameValue(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::memcmp(&a, &b, sizeof a) == 0;  // -0.0 differs from 0.0
}

// Values that exercise every op's corner cases.
const std::vector<double>& EdgeValues() {
  static const std::vector<double> v = {
      0.0, -0.0, 1.0, -1.0, 2.0, -2.0, 0.5, 3.0, -3.5, 1e-300, 1e300, kInf, -kInf, kNan, 0.1, 7.25,
      -0.75, 100.0, 1e-5, 2.5, -2.5, 0.25, 1e308, -1e308, 4.0, 9.0, 0.999, 1.001, M_PI, -M_PI,
      // where floor, ceil and round are easy to get wrong
      0.49999999999999994, -0.5, 4503599627370497.0, -4503599627370495.5};
  return v;
}

// A layout of three scalar observables a, b, c, and n envs holding every
// combination (cycled) of edge values.
struct Fixture {
  ObsLayout layout;
  ObsBatch obs;
  explicit Fixture(int n) {
    layout.Add("a", 1);
    layout.Add("b", 1);
    layout.Add("c", 1);
    obs = ObsBatch(&layout, n);
    const auto& v = EdgeValues();
    const int k = static_cast<int>(v.size());
    for (int e = 0; e < n; ++e) {
      obs.Component(0, 0)[e] = v[e % k];
      obs.Component(1, 0)[e] = v[(e / k) % k];
      obs.Component(2, 0)[e] = v[(e / (k * k)) % k];
    }
  }
};

// One op over obs a, b, c, or with operand `uniform_slot` (0..2) replaced by
// a parameter; the result is the total and a component, and its negation a second component.
Program OneOp(OpCode code, int uniform_slot, double uniform_value) {
  Program p;
  p.uniform_init = {uniform_value};
  Param param;
  param.name = "w";
  param.role = "weight";
  param.value = param.original = uniform_value;
  p.params = {param};
  p.param_uniform = {0};
  p.obs_names = {"a", "b", "c"};
  p.obs_map = {{0, 0}, {1, 0}, {2, 0}};
  Operand ops[3] = {{Source::kObs, 0}, {Source::kObs, 1}, {Source::kObs, 2}};
  if (uniform_slot >= 0) ops[uniform_slot] = {Source::kUniform, 0};
  p.varying_code.push_back(Instr{code, false, 0, ops[0], ops[1], ops[2]});
  p.varying_code.push_back(Instr{OpCode::kNeg, false, 1, {Source::kRegister, 0}, {}, {}});
  p.num_registers = 2;
  p.total = Output{"total", {Source::kRegister, 0}};
  p.components = {Output{"value", {Source::kRegister, 0}},
                  Output{"negated", {Source::kRegister, 1}}};
  p.Finalize();
  return p;
}

// A program over obs a, b, c with two parameters of one role and value
// (uniforms 0 and 1); the code and outputs are the caller's.
Program TwoParams(const char* first, const char* second, const char* role, double value) {
  Program p;
  p.uniform_init = {value, value};
  for (const char* name : {first, second}) {
    Param param;
    param.name = name;
    param.role = role;
    param.value = param.original = value;
    p.params.push_back(param);
  }
  p.param_uniform = {0, 1};
  p.obs_names = {"a", "b", "c"};
  p.obs_map = {{0, 0}, {1, 0}, {2, 0}};
  return p;
}

// Totals and component values of two runs, bit for bit (at most 5 failures reported).
void ExpectSameBits(const std::vector<double>& r1, const std::vector<double>& r2,
                    const std::vector<double>& c1, const std::vector<double>& c2,
                    const std::string& what, const char* first, const char* second) {
  int bad = 0;
  for (size_t e = 0; e < r1.size() && bad < 5; ++e) {
    if (!SameValue(r1[e], r2[e])) {
      ADD_FAILURE() << what << ": env " << e << " total: " << first << " " << r1[e] << ", "
                    << second << " " << r2[e];
      ++bad;
    }
  }
  for (size_t i = 0; i < c1.size() && bad < 5; ++i) {
    if (!SameValue(c1[i], c2[i])) {
      ADD_FAILURE() << what << ": component value " << i << ": " << first << " " << c1[i] << ", "
                    << second << " " << c2[i];
      ++bad;
    }
  }
}

void ExpectSameResults(Program& interpreted, Program& native, const ObsBatch& obs,
                       const std::string& what) {
  const int n = obs.size();
  const size_t k = interpreted.components.size();
  std::vector<double> r1(n), r2(n), c1(k * n), c2(k * n);
  interpreted.Evaluate(obs, r1, c1);
  native.Evaluate(obs, r2, c2);
  ExpectSameBits(r1, r2, c1, c2, what, "interpreted", "native");
  EXPECT_EQ(interpreted.non_finite().total, native.non_finite().total) << what;
  EXPECT_EQ(interpreted.non_finite().components, native.non_finite().components) << what;
  EXPECT_EQ(interpreted.ok(), native.ok()) << what;
}

// The same program on the same values read in place from a caller's
// row-major (n x 3) array (stride 4: a padding column of NaN between rows),
// and from one stored last env first (stride -4), must give the bits and
// counts it gives on the component-major batch.
void ExpectSameOnColumns(Program& p, const ObsBatch& obs, const std::string& what) {
  const int n = obs.size();
  const size_t k = p.components.size();
  std::vector<double> want(n), want_c(k * n);
  p.Evaluate(obs, want, want_c);
  const NonFiniteStats want_stats = p.non_finite();
  constexpr ptrdiff_t kRow = 4;
  std::vector<double> rows(static_cast<size_t>(n) * kRow, kNan), reversed(rows.size(), kNan);
  for (int e = 0; e < n; ++e) {
    for (int j = 0; j < 3; ++j) {
      rows[e * kRow + j] = obs.Component(j, 0)[e];
      reversed[(n - 1 - e) * kRow + j] = obs.Component(j, 0)[e];
    }
  }
  for (const bool backwards : {false, true}) {
    std::vector<const double*> column(3);
    std::vector<ptrdiff_t> stride(3, backwards ? -kRow : kRow);
    // (no envs: no arrays to point into, and no arithmetic on a null pointer)
    for (int j = 0; j < 3 && n > 0; ++j) {
      column[j] = backwards ? reversed.data() + (n - 1) * kRow + j : rows.data() + j;
    }
    std::vector<double> got(n), got_c(k * n);
    p.Evaluate(ObsColumns{n, column, stride}, got, got_c);
    const std::string where = what + (backwards ? " (stride -4)" : " (stride 4)");
    ExpectSameBits(want, got, want_c, got_c, where, "contiguous", "in place");
    EXPECT_EQ(p.non_finite().total, want_stats.total) << where;
    EXPECT_EQ(p.non_finite().components, want_stats.components) << where;
  }
}

TEST_F(NativeTest, EveryOpGivesTheInterpretersBits) {
  // every op, all operands varying, then each operand in turn a uniform:
  // built into one library (one compiler run)
  std::vector<OpCode> codes;
  for (int c = 0; c <= static_cast<int>(OpCode::kCopy); ++c)
    codes.push_back(static_cast<OpCode>(c));
  const std::vector<double> uniforms = {2.0, 0.5, -3.0, 0.0, kNan};
  std::vector<Program> interpreted, native;
  std::vector<std::string> names;
  for (OpCode code : codes) {
    for (int slot = -1; slot < Arity(code); ++slot) {
      if (slot >= 0 && Arity(code) == 1)
        continue;  // all operands uniform: a uniform op, not a varying one
      for (double u : slot < 0 ? std::vector<double>{1.0} : uniforms) {
        interpreted.push_back(OneOp(code, slot, u));
        names.push_back(std::string(OpCodeName(code)) + " uniform@" + std::to_string(slot) + "=" +
                        std::to_string(u));
      }
    }
  }
  native = interpreted;
  std::vector<Program*> ptrs;
  for (Program& p : native) ptrs.push_back(&p);
  const NativeResult r = AttachNative(ptrs, Options());
  ASSERT_TRUE(r.ok) << r.error;
  const auto& v = EdgeValues();
  const int n = static_cast<int>(v.size() * v.size()) + 3;  // all (a, b) pairs; c cycles slowly
  Fixture f(n);
  for (size_t i = 0; i < native.size(); ++i) {
    ASSERT_TRUE(native[i].native());
    ExpectSameResults(interpreted[i], native[i], f.obs, names[i]);
  }
  // the third operand sweeps too (a second batch where c varies fastest)
  Fixture g(static_cast<int>(v.size()) * 3);
  for (int e = 0; e < g.obs.size(); ++e)
    std::swap(g.obs.Component(0, 0)[e], g.obs.Component(2, 0)[e]);
  for (size_t i = 0; i < native.size(); ++i)
    ExpectSameResults(interpreted[i], native[i], g.obs, names[i] + " (c sweep)");
  // both tiers read strided observables in place, every op
  for (size_t i = 0; i < native.size(); ++i) {
    ExpectSameOnColumns(interpreted[i], f.obs, names[i] + " interpreted");
    ExpectSameOnColumns(native[i], f.obs, names[i] + " native");
  }
}

TEST_F(NativeTest, RepeatedOpsAndTanhBlocksGiveTheSameBits) {
  // tanh(w1 * a) and tanh(w2 * a) with w1 = w2: the interpreter computes the
  // second from the first (the repeat is found once the parameters' values
  // are known, and r0 is reused, so the first result must live on in
  // another register); tanh takes one branch for blocks of values that all
  // take it. Values in blocks of 4 that are all small, all large, mixed and
  // not finite, at two offsets, against ops::Tanh per value, in both tiers,
  // then with w2 changed (no repeat).
  Program interpreted = TwoParams("w1", "w2", "weight", 3.0);
  const Operand a{Source::kObs, 0}, b{Source::kObs, 1}, w1{Source::kUniform, 0},
      w2{Source::kUniform, 1};
  auto r = [](uint32_t i) { return Operand{Source::kRegister, i}; };
  interpreted.varying_code = {
      Instr{OpCode::kMul, false, 0, w1, a, {}},      Instr{OpCode::kTanh, false, 1, r(0), {}, {}},
      Instr{OpCode::kMul, false, 2, w2, a, {}},      Instr{OpCode::kTanh, false, 0, r(2), {}, {}},
      Instr{OpCode::kSub, false, 2, r(1), r(0), {}}, Instr{OpCode::kMul, false, 3, w1, b, {}},
      Instr{OpCode::kAdd, false, 1, r(2), r(3), {}},
  };
  interpreted.num_registers = 4;
  interpreted.total = Output{"total", r(1)};
  interpreted.components = {Output{"first", r(0)}, Output{"difference", r(2)}};
  interpreted.Finalize();
  interpreted.set_non_finite_policy(NonFinitePolicy::kFail);  // NaN stays NaN
  Program native = interpreted;
  ASSERT_TRUE(AttachNative(native, Options()).ok);
  const int n = 301;
  Fixture f(n);
  for (int e = 0; e < n; ++e) {
    const int block = (e + e / 64) / 4 % 4;  // the pattern shifts by one env every 64
    double x = 0.0;
    switch (block) {
      case 0: x = 0.01 * (e % 7) - 0.03; break;  // |3 a| < 0.55: the first branch
      case 1: x = (e % 2 ? -1.0 : 1.0) * (0.2 + 0.7 * (e % 9)); break;  // the second
      case 2: x = e % 3 == 0 ? 0.05 : -0.4 * (e % 5); break;            // both
      default: {
        const double odd[] = {kNan, kInf, -kInf, -0.0, 0.0, 1e300, -1e-300, 7.0};
        x = odd[e % 8];
      }
    }
    f.obs.Component(0, 0)[e] = x;
  }
  for (const double w : {3.0, 2.5}) {
    interpreted.SetParam(1, w);
    native.SetParam(1, w);
    ExpectSameResults(interpreted, native, f.obs, "w2 = " + std::to_string(w));
    std::vector<double> rewards(n), comps(2 * n);
    interpreted.Evaluate(f.obs, rewards, comps);
    for (int e = 0; e < n; ++e) {
      const double x = f.obs.Component(0, 0)[e];
      const double t1 = ops::Tanh(3.0 * x), t2 = ops::Tanh(w * x);
      ASSERT_TRUE(SameValue(comps[e], t2)) << "env " << e << ": tanh(" << w << " * " << x << ")";
      ASSERT_TRUE(SameValue(comps[n + e], t1 - t2)) << "env " << e << ", w2 = " << w;
    }
  }
}

TEST_F(NativeTest, ParametersChangeWithoutRebuilding) {
  // a / w: w = 2 takes the multiply-by-reciprocal path, w = 3 a real division,
  // w = 2^-1074 (subnormal: no exact reciprocal) and 2^1023 (reciprocal subnormal) division again
  Program interpreted = OneOp(OpCode::kDiv, 1, 2.0);
  Program native = interpreted;
  ASSERT_TRUE(AttachNative(native, Options()).ok);
  Fixture f(200);
  for (double w :
       {2.0, 3.0, 0.125, -4.0, std::ldexp(1.0, -1074), std::ldexp(1.0, 1023), 0.0, kInf}) {
    interpreted.SetParam(0, w);
    native.SetParam(0, w);
    ExpectSameResults(interpreted, native, f.obs, "a / " + std::to_string(w));
  }
  // a ** w: w = 2 squares, others call pow
  Program ip = OneOp(OpCode::kPow, 1, 2.0);
  Program np = ip;
  ASSERT_TRUE(AttachNative(np, Options()).ok);
  for (double w : {2.0, 0.5, 3.0, -1.0}) {
    ip.SetParam(0, w);
    np.SetParam(0, w);
    ExpectSameResults(ip, np, f.obs, "a ** " + std::to_string(w));
  }
}

TEST_F(NativeTest, UniformExponentsChosenOncePerCallGiveTheInterpretersBits) {
  // a ** p + b ** q, p and q parameters: the kernel picks its loop by whether
  // every uniform exponent is 2 (then it squares, a loop that vectorises) or
  // not (then it tests each exponent per env, as one may be 2 and another
  // not); every mix, on contiguous and strided observables, with components.
  Program interpreted = TwoParams("p", "q", "exponent", 2.0);
  interpreted.varying_code = {
      Instr{OpCode::kPow, false, 0, {Source::kObs, 0}, {Source::kUniform, 0}, {}},
      Instr{OpCode::kPow, false, 1, {Source::kObs, 1}, {Source::kUniform, 1}, {}},
      Instr{OpCode::kAdd, false, 2, {Source::kRegister, 0}, {Source::kRegister, 1}, {}}};
  interpreted.num_registers = 3;
  interpreted.total = Output{"total", {Source::kRegister, 2}};
  interpreted.components = {Output{"first", {Source::kRegister, 0}},
                            Output{"second", {Source::kRegister, 1}}};
  interpreted.Finalize();
  Program native = interpreted;
  ASSERT_TRUE(AttachNative(native, Options()).ok);
  EXPECT_NE(NativeSource(native).find("kSquares ?"), std::string::npos);
  Fixture f(static_cast<int>(EdgeValues().size() * EdgeValues().size()));
  for (double p : {2.0, 3.0, 0.5, -2.0, kNan}) {
    for (double q : {2.0, -1.0, kInf}) {
      interpreted.SetParam(0, p);
      native.SetParam(0, p);
      interpreted.SetParam(1, q);
      native.SetParam(1, q);
      const std::string what = "a ** " + std::to_string(p) + " + b ** " + std::to_string(q);
      ExpectSameResults(interpreted, native, f.obs, what);
      ExpectSameOnColumns(native, f.obs, what + " native");
      std::vector<double> r1(f.obs.size()), r2(f.obs.size());
      interpreted.Evaluate(f.obs, r1, {});
      native.Evaluate(f.obs, r2, {});
      ExpectSameBits(r1, r2, {}, {}, what + ", no components", "interpreted", "native");
    }
  }
}

TEST_F(NativeTest, ExactReciprocalIsExactlyWhenMultiplyingIsTheSame) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-1e6, 1e6);
  for (int k = -1074; k <= 1023; k += 7) {
    const double b = std::ldexp(1.0, k);
    const bool claim = ops::ExactReciprocal(b);
    EXPECT_EQ(claim, std::isnormal(b) && std::isnormal(1.0 / b)) << "2^" << k;
    if (!claim) continue;
    for (int i = 0; i < 50; ++i) {
      const double x = unit(rng) * std::ldexp(1.0, static_cast<int>(rng() % 600) - 300);
      EXPECT_TRUE(SameValue(x / b, x * (1.0 / b))) << x << " / 2^" << k;
    }
  }
  EXPECT_FALSE(ops::ExactReciprocal(3.0));
  EXPECT_FALSE(ops::ExactReciprocal(0.0));
  EXPECT_FALSE(ops::ExactReciprocal(kInf));
  EXPECT_FALSE(ops::ExactReciprocal(kNan));
  EXPECT_TRUE(ops::ExactReciprocal(-0.5));
}

TEST_F(NativeTest, NonFiniteValuesAreCountedAndReplacedAsInterpreted) {
  // a + b, over edge values with inf and NaN: the same counts per output and
  // the same replaced values under both policies
  for (NonFinitePolicy policy : {NonFinitePolicy::kReplaceWithZero, NonFinitePolicy::kFail}) {
    Program interpreted = OneOp(OpCode::kAdd, -1, 1.0);
    Program native = interpreted;
    ASSERT_TRUE(AttachNative(native, Options()).ok);
    interpreted.set_non_finite_policy(policy);
    native.set_non_finite_policy(policy);
    Fixture f(900);
    ExpectSameResults(interpreted, native, f.obs, "a + b");
    EXPECT_GT(native.non_finite().total, 0);
    EXPECT_EQ(native.ok(), policy != NonFinitePolicy::kFail);
  }
}

TEST_F(NativeTest, EveryBatchSizeAndNoComponents) {
  Program interpreted = OneOp(OpCode::kMulAdd, 1, 0.5);
  Program native = interpreted;
  ASSERT_TRUE(AttachNative(native, Options()).ok);
  for (int n : {0, 1, 2, 3, 127, 128, 129, 1000}) {
    Fixture f(n);
    ExpectSameResults(interpreted, native, f.obs, "n = " + std::to_string(n));
    std::vector<double> r1(n), r2(n);
    interpreted.Evaluate(f.obs, r1, {});
    native.Evaluate(f.obs, r2, {});
    for (int e = 0; e < n; ++e) EXPECT_TRUE(SameValue(r1[e], r2[e])) << "no components, env " << e;
    ExpectSameOnColumns(interpreted, f.obs, "interpreted, n = " + std::to_string(n));
    ExpectSameOnColumns(native, f.obs, "native, n = " + std::to_string(n));
  }
}

TEST_F(NativeTest, ASecondBuildComesFromTheCache) {
  Program p = OneOp(OpCode::kHypot, -1, 1.0);
  const NativeResult first = AttachNative(p, Options());
  ASSERT_TRUE(first.ok) << first.error;
  Program q = OneOp(OpCode::kHypot, -1, 1.0);
  const NativeResult second = AttachNative(q, Options());
  ASSERT_TRUE(second.ok) << second.error;
  EXPECT_TRUE(second.cached);
  EXPECT_EQ(first.library, second.library);
  // a different program is a different library
  Program r = OneOp(OpCode::kArctan2, -1, 1.0);
  const NativeResult third = AttachNative(r, Options());
  ASSERT_TRUE(third.ok) << third.error;
  EXPECT_NE(third.library, first.library);
  // copies share the loaded library; detaching one leaves the other native
  Program copy = q;
  q.DetachNative();
  EXPECT_FALSE(q.native());
  EXPECT_TRUE(copy.native());
  Fixture f(50);
  ExpectSameResults(q, copy, f.obs, "copy after detach");
}

TEST_F(NativeTest, FailuresLeaveTheProgramInterpretedWithAReason) {
  Fixture f(40);
  {
    Program p = OneOp(OpCode::kAdd, -1, 1.0);
    NativeOptions o = Options();
    o.compiler = "/nonexistent/c++";
    const NativeResult r = AttachNative(p, o);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("cannot run the C++ compiler"), std::string::npos) << r.error;
    EXPECT_FALSE(p.native());
    Program q = OneOp(OpCode::kAdd, -1, 1.0);
    ExpectSameResults(q, p, f.obs, "after a failed build");
  }
  {
    Program p = OneOp(OpCode::kAdd, -1, 1.0);
    NativeOptions o = Options();
    o.flags = {"-fPIC", "-shared", "-DOOPS=(", "-include", "/nonexistent/header.h"};
    const NativeResult r = AttachNative(p, o);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("failed (exit"), std::string::npos) << r.error;
    EXPECT_FALSE(p.native());
    // the source is kept for a bug report, in a private build folder of its own
    const size_t on = r.error.find(" on "), kept = r.error.find(" (kept");
    ASSERT_NE(kept, std::string::npos) << r.error;
    const fs::path source = r.error.substr(on + 4, kept - on - 4);
    EXPECT_TRUE(fs::exists(source)) << source;
    EXPECT_EQ(fs::status(source.parent_path()).permissions() & fs::perms::all,
              fs::perms::owner_all);
    fs::remove_all(source.parent_path());
  }
  {
    Program p = OneOp(OpCode::kAdd, -1, 1.0);
    NativeOptions o = Options();
    o.max_ops = 1;
    const NativeResult r = AttachNative(p, o);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("limit"), std::string::npos) << r.error;
  }
  {
    Program p = OneOp(OpCode::kAdd, -1, 1.0);
    NativeOptions o = Options();
    o.cache_dir = "/proc/rewardc-cannot-write-here";
    const NativeResult r = AttachNative(p, o);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("cache directory"), std::string::npos) << r.error;
  }
  {
    // a cache others may write to is refused: its libraries would be loaded here
    const fs::path open_dir = dir_ / "open";
    fs::create_directories(open_dir);
    fs::permissions(open_dir, fs::perms::all);
    Program p = OneOp(OpCode::kAdd, -1, 1.0);
    NativeOptions o = Options();
    o.cache_dir = open_dir;
    const NativeResult r = AttachNative(p, o);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("writable by no one else"), std::string::npos) << r.error;
    EXPECT_FALSE(p.native());
  }
}

// The files of one cache entry: <key>.so, <key>.sha256, <key>.cc.
struct Entry {
  fs::path so, sum, cc;
};
Entry EntryOf(const NativeResult& r) {
  const fs::path so = r.library;
  fs::path base = so;
  base.replace_extension();
  return {so, fs::path(base.string() + ".sha256"), fs::path(base.string() + ".cc")};
}

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void WriteBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

// A kernel is taken from the cache only when its files are this user's,
// closed to others, and agree with each other: anything else is said and
// the kernel built again (and the program gets the right results).
TEST_F(NativeTest, ACachedKernelIsVerifiedBeforeItIsLoaded) {
  Fixture f(64);
  Program reference = OneOp(OpCode::kHypot, -1, 1.0);
  Program p = OneOp(OpCode::kHypot, -1, 1.0);
  const NativeResult first = AttachNative(p, Options());
  ASSERT_TRUE(first.ok) << first.error;
  const Entry e = EntryOf(first);
  for (const fs::path& file : {e.so, e.sum, e.cc}) {
    ASSERT_TRUE(fs::exists(file)) << file;
    EXPECT_EQ(fs::status(file).permissions() & fs::perms::all,
              fs::perms::owner_read | fs::perms::owner_write)
        << file;
  }
  // another program's library, for swapping in
  Program other = OneOp(OpCode::kArctan2, -1, 1.0);
  const NativeResult other_built = AttachNative(other, Options());
  ASSERT_TRUE(other_built.ok) << other_built.error;
  const Entry o = EntryOf(other_built);

  const auto expect_rebuilt = [&](const std::string& why, const std::string& what) {
    Program q = OneOp(OpCode::kHypot, -1, 1.0);
    const NativeResult r = AttachNative(q, Options());
    ASSERT_TRUE(r.ok) << what << ": " << r.error;
    EXPECT_FALSE(r.cached) << what;
    EXPECT_NE(r.warning.find(why), std::string::npos) << what << ": " << r.warning;
    ExpectSameResults(reference, q, f.obs, what);
    // rebuilt: the next attach finds a good entry again
    Program again = OneOp(OpCode::kHypot, -1, 1.0);
    const NativeResult next = AttachNative(again, Options());
    EXPECT_TRUE(next.cached) << what << ": " << next.warning;
    EXPECT_EQ(next.warning, "") << what;
  };
  std::string bytes = ReadBytes(e.so);
  bytes[bytes.size() / 2] ^= 0x5a;
  WriteBytes(e.so, bytes);
  expect_rebuilt("does not match its checksum", "a changed byte");
  fs::copy_file(o.so, e.so, fs::copy_options::overwrite_existing);
  expect_rebuilt("does not match its checksum", "another kernel's library");
  fs::copy_file(o.so, e.so, fs::copy_options::overwrite_existing);
  fs::copy_file(o.sum, e.sum, fs::copy_options::overwrite_existing);
  expect_rebuilt("does not match its checksum", "another kernel's library and checksum");
  WriteBytes(e.cc, ReadBytes(e.cc) + "// edited\n");
  expect_rebuilt("its source differs", "an edited source");
  fs::permissions(e.so, fs::perms::others_write, fs::perm_options::add);
  expect_rebuilt("writable by others", "a library others may write");
  fs::remove(e.so);
  fs::create_symlink(o.so, e.so);
  expect_rebuilt("cannot open", "a symbolic link");
  fs::remove(e.sum);
  expect_rebuilt("missing", "no checksum");
  if (::geteuid() == 0) {  // root can give a file away: a file of another user is not taken
    ASSERT_EQ(::chown(e.so.c_str(), 65534, 65534), 0);
    expect_rebuilt("belongs to another user", "another user's library");
  }
}

// The cache folder, and every folder above it, must be closed to others
// (a sticky folder such as /tmp is fine above it).
TEST_F(NativeTest, ACacheOthersCouldChangeIsRefused) {
  const fs::path open_parent = dir_ / "open-parent";
  fs::create_directories(open_parent);
  fs::permissions(open_parent, fs::perms::all);
  Program p = OneOp(OpCode::kAdd, -1, 1.0);
  NativeOptions o = Options();
  o.cache_dir = open_parent / "cache";
  NativeResult r = AttachNative(p, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("on the way to the cache directory"), std::string::npos) << r.error;
  EXPECT_FALSE(p.native());
  // sticky, as /tmp: others may add entries but not replace ours
  fs::permissions(open_parent, fs::perms::all | fs::perms::sticky_bit);
  r = AttachNative(p, o);
  EXPECT_TRUE(r.ok) << r.error;
  // a new cache folder is created closed (0700)
  EXPECT_EQ(fs::status(o.cache_dir).permissions() & fs::perms::all, fs::perms::owner_all);
}

// What runs is the bytes that were verified, loaded from memory: the cache's
// file can change afterwards. Kernels loaded and unloaded in turn never get
// each other's code (a loaded library is found again by its path, so the
// memfd's path must not be reused while one is loaded).
TEST_F(NativeTest, LoadedKernelsAreTheVerifiedBytes) {
  Fixture f(64);
  Program reference_add = OneOp(OpCode::kAdd, -1, 1.0);
  Program reference_mul = OneOp(OpCode::kMul, -1, 1.0);
  Program p = OneOp(OpCode::kAdd, -1, 1.0);
  const NativeResult r = AttachNative(p, Options());
  ASSERT_TRUE(r.ok) << r.error;
  WriteBytes(r.library, "not a library");
  ExpectSameResults(reference_add, p, f.obs, "after the cache's file changed");
  p.DetachNative();
  for (int i = 0; i < 20; ++i) {
    Program add = OneOp(OpCode::kAdd, -1, 1.0);
    Program mul = OneOp(OpCode::kMul, -1, 1.0);
    ASSERT_TRUE(AttachNative(i % 2 == 0 ? add : mul, Options()).ok);
    ASSERT_TRUE(AttachNative(i % 2 == 0 ? mul : add, Options()).ok);
    ExpectSameResults(reference_add, add, f.obs, "add, round " + std::to_string(i));
    ExpectSameResults(reference_mul, mul, f.obs, "mul, round " + std::to_string(i));
  }
}

// Names are the host's: the same program under other names, or carrying
// C++ in its names, has the same source, and none of the names is in it.
TEST_F(NativeTest, TheSourceHoldsNoNames) {
  Program p = OneOp(OpCode::kMul, 1, 2.0);
  Program q = p;
  const std::string code = "x\n static int pwn = ::system(\"touch /tmp/pwned\"); (void)pwn;\n";
  q.total.name = code;
  for (Output& c : q.components) c.name = code;
  for (Param& param : q.params) param.name = param.role = code;
  for (std::string& n : q.obs_names) n = code;
  for (Instr& in : q.varying_code) in.begin = 17, in.end = 99;
  EXPECT_EQ(NativeSource(p), NativeSource(q));
  EXPECT_EQ(NativeSource(q).find("system"), std::string::npos);
}

TEST_F(NativeTest, TheSourceIsSelfContainedAndNamesItsOps) {
  Program p = OneOp(OpCode::kFloorDiv, -1, 1.0);
  const std::string src = NativeSource(p);
  EXPECT_NE(src.find("rewardc_kernel_0"), std::string::npos);
  EXPECT_NE(src.find("ops::FloorDiv"), std::string::npos);
  EXPECT_NE(src.find("// floordiv"), std::string::npos);
  EXPECT_EQ(src.find("#include \"runtime"), std::string::npos) << "must not need the source tree";
}

}  // namespace
}  // namespace rewardc::runtime
