// A batched reward program: the target of lowering (compiler/lower.h).
//
// Consumes: an ObsBatch of n environments (or ObsColumns: the same values
// wherever they are, e.g. a caller's row-major arrays read in place) and the
// current parameter values. Produces: n totals, n values per component, and counts of non-finite
// results. Vectors are scalarised by the compiler, so every op works on one
// number per env: an op processes a whole chunk of envs per call (dispatch is
// paid once per chunk, as in vectorised query engines).
//
// Values are of three kinds:
//   constant  fixed at compile time (folded away)
//   uniform   the same for every env: depends only on parameters; computed
//             once per Evaluate as a scalar, so a tuned weight needs no recompile
//   varying   one value per env, computed chunk by chunk into registers
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "runtime/obs_layout.h"
#include "runtime/reward.h"

namespace rewardc::runtime {

// Elementwise operations (one or more scalar operands, one result).
enum class OpCode : uint8_t {
  // binary arithmetic (numpy float64 semantics)
  kAdd,
  kSub,
  kMul,
  kDiv,
  kFloorDiv,
  kMod,
  kPow,
  kMinimum,
  kMaximum,  // numpy: NaN propagates
  kPyMin,
  kPyMax,  // Python's min/max of two: the first wins ties, NaN does not propagate
  kArctan2,
  kHypot,
  kCopysign,
  kFmod,
  // comparisons and logic, giving 0 or 1
  kLt,
  kLe,
  kGt,
  kGe,
  kEq,
  kNe,
  kAnd,
  kOr,
  kXor,
  // unary
  kNeg,
  kAbs,
  kExp,
  kLog,
  kLog2,
  kLog10,
  kLog1p,
  kExpm1,
  kSqrt,
  kSquare,
  kTanh,
  kSinh,
  kCosh,
  kSin,
  kCos,
  kTan,
  kArcsin,
  kArccos,
  kArctan,
  kSign,
  kFloor,
  kCeil,
  kRound,
  kSigmoid,
  kRelu,
  kReciprocal,
  kDeg2Rad,
  kRad2Deg,
  kIsNan,
  kIsInf,
  kIsFinite,
  kNot,
  kTruth,
  // ternary
  kSelect,  // a != 0 ? b : c (both sides already computed; only one is kept)
  kMulAdd,  // a * b + c   (fused passes: two roundings, exactly as the separate ops)
  kMulSub,  // a * b - c
  kSubMul,  // a - b * c
  kClip,    // minimum(maximum(a, b), c)
  kCopy,
};
const char* OpCodeName(OpCode code);
int Arity(OpCode code);
// The scalar semantics of one op (used for uniform values, folding and tests).
double ApplyScalar(OpCode code, double a, double b, double c);

// Where an operand comes from.
enum class Source : uint8_t {
  kRegister,  // a varying value computed earlier in the chunk
  kObs,       // a varying value read straight from the ObsBatch: component `index`
  kUniform,   // a uniform value: uniforms[index]
};

struct Operand {
  Source source = Source::kUniform;
  uint32_t index = 0;
};

// A named tunable constant: a numeric literal of the source, or a float
// constant of the task file that the reward reads (task_constant).
struct Param {
  // the variable it is assigned to, or "<role>@line:col"; a task constant's
  // name in the task file ("dt", "rew_scales.lin_vel": tasks::ConstantParamName)
  std::string name;
  std::string role;  // weight | threshold | exponent | offset | epsilon | bound | constant
  double value = 0;
  double original = 0;
  bool is_int = false;  // written as an integer literal
  // a [constants] value of the task: shared by every read, written back into
  // a constants overlay (tasks::FormatConstantOverlay), never into the source;
  // begin = end = 0 and line, column are the task file's
  bool task_constant = false;
  uint32_t begin = 0, end = 0;  // source span (code point offsets)
  int line = 0, column = 0;
  // What the literal does, for the tuner (tuner/params.h); set by lowering.
  // The observable components ("copter_pos[2]") on the other side of the
  // comparisons, min / max and clip calls the literal is an operand of, sorted;
  // empty when it is compared with no observable.
  std::vector<std::string> compared_with;
  // Literals that are factors of the same product share this id (>= 0): in
  // `0.1 * np.sum(x) / 2.0` both 0.1 and 2.0 scale one term, so tuning one of
  // them is enough. -1: not a factor of a product (or read more than once).
  int product = -1;
};

// One op of the program; its result is a register (varying) or a uniform.
struct Instr {
  OpCode code;
  bool uniform;  // computed once per Evaluate (all operands uniform)
  uint32_t dst;  // register or uniform index
  Operand a, b, c;
  uint32_t begin = 0, end = 0;  // source span it came from
};

// An output: the total or one component.
struct Output {
  std::string name;
  Operand value;
  bool negated = false;  // subtracted from the total (components only)
};

// What to do when a result is NaN or infinite.
enum class NonFinitePolicy {
  kReplaceWithZero,  // count it, use 0 (the run goes on)
  kFail,             // count it; Evaluate reports failure
};

// Bit 63 of the mark is set exactly when x is infinite or NaN (its exponent
// bits are all ones, so adding one to the exponent field carries into the
// sign bit). OR-ed over a batch it tells whether anything there is
// non-finite: integer ops only, so the loop that computes it vectorises.
inline uint64_t NonFiniteMark(double x) {
  uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  return (bits & 0x7ff0000000000000ull) + (1ull << 52);
}
inline bool MarksNonFinite(uint64_t mark) { return (mark >> 63) != 0; }

struct NonFiniteStats {
  int64_t total = 0;                // non-finite totals in the last Evaluate
  std::vector<int64_t> components;  // per component
  int64_t cumulative = 0;           // over every Evaluate since Reset
};

// Where Evaluate reads the observables from: per observable component (the
// index of a kObs operand, the layout's component order), a pointer to env
// 0's value and the distance in doubles from one env's value to the next's.
// An ObsBatch is the case column[c] = data + c * n, stride 1; a C-contiguous
// (n x k) float64 array of field f gives column[offset(f) + j] = data + j,
// stride k. Only the components the program reads need a column
// (Program::obs_read()); the values are read, never written, and the result
// is the same bit for bit wherever they are.
struct ObsColumns {
  int n = 0;
  std::span<const double* const> column;  // (total_dim): component c of env e at
  std::span<const ptrdiff_t> stride;      // (total_dim)  column[c][e * stride[c]]
};

class Program : public RewardFunction {
 public:
  // Chunk of envs processed per op call: small enough for the registers to stay in L1/L2.
  static constexpr int kChunk = 128;

