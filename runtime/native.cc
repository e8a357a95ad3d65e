#include "runtime/native.h"

#include <dlfcn.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cassert>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <system_error>

#include <fmt/format.h>
#include <openssl/evp.h>

#include "base/status.h"

extern char** environ;

namespace rewardc::runtime {
namespace {

namespace fs = std::filesystem;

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
      // ops::Pow squares for an exponent of 2. A uniform exponent is tested
      // once per call, outside the loop (kSquares: every uniform exponent of
      // the program is 2; the loop is built both ways): GCC does not unswitch
      // a loop of a reward's size itself, and a test in the loop keeps it from
      // vectorising. Without kSquares the test stays per env (some exponents
      // may be 2 and others not), which costs nothing beside pow's call.
      if (in.b.source == Source::kUniform)
        return fmt::format("(kSquares ? {0} * {0} : ({1} == 2.0 ? {0} * {0} : std::pow({0}, {1})))",
                           a, b);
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
    case OpCode::kTanh: return call1("ops::Tanh");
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

// SHA-256 in hex (OpenSSL): the cache key, and the checksum a cached
// library is verified against before it is loaded.
std::string Sha256Hex(std::string_view data) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_Digest(data.data(), data.size(), md, &len, EVP_sha256(), nullptr) != 1) return "";
  std::string hex;
  for (unsigned int i = 0; i < len; ++i) hex += fmt::format("{:02x}", md[i]);
  return hex;
}

// The line of a <key>.sha256 file, as sha256sum writes it: the library's
// hash and its file name, which holds the key. So the checksum vouches for
// these bytes as the build of this key, not just as some valid library (a
// checksum copied from another entry names another file).
std::string Checksum(std::string_view library, const std::string& file_name) {
  return Sha256Hex(library) + "  " + file_name + "\n";
}

std::string ErrnoText(int e) { return std::error_code(e, std::generic_category()).message(); }

// A file descriptor, closed when it goes.
class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }
  bool ok() const { return fd_ >= 0; }

 private:
  int fd_;
};

// Why st does not describe something only this user can change, or "".
std::string NotPrivate(const struct stat& st, const std::string& what) {
  if (st.st_uid != ::geteuid())
    return fmt::format("{} belongs to another user (uid {})", what, st.st_uid);
  if ((st.st_mode & (S_IWGRP | S_IWOTH)) != 0)
    return fmt::format("{} is writable by others (mode {:o})", what, st.st_mode & 07777);
  return "";
}

// Opens the cache folder, creating it (mode 0700) when it is missing, and
// checks that no other user can change what it holds: each folder on the
// way from / belongs to this user or to root and is writable by nobody else
// unless it is sticky (as /tmp is: others may add entries there, but not
// rename or remove ours), and the folder itself belongs to this user and is
// writable by nobody else. Afterwards the folder is used through the
// descriptor only (openat, renameat), so renaming a path later changes
// nothing. The descriptor, or why the folder cannot be used.
base::Expected<int> OpenCacheDir(const fs::path& dir) {
  std::error_code ec;
  if (dir.has_parent_path()) fs::create_directories(dir.parent_path(), ec);
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST) {
    return base::Unexpected(
        fmt::format("cannot create the cache directory {}: {}", dir.string(), ErrnoText(errno)));
  }
  const fs::path real = fs::canonical(dir, ec);
  if (ec) {
    return base::Unexpected(
        fmt::format("cannot resolve the cache directory {}: {}", dir.string(), ec.message()));
  }
  const std::string fix =
      "; a library planted there would run in this process, so the cache directory must belong "
      "to this user and be writable by no one else, and each folder above it must be this "
      "user's or root's and not writable by others unless sticky, as /tmp (chmod go-w, or set "
      "REWARDC_CACHE_DIR to a folder of your own)";
  fs::path at = real.root_path();
  std::vector<fs::path> chain = {at};
  for (const fs::path& part : real.relative_path()) chain.push_back(at /= part);
  for (size_t i = 0; i + 1 < chain.size(); ++i) {
    struct stat st {};
    if (::lstat(chain[i].c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
      return base::Unexpected(
          fmt::format("cannot check {} (on the way to the cache directory)", chain[i].string()));
    }
    const bool owner_ok = st.st_uid == ::geteuid() || st.st_uid == 0;
    const bool mode_ok = (st.st_mode & (S_IWGRP | S_IWOTH)) == 0 || (st.st_mode & S_ISVTX) != 0;
    if (!owner_ok || !mode_ok) {
      return base::Unexpected(fmt::format(
          "{}, on the way to the cache directory {}, {}{}", chain[i].string(), real.string(),
          owner_ok ? fmt::format("is writable by others (mode {:o})", st.st_mode & 07777)
                   : fmt::format("belongs to another user (uid {})", st.st_uid),
          fix));
    }
  }
  const int fd = ::open(real.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) {
    return base::Unexpected(
        fmt::format("cannot open the cache directory {}: {}", real.string(), ErrnoText(errno)));
  }
  struct stat st {};
  std::string why = ::fstat(fd, &st) != 0 ? "cannot be checked"
                                          : NotPrivate(st, "the cache directory " + real.string());
  if (!why.empty()) {
    ::close(fd);
    return base::Unexpected(why + fix);
  }
  return fd;
}

