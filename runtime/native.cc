#include "runtime/native.h"

#include <dlfcn.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cassert>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

extern char** environ;

namespace rewardc::runtime {
namespace {

// runtime/scalar_ops.h, pasted into every generated source (native_prelude.inc
// is written by runtime/CMakeLists.txt from that header).
constexpr const char* kPrelude =
#include "native_prelude.inc"
    ;

// The C++ expression of one op over operand expressions a, b, c: the same
// definition the interpreter applies (runtime/program.cc), op for op.
std::string Expr(const Instr& in, const std::string& a, const std::string& b,
                 const std::string& c) {
  const auto call1 = [&](const char* f) { return fmt::format("{}({})", f, a); };
  const auto call2 = [&](const char* f) { return fmt::format("{}({}, {})", f, a, b); };
  switch (in.code) {
    case OpCode::kAdd: return fmt::format("{} + {}", a, b);
    case OpCode::kSub: return fmt::format("{} - {}", a, b);
    case OpCode::kMul: return fmt::format("{} * {}", a, b);
    case OpCode::kDiv:
      // by a uniform power of two: a multiply, as the interpreter does (exact:
      // ops::ExactReciprocal) (kReciprocals: every uniform divisor of the program is one; the loop
      // is built both ways)
      if (in.b.source == Source::kUniform)
        return fmt::format("(kReciprocals ? {0} * {1}_inv : {0} / {1})", a, b);
      return fmt::format("{} / {}", a, b);
    case OpCode::kFloorDiv: return call2("ops::FloorDiv");
    case OpCode::kMod: return call2("ops::Mod");
    case OpCode::kPow:
      // ops::Pow squares for an exponent of 2; a uniform one is tested once per
      // batch (the compiler hoists the test out of the loop).
      if (in.b.source == Source::kUniform)
        return fmt::format("({1} == 2.0 ? {0} * {0} : std::pow({0}, {1}))", a, b);
      return call2("ops::Pow");
    case OpCode::kMinimum: return call2("ops::Minimum");
    case OpCode::kMaximum: return call2("ops::Maximum");
    case OpCode::kPyMin: return call2("ops::PyMin");
    case OpCode::kPyMax: return call2("ops::PyMax");
    case OpCode::kArctan2: return call2("std::atan2");
    case OpCode::kHypot: return call2("std::hypot");
    case OpCode::kCopysign: return call2("std::copysign");
    case OpCode::kFmod: return call2("std::fmod");
    case OpCode::kLt: return fmt::format("({} < {} ? 1.0 : 0.0)", a, b);
    case OpCode::kLe: return fmt::format("({} <= {} ? 1.0 : 0.0)", a, b);
    case OpCode::kGt: return fmt::format("({} > {} ? 1.0 : 0.0)", a, b);
    case OpCode::kGe: return fmt::format("({} >= {} ? 1.0 : 0.0)", a, b);
    case OpCode::kEq: return fmt::format("({} == {} ? 1.0 : 0.0)", a, b);
    case OpCode::kNe: return fmt::format("({} != {} ? 1.0 : 0.0)", a, b);
    case OpCode::kAnd: return fmt::format("((({} != 0) & ({} != 0)) ? 1.0 : 0.0)", a, b);
    case OpCode::kOr: return fmt::format("((({} != 0) | ({} != 0)) ? 1.0 : 0.0)", a, b);
    case OpCode::kXor: return fmt::format("((({} != 0) != ({} != 0)) ? 1.0 : 0.0)", a, b);
    case OpCode::kNeg: return fmt::format("-{}", a);
    case OpCode::kAbs: return call1("std::fabs");
    case OpCode::kExp: return call1("std::exp");
    case OpCode::kLog: return call1("std::log");
    case OpCode::kLog2: return call1("std::log2");
    case OpCode::kLog10: return call1("std::log10");
    case OpCode::kLog1p: return call1("std::log1p");
    case OpCode::kExpm1: return call1("std::expm1");
    case OpCode::kSqrt: return call1("std::sqrt");
    case OpCode::kSquare: return fmt::format("{0} * {0}", a);
    case OpCode::kTanh: return call1("std::tanh");
    case OpCode::kSinh: return call1("std::sinh");
    case OpCode::kCosh: return call1("std::cosh");
    case OpCode::kSin: return call1("std::sin");
    case OpCode::kCos: return call1("std::cos");
    case OpCode::kTan: return call1("std::tan");
    case OpCode::kArcsin: return call1("std::asin");
    case OpCode::kArccos: return call1("std::acos");
    case OpCode::kArctan: return call1("std::atan");
    case OpCode::kSign: return call1("ops::Sign");
    case OpCode::kFloor: return call1("std::floor");
    case OpCode::kCeil: return call1("std::ceil");
    case OpCode::kRound: return call1("ops::Round");
    case OpCode::kSigmoid: return call1("ops::Sigmoid");
    case OpCode::kRelu: return call1("ops::Relu");
    case OpCode::kReciprocal: return fmt::format("1.0 / {}", a);
    case OpCode::kDeg2Rad: return fmt::format("{} * (M_PI / 180.0)", a);
    case OpCode::kRad2Deg: return fmt::format("{} * (180.0 / M_PI)", a);
    case OpCode::kIsNan: return fmt::format("(std::isnan({}) ? 1.0 : 0.0)", a);
    case OpCode::kIsInf: return fmt::format("(std::isinf({}) ? 1.0 : 0.0)", a);
    case OpCode::kIsFinite: return fmt::format("(std::isfinite({}) ? 1.0 : 0.0)", a);
    case OpCode::kNot: return fmt::format("({} == 0 ? 1.0 : 0.0)", a);
    case OpCode::kTruth: return fmt::format("({} != 0 ? 1.0 : 0.0)", a);
    case OpCode::kSelect: return fmt::format("({} != 0 ? {} : {})", a, b, c);
    case OpCode::kMulAdd: return fmt::format("ops_native::MulAdd({}, {}, {})", a, b, c);
    case OpCode::kMulSub: return fmt::format("ops_native::MulSub({}, {}, {})", a, b, c);
    case OpCode::kSubMul: return fmt::format("ops_native::SubMul({}, {}, {})", a, b, c);
    case OpCode::kClip: return fmt::format("ops::Clip({}, {}, {})", a, b, c);
    case OpCode::kCopy: return a;
  }
  return "ops::kNan";
}

// FNV-1a, 64 bits: the cache key of a source + compiler + flags.
uint64_t Hash(std::string_view s, uint64_t h = 1469598103934665603ull) {
  for (const unsigned char ch : s) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  return h;
}

std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool WriteFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  return static_cast<bool>(out);
}

// Runs argv with stdout and stderr to log; the exit status, or -1 when it could not start.
int Run(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status) == 127 ? -1 : WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

std::string FirstLines(const std::string& text, int lines) {
  size_t pos = 0;
  for (int i = 0; i < lines && pos != std::string::npos; ++i) {
    pos = text.find('\n', pos == 0 ? 0 : pos + 1);
  }
  return pos == std::string::npos ? text : text.substr(0, pos);
}

constexpr const char* kSymbolPrefix = "rewardc_kernel_";

// One program's kernel: namespace rewardc_native::kernel<id> and the
// extern "C" function rewardc_kernel_<id>.
std::string KernelSource(const Program& p, int id) {
  std::string body;     // the loop body
  std::string columns;  // obs column pointers
  std::string loads;    // uniforms read once per call
  std::map<uint32_t, bool> obs_used, uniform_used, reciprocal_used;
  std::vector<std::string> reg_name(p.num_registers);

  auto operand = [&](const Operand& o) -> std::string {
    switch (o.source) {
      case Source::kRegister:
        assert(o.index < reg_name.size() && !reg_name[o.index].empty() &&
               "register read before written");
        return reg_name[o.index];
      case Source::kObs: obs_used[o.index] = true; return fmt::format("c{}[e]", o.index);
      case Source::kUniform: break;
    }
    uniform_used[o.index] = true;
    return fmt::format("u{}", o.index);
  };

  // name -> (op, operand names): to see which components the total's check covers
  struct Def {
    OpCode code;
    std::string a, b;
  };
  std::map<std::string, Def> defs;
  for (size_t i = 0; i < p.varying_code.size(); ++i) {
    const Instr& in = p.varying_code[i];
    const int k = Arity(in.code);
    const std::string a = operand(in.a);
    const std::string b = k >= 2 ? operand(in.b) : "";
    const std::string c = k >= 3 ? operand(in.c) : "";
    defs[fmt::format("v{}", i)] = Def{in.code, a, b};
    const std::string name = fmt::format("v{}", i);
    if (in.code == OpCode::kDiv && in.b.source == Source::kUniform)
      reciprocal_used[in.b.index] = true;
    body += fmt::format("    const double {} = {};  // {} @{}..{}\n", name, Expr(in, a, b, c),
                        OpCodeName(in.code), in.begin, in.end);
    reg_name[in.dst] = name;
  }
  const std::string total = operand(p.total.value);
  // The terms of the total: what it adds or subtracts (through negations).
  // A non-finite term makes the total non-finite (inf or NaN is never
  // cancelled by adding), so a component that is a term, or a term negated,
  // needs no check of its own: a clean total's mark vouches for it, and a
  // marked total has every output counted exactly.
  std::map<std::string, bool> terms;
  for (std::vector<std::string> todo = {total}; !todo.empty();) {
    const std::string v = todo.back();
    todo.pop_back();
    terms[v] = true;
    const auto it = defs.find(v);
    if (it == defs.end()) continue;
    const Def& d = it->second;
    if (d.code == OpCode::kAdd || d.code == OpCode::kSub) {
      todo.push_back(d.a);
      todo.push_back(d.b);
    } else if (d.code == OpCode::kNeg || d.code == OpCode::kCopy) {
      todo.push_back(d.a);
    }
  }
  auto covered = [&](const std::string& v) {
    if (terms.count(v) != 0) return true;
    const auto it = defs.find(v);
    return it != defs.end() && it->second.code == OpCode::kNeg && terms.count(it->second.a) != 0;
  };
  std::string stores = fmt::format("    rewards[e] = {0};\n    m0 |= Mark({0});\n", total);
  std::string comp_stores, mark_init = "  uint64_t m0 = 0;\n", mark_store = "  marks[0] = m0;\n";
  for (size_t c = 0; c < p.components.size(); ++c) {
    const std::string v = operand(p.components[c].value);
    comp_stores +=
        fmt::format("      components[{} * nn + e] = {};  // {}\n", c, v, p.components[c].name);
    if (covered(v)) {
      mark_store +=
          fmt::format("  if (kComponents) marks[{}] = m0;  // a term of the total\n", c + 1);
      continue;
    }
    comp_stores += fmt::format("      m{} |= Mark({});\n", c + 1, v);
    mark_init += fmt::format("  uint64_t m{} = 0;\n", c + 1);
    mark_store += fmt::format("  if (kComponents) marks[{0}] = m{0};\n", c + 1);
  }
  for (const auto& [index, used] : obs_used) {
    columns += fmt::format("  const double* __restrict c{0} = obs + {0} * nn;\n", index);
  }
  for (const auto& [index, used] : uniform_used)
    loads += fmt::format("  const double u{0} = uniforms[{0}];\n", index);
  std::string exact = "true";
  for (const auto& [index, used] : reciprocal_used) {
    loads += fmt::format("  const double u{0}_inv = 1.0 / u{0};\n", index);
    exact += fmt::format(" && rewardc_native::ops::ExactReciprocal(uniforms[{}])", index);
  }

  std::string src;
  src += fmt::format("// kernel {}: {} varying ops, {} components\n", id, p.varying_code.size(),
                     p.components.size());
  src += fmt::format("namespace rewardc_native::kernel{} {{\n", id);
  src += "template <bool kComponents, bool kReciprocals>\n";
  src += "void Run(int n, const double* __restrict obs, const double* __restrict uniforms,\n";
  src +=
      "         double* __restrict rewards, double* __restrict components, uint64_t* __restrict "
      "marks) {\n";
  src += "  const std::ptrdiff_t nn = n;\n";
  src += columns + loads + mark_init;
  src += "  (void)nn; (void)obs; (void)uniforms; (void)components; (void)kReciprocals;\n";
  src += "  for (std::ptrdiff_t e = 0; e < nn; ++e) {\n";
  src += body + stores;
  if (!comp_stores.empty()) src += "    if constexpr (kComponents) {\n" + comp_stores + "    }\n";
  src += "  }\n" + mark_store + "}\n}  // namespace rewardc_native::kernel" + std::to_string(id) +
         "\n\n";
  src += fmt::format(
      "extern \"C\" void {}{}(int n, const double* obs, const double* uniforms, double* rewards,\n",
      kSymbolPrefix, id);
  src += "                               double* components, uint64_t* marks) {\n";
  src += fmt::format("  using rewardc_native::kernel{}::Run;\n", id);
  src += "  const bool reciprocals = " + exact + ";\n";
  src += "  if (components != nullptr) {\n";
  src +=
      "    (reciprocals ? Run<true, true> : Run<true, false>)(n, obs, uniforms, rewards, "
      "components, marks);\n";
  src += "  } else {\n";
  src +=
      "    (reciprocals ? Run<false, true> : Run<false, false>)(n, obs, uniforms, rewards, "
      "components, marks);\n";
  src += "  }\n}\n\n";
  return src;
}

// What every generated file starts with: the scalar semantics and helpers.
std::string Prelude() {
  std::string src;
  src += "// Generated by rewardc (runtime/native.cc) from lowered reward programs.\n";
  src +=
      "#include <cmath>\n#include <cstddef>\n#include <cstdint>\n#include <cstring>\n#include "
      "<limits>\n";
  src += "namespace rewardc_native {\nnamespace ops {\n";
  // The prelude's own namespace lines are dropped: its functions land in rewardc_native::ops.
  std::istringstream prelude(kPrelude);
  for (std::string line; std::getline(prelude, line);) {
    if (line.rfind("#pragma", 0) == 0 || line.rfind("#include", 0) == 0 ||
        line.rfind("namespace ", 0) == 0 || line.rfind("}  // namespace", 0) == 0) {
      continue;
    }
    src += line + "\n";
  }
  src += "}  // namespace ops\nnamespace ops_native {\n";
  // Two roundings, as the interpreter: the product is named so it cannot be contracted.
  src +=
      "inline double MulAdd(double a, double b, double c) { const double p = a * b; return p + c; "
      "}\n";
  src +=
      "inline double MulSub(double a, double b, double c) { const double p = a * b; return p - c; "
      "}\n";
  src +=
      "inline double SubMul(double a, double b, double c) { const double p = b * c; return a - p; "
      "}\n";
  src += "}  // namespace ops_native\n\n";
  // Program::NonFiniteMark, the same bits
  src +=
      "inline uint64_t Mark(double x) {\n  uint64_t bits;\n  std::memcpy(&bits, &x, sizeof "
      "bits);\n";
  src += "  return (bits & 0x7ff0000000000000ull) + (1ull << 52);\n}\n";
  src += "}  // namespace rewardc_native\n\n";
  return src;
}

}  // namespace