  Program() = default;

  // --- built by the compiler ---
  std::vector<Instr> uniform_code;   // run once per Evaluate, in order
  std::vector<Instr> varying_code;   // run per chunk, in order
  std::vector<double> uniform_init;  // initial uniform table (constants; params are refreshed)
  std::vector<int> param_uniform;    // param i lives in uniforms[param_uniform[i]]
  std::vector<Param> params;
  Output total;
  std::vector<Output> components;
  uint32_t num_registers = 0;
  std::vector<std::string> obs_names;        // component index -> "copter_pos[2]" (for dumps)
  std::vector<std::pair<int, int>> obs_map;  // component index -> (field, k) in the task layout

  // --- RewardFunction ---
  const std::vector<std::string>& component_names() const override { return component_names_; }
  void Evaluate(const ObsBatch& obs, std::span<double> rewards,
                std::span<double> components) override;
  // The same on observables read in place (see ObsColumns); obs.column and
  // obs.stride must cover every index of obs_read().
  void Evaluate(const ObsColumns& obs, std::span<double> rewards, std::span<double> components);
  // The observable components the program reads (kObs operand indices), sorted; set by Finalize.
  const std::vector<uint32_t>& obs_read() const { return obs_read_; }

  // Finishes construction (call after filling the fields above).
  void Finalize();
  // Parameters: change without recompiling.
  void SetParam(int index, double value);
  int FindParam(const std::string& name) const;
  void ResetParams();

