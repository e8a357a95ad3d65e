#include "runtime/program.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "runtime/scalar_ops.h"

namespace rewardc::runtime {
namespace {

// An operand resolved for one chunk: a pointer (varying) or a value (uniform).
struct Arg {
  const double* p;
  double s;
  bool scalar;
};

// d = f(a, b) over m envs, with either operand possibly a scalar.
template <class F>
inline void Binary(double* __restrict d, Arg a, Arg b, int m, F f) {
  if (a.scalar) {
    const double x = a.s;
    const double* __restrict y = b.p;
    for (int i = 0; i < m; ++i) d[i] = f(x, y[i]);
  } else if (b.scalar) {
    const double* __restrict x = a.p;
    const double y = b.s;
    for (int i = 0; i < m; ++i) d[i] = f(x[i], y);
  } else {
    const double* __restrict x = a.p;
    const double* __restrict y = b.p;
    for (int i = 0; i < m; ++i) d[i] = f(x[i], y[i]);
  }
}

template <class F>
inline void Unary(double* __restrict d, Arg a, int m, F f) {
  const double* __restrict x = a.p;
  for (int i = 0; i < m; ++i) d[i] = f(x[i]);
}

// Ternary ops: operands may each be scalar; strides of 0 or 1.
template <class F>
inline void Ternary(double* __restrict d, Arg a, Arg b, Arg c, int m, F f) {
  const double* pa = a.scalar ? &a.s : a.p;
  const double* pb = b.scalar ? &b.s : b.p;
  const double* pc = c.scalar ? &c.s : c.p;
  const int sa = a.scalar ? 0 : 1, sb = b.scalar ? 0 : 1, sc = c.scalar ? 0 : 1;
  if (sa && sb && sc) {
    for (int i = 0; i < m; ++i) d[i] = f(pa[i], pb[i], pc[i]);
  } else {
    for (int i = 0; i < m; ++i) d[i] = f(pa[i * sa], pb[i * sb], pc[i * sc]);
  }
}

// d = tanh(x) over m envs, in a function of its own: inside Interpret, which
// is large, GCC does not inline ops::Tanh (its growth limit is reached) and
// the loop would call it per value instead of vectorising.
// ops::Tanh computes both of its branches for every value and keeps one (a
// loop of it vectorises); a block of kTanhBlock values that all take the
// same branch computes only that one, with the same bits.
constexpr int kTanhBlock = 4;
[[gnu::noinline]] void TanhLoop(double* __restrict d, const double* __restrict x, int m) {
  int i = 0;
  for (; i + kTanhBlock <= m; i += kTanhBlock) {
    const double* __restrict xb = x + i;
    double* __restrict db = d + i;
    uint64_t any = 0, all = ~uint64_t{0};
    for (int j = 0; j < kTanhBlock; ++j) {
      const uint64_t small = ops::TanhSmallMask(__builtin_bit_cast(uint64_t, std::fabs(xb[j])));
      any |= small;
      all &= small;
    }
    if (any == 0) {
      for (int j = 0; j < kTanhBlock; ++j)
        db[j] = std::copysign(ops::TanhLarge(std::fabs(xb[j])), xb[j]);
    } else if (all != 0) {
      for (int j = 0; j < kTanhBlock; ++j)
        db[j] = std::copysign(ops::TanhSmall(std::fabs(xb[j])), xb[j]);
    } else {
      for (int j = 0; j < kTanhBlock; ++j) db[j] = ops::Tanh(xb[j]);
    }
  }
  for (; i < m; ++i) d[i] = ops::Tanh(x[i]);
}

// Rows of a strided array into K runs: to[j * kChunk + i] = from[i * stride + j]
// for the m rows of a chunk (exact copies). Rows of exactly K values (a
// C-contiguous (n x K) array) take a loop with the stride known, which the
// compiler vectorises with shuffles.
template <int K>
inline void Deinterleave(const double* __restrict from, ptrdiff_t stride, int m,
                         double* __restrict to) {
  if (stride == K) {
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < K; ++j) to[j * Program::kChunk + i] = from[i * K + j];
    }
    return;
  }
  for (int i = 0; i < m; ++i) {
    const double* row = from + i * stride;
    for (int j = 0; j < K; ++j) to[j * Program::kChunk + i] = row[j];
  }
}