std::string NativeSource(std::span<const Program* const> programs) {
  std::string src = Prelude();
  for (size_t i = 0; i < programs.size(); ++i)
    src += KernelSource(*programs[i], static_cast<int>(i));
  return src;
}

std::string NativeSource(const Program& program) {
  const Program* one[] = {&program};
  return NativeSource(one);
}

std::string NativeCompiler(const NativeOptions& options) {
  if (!options.compiler.empty()) return options.compiler;
  if (const char* env = std::getenv("REWARDC_CXX"); env != nullptr && *env != '\0') return env;
  return REWARDC_NATIVE_DEFAULT_CXX;
}

std::vector<std::string> NativeFlags(const NativeOptions& options) {
  if (!options.flags.empty()) return options.flags;
  std::vector<std::string> flags = kDefaultNativeFlags;
  if (const char* env = std::getenv("REWARDC_NATIVE_FLAGS"); env != nullptr) {
    std::istringstream in(env);
    for (std::string f; in >> f;) flags.push_back(f);
  }
  return flags;
}

std::filesystem::path NativeCacheDir(const NativeOptions& options) {
  namespace fs = std::filesystem;
  if (!options.cache_dir.empty()) return options.cache_dir;
  auto env = [](const char* name) -> const char* {
    const char* v = std::getenv(name);
    return v != nullptr && *v != '\0' ? v : nullptr;
  };
  if (const char* d = env("REWARDC_CACHE_DIR")) return fs::path(d) / "native";
  if (const char* d = env("XDG_CACHE_HOME")) return fs::path(d) / "rewardc" / "native";
  if (const char* d = env("HOME")) return fs::path(d) / ".cache" / "rewardc" / "native";
  std::error_code ec;
  return fs::temp_directory_path(ec) / fmt::format("rewardc-native-{}", ::geteuid());
}

