// Tests for compiler/printer.h: printing is idempotent over every error-free
// golden file and every manual reward, and parenthesises minimally.
#include "compiler/printer.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "compiler/frontend.h"
#include "compiler/render.h"

namespace rewardc::compiler::printer_test {
namespace {

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Golden files that expect no error, and every tasks/*/*_manual.py.
std::vector<std::filesystem::path> PrintableFiles() {
  std::vector<std::filesystem::path> paths;
  const std::filesystem::path root(REWARDC_SOURCE_DIR);
  for (const auto& entry : std::filesystem::directory_iterator(root / "tests/golden")) {
    if (entry.path().extension() != ".py") continue;
    if (ReadFile(entry.path()).find("expect: error") != std::string::npos) continue;
    paths.push_back(entry.path());
  }
  for (const auto& robot : std::filesystem::directory_iterator(root / "tasks")) {
    if (!robot.is_directory()) continue;
    for (const auto& entry : std::filesystem::directory_iterator(robot.path())) {
      const std::string name = entry.path().filename().string();
      if (name.size() > 10 && name.ends_with("_manual.py")) paths.push_back(entry.path());
    }
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

// Parses `text` (which must have no syntax error) and prints it back.
std::string Reprint(const std::string& name, const std::string& text) {
  FrontEnd fe = ParseOnly(name, text);
  EXPECT_FALSE(fe.sink.has_errors()) << name << ":\n"
                                     << text << "\n"
                                     << RenderText(*fe.source, fe.sink.diagnostics());
  return PrintModule(fe.module);
}

class PrinterRoundTripTest : public ::testing::TestWithParam<std::filesystem::path> {};

TEST_P(PrinterRoundTripTest, PrintIsIdempotent) {
  const std::string name = GetParam().filename().string();
  const std::string once = Reprint(name, ReadFile(GetParam()));
  const std::string twice = Reprint(name + " (printed)", once);
  EXPECT_EQ(once, twice);
}

INSTANTIATE_TEST_SUITE_P(Files, PrinterRoundTripTest, ::testing::ValuesIn(PrintableFiles()),
                         [](const ::testing::TestParamInfo<std::filesystem::path>& info) {
                           std::string name = info.param.parent_path().filename().string() + "_" +
                                              info.param.stem().string();
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

TEST(PrinterRoundTripTest, FindsFilesToPrint) { EXPECT_GE(PrintableFiles().size(), 9u); }

// The printed form of `expr` as the value of a return statement.
std::string PrintedExpr(const std::string& expr) {
  const std::string printed = Reprint("<expr>", "def f(a, b, c, x, y):\n    return " + expr + "\n");
  const std::string prefix = "def f(a, b, c, x, y):\n    return ";
  EXPECT_EQ(printed.rfind(prefix, 0), 0u) << printed;
  std::string out = printed.substr(std::min(prefix.size(), printed.size()));
  while (!out.empty() && out.back() == '\n') out.pop_back();
  return out;
}

TEST(PrinterTest, KeepsNeededParentheses) {
  EXPECT_EQ(PrintedExpr("(a + b) * c"), "(a + b) * c");
  EXPECT_EQ(PrintedExpr("a - (b - c)"), "a - (b - c)");
  EXPECT_EQ(PrintedExpr("a / (b * c)"), "a / (b * c)");
  EXPECT_EQ(PrintedExpr("(-x) ** 2"), "(-x) ** 2");
  EXPECT_EQ(PrintedExpr("(a ** b) ** c"), "(a ** b) ** c");
  EXPECT_EQ(PrintedExpr("(a < b) < c"), "(a < b) < c");
  EXPECT_EQ(PrintedExpr("(x if c else y) + 1"), "(x if c else y) + 1");
}

TEST(PrinterTest, DropsRedundantParentheses) {
  EXPECT_EQ(PrintedExpr("((a * b)) + (c)"), "a * b + c");
  EXPECT_EQ(PrintedExpr("(a - b) - c"), "a - b - c");
  EXPECT_EQ(PrintedExpr("a ** (b ** c)"), "a ** b ** c");
  EXPECT_EQ(PrintedExpr("(-x ** 2)"), "-x ** 2");
}

TEST(PrinterTest, PrintsOperatorsAsWritten) {
  EXPECT_EQ(PrintedExpr("-x ** 2"), "-x ** 2");
  EXPECT_EQ(PrintedExpr("2 ** -1"), "2 ** -1");
  EXPECT_EQ(PrintedExpr("a < b <= c"), "a < b <= c");
  EXPECT_EQ(PrintedExpr("x if c else y"), "x if c else y");
  EXPECT_EQ(PrintedExpr("not a and b or c"), "not a and b or c");
  EXPECT_EQ(PrintedExpr("1e-6 + .5 + 1_000 + 0x10"), "1e-6 + .5 + 1_000 + 0x10");
}

TEST(PrinterTest, PrintsFourSpaceBlocks) {
  const std::string printed = Reprint("<block>",
                                      "def f(a):\n"
                                      "  if a > 0:\n"
                                      "        return 1.0\n"
                                      "  else:\n"
                                      "   return 2.0\n");
  EXPECT_EQ(printed,
            "def f(a):\n"
            "    if a > 0:\n"
            "        return 1.0\n"
            "    else:\n"
            "        return 2.0\n");
}

}  // namespace
}  // namespace rewardc::compiler::printer_test