// The same for the row lengths of the tasks' observables (3: a position or
// velocity, 4: a quaternion, 7: a pose) with the stride known, so that the
// loads are at fixed offsets: K components of rows of S values.
template <int K, int S>
inline void DeinterleaveRows(const double* __restrict from, int m, double* __restrict to) {
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < K; ++j) to[j * Program::kChunk + i] = from[i * S + j];
  }
}

template <int K>
inline void DeinterleaveStrided(const double* __restrict from, ptrdiff_t stride, int m,
                                double* __restrict to) {
  switch (stride) {
    case 3:
      if constexpr (K < 3) return DeinterleaveRows<K, 3>(from, m, to);
      break;
    case 4:
      if constexpr (K < 4) return DeinterleaveRows<K, 4>(from, m, to);
      break;
    case 7:
      if constexpr (K < 7) return DeinterleaveRows<K, 7>(from, m, to);
      break;
    default: break;
  }
  Deinterleave<K>(from, stride, m, to);
}

inline void DeinterleaveAny(const double* __restrict from, ptrdiff_t stride, uint32_t count, int m,
                            double* __restrict to) {
  for (int i = 0; i < m; ++i) {
    const double* row = from + i * stride;
    for (uint32_t j = 0; j < count; ++j) to[j * Program::kChunk + i] = row[j];
  }
}

}  // namespace

const char* OpCodeName(OpCode code) {
  switch (code) {
    case OpCode::kAdd: return "add";
    case OpCode::kSub: return "sub";
    case OpCode::kMul: return "mul";
    case OpCode::kDiv: return "div";
    case OpCode::kFloorDiv: return "floordiv";
    case OpCode::kMod: return "mod";
    case OpCode::kPow: return "pow";
    case OpCode::kMinimum: return "minimum";
    case OpCode::kMaximum: return "maximum";
    case OpCode::kPyMin: return "pymin";
    case OpCode::kPyMax: return "pymax";
    case OpCode::kArctan2: return "arctan2";
    case OpCode::kHypot: return "hypot";
    case OpCode::kCopysign: return "copysign";
    case OpCode::kFmod: return "fmod";
    case OpCode::kLt: return "lt";
    case OpCode::kLe: return "le";
    case OpCode::kGt: return "gt";
    case OpCode::kGe: return "ge";
    case OpCode::kEq: return "eq";
    case OpCode::kNe: return "ne";
    case OpCode::kAnd: return "and";
    case OpCode::kOr: return "or";
    case OpCode::kXor: return "xor";
    case OpCode::kNeg: return "neg";
    case OpCode::kAbs: return "abs";
    case OpCode::kExp: return "exp";
    case OpCode::kLog: return "log";
    case OpCode::kLog2: return "log2";
    case OpCode::kLog10: return "log10";
    case OpCode::kLog1p: return "log1p";
    case OpCode::kExpm1: return "expm1";
    case OpCode::kSqrt: return "sqrt";
    case OpCode::kSquare: return "square";
    case OpCode::kTanh: return "tanh";
    case OpCode::kSinh: return "sinh";
    case OpCode::kCosh: return "cosh";
    case OpCode::kSin: return "sin";
    case OpCode::kCos: return "cos";
    case OpCode::kTan: return "tan";
    case OpCode::kArcsin: return "arcsin";
    case OpCode::kArccos: return "arccos";
    case OpCode::kArctan: return "arctan";
    case OpCode::kSign: return "sign";
    case OpCode::kFloor: return "floor";
    case OpCode::kCeil: return "ceil";
    case OpCode::kRound: return "round";
    case OpCode::kSigmoid: return "sigmoid";
    case OpCode::kRelu: return "relu";
    case OpCode::kReciprocal: return "reciprocal";
    case OpCode::kDeg2Rad: return "deg2rad";
    case OpCode::kRad2Deg: return "rad2deg";
    case OpCode::kIsNan: return "isnan";
    case OpCode::kIsInf: return "isinf";
    case OpCode::kIsFinite: return "isfinite";
    case OpCode::kNot: return "not";
    case OpCode::kTruth: return "truth";
    case OpCode::kSelect: return "select";
    case OpCode::kMulAdd: return "muladd";
    case OpCode::kMulSub: return "mulsub";
    case OpCode::kSubMul: return "submul";
    case OpCode::kClip: return "clip";
    case OpCode::kCopy: return "copy";
  }
  return "?";
}

int Arity(OpCode code) {
  if (code == OpCode::kSelect || code == OpCode::kClip || code == OpCode::kMulAdd ||
      code == OpCode::kMulSub || code == OpCode::kSubMul) {
    return 3;
  }
  if (code >= OpCode::kNeg && code <= OpCode::kTruth) return 1;
  if (code == OpCode::kCopy) return 1;
  return 2;
}