NativeResult AttachNative(std::span<Program* const> programs, const NativeOptions& options) {
  namespace fs = std::filesystem;
  const auto t0 = std::chrono::steady_clock::now();
  NativeResult result;
  auto finish = [&]() {
    result.build_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return result;
  };
  size_t ops = 0;
  for (const Program* p : programs) ops += p->varying_code.size();
  if (ops > options.max_ops) {
    result.error = fmt::format("{} varying ops, more than the native tier's limit of {}", ops,
                               options.max_ops);
    return finish();
  }
  const std::vector<const Program*> views(programs.begin(), programs.end());
  const std::string source = NativeSource(views);
  const std::string compiler = NativeCompiler(options);
  const std::vector<std::string> flags = NativeFlags(options);
  uint64_t key = Hash(source);
  key = Hash(compiler, key);
  for (const std::string& f : flags) key = Hash(f + '\0', key);
  const fs::path dir = NativeCacheDir(options);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    result.error =
        fmt::format("cannot create the cache directory {}: {}", dir.string(), ec.message());
    return finish();
  }
  // Libraries from the cache are loaded into this process: the directory
  // must be this user's and closed to others, or anyone could plant one.
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || st.st_uid != ::geteuid() ||
      (st.st_mode & (S_IWGRP | S_IWOTH)) != 0) {
    result.error = fmt::format(
        "the cache directory {} must belong to this user and be writable by no one else",
        dir.string());
    return finish();
  }
  const std::string stem = fmt::format("{:016x}", key);
  const fs::path cc = dir / (stem + ".cc");
  const fs::path so = dir / (stem + ".so");
  result.library = so;
  // A library is reused only beside the very source it was built from.
  result.cached = fs::exists(so, ec) && ReadFile(cc) == source;
  if (!result.cached) {
    // Built under temporary names, renamed into place: processes sharing the
    // cache never load a half-written library.
    static std::atomic<int> builds{0};
    const std::string tag = fmt::format("{}.{}", ::getpid(), builds.fetch_add(1));
    const fs::path tmp_cc = dir / (stem + "." + tag + ".cc");
    const fs::path tmp_so = dir / (stem + "." + tag + ".so");
    const fs::path log = dir / (stem + "." + tag + ".log");
    if (!WriteFile(tmp_cc, source)) {
      result.error = fmt::format("cannot write {}", tmp_cc.string());
      return finish();
    }
    std::vector<std::string> argv = {compiler};
    argv.insert(argv.end(), flags.begin(), flags.end());
    argv.insert(argv.end(), {tmp_cc.string(), "-o", tmp_so.string()});
    const int rc = Run(argv, log);
    if (rc != 0) {
      const std::string output = ReadFile(log);
      result.error =
          rc < 0 ? fmt::format("cannot run the C++ compiler `{}` (set REWARDC_CXX)", compiler)
                 : fmt::format("`{}` failed (exit {}) on {} (kept for a bug report):\n{}", compiler,
                               rc, tmp_cc.string(), FirstLines(output, 12));
      fs::remove(tmp_so, ec);
      fs::remove(log, ec);
      if (rc < 0) fs::remove(tmp_cc, ec);
      return finish();
    }
    fs::remove(log, ec);
    fs::rename(tmp_so, so, ec);
    if (!ec) fs::rename(tmp_cc, cc, ec);
    if (ec) {
      result.error =
          fmt::format("cannot move the built library into {}: {}", dir.string(), ec.message());
      fs::remove(tmp_so, ec);
      fs::remove(tmp_cc, ec);
      return finish();
    }
  }
  void* handle = ::dlopen(so.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = ::dlerror();
    result.error =
        fmt::format("cannot load {}: {}", so.string(), why != nullptr ? why : "unknown error");
    return finish();
  }
  std::shared_ptr<void> keep_alive(handle, [](void* h) { ::dlclose(h); });
  std::vector<Program::NativeKernel> kernels;
  for (size_t i = 0; i < programs.size(); ++i) {
    const std::string name = fmt::format("{}{}", kSymbolPrefix, i);
    void* symbol = ::dlsym(handle, name.c_str());
    if (symbol == nullptr) {
      result.error = fmt::format("{} has no {}", so.string(), name);
      return finish();
    }
    kernels.push_back(reinterpret_cast<Program::NativeKernel>(symbol));
  }
  // all or nothing: attached only once every kernel was found
  for (size_t i = 0; i < programs.size(); ++i)
    programs[i]->AttachNativeKernel(kernels[i], keep_alive);
  result.ok = true;
  return finish();
}

NativeResult AttachNative(Program& program, const NativeOptions& options) {
  Program* one[] = {&program};
  return AttachNative(one, options);
}

}  // namespace rewardc::runtime
