// The native tier of a reward program: the program's varying code written out
// as one C++ loop over the envs, built into a shared library by the system's
// C++ compiler, loaded with dlopen and attached to the Program, whose Evaluate
// then calls it instead of interpreting the ops.
//
// Consumes: a finished runtime::Program (its varying code and outputs).
// Produces: C++ source (NativeSource), and a Program whose Evaluate runs the
// compiled kernel (AttachNative). Parameters stay in the uniform table that
// Evaluate passes to the kernel, so SetParam still needs no recompile; the
// non-finite counting and replacing stays in Program::Evaluate.
//
// Results are the interpreter's, bit for bit: the kernel applies the same
// scalar operations (runtime/scalar_ops.h is pasted into the source) in the
// same order, with floating-point contraction off. Built libraries are kept
// in a cache directory keyed by a hash of the source, the compiler and its
// flags, so a reward seen before loads in about a millisecond.
//
// Reward text is untrusted, and this is where it would otherwise become
// code: so the source holds nothing of it. It is written from the program's
// structure only (ops, operand indices, counts, all formatted here); names,
// spans and constants stay in the Program the host holds, and comments name
// ops by position. The C++ source is therefore the same for any two rewards
// that differ only in names or constants.
//
// What the native tier trusts: the compiler (NativeCompiler: $REWARDC_CXX
// or the one rewardc was built with, found through $PATH when it is a bare
// name) and its flags, the temp dir where it builds (in a fresh folder of
// mode 0700), and the cache folder, which must belong to this user and be
// writable by no one else, with every folder above it this user's or
// root's and not writable by others (unless sticky, as /tmp). A library is
// taken from the cache only when it is this user's, not writable by others,
// and matches the SHA-256 stored beside it, as its source matches the
// program's; the verified bytes are then loaded from a sealed memory file,
// never from the cache's path, so nothing can swap the file between the
// check and dlopen.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "runtime/program.h"

namespace rewardc::runtime {

struct NativeOptions {
  // The C++ compiler: empty means $REWARDC_CXX, else the compiler rewardc was built with.
  std::string compiler;
  // Flags before the source file; empty means kDefaultNativeFlags, the -march= rewardc was
  // built with (if any), then $REWARDC_NATIVE_FLAGS.
  std::vector<std::string> flags;
  // Where libraries are kept: empty means $REWARDC_CACHE_DIR/native, else
  // $XDG_CACHE_HOME/rewardc/native, else ~/.cache/rewardc/native, else the temp dir.
  std::filesystem::path cache_dir;
  // Programs with more varying ops than this stay interpreted (compile time grows with size).
  size_t max_ops = 20000;
};

// -O3 like the hand-written baseline; contraction off so a * b + c is never
// fused into one rounding (the interpreter rounds twice); no errno from libm,
// which lets sqrt inline and vectorise without changing any result; and no
// floating-point traps: rewardc never unmasks them nor reads the exception
// flags, and only with this may GCC compute both sides of a comparison's
// select and blend them (a compare may raise a flag, so under the default
// it stays a branch and the loop scalar). It changes no value: the
// optimisations that do have flags of their own (-fassociative-math,
// -ffinite-math-only, -fno-signed-zeros, ...), none set here, and it is
// clang's default. The tests of the native tier check every op, bit for
// bit, under these flags.
inline const std::vector<std::string> kDefaultNativeFlags = {"-O3",
                                                             "-std=c++17",
                                                             "-fPIC",
                                                             "-shared",
                                                             "-ffp-contract=off",
                                                             "-fno-math-errno",
                                                             "-fno-trapping-math",
                                                             "-w"};

struct NativeResult {
  bool ok = false;
  bool cached = false;  // the library was already built
  std::string error;    // why the program stays interpreted (when !ok)
  std::string warning;  // a cached library that was not used, and why (it was built again)
  double build_ms = 0;  // generating, compiling (or finding) and loading
  std::filesystem::path library;
};

// The C++ translation unit for programs: self-contained, one extern "C"
// function `rewardc_kernel_<i>` per program (see Program::NativeKernel).
std::string NativeSource(std::span<const Program* const> programs);
std::string NativeSource(const Program& program);

// Builds (or finds in the cache) the kernel and attaches it to program. On
// failure the program is left as it was (interpreted) and error says why:
// no compiler, a compiler error (with its first lines), a program too large,
// a cache directory that cannot be written or that others could write to.
NativeResult AttachNative(Program& program, const NativeOptions& options = {});
// Several programs in one library, one compiler run (a design round's
// samples, tests); all are attached or none.
NativeResult AttachNative(std::span<Program* const> programs, const NativeOptions& options = {});

// The options as resolved from the environment (for messages and tests).
std::string NativeCompiler(const NativeOptions& options);
std::vector<std::string> NativeFlags(const NativeOptions& options);
std::filesystem::path NativeCacheDir(const NativeOptions& options);

}  // namespace rewardc::runtime