double ApplyScalar(OpCode code, double a, double b, double c) {
  using namespace ops;
  switch (code) {
    case OpCode::kAdd: return a + b;
    case OpCode::kSub: return a - b;
    case OpCode::kMul: return a * b;
    case OpCode::kDiv: return Div(a, b);
    case OpCode::kFloorDiv: return FloorDiv(a, b);
    case OpCode::kMod: return Mod(a, b);
    case OpCode::kPow: return Pow(a, b);
    case OpCode::kMinimum: return Minimum(a, b);
    case OpCode::kMaximum: return Maximum(a, b);
    case OpCode::kPyMin: return PyMin(a, b);
    case OpCode::kPyMax: return PyMax(a, b);
    case OpCode::kArctan2: return std::atan2(a, b);
    case OpCode::kHypot: return std::hypot(a, b);
    case OpCode::kCopysign: return std::copysign(a, b);
    case OpCode::kFmod: return std::fmod(a, b);
    case OpCode::kLt: return a < b;
    case OpCode::kLe: return a <= b;
    case OpCode::kGt: return a > b;
    case OpCode::kGe: return a >= b;
    case OpCode::kEq: return a == b;
    case OpCode::kNe: return a != b;
    case OpCode::kAnd: return (a != 0) && (b != 0);
    case OpCode::kOr: return (a != 0) || (b != 0);
    case OpCode::kXor: return (a != 0) != (b != 0);
    case OpCode::kNeg: return -a;
    case OpCode::kAbs: return std::fabs(a);
    case OpCode::kExp: return std::exp(a);
    case OpCode::kLog: return std::log(a);
    case OpCode::kLog2: return std::log2(a);
    case OpCode::kLog10: return std::log10(a);
    case OpCode::kLog1p: return std::log1p(a);
    case OpCode::kExpm1: return std::expm1(a);
    case OpCode::kSqrt: return std::sqrt(a);
    case OpCode::kSquare: return a * a;
    case OpCode::kTanh: return ops::Tanh(a);
    case OpCode::kSinh: return std::sinh(a);
    case OpCode::kCosh: return std::cosh(a);
    case OpCode::kSin: return std::sin(a);
    case OpCode::kCos: return std::cos(a);
    case OpCode::kTan: return std::tan(a);
    case OpCode::kArcsin: return std::asin(a);
    case OpCode::kArccos: return std::acos(a);
    case OpCode::kArctan: return std::atan(a);
    case OpCode::kSign: return Sign(a);
    case OpCode::kFloor: return std::floor(a);
    case OpCode::kCeil: return std::ceil(a);
    case OpCode::kRound: return Round(a);
    case OpCode::kSigmoid: return Sigmoid(a);
    case OpCode::kRelu: return Relu(a);
    case OpCode::kReciprocal: return 1.0 / a;
    case OpCode::kDeg2Rad: return a * (M_PI / 180.0);
    case OpCode::kRad2Deg: return a * (180.0 / M_PI);
    case OpCode::kIsNan: return std::isnan(a);
    case OpCode::kIsInf: return std::isinf(a);
    case OpCode::kIsFinite: return std::isfinite(a);
    case OpCode::kNot: return a == 0;
    case OpCode::kTruth: return Truth(a);
    case OpCode::kSelect: return a != 0 ? b : c;
    case OpCode::kMulAdd: {
      const double p = a * b;
      return p + c;
    }
    case OpCode::kMulSub: {
      const double p = a * b;
      return p - c;
    }
    case OpCode::kSubMul: {
      const double p = b * c;
      return a - p;
    }
    case OpCode::kClip: return Clip(a, b, c);
    case OpCode::kCopy: return a;
  }
  return kNan;
}

