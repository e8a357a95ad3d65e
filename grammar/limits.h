// Input limits of the reward language's front end.
//
// Kept apart from the ANTLR-facing headers so that any layer can name them
// (tests, docs, the CLI) without seeing ANTLR.
#pragma once

namespace rewardc::grammar {

// Input limits. Each bounds the work and the recursion depth of the parser
// and of every later pass, so no input can exhaust the stack or hang.
// Brackets nest at most this deep: LLM rewards rarely exceed 6, and each
// level costs several parser frames.
inline constexpr int kMaxBracketDepth = 100;
// Tokens per logical line: a 30-line reward has lines of 10-60 tokens. Long
// operator chains build ASTs this deep, which later passes walk recursively.
inline constexpr int kMaxLineTokens = 5000;
// Tokens per file: about 100 times a typical reward.
inline constexpr int kMaxFileTokens = 200000;
// Indentation levels: nested blocks deeper than this are never meaningful here.
inline constexpr int kMaxIndentDepth = 50;

}  // namespace rewardc::grammar