constexpr size_t kMaxFileBytes = size_t{256} << 20;  // a kernel library is tens of KB

// The whole of the regular file dirfd/name, when it belongs to this user
// and nobody else can write it. nullopt when it is missing (*why stays
// empty) or unfit (*why says why).
std::optional<std::string> ReadPrivateFile(int dirfd, const std::string& name, std::string* why) {
  Fd fd(::openat(dirfd, name.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC));
  if (!fd.ok()) {
    if (errno != ENOENT) *why = fmt::format("cannot open {}: {}", name, ErrnoText(errno));
    return std::nullopt;
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode)) {
    *why = name + " is not a regular file";
    return std::nullopt;
  }
  if (std::string w = NotPrivate(st, name); !w.empty()) {
    *why = std::move(w);
    return std::nullopt;
  }
  if (static_cast<size_t>(st.st_size) > kMaxFileBytes) {
    *why = name + " is too large";
    return std::nullopt;
  }
  std::string data;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd.get(), buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      *why = fmt::format("cannot read {}: {}", name, ErrnoText(errno));
      return std::nullopt;
    }
    if (n == 0) break;
    data.append(buffer, static_cast<size_t>(n));
    if (data.size() > kMaxFileBytes) {
      *why = name + " is too large";
      return std::nullopt;
    }
  }
  return data;
}