void Program::Finalize() {
#ifndef NDEBUG
  for (const Instr& in : varying_code) {
    const int k = Arity(in.code);
    const bool any_varying = in.a.source != Source::kUniform ||
                             (k >= 2 && in.b.source != Source::kUniform) ||
                             (k >= 3 && in.c.source != Source::kUniform);
    assert(any_varying &&
           "a varying op reads at least one varying operand (else it belongs in uniform_code)");
  }
#endif
  component_names_.clear();
  for (const Output& c : components) component_names_.push_back(c.name);
  std::vector<bool> read;
  auto note = [&](const Operand& o) {
    if (o.source != Source::kObs) return;
    if (read.size() <= o.index) read.resize(o.index + 1, false);
    read[o.index] = true;
  };
  for (const Instr& in : varying_code) {
    const int k = Arity(in.code);
    note(in.a);
    if (k >= 2) note(in.b);
    if (k >= 3) note(in.c);
  }
  note(total.value);
  for (const Output& c : components) note(c.value);
  obs_read_.clear();
  for (uint32_t c = 0; c < read.size(); ++c)
    if (read[c]) obs_read_.push_back(c);
  obs_width_ = static_cast<uint32_t>(read.size());
  batch_column_.assign(obs_width_, nullptr);
  batch_stride_.assign(obs_width_, 1);
  chunk_obs_.assign(obs_width_, nullptr);
  gathered_.assign(obs_read_.size() * kChunk, 0.0);
  uniforms_ = uniform_init;
  regs_.assign(static_cast<size_t>(num_registers) * kChunk, 0.0);
  stats_ = NonFiniteStats{};
  stats_.components.assign(components.size(), 0);
  uniforms_dirty_ = true;
  exec_dirty_ = true;
}

void Program::SetParam(int index, double value) {
  params[index].value = value;
  uniforms_dirty_ = true;
}

