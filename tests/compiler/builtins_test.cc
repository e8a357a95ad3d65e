// Tests for compiler/builtins.h: the builtin table is well formed and the
// common functions are found.
#include "compiler/builtins.h"

#include <algorithm>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace rewardc::compiler {
namespace {

TEST(BuiltinsTest, NoDuplicateNames) {
  std::set<std::pair<Library, std::string>> seen;
  for (const Builtin& b : AllBuiltins()) {
    EXPECT_TRUE(seen.emplace(b.library, b.name).second) << ModuleName(b.library) << "." << b.name;
  }
}

TEST(BuiltinsTest, EveryEntryIsDocumented) {
  for (const Builtin& b : AllBuiltins()) {
    ASSERT_NE(b.name, nullptr);
    const std::string name = b.name;
    EXPECT_FALSE(name.empty());
    ASSERT_NE(b.signature, nullptr) << name;
    ASSERT_NE(b.doc, nullptr) << name;
    EXPECT_FALSE(std::string(b.signature).empty()) << name;
    EXPECT_FALSE(std::string(b.doc).empty()) << name;
    EXPECT_LE(b.min_args, b.max_args) << name;
    EXPECT_GE(b.min_args, 0) << name;
  }
}

TEST(BuiltinsTest, FindsCommonFunctions) {
  const Builtin* norm = FindBuiltin(Library::kNumpy, "linalg.norm");
  ASSERT_NE(norm, nullptr);
  EXPECT_EQ(norm->op, BuiltinOp::kNorm);

  const Builtin* torch_norm = FindBuiltin(Library::kTorch, "norm");
  ASSERT_NE(torch_norm, nullptr);
  EXPECT_EQ(torch_norm->op, BuiltinOp::kNorm);

  const Builtin* sqrt = FindBuiltin(Library::kMath, "sqrt");
  ASSERT_NE(sqrt, nullptr);
  EXPECT_EQ(sqrt->op, BuiltinOp::kSqrt);

  const Builtin* sum = FindBuiltin(Library::kMethod, "sum");
  ASSERT_NE(sum, nullptr);
  EXPECT_EQ(sum->op, BuiltinOp::kSum);

  EXPECT_EQ(FindBuiltin(Library::kNumpy, "linalg.normm"), nullptr);
  EXPECT_EQ(FindBuiltin(Library::kTorch, "normtorch"), nullptr);
}

TEST(BuiltinsTest, ModulesAndNames) {
  Library lib;
  ASSERT_TRUE(ModuleFromName("numpy", &lib));
  EXPECT_EQ(lib, Library::kNumpy);
  ASSERT_TRUE(ModuleFromName("torch", &lib));
  EXPECT_EQ(lib, Library::kTorch);
  ASSERT_TRUE(ModuleFromName("math", &lib));
  EXPECT_EQ(lib, Library::kMath);
  EXPECT_FALSE(ModuleFromName("os", &lib));
  EXPECT_TRUE(IsSubmodule(Library::kNumpy, "linalg"));
  EXPECT_FALSE(IsSubmodule(Library::kNumpy, "random"));
  const std::vector<std::string> names = BuiltinNames(Library::kNumpy);
  EXPECT_NE(std::find(names.begin(), names.end(), "linalg.norm"), names.end());
}

}  // namespace
}  // namespace rewardc::compiler
