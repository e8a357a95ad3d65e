// Tests for compiler/builtins.h: the builtin table is well formed and the
// common functions are found.
#include "compiler/builtins.h"

#include <algorithm>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace rewardc::compiler::builtins_test {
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
    // The signature agrees with the table: it shows at least the required
    // positional arguments and no more than are accepted ("..." marks a
    // variadic tail), and each `name=` it shows is an accepted keyword.
    // Constants (np.pi) have no parameter list.
    const std::string sig = b.signature;
    const size_t open = sig.find('(');
    if (open == std::string::npos) {
      EXPECT_EQ(b.max_args, 0) << sig;
      continue;
    }
    ASSERT_EQ(sig.back(), ')') << sig;
    std::vector<std::string> params(1);
    int depth = 0;
    for (size_t i = open + 1; i + 1 < sig.size(); ++i) {
      const char c = sig[i];
      depth += (c == '[' || c == '(') - (c == ']' || c == ')');
      if (c == ',' && depth == 0) {
        params.emplace_back();
      } else if (c != ' ' || !params.back().empty()) {
        params.back() += c;
      }
    }
    if (params.size() == 1 && params[0].empty()) params.clear();
    int bare = 0;
    bool variadic = false;
    for (const std::string& p : params) {
      if (p == "...") {
        variadic = true;
      } else if (const size_t eq = p.find('='); eq != std::string::npos && p[0] != '[') {
        const std::string kw = p.substr(0, eq);
        EXPECT_NE(std::find(b.keywords.begin(), b.keywords.end(), kw), b.keywords.end())
            << sig << ": `" << kw << "` is not an accepted keyword";
      } else {
        ++bare;
      }
    }
    EXPECT_GE(bare, b.min_args) << sig;
    EXPECT_LE(bare, b.max_args) << sig;
    if (variadic) {
      EXPECT_GT(b.max_args, bare) << sig;
    }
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
}  // namespace rewardc::compiler::builtins_test