int Program::FindParam(const std::string& name) const {
  for (size_t i = 0; i < params.size(); ++i) {
    if (params[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

void Program::ResetParams() {
  for (Param& p : params) p.value = p.original;
  uniforms_dirty_ = true;
}

void Program::RunUniforms() {
  uniforms_ = uniform_init;
  for (size_t i = 0; i < params.size(); ++i) uniforms_[param_uniform[i]] = params[i].value;
  auto val = [&](const Operand& o) { return uniforms_[o.index]; };
  for (const Instr& in : uniform_code)
    uniforms_[in.dst] = ApplyScalar(in.code, val(in.a), val(in.b), val(in.c));
  uniforms_dirty_ = false;
  exec_dirty_ = true;
}

// An op of varying_code that computes what an earlier one computed (the same
// op on the same observables, the same earlier values and uniforms of the
// same bits) gives the same bits, so the interpreter reads the earlier
// result instead: two literals of one value are two parameters, so
// `np.tanh(3.0 * d)` written twice is two ops until the values are known.
// The values are numbered as they are computed, the repeats dropped, and
// registers allocated again (a value kept for a later reader lives longer).
// A destination never shares a register with an operand (the batched ops
// take __restrict pointers).
void Program::BuildExec() {
  using Key = std::array<uint64_t, 7>;
  std::map<Key, uint32_t> known;
  std::vector<uint32_t> reg_value(num_registers, 0);
  std::vector<Instr> values;  // one per value; register operands and dst are value numbers
  values.reserve(varying_code.size());
  auto to_value = [&](Operand o) {
    if (o.source == Source::kRegister) o.index = reg_value[o.index];
    return o;
  };
  auto key_of = [&](const Operand& o, uint64_t* tag, uint64_t* id) {
    *tag = static_cast<uint64_t>(o.source) + 1;
    *id = o.source == Source::kUniform ? __builtin_bit_cast(uint64_t, uniforms_[o.index]) : o.index;
  };
  for (const Instr& in : varying_code) {
    Instr v = in;
    const int k = Arity(in.code);
    v.a = to_value(in.a);
    if (k >= 2) v.b = to_value(in.b);
    if (k >= 3) v.c = to_value(in.c);
    Key key{static_cast<uint64_t>(in.code), 0, 0, 0, 0, 0, 0};
    key_of(v.a, &key[1], &key[2]);
    if (k >= 2) key_of(v.b, &key[3], &key[4]);
    if (k >= 3) key_of(v.c, &key[5], &key[6]);
    const auto [it, added] = known.emplace(key, static_cast<uint32_t>(values.size()));
    if (added) {
      v.dst = it->second;
      values.push_back(v);
    }
    reg_value[in.dst] = it->second;
  }
  exec_total_ = to_value(total.value);
  exec_components_.clear();
  for (const Output& c : components) exec_components_.push_back(to_value(c.value));
  // the last op reading each value (values.size(): an output)
  const uint32_t end = static_cast<uint32_t>(values.size());
  std::vector<uint32_t> last(values.size(), 0);
  std::vector<bool> read(values.size(), false);
  auto note = [&](const Operand& o, uint32_t at) {
    if (o.source != Source::kRegister) return;
    last[o.index] = std::max(last[o.index], at);
    read[o.index] = true;
  };
  for (uint32_t i = 0; i < values.size(); ++i) {
    const int k = Arity(values[i].code);
    note(values[i].a, i);
    if (k >= 2) note(values[i].b, i);
    if (k >= 3) note(values[i].c, i);
  }
  note(exec_total_, end);
  for (const Operand& o : exec_components_) note(o, end);
  std::vector<uint32_t> reg_of(values.size(), 0), free_regs;
  exec_registers_ = 0;
  auto reg = [&](Operand o) {
    if (o.source == Source::kRegister) o.index = reg_of[o.index];
    return o;
  };
  exec_code_.clear();
  for (uint32_t i = 0; i < values.size(); ++i) {
    Instr in = values[i];
    const int k = Arity(in.code);
    in.a = reg(in.a);
    if (k >= 2) in.b = reg(in.b);
    if (k >= 3) in.c = reg(in.c);
    if (free_regs.empty()) free_regs.push_back(exec_registers_++);
    reg_of[i] = free_regs.back();
    free_regs.pop_back();
    in.dst = reg_of[i];
    exec_code_.push_back(in);
    // operands read for the last time here, and a value nothing reads, free their registers
    const Operand ops[3] = {values[i].a, values[i].b, values[i].c};
    for (int j = 0; j < k; ++j) {
      const Operand& o = ops[j];
      if (o.source != Source::kRegister || last[o.index] != i) continue;
      if (std::find(free_regs.begin(), free_regs.end(), reg_of[o.index]) == free_regs.end())
        free_regs.push_back(reg_of[o.index]);
    }
    if (!read[i]) free_regs.push_back(reg_of[i]);
  }
  exec_total_ = reg(exec_total_);
  for (Operand& o : exec_components_) o = reg(o);
  exec_dirty_ = false;
}

void Program::AttachNativeKernel(NativeKernel kernel, std::shared_ptr<void> keep_alive) {
  native_kernel_ = kernel;
  native_keep_alive_ = std::move(keep_alive);
}

void Program::DetachNative() {
  native_kernel_ = nullptr;
  native_keep_alive_.reset();
}

void Program::Evaluate(const ObsBatch& obs, std::span<double> rewards, std::span<double> comps) {
  const int n = obs.size();
  assert(obs.data().size() >= static_cast<size_t>(obs_width_) * n &&
         "the batch holds every component the program reads");
  for (uint32_t c : obs_read_) batch_column_[c] = obs.data().data() + static_cast<size_t>(c) * n;
  Evaluate(ObsColumns{n, batch_column_, batch_stride_}, rewards, comps);
}

void Program::Evaluate(const ObsColumns& obs, std::span<double> rewards, std::span<double> comps) {
  [[maybe_unused]] const int n = obs.n;
  assert(obs.column.size() >= obs_width_ && obs.stride.size() >= obs_width_ &&
         "a column for every component the program reads");
  assert(static_cast<int>(rewards.size()) >= n && "one reward per env");
  assert((comps.empty() || comps.size() >= components.size() * static_cast<size_t>(n)) &&
         "components: (num_components x n) or empty");
  if (uniforms_dirty_) RunUniforms();
  stats_.total = 0;
  std::fill(stats_.components.begin(), stats_.components.end(), 0);
  ok_ = true;
  if (native_kernel_ != nullptr) {
    RunNative(obs, rewards, comps);
  } else {
    Interpret(obs, rewards, comps);
  }
  stats_.cumulative += stats_.total;
  if (stats_.total > 0 && policy_ == NonFinitePolicy::kFail) ok_ = false;
}

void Program::FinishOutput(double* dst, int m, int64_t* count) const {
  int64_t bad = 0;
  for (int i = 0; i < m; ++i) {
    if (std::isfinite(dst[i])) continue;
    ++bad;
    if (policy_ == NonFinitePolicy::kReplaceWithZero) dst[i] = 0.0;
  }
  *count += bad;
}

void Program::RunNative(const ObsColumns& obs, std::span<double> rewards, std::span<double> comps) {
  const int n = obs.n;
  if (n == 0) return;
  double* comp_data = comps.empty() || components.empty() ? nullptr : comps.data();
  uint64_t marks_small[8];
  std::vector<uint64_t> marks_large;
  uint64_t* marks = marks_small;
  if (components.size() + 1 > std::size(marks_small)) {
    marks_large.assign(components.size() + 1, 0);
    marks = marks_large.data();
  }
  native_kernel_(n, obs.column.data(), obs.stride.data(), uniforms_.data(), rewards.data(),
                 comp_data, marks);
  if (MarksNonFinite(marks[0])) FinishOutput(rewards.data(), n, &stats_.total);
  if (comp_data != nullptr) {
    for (size_t c = 0; c < components.size(); ++c) {
      if (MarksNonFinite(marks[c + 1])) {
        FinishOutput(comp_data + c * static_cast<size_t>(n), n, &stats_.components[c]);
      }
    }
  }
}

void Program::Interpret(const ObsColumns& obs, std::span<double> rewards, std::span<double> comps) {
  using namespace ops;
  const int n = obs.n;
  if (exec_dirty_) BuildExec();
  if (regs_.size() < static_cast<size_t>(exec_registers_) * kChunk)
    regs_.assign(static_cast<size_t>(exec_registers_) * kChunk, 0.0);
  double* regs = regs_.data();
  const double** chunk_obs = chunk_obs_.data();
  // What to gather per chunk: the strided components in groups of neighbours
  // (components j, j+1, ... of one row: column[c + 1] == column[c] + 1, the
  // same stride), so a row-major (n x k) array is deinterleaved in one pass.
  std::vector<Gather>& gathers = gathers_;
  std::vector<uint32_t>& contiguous = contiguous_;
  gathers.clear();
  contiguous.clear();
  for (size_t r = 0; r < obs_read_.size(); ++r) {
    const uint32_t c = obs_read_[r];
    if (obs.stride[c] == 1) {
      contiguous.push_back(c);
      continue;
    }
    chunk_obs[c] = gathered_.data() + r * kChunk;
    if (!gathers.empty()) {
      Gather& last = gathers.back();
      const uint32_t prev = obs_read_[last.slot + last.count - 1];
      if (last.slot + last.count == r && prev + 1 == c && obs.stride[prev] == obs.stride[c] &&
          obs.column[prev] + 1 == obs.column[c]) {
        ++last.count;
        continue;
      }
    }
    gathers.push_back(Gather{obs.column[c], obs.stride[c], static_cast<uint32_t>(r), 1});
  }

  for (int start = 0; start < n; start += kChunk) {
    const int m = std::min(kChunk, n - start);
    // the chunk's observables: in place when contiguous, else gathered once
    // (exact copies) into runs of their own that the ops then read
    for (const Gather& g : gathers) {
      const double* from = g.first + static_cast<ptrdiff_t>(start) * g.stride;
      double* to = gathered_.data() + g.slot * kChunk;
      switch (g.count) {
        case 1: DeinterleaveStrided<1>(from, g.stride, m, to); break;
        case 2: DeinterleaveStrided<2>(from, g.stride, m, to); break;
        case 3: DeinterleaveStrided<3>(from, g.stride, m, to); break;
        case 4: Deinterleave<4>(from, g.stride, m, to); break;
        default: DeinterleaveAny(from, g.stride, g.count, m, to);
      }
    }
    for (const uint32_t c : contiguous) chunk_obs[c] = obs.column[c] + start;
    auto arg = [&](const Operand& o) -> Arg {
      switch (o.source) {
        case Source::kRegister: return Arg{regs + static_cast<size_t>(o.index) * kChunk, 0, false};
        case Source::kObs: return Arg{chunk_obs[o.index], 0, false};
        case Source::kUniform: break;
      }
      return Arg{nullptr, uniforms_[o.index], true};
    };
    for (const Instr& in : exec_code_) {
      double* d = regs + static_cast<size_t>(in.dst) * kChunk;
      const Arg a = arg(in.a);
      switch (in.code) {
        // binary arithmetic: the hot path; simple lambdas vectorise
        case OpCode::kAdd:
          Binary(d, a, arg(in.b), m, [](double x, double y) { return x + y; });
          break;
        case OpCode::kSub:
          Binary(d, a, arg(in.b), m, [](double x, double y) { return x - y; });
          break;
        case OpCode::kMul:
          Binary(d, a, arg(in.b), m, [](double x, double y) { return x * y; });
          break;
        case OpCode::kDiv: {
          const Arg b = arg(in.b);
          if (b.scalar &&
              ExactReciprocal(b.s)) {  // x / 2: a multiply by 0.5, exactly the same result
            Binary(d, a, Arg{nullptr, 1.0 / b.s, true}, m,
                   [](double x, double y) { return x * y; });
          } else {
            Binary(d, a, b, m, [](double x, double y) { return x / y; });
          }
          break;
        }
        case OpCode::kPow: {
          const Arg b = arg(in.b);
          if (b.scalar && b.s == 2.0) {  // x ** 2: ops::Pow squares, without a test per env
            Unary(d, a, m, [](double x) { return x * x; });
          } else {
            Binary(d, a, b, m, [](double x, double y) { return Pow(x, y); });
          }
          break;
        }
        case OpCode::kLt:
          Binary(d, a, arg(in.b), m, [](double x, double y) { return x < y ? 1.0 : 0.0; });
          break;
        case OpCode::kLe:
          Binary(d, a, arg(in.b), m, [](double x, double y) { return x <= y ? 1.0 : 0.0; });
          break;
        case OpCode::kGt:
          Binary(d, a, arg(in.b), m, [](double x, double y) { return x > y ? 1.0 : 0.0; });
          break;
        case OpCode::kGe:
          Binary(d, a, arg(in.b), m, [](double x, double y) { return x >= y ? 1.0 : 0.0; });
          break;
        case OpCode::kEq:
          Binary(d, a, arg(in.b), m, [](double x, double y) { return x == y ? 1.0 : 0.0; });
          break;
        case OpCode::kNe:
          Binary(d, a, arg(in.b), m, [](double x, double y) { return x != y ? 1.0 : 0.0; });
          break;
        case OpCode::kMinimum: Binary(d, a, arg(in.b), m, Minimum); break;
        case OpCode::kMaximum: Binary(d, a, arg(in.b), m, Maximum); break;
        case OpCode::kPyMin: Binary(d, a, arg(in.b), m, PyMin); break;
        case OpCode::kPyMax: Binary(d, a, arg(in.b), m, PyMax); break;
        case OpCode::kAbs: Unary(d, a, m, [](double x) { return std::fabs(x); }); break;
        case OpCode::kNeg: Unary(d, a, m, [](double x) { return -x; }); break;
        case OpCode::kSquare: Unary(d, a, m, [](double x) { return x * x; }); break;
        case OpCode::kSqrt: Unary(d, a, m, [](double x) { return std::sqrt(x); }); break;
        case OpCode::kSelect: {
          const Arg b = arg(in.b), c = arg(in.c);
          if (!a.scalar && b.scalar &&
              c.scalar) {  // `1.0 if cond else 0.0`: a blend that vectorises
            const double* __restrict x = a.p;
            const double y = b.s, z = c.s;
            for (int i = 0; i < m; ++i) d[i] = x[i] != 0 ? y : z;
          } else {
            Ternary(d, a, b, c, m, [](double x, double y, double z) { return x != 0 ? y : z; });
          }
          break;
        }
        case OpCode::kClip: Ternary(d, a, arg(in.b), arg(in.c), m, Clip); break;
        case OpCode::kMulAdd:
          Ternary(d, a, arg(in.b), arg(in.c), m, [](double x, double y, double z) {
            const double p = x * y;
            return p + z;
          });
          break;
        case OpCode::kMulSub:
          Ternary(d, a, arg(in.b), arg(in.c), m, [](double x, double y, double z) {
            const double p = x * y;
            return p - z;
          });
          break;
        case OpCode::kSubMul:
          Ternary(d, a, arg(in.b), arg(in.c), m, [](double x, double y, double z) {
            const double p = y * z;
            return x - p;
          });
          break;
        // unary functions: one loop each (no per-element dispatch)
        case OpCode::kExp: Unary(d, a, m, [](double x) { return std::exp(x); }); break;
        case OpCode::kLog: Unary(d, a, m, [](double x) { return std::log(x); }); break;
        case OpCode::kTanh: TanhLoop(d, a.p, m); break;
        case OpCode::kSin: Unary(d, a, m, [](double x) { return std::sin(x); }); break;
        case OpCode::kCos: Unary(d, a, m, [](double x) { return std::cos(x); }); break;
        case OpCode::kFloor: Unary(d, a, m, [](double x) { return std::floor(x); }); break;
        case OpCode::kCeil: Unary(d, a, m, [](double x) { return std::ceil(x); }); break;
        case OpCode::kNot: Unary(d, a, m, [](double x) { return x == 0 ? 1.0 : 0.0; }); break;
        case OpCode::kTruth: Unary(d, a, m, [](double x) { return x != 0 ? 1.0 : 0.0; }); break;
        case OpCode::kSign: Unary(d, a, m, Sign); break;
        case OpCode::kRelu: Unary(d, a, m, Relu); break;
        case OpCode::kSigmoid: Unary(d, a, m, Sigmoid); break;
        case OpCode::kReciprocal: Unary(d, a, m, [](double x) { return 1.0 / x; }); break;
        case OpCode::kAnd:
          Binary(d, a, arg(in.b), m,
                 [](double x, double y) { return ((x != 0) & (y != 0)) ? 1.0 : 0.0; });
          break;
        case OpCode::kOr:
          Binary(d, a, arg(in.b), m,
                 [](double x, double y) { return ((x != 0) | (y != 0)) ? 1.0 : 0.0; });
          break;
        case OpCode::kFloorDiv: Binary(d, a, arg(in.b), m, FloorDiv); break;
        case OpCode::kMod: Binary(d, a, arg(in.b), m, Mod); break;
        default: {
          // everything else through the scalar definition (still one dispatch per chunk)
          const int k = Arity(in.code);
          if (k == 1) {
            const OpCode code = in.code;
            Unary(d, a, m, [code](double x) { return ApplyScalar(code, x, 0, 0); });
          } else if (k == 2) {
            const OpCode code = in.code;
            Binary(d, a, arg(in.b), m,
                   [code](double x, double y) { return ApplyScalar(code, x, y, 0); });
          } else {
            const OpCode code = in.code;
            Ternary(d, a, arg(in.b), arg(in.c), m,
                    [code](double x, double y, double z) { return ApplyScalar(code, x, y, z); });
          }
        }
      }
    }
    // outputs, with non-finite values counted (and replaced by 0 unless the policy fails the run)
    auto emit = [&](const Operand& value, double* __restrict dst, int64_t* count) {
      const Arg v = arg(value);
      uint64_t mark = 0;
      if (v.scalar) {
        std::fill(dst, dst + m, v.s);
        mark = NonFiniteMark(v.s);
      } else {
        const double* __restrict x = v.p;
        for (int i = 0; i < m; ++i) {
          dst[i] = x[i];
          mark |= NonFiniteMark(x[i]);
        }
      }
      if (MarksNonFinite(mark)) FinishOutput(dst, m, count);
    };
    emit(exec_total_, rewards.data() + start, &stats_.total);
    if (!comps.empty()) {
      for (size_t c = 0; c < components.size(); ++c) {
        emit(exec_components_[c], comps.data() + c * static_cast<size_t>(n) + start,
             &stats_.components[c]);
      }
    }
  }
}

std::string Program::Dump(
    const std::function<std::string(uint32_t begin, uint32_t end)>& span_text) const {
  const auto where = [&](const Instr& in) {
    return span_text ? span_text(in.begin, in.end) : fmt::format("@{}..{}", in.begin, in.end);
  };
  auto name = [&](const Operand& o) -> std::string {
    switch (o.source) {
      case Source::kRegister: return fmt::format("r{}", o.index);
      case Source::kObs:
        return o.index < obs_names.size() ? obs_names[o.index] : fmt::format("obs{}", o.index);
      case Source::kUniform: break;
    }
    for (size_t i = 0; i < param_uniform.size(); ++i) {
      if (param_uniform[i] == static_cast<int>(o.index)) return fmt::format("${}", params[i].name);
    }
    return fmt::format("u{}={}", o.index, uniform_init[o.index]);
  };
  std::string out;
  out += fmt::format("; {} params, {} uniform ops, {} varying ops, {} registers\n", params.size(),
                     uniform_code.size(), varying_code.size(), num_registers);
  for (size_t i = 0; i < params.size(); ++i) {
    out += fmt::format("param ${} = {} ({}, {}:{})\n", params[i].name, params[i].value,
                       params[i].role, params[i].line, params[i].column);
  }
  auto line = [&](const Instr& in, char kind) {
    std::string s = fmt::format("{}{} = {}", kind, in.dst, OpCodeName(in.code));
    const int k = Arity(in.code);
    s += " " + name(in.a);
    if (k >= 2) s += ", " + name(in.b);
    if (k >= 3) s += ", " + name(in.c);
    return s;
  };
  for (const Instr& in : uniform_code)
    out += fmt::format("{:<48} ; {}\n", line(in, 'u'), where(in));
  for (const Instr& in : varying_code)
    out += fmt::format("{:<48} ; {}\n", line(in, 'r'), where(in));
  out += fmt::format("total = {}\n", name(total.value));
  for (const Output& c : components)
    out += fmt::format("component {}{} = {}\n", c.negated ? "-" : "", c.name, name(c.value));
  return out;
}

}  // namespace rewardc::runtime