bool WriteAll(int fd, std::string_view data) {
  while (!data.empty()) {
    const ssize_t n = ::write(fd, data.data(), data.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data.remove_prefix(static_cast<size_t>(n));
  }
  return true;
}

// Writes dirfd/name (mode 0600) through a new temporary file renamed into
// place, so a reader finds the old file, the new one or none.
base::Status WritePrivateFile(int dirfd, const std::string& name, std::string_view data) {
  static std::atomic<int> counter{0};
  const std::string tmp = fmt::format("{}.tmp.{}.{}", name, ::getpid(), counter.fetch_add(1));
  const int fd =
      ::openat(dirfd, tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
  if (fd < 0)
    return base::Status::Error(fmt::format("cannot create {}: {}", tmp, ErrnoText(errno)));
  const bool written = WriteAll(fd, data);
  const bool closed = ::close(fd) == 0;
  if (!written || !closed || ::renameat(dirfd, tmp.c_str(), dirfd, name.c_str()) != 0) {
    const int e = errno;
    ::unlinkat(dirfd, tmp.c_str(), 0);
    return base::Status::Error(fmt::format("cannot write {}: {}", name, ErrnoText(e)));
  }
  return base::Status::Ok();
}

// A fresh folder of this process's own in the temp dir (mkdtemp: mode 0700,
// an unguessable name), where the compiler reads the source and writes the
// library: no other user can put anything in its way. Removed at the end
// unless kept (for a bug report).
struct BuildDir {
  fs::path path;
  bool keep = false;
  BuildDir() {
    std::error_code ec;
    std::string pattern = (fs::temp_directory_path(ec) / "rewardc-build-XXXXXX").string();
    if (!ec && ::mkdtemp(pattern.data()) != nullptr) path = pattern;
  }
  BuildDir(const BuildDir&) = delete;
  BuildDir& operator=(const BuildDir&) = delete;
  ~BuildDir() {
    std::error_code ec;
    if (!path.empty() && !keep) fs::remove_all(path, ec);
  }
};

// Writes folder/name, a new file (mode 0600) in a folder of this process's own.
base::Status WriteFileIn(const fs::path& folder, const std::string& name, std::string_view data) {
  const fs::path path = folder / name;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
  if (fd < 0)
    return base::Status::Error(
        fmt::format("cannot create {}: {}", path.string(), ErrnoText(errno)));
  const bool written = WriteAll(fd, data);
  if (::close(fd) != 0 || !written)
    return base::Status::Error(fmt::format("cannot write {}", path.string()));
  return base::Status::Ok();
}

// Runs argv in folder cwd with stdout and stderr to log; the exit status, or
// -1 when it could not start.
int Run(const std::vector<std::string>& argv, const fs::path& cwd, const fs::path& log) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0600);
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

// A kernel library loaded from bytes in memory: they are copied into a
// sealed memfd (no more writes, no resizing) and dlopen maps that through
// /proc/self/fd/N, so what runs is exactly the bytes that were verified,
// whatever happens to the cache's files meanwhile.
struct LoadedLibrary {
  void* handle = nullptr;
  int fd = -1;
  std::string path;  // /proc/self/fd/N
  LoadedLibrary() = default;
  LoadedLibrary(const LoadedLibrary&) = delete;
  LoadedLibrary& operator=(const LoadedLibrary&) = delete;
  ~LoadedLibrary() {
    if (handle != nullptr) ::dlclose(handle);
    // dlopen finds a library loaded already by its path: while one is
    // loaded from /proc/self/fd/N, N must not name another kernel's memfd.
    // Closed only when the library is really gone (a library marked
    // NODELETE stays after dlclose; its descriptor then stays open too).
    if (fd < 0) return;
    if (handle != nullptr) {
      if (void* still = ::dlopen(path.c_str(), RTLD_NOW | RTLD_NOLOAD)) {
        ::dlclose(still);
        return;
      }
    }
    ::close(fd);
  }
};

base::Expected<std::shared_ptr<LoadedLibrary>> LoadLibrary(std::string_view bytes) {
  auto lib = std::make_shared<LoadedLibrary>();
  lib->fd = ::memfd_create("rewardc-kernel", MFD_CLOEXEC | MFD_ALLOW_SEALING);
  if (lib->fd < 0) {
    return base::Unexpected("cannot create a memory file for the kernel: " + ErrnoText(errno));
  }
  if (!WriteAll(lib->fd, bytes) ||
      ::fcntl(lib->fd, F_ADD_SEALS, F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_WRITE | F_SEAL_SEAL) !=
          0) {
    return base::Unexpected("cannot fill and seal the kernel's memory file: " + ErrnoText(errno));
  }
  lib->path = fmt::format("/proc/self/fd/{}", lib->fd);
  lib->handle = ::dlopen(lib->path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (lib->handle == nullptr) {
    const char* why = ::dlerror();
    return base::Unexpected(fmt::format("cannot load the kernel through {}: {}", lib->path,
                                        why != nullptr ? why : "unknown error"));
  }
  return lib;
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
//
// What may go into the source: the fixed text below, OpCodeName's fixed
// names, and integers formatted here (op positions, register, column,
// uniform and component indices, counts). Nothing else of the Program is
// read: not its component, parameter or observable names (text of the
// reward, kept by the host in Program), not its source spans, not even its
// constants (they live in the uniform table). So the source is a function
// of the program's structure alone, whatever the reward's text says.
std::string KernelSource(const Program& p, int id) {
  std::string body;     // the loop body
  std::string columns;  // obs column pointers
  std::string loads;    // uniforms read once per call
  std::map<uint32_t, bool> obs_used, uniform_used, reciprocal_used, exponent_used;
  std::vector<std::string> reg_name(p.num_registers);

  auto operand = [&](const Operand& o) -> std::string {
    switch (o.source) {
      case Source::kRegister:
        assert(o.index < reg_name.size() && !reg_name[o.index].empty() &&
               "register read before written");
        return reg_name[o.index];
      case Source::kObs: obs_used[o.index] = true; return fmt::format("c{0}[e * s{0}]", o.index);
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
    if (in.code == OpCode::kPow && in.b.source == Source::kUniform)
      exponent_used[in.b.index] = true;
    // the comment: the op's position and its name from OpCodeName's fixed table
    body += fmt::format("    const double {} = {};  // {} (op {})\n", name, Expr(in, a, b, c),
                        OpCodeName(in.code), i);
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
    comp_stores += fmt::format("      components[{} * nn + e] = {};\n", c, v);
    if (covered(v)) {
      mark_store +=
          fmt::format("  if (kComponents) marks[{}] = m0;  // a term of the total\n", c + 1);
      continue;
    }
    comp_stores += fmt::format("      m{} |= Mark({});\n", c + 1, v);
    mark_init += fmt::format("  uint64_t m{} = 0;\n", c + 1);
    mark_store += fmt::format("  if (kComponents) marks[{0}] = m{0};\n", c + 1);
  }
  std::string strided = "false";
  for (const auto& [index, used] : obs_used) {
    columns += fmt::format("  const double* __restrict c{0} = columns[{0}];\n", index);
    columns += fmt::format("  const std::ptrdiff_t s{0} = kStrided ? strides[{0}] : 1;\n", index);
    strided += fmt::format(" || strides[{}] != 1", index);
  }
  for (const auto& [index, used] : uniform_used)
    loads += fmt::format("  const double u{0} = uniforms[{0}];\n", index);
  std::string exact = "true";
  for (const auto& [index, used] : reciprocal_used) {
    loads += fmt::format("  const double u{0}_inv = 1.0 / u{0};\n", index);
    exact += fmt::format(" && rewardc_native::ops::ExactReciprocal(uniforms[{}])", index);
  }
  std::string squares = "true";
  for (const auto& [index, used] : exponent_used)
    squares += fmt::format(" && uniforms[{}] == 2.0", index);

  std::string src;
  src += fmt::format("// kernel {}: {} varying ops, {} components\n", id, p.varying_code.size(),
                     p.components.size());
  src += fmt::format("namespace rewardc_native::kernel{} {{\n", id);
  src += "template <bool kComponents, bool kReciprocals, bool kSquares, bool kStrided>\n";
  src +=
      "void Run(int n, const double* const* __restrict columns, const std::ptrdiff_t* __restrict "
      "strides,\n";
  src +=
      "         const double* __restrict uniforms, double* __restrict rewards, double* __restrict "
      "components,\n";
  src += "         uint64_t* __restrict marks) {\n";
  src += "  const std::ptrdiff_t nn = n;\n";
  src += columns + loads + mark_init;
  src +=
      "  (void)nn; (void)columns; (void)strides; (void)uniforms; (void)components; "
      "(void)kReciprocals; (void)kSquares;\n";
  // No iteration reads what another writes (the outputs are restrict and
  // each component's row is its own): said outright, because GCC cannot see
  // that components[i * nn + e] and components[j * nn + e] never meet and
  // gives up on vectorising once the pairs to check at run time pass ten
  // (from six components on). Other compilers ignore the pragma (-w).
  src += "#pragma GCC ivdep\n";
  src += "  for (std::ptrdiff_t e = 0; e < nn; ++e) {\n";
  src += body + stores;
  if (!comp_stores.empty()) src += "    if constexpr (kComponents) {\n" + comp_stores + "    }\n";
  src += "  }\n" + mark_store + "}\n}  // namespace rewardc_native::kernel" + std::to_string(id) +
         "\n\n";
  src += fmt::format(
      "extern \"C\" void {}{}(int n, const double* const* columns, const std::ptrdiff_t* "
      "strides,\n",
      kSymbolPrefix, id);
  src +=
      "                      const double* uniforms, double* rewards, double* components, "
      "uint64_t* marks) {\n";
  src += fmt::format("  using rewardc_native::kernel{}::Run;\n", id);
  src += "  const bool reciprocals = " + exact + ";\n";
  src += "  const bool squares = " + squares + ";\n";
  src += "  const bool strided = " + strided + ";\n";
  src +=
      "  using K = void (*)(int, const double* const*, const std::ptrdiff_t*, const double*, "
      "double*, double*, uint64_t*);\n";
  // Which copies of the loop the library holds: with and without
  // components; contiguous (a stride of 1 is a constant, so loads
  // vectorise) with and without reciprocals, or strided, which always
  // divides (multiplying by an exact reciprocal gives the same bits). Each
  // with every uniform exponent 2 (kSquares); a program with uniform
  // exponents has two more copies, strided ones, that test them per env and
  // serve any call where one is not 2 (they call pow, so neither a stride
  // of 1 nor a reciprocal would gain anything there). Six copies, or eight.
  const std::string unsquared = exponent_used.empty() ? "true" : "false";
  src += "  static const K kRuns[2][2] = {  // [components][reciprocals]\n";
  src += "      {Run<false, false, true, false>, Run<false, true, true, false>},\n";
  src += "      {Run<true, false, true, false>, Run<true, true, true, false>}};\n";
  src += "  static const K kStridedRuns[2][2] = {  // [components][squares]\n";
  src += fmt::format("      {{Run<false, false, {0}, true>, Run<false, false, true, true>}},\n",
                     unsquared);
  src += fmt::format("      {{Run<true, false, {0}, true>, Run<true, false, true, true>}}}};\n",
                     unsquared);
  src += "  const bool with_components = components != nullptr;\n";
  src += "  const K run = strided || !squares ? kStridedRuns[with_components][squares]\n";
  src += "                                    : kRuns[with_components][reciprocals];\n";
  src += "  run(n, columns, strides, uniforms, rewards, components, marks);\n";
  src += "}\n\n";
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
  if (const std::string arch = REWARDC_NATIVE_ARCH_FLAG; !arch.empty()) flags.push_back(arch);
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
  // the key: the layout of the cache's files, the compiler, its flags, the source
  std::string keyed = fmt::format("rewardc native cache 2\n{}\n", compiler);
  for (const std::string& f : flags) keyed += f + '\0';
  const std::string key = Sha256Hex(keyed + "\n" + source);
  if (key.empty()) {
    result.error = "cannot compute SHA-256 (OpenSSL)";
    return finish();
  }
  const fs::path dir = NativeCacheDir(options);
  base::Expected<int> cache_fd = OpenCacheDir(dir);
  if (!cache_fd) {
    result.error = cache_fd.error();
    return finish();
  }
  const Fd cache(*cache_fd);
  // <key>.so, its checksum <key>.sha256, and <key>.cc, the source it was built from
  const std::string so = key + ".so", sum = key + ".sha256", cc = key + ".cc";
  result.library = dir / so;

  // A cached library counts only when its checksum and its source match
  // (what is wrong with one is said, and it is built again).
  std::string library;
  std::string why;
  std::optional<std::string> bytes = ReadPrivateFile(cache.get(), so, &why);
  if (bytes) {
    const std::optional<std::string> stored = ReadPrivateFile(cache.get(), sum, &why);
    const std::optional<std::string> built_from = ReadPrivateFile(cache.get(), cc, &why);
    if (!stored || !built_from) {
      if (why.empty()) why = "its checksum or source is missing";
    } else if (*stored != Checksum(*bytes, so)) {
      why = "it does not match its checksum";
    } else if (*built_from != source) {
      why = "its source differs";
    } else {
      library = std::move(*bytes);
      result.cached = true;
    }
  }
  if (!result.cached && !why.empty()) {
    result.warning = fmt::format("the cached kernel {} was not used ({}); built again",
                                 result.library.string(), why);
  }
  if (!result.cached) {
    BuildDir build;
    if (build.path.empty()) {
      result.error = "cannot create a private build folder in the temp dir: " + ErrnoText(errno);
      return finish();
    }
    if (base::Status written = WriteFileIn(build.path, "kernel.cc", source); !written) {
      result.error = written.message();
      return finish();
    }
    std::vector<std::string> argv = {compiler};
    argv.insert(argv.end(), flags.begin(), flags.end());
    argv.insert(argv.end(), {"kernel.cc", "-o", "kernel.so"});
    const fs::path log = build.path / "compile.log";
    const int rc = Run(argv, build.path, log);
    if (rc != 0) {
      std::string output;
      {
        const Fd build_fd(::open(build.path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
        std::string ignored;
        output = ReadPrivateFile(build_fd.get(), "compile.log", &ignored).value_or("");
      }
      build.keep = rc > 0;
      result.error =
          rc < 0 ? fmt::format("cannot run the C++ compiler `{}` (set REWARDC_CXX)", compiler)
                 : fmt::format("`{}` failed (exit {}) on {} (kept for a bug report):\n{}", compiler,
                               rc, (build.path / "kernel.cc").string(), FirstLines(output, 12));
      return finish();
    }
    {
      const Fd build_fd(::open(build.path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
      std::string read_error;
      std::optional<std::string> built = ReadPrivateFile(build_fd.get(), "kernel.so", &read_error);
      if (!built) {
        result.error = fmt::format("the compiler left no usable library: {}",
                                   read_error.empty() ? "kernel.so is missing" : read_error);
        return finish();
      }
      library = std::move(*built);
    }
    // into the cache: the checksum last, so an entry is whole once it has one
    base::Status stored = WritePrivateFile(cache.get(), so, library);
    if (stored) stored = WritePrivateFile(cache.get(), cc, source);
    if (stored) stored = WritePrivateFile(cache.get(), sum, Checksum(library, so));
    if (!stored) {
      result.error =
          fmt::format("cannot store the built library in {}: {}", dir.string(), stored.message());
      return finish();
    }
  }
  base::Expected<std::shared_ptr<LoadedLibrary>> loaded_library = LoadLibrary(library);
  if (!loaded_library) {
    result.error = loaded_library.error();
    return finish();
  }
  std::shared_ptr<LoadedLibrary> loaded = *loaded_library;
  std::vector<Program::NativeKernel> kernels;
  for (size_t i = 0; i < programs.size(); ++i) {
    const std::string name = fmt::format("{}{}", kSymbolPrefix, i);
    void* symbol = ::dlsym(loaded->handle, name.c_str());
    if (symbol == nullptr) {
      result.error = fmt::format("{} has no {}", result.library.string(), name);
      return finish();
    }
    kernels.push_back(reinterpret_cast<Program::NativeKernel>(symbol));
  }
  // all or nothing: attached only once every kernel was found
  for (size_t i = 0; i < programs.size(); ++i) programs[i]->AttachNativeKernel(kernels[i], loaded);
  result.ok = true;
  return finish();
}

NativeResult AttachNative(Program& program, const NativeOptions& options) {
  Program* one[] = {&program};
  return AttachNative(one, options);
}

}  // namespace rewardc::runtime
