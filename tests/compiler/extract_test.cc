// Tests for compiler/extract.h: finding the reward's code block in an LLM
// answer, with positions that still point into the answer.
#include "compiler/extract.h"

#include <string>

#include <gtest/gtest.h>

#include "compiler/diagnostics.h"
#include "compiler/frontend.h"
#include "compiler/source.h"
#include "tasks/task_spec.h"

namespace rewardc::compiler::extract_test {
namespace {

const tasks::TaskSpec& Hovering() {
  static const tasks::TaskSpec task = *tasks::LoadTask("quadcopter/hovering").spec;
  return task;
}

// Runs ExtractCode alone.
struct Extracted {
  explicit Extracted(const std::string& text) : source("answer.md", text) {
    ok = ExtractCode(source, sink);
  }
  bool Has(Code code) const {
    for (const Diagnostic& d : sink.diagnostics()) {
      if (d.code == code) return true;
    }
    return false;
  }
  SourceFile source;
  DiagnosticSink sink;
  bool ok = false;
};

TEST(ExtractTest, PlainSourceIsLeftAsItIs) {
  const std::string text = "def reward_function(copter_pos):\n    return copter_pos[2]\n";
  Extracted e(text);
  EXPECT_TRUE(e.ok);
  EXPECT_EQ(e.source.code(), text);
  EXPECT_TRUE(e.sink.diagnostics().empty());
}

TEST(ExtractTest, SinglePythonBlockKeepsPositions) {
  const std::string text =
      "Here is a reward for hovering:\n"
      "\n"
      "```python\n"
      "import numpy as np\n"
      "\n"
      "def reward_function(copter_pos, target_pos):\n"
      "    return -np.linalg.norm(copter_pos - target_poss)\n"
      "```\n"
      "\n"
      "It rewards closeness (and is negative elsewhere).\n";
  Extracted e(text);
  ASSERT_TRUE(e.ok);
  EXPECT_EQ(e.source.code().size(), text.size());
  EXPECT_EQ(e.source.code().find("Here"), std::string::npos);
  EXPECT_EQ(e.source.code().find("```"), std::string::npos);
  EXPECT_NE(e.source.code().find("def reward_function"), std::string::npos);

  FrontEnd fe = RunFrontEnd("answer.md", text, Hovering());
  ASSERT_EQ(fe.sink.error_count(), 1);
  const Diagnostic* unknown = nullptr;
  for (const Diagnostic& d : fe.sink.diagnostics()) {
    if (d.code == Code::E0101) unknown = &d;
  }
  ASSERT_NE(unknown, nullptr);
  const LineCol at = fe.source->Position(unknown->span.begin);
  EXPECT_EQ(at.line, 7);  // a line of the answer, not of the block
  EXPECT_EQ(at.column, 41);
  EXPECT_EQ(fe.source->Text(unknown->span), "target_poss");
}

TEST(ExtractTest, FenceWithoutLanguage) {
  Extracted e(
      "Try this:\n"
      "```\n"
      "def reward_function(copter_pos):\n"
      "    return copter_pos[2]\n"
      "```\n");
  EXPECT_TRUE(e.ok);
  EXPECT_EQ(e.source.code().find("Try"), std::string::npos);
  EXPECT_TRUE(e.sink.diagnostics().empty());
}

TEST(ExtractTest, TildeFences) {
  Extracted e(
      "Answer:\n"
      "~~~python\n"
      "def reward_function(copter_pos):\n"
      "    return copter_pos[2]\n"
      "~~~\n");
  EXPECT_TRUE(e.ok);
  EXPECT_EQ(e.source.code().find("~~~"), std::string::npos);
  EXPECT_NE(e.source.code().find("def reward_function"), std::string::npos);
}

TEST(ExtractTest, AnswerCutOffInsideItsBlock) {
  const std::string text =
      "Here you go:\n"
      "```python\n"
      "import numpy as np\n"
      "def reward_function(copter_pos, target_pos):\n"
      "    return -np.linalg.norm(copter_pos - target_pos)\n";
  Extracted e(text);
  EXPECT_TRUE(e.ok);
  EXPECT_NE(e.source.code().find("return -np.linalg.norm"), std::string::npos);
  FrontEnd fe = RunFrontEnd("answer.md", text, Hovering());
  EXPECT_FALSE(fe.sink.has_errors());
}

TEST(ExtractTest, NoCode) {
  Extracted e(
      "I cannot write the reward without more information about the robot.\n"
      "Could you describe the observation space?\n");
  EXPECT_FALSE(e.ok);
  EXPECT_TRUE(e.Has(Code::E0016));
}

TEST(ExtractTest, BlocksWithoutAFunctionAreNoCode) {
  Extracted e(
      "Install numpy first:\n"
      "```bash\n"
      "pip install numpy\n"
      "```\n"
      "```python\n"
      "x = 1\n"
      "```\n");
  EXPECT_FALSE(e.ok);
  EXPECT_TRUE(e.Has(Code::E0016));
}

TEST(ExtractTest, TwoCandidateBlocks) {
  Extracted e(
      "First:\n"
      "```python\n"
      "def reward_function(copter_pos):\n"
      "    return copter_pos[2]\n"
      "```\n"
      "Or:\n"
      "```python\n"
      "def reward_function(copter_pos):\n"
      "    return -copter_pos[2]\n"
      "```\n");
  EXPECT_FALSE(e.ok);
  ASSERT_TRUE(e.Has(Code::E0017));
  const Diagnostic& d = e.sink.diagnostics().front();
  EXPECT_EQ(e.source.Position(d.span.begin).line, 3);
  ASSERT_EQ(d.labels.size(), 1u);
  EXPECT_EQ(e.source.Position(d.labels[0].span.begin).line, 8);
}

TEST(ExtractTest, PythonBlockChosenAmongOthers) {
  const std::string text =
      "The environment is set up with:\n"
      "```bash\n"
      "def not_python() { echo; }\n"
      "```\n"
      "and the reward is:\n"
      "```python\n"
      "def reward_function(copter_pos):\n"
      "    return copter_pos[2]\n"
      "```\n";
  Extracted e(text);
  ASSERT_TRUE(e.ok);
  EXPECT_EQ(e.source.code().find("not_python"), std::string::npos);
  EXPECT_NE(e.source.code().find("def reward_function"), std::string::npos);
  FrontEnd fe = RunFrontEnd("answer.md", text, Hovering());
  EXPECT_FALSE(fe.sink.has_errors());
}

}  // namespace
}  // namespace rewardc::compiler::extract_test