  void set_non_finite_policy(NonFinitePolicy p) { policy_ = p; }
  const NonFiniteStats& non_finite() const { return stats_; }
  // False after an Evaluate that met a non-finite value under kFail.
  bool ok() const { return ok_; }

  // One op per line with its source span, for `rewardc compile --dump`:
  // " ; @begin..end", or what span_text makes of the span.
  std::string Dump(
      const std::function<std::string(uint32_t begin, uint32_t end)>& span_text = {}) const;

  // --- native tier (runtime/native.h) ---
  // A compiled kernel: computes the total and (when components is not null)
  // every component of n envs, from the observables (component c of env e at
  // columns[c][e * strides[c]], as ObsColumns) and the uniform table.
  // Non-finite values are left as they are.
  //   rewards: (n)   components: (num_components x n) or null
  // marks: (1 + num_components) entries, each the OR of NonFiniteMark over
  // that output's n values (the total first).
  using NativeKernel = void (*)(int n, const double* const* columns, const ptrdiff_t* strides,
                                const double* uniforms, double* rewards, double* components,
                                uint64_t* marks);
  // From now on Evaluate calls kernel; keep_alive owns what the kernel lives
  // in (the loaded library) and is shared by copies of the program.
  void AttachNativeKernel(NativeKernel kernel, std::shared_ptr<void> keep_alive);
  void DetachNative();
  bool native() const { return native_kernel_ != nullptr; }

 private:
  void RunUniforms();
  // Fills exec_* from varying_code for the current uniform values (see program.cc).
  void BuildExec();
  void Interpret(const ObsColumns& obs, std::span<double> rewards, std::span<double> comps);
  void RunNative(const ObsColumns& obs, std::span<double> rewards, std::span<double> comps);
  // Counts the non-finite values of dst[0..m) into *count and, under
  // kReplaceWithZero, replaces them by 0 (called only where a mark says so).
  void FinishOutput(double* dst, int m, int64_t* count) const;
  std::vector<std::string> component_names_;
  std::vector<double> uniforms_;
  std::vector<double> regs_;  // (num_registers x kChunk)
  std::vector<uint32_t> obs_read_;
  // Evaluate(ObsBatch)'s columns: (obs_width_) each
  std::vector<const double*> batch_column_;
  std::vector<ptrdiff_t> batch_stride_;
  uint32_t obs_width_ = 0;  // 1 + the largest component index read (0: none)
  // The interpreter's view of one chunk: component c's m values at chunk_obs_[c],
  // in place when its stride is 1, else gathered into gathered_.
  std::vector<const double*> chunk_obs_;  // (obs_width_)
  std::vector<double> gathered_;          // (obs_read_.size() x kChunk)
  // Components count neighbours from `first` on (a stride apart from env to env),
  // gathered into the runs from gathered_[slot * kChunk] on; set per Evaluate.
  struct Gather {
    const double* first;
    ptrdiff_t stride;
    uint32_t slot, count;
  };
  std::vector<Gather> gathers_;
  std::vector<uint32_t> contiguous_;  // components read in place
  // What the interpreter runs: varying_code without the ops that repeat an
  // earlier op for the current uniform values, and the outputs' operands in
  // its registers; rebuilt after the uniforms change.
  std::vector<Instr> exec_code_;
  Operand exec_total_;
  std::vector<Operand> exec_components_;
  uint32_t exec_registers_ = 0;
  bool exec_dirty_ = true;
  NonFinitePolicy policy_ = NonFinitePolicy::kReplaceWithZero;
  NonFiniteStats stats_;
  bool ok_ = true;
  bool uniforms_dirty_ = true;
  NativeKernel native_kernel_ = nullptr;
  std::shared_ptr<void> native_keep_alive_;
};

}  // namespace rewardc::runtime
